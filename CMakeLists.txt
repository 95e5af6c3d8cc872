cmake_minimum_required(VERSION 3.25)
project(crashsim VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Bit-identical results: no fused multiply-add contraction, no fast-math.
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off -fno-fast-math)
# Scalar Eigen: the models work on 3-vectors, which SSE2 packets of two only split and shuffle (the vehicle
# step is 8 % faster without them, bench/bench_vehicle). Defined for every target, so Eigen types have one layout.
add_compile_definitions(EIGEN_DONT_VECTORIZE)

option(CRASHSIM_EDITOR "Build the Dear ImGui case editor (needs GLFW)" ON)
option(CRASHSIM_BENCH "Build the benchmarks in bench/ (off in the sanitizer build)" ON)
option(CRASHSIM_FUZZ "Build the libFuzzer targets in fuzz/ (clang; see tools/fuzz)" OFF)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(doctest REQUIRED)
find_package(assimp REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)

add_subdirectory(engine)
add_subdirectory(render)
add_subdirectory(app)

if(CRASHSIM_FUZZ)
  add_subdirectory(fuzz)
endif()

enable_testing()
add_subdirectory(tests)
if(CRASHSIM_BENCH)
  add_subdirectory(bench)
endif()
