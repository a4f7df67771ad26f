find_package(doctest REQUIRED)

# doctest's main, compiled once and shared by every test executable.
add_library(mvp_test_main STATIC support/test_main.cpp)
target_link_libraries(mvp_test_main PUBLIC mvp::mvp doctest::doctest)
target_include_directories(mvp_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mvp_test_main PUBLIC MVP_DATA_DIR="${MVP_DATA_DIR}"
                                                 MVP_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
mvp_target_warnings(mvp_test_main)

# The third-party and standard headers every test parses (about 3 s per file otherwise, twice
# in CI), precompiled once by this object library and reused by every test executable. The
# library's own headers are left out so that each test still proves their includes complete.
add_library(mvp_test_pch OBJECT support/pch_anchor.cpp)
# Same usage requirements and flags as the tests below, so that the header is valid for them.
target_link_libraries(mvp_test_pch PRIVATE mvp_test_main $<TARGET_NAME_IF_EXISTS:mvp::io>
                                           $<TARGET_NAME_IF_EXISTS:mvp_tool_lib>)
mvp_target_warnings(mvp_test_pch)
target_precompile_headers(mvp_test_pch PRIVATE
  <doctest/doctest.h> <Eigen/Core> <Eigen/Geometry> <algorithm> <array> <cmath> <cstdint>
  <filesystem> <fstream> <limits> <map> <random> <string> <vector>)

# One executable per tests/test_*.cpp, each registered with CTest.
file(GLOB _mvp_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# tests/test_tool_*.cpp exercise the tool and its building blocks: only with the tool.
if(NOT TARGET mvp_tool_lib)
  list(FILTER _mvp_test_sources EXCLUDE REGEX ".*/test_tool_[^/]*\\.cpp$")
endif()
# tests/test_pcl_*.cpp test the optional PCL adaptor (include/mvp/adaptors/pcl.hpp): built only
# where PCL is found (libpcl-dev; CI does not install it).
find_package(PCL 1.10 QUIET COMPONENTS common)
if(NOT PCL_FOUND)
  message(STATUS "mvp: PCL not found, the PCL adaptor's test (tests/test_pcl_*.cpp) is not built")
  list(FILTER _mvp_test_sources EXCLUDE REGEX ".*/test_pcl_[^/]*\\.cpp$")
endif()
foreach(_src ${_mvp_test_sources})
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE mvp_test_main)
  if(_name MATCHES "^test_pcl_")
    target_include_directories(${_name} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(${_name} PRIVATE ${PCL_LIBRARIES})
  else()
    target_precompile_headers(${_name} REUSE_FROM mvp_test_pch)
  endif()
  if(TARGET mvp::io)
    target_link_libraries(${_name} PRIVATE mvp::io)
  endif()
  # Frame loading, image files and the tool's other building blocks.
  if(TARGET mvp_tool_lib)
    target_link_libraries(${_name} PRIVATE mvp_tool_lib)
  endif()
  mvp_target_warnings(${_name})
  add_test(NAME ${_name} COMMAND ${_name})
  if(TARGET mvp_cli)
    set_tests_properties(${_name} PROPERTIES ENVIRONMENT "MVP_TOOL=$<TARGET_FILE:mvp_cli>")
  endif()
endforeach()

# The datasets of support/dataset_fixture.hpp as a program, for the dataset benchmark
# (bench/dataset/run.sh) and for trying `mvp dataset` by hand.
if(TARGET mvp_tool_lib)
  add_executable(mvp_dataset_fixture support/make_dataset_fixture.cpp)
  target_link_libraries(mvp_dataset_fixture PRIVATE mvp_tool_lib mvp::mvp)
  target_include_directories(mvp_dataset_fixture PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  mvp_target_warnings(mvp_dataset_fixture)
endif()
