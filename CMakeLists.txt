cmake_minimum_required(VERSION 3.21)

# The version is defined once, in include/mvp/version.hpp.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/mvp/version.hpp" _mvp_version_lines
     REGEX "#define MVP_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(_line ${_mvp_version_lines})
  if(_line MATCHES "#define MVP_VERSION_(MAJOR|MINOR|PATCH) ([0-9]+)")
    set(_mvp_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
  endif()
endforeach()
project(mvp VERSION ${_mvp_MAJOR}.${_mvp_MINOR}.${_mvp_PATCH} LANGUAGES CXX)

option(MVP_BUILD_TESTS "Build the mvp tests" ${PROJECT_IS_TOP_LEVEL})
option(MVP_BUILD_BENCHMARKS "Build the mvp benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(MVP_BUILD_EXAMPLES "Build the mvp examples and the mvp tool" ${PROJECT_IS_TOP_LEVEL})
option(MVP_INSTALL "Generate the install target" ${PROJECT_IS_TOP_LEVEL})
option(MVP_BUILD_FUZZERS "Build the libFuzzer targets of fuzz/ (Clang only; scripts/fuzz.sh)" OFF)

# The Python module (python/, docs/PYTHON.md), for Debian's /usr/bin/python3 unless
# Python_EXECUTABLE says otherwise (Debian's numpy, pytest and torch live there). On by default
# at top level when pybind11 is found, except in sanitizer builds: an instrumented module does
# not load into an uninstrumented interpreter.
if(PROJECT_IS_TOP_LEVEL AND NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the mvp module")
endif()
set(_mvp_python_default OFF)
if(PROJECT_IS_TOP_LEVEL AND NOT DEFINED MVP_BUILD_PYTHON AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  find_package(Python 3.8 QUIET COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    find_package(pybind11 2.10 CONFIG QUIET)
  endif()
  set(_mvp_python_default ${pybind11_FOUND})
  if(NOT pybind11_FOUND)
    message(STATUS "mvp: Python module off (needs pybind11-dev, python3-pybind11, python3-dev)")
  endif()
endif()
option(MVP_BUILD_PYTHON "Build the mvp Python module (needs the tool's library)" ${_mvp_python_default})

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

# The header-only library: all of include/mvp, needing only Eigen. The io/ headers that parse
# JSON additionally need nlohmann_json, which mvp::io brings.
add_library(mvp INTERFACE)
add_library(mvp::mvp ALIAS mvp)
target_include_directories(mvp INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                         $<INSTALL_INTERFACE:include>)
target_compile_features(mvp INTERFACE cxx_std_20)
# Threads: VirtualPointGenerator's GeneratorConfig::threads (std::jthread).
find_package(Threads REQUIRED)
target_link_libraries(mvp INTERFACE Eigen3::Eigen Threads::Threads)

if(NOT TARGET nlohmann_json::nlohmann_json)
  find_package(nlohmann_json 3 QUIET)
endif()
if(TARGET nlohmann_json::nlohmann_json)
  add_library(mvp_io INTERFACE)
  add_library(mvp::io ALIAS mvp_io)
  set_target_properties(mvp_io PROPERTIES EXPORT_NAME io)
  target_link_libraries(mvp_io INTERFACE mvp nlohmann_json::nlohmann_json)
  set(MVP_HAVE_IO ON)
endif()

# Warnings (and -Werror) for mvp's own test, benchmark and tool targets only; never for
# consumers of the INTERFACE targets.
function(mvp_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wconversion -Wshadow
                                           -Werror)
endfunction()

# Where the real test frames live: the repository's own data/ (data/README.md); the environment
# variable MVP_DATA_DIR overrides this at run time.
set(MVP_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data" CACHE PATH
    "Directory with the real test frames (kitti/, nuscenes/)")

if(MVP_BUILD_TESTS)
  enable_testing()
endif()
# The tool first: tests and benchmarks link its building blocks when it is built.
if(MVP_BUILD_EXAMPLES OR MVP_BUILD_PYTHON)
  include(GNUInstallDirs)
  add_subdirectory(tools)
endif()
if(MVP_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(MVP_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(MVP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(MVP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(MVP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

if(MVP_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  set(_mvp_targets mvp)
  if(MVP_HAVE_IO)
    list(APPEND _mvp_targets mvp_io)
  endif()
  install(TARGETS ${_mvp_targets} EXPORT mvpTargets)
  install(DIRECTORY include/mvp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(MVP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_DATADIR}/cmake/mvp)
  install(EXPORT mvpTargets NAMESPACE mvp:: DESTINATION ${MVP_INSTALL_CMAKEDIR})
  configure_package_config_file(cmake/mvpConfig.cmake.in
                                ${CMAKE_CURRENT_BINARY_DIR}/mvpConfig.cmake
                                INSTALL_DESTINATION ${MVP_INSTALL_CMAKEDIR})
  # Header-only: any architecture may use it.
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mvpConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mvpConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/mvpConfigVersion.cmake
          DESTINATION ${MVP_INSTALL_CMAKEDIR})
endif()
