# Results + Model -> abstract scene (no GL) -> OSMesa GL layer -> PNG / MP4 / GIF.
file(GLOB_RECURSE RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(RENDER_SOURCES)
  find_package(ZLIB REQUIRED)  # PNG deflate
  find_package(Threads REQUIRED)  # the video encoder's worker
  add_library(crashsim_render STATIC ${RENDER_SOURCES})
  target_include_directories(crashsim_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(crashsim_render PUBLIC crashsim_engine
                        PRIVATE PkgConfig::OSMESA PkgConfig::STB PkgConfig::LIBAV assimp::assimp ZLIB::ZLIB
                                Threads::Threads)
  # Fonts and models are read from the source tree unless CRASHSIM_ASSETS names another directory.
  target_compile_definitions(crashsim_render PRIVATE CRASHSIM_ASSET_DIR="${PROJECT_SOURCE_DIR}/assets")
endif()
