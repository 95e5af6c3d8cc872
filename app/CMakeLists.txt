# The `crashsim` command wires case parsing, the engine, writers and render together.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
if(NOT APP_SOURCES)
  return()  # nothing to wire yet
endif()
add_library(crashsim_app STATIC ${APP_SOURCES})
target_include_directories(crashsim_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crashsim_app PUBLIC crashsim_case crashsim_engine PRIVATE nlohmann_json::nlohmann_json)
if(TARGET crashsim_render)
  # What `crashsim run` and the editor share: Model + Results -> the render room's SceneInput.
  file(GLOB SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cpp)
  add_library(crashsim_scene STATIC ${SCENE_SOURCES})
  target_include_directories(crashsim_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(crashsim_scene PUBLIC crashsim_engine crashsim_render)
  target_link_libraries(crashsim_app PUBLIC crashsim_render crashsim_scene)
  target_compile_definitions(crashsim_app PUBLIC CRASHSIM_HAVE_RENDER=1)
endif()
target_compile_definitions(crashsim_app PUBLIC CRASHSIM_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
# MPI is optional: with it `crashsim uncertainty` spreads samples over the ranks of an mpirun/srun launch.
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  target_link_libraries(crashsim_app PRIVATE MPI::MPI_C)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/cli/sample_pool.cpp PROPERTIES COMPILE_DEFINITIONS
                              CRASHSIM_HAVE_MPI=1)
  message(STATUS "MPI found (${MPI_C_LIBRARY_VERSION_STRING}): crashsim uncertainty runs under mpirun")
else()
  message(STATUS "MPI not found: crashsim uncertainty runs on one machine's threads only")
endif()

add_executable(crashsim ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(crashsim PRIVATE crashsim_app)

# ---- The case editor (issue 9): Dear ImGui + GLFW window ----
# crashsim_editor holds everything (document, catalogue, runs, UI, window); only `crashsim edit` opens GLFW, so
# every other command runs without a display. Its top view draws render's scenes through ImGui's draw lists.
if(CRASHSIM_EDITOR)
  pkg_check_modules(IMGUI IMPORTED_TARGET imgui)
  pkg_check_modules(GLFW IMPORTED_TARGET glfw3)
  find_package(Threads REQUIRED)
  if(IMGUI_FOUND AND GLFW_FOUND)
    file(GLOB EDITOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/editor/*.cpp)
    add_library(crashsim_editor STATIC ${EDITOR_SOURCES})
    target_include_directories(crashsim_editor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(crashsim_editor PUBLIC crashsim_case crashsim_engine PkgConfig::IMGUI  # scene_imgui.h
                          PRIVATE nlohmann_json::nlohmann_json PkgConfig::GLFW ${CMAKE_DL_LIBS} Threads::Threads)
    target_link_libraries(crashsim_editor PUBLIC crashsim_scene)  # its top view draws render's scene
    target_link_libraries(crashsim_app PUBLIC crashsim_editor)
    target_compile_definitions(crashsim_app PUBLIC CRASHSIM_HAVE_EDITOR=1)
  else()
    message(WARNING "CRASHSIM_EDITOR: imgui or glfw3 not found; `crashsim edit` will say the editor is not built")
  endif()
endif()
