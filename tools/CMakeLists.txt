# The mvp command-line tool. Its building blocks (frame loading, image files, output writing,
# pictures, evaluation) form a static library that the tool and the tests share.
if(NOT TARGET mvp::io)
  message(FATAL_ERROR "the mvp tool needs nlohmann_json (Debian: nlohmann-json3-dev)")
endif()
find_path(MVP_STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
find_library(MVP_STB_LIBRARY stb REQUIRED)
find_package(ZLIB REQUIRED)  # PNG writing
find_package(Threads REQUIRED)  # pictures are drawn in parallel

# Rooms (docs/DESIGN.md): cli/ the command table's argv front-ends, app/ the typed entry points
# and what they load, compute and write, render/ the pictures. main.cpp is the executable.
file(GLOB _mvp_tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mvp/*/*.cpp)
add_library(mvp_tool_lib STATIC ${_mvp_tool_sources})
target_include_directories(mvp_tool_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mvp)
target_include_directories(mvp_tool_lib SYSTEM PRIVATE ${MVP_STB_INCLUDE_DIR})
target_link_libraries(mvp_tool_lib PUBLIC mvp::io Threads::Threads PRIVATE ${MVP_STB_LIBRARY} ZLIB::ZLIB)
mvp_target_warnings(mvp_tool_lib)
# Eigen, nlohmann-json and the standard headers, parsed once instead of in every source file.
target_precompile_headers(mvp_tool_lib PRIVATE <Eigen/Core> <Eigen/Geometry> <nlohmann/json.hpp>
                          <algorithm> <cmath> <filesystem> <string> <vector>)

add_executable(mvp_cli mvp/main.cpp)
set_target_properties(mvp_cli PROPERTIES OUTPUT_NAME mvp RUNTIME_OUTPUT_DIRECTORY
                                                          ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(mvp_cli PRIVATE mvp_tool_lib)
mvp_target_warnings(mvp_cli)
if(MVP_INSTALL)
  install(TARGETS mvp_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
