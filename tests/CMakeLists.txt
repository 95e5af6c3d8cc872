# One doctest binary per subsystem: tests/test_<room>.cpp -> build/bin/test_<room>.
add_library(crashsim_doctest_main OBJECT doctest_main.cpp)
target_link_libraries(crashsim_doctest_main PUBLIC doctest::doctest)

file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} $<TARGET_OBJECTS:crashsim_doctest_main>)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/engine
                                             ${PROJECT_SOURCE_DIR}/support)
  target_link_libraries(${name} PRIVATE crashsim_case crashsim_engine doctest::doctest nlohmann_json::nlohmann_json)
  foreach(lib crashsim_render crashsim_app)
    if(TARGET ${lib})
      target_link_libraries(${name} PRIVATE ${lib})
    endif()
  endforeach()
  target_compile_definitions(${name} PRIVATE CRASHSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             CRASHSIM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300)
endforeach()
# Reconstruction runs a few hundred short simulations per test case: ~30 s of CPU, far longer on a loaded machine.
set_tests_properties(test_reconstruct PROPERTIES TIMEOUT 1200)
# The report runs a reconstruction and a study with --report (and Chromium); uncertainty interrupts and resumes
# studies: a minute or two of CPU each, far longer on a loaded machine.
set_tests_properties(test_report test_uncertainty PROPERTIES TIMEOUT 900)
