# The mvp Python module (docs/PYTHON.md): the package python/mvp (pure Python) around the
# extension mvp._core (pybind11). The build tree's ${CMAKE_CURRENT_BINARY_DIR} is importable
# (PYTHONPATH=build/python); `cmake --install --component python` installs the package into
# ${MVP_PYTHON_INSTALL_DIR} under the prefix.
find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)
if(NOT TARGET mvp_tool_lib)
  message(FATAL_ERROR "MVP_BUILD_PYTHON needs the tool's library (tools/; nlohmann-json3-dev, libstb-dev)")
endif()
# load_frame and Generator reuse the tool's loaders and pipeline, linked into a shared object.
set_target_properties(mvp_tool_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)

# NO_EXTRAS: no link-time optimisation (it would double the link time of a module whose hot
# code is the header-only library compiled in anyway).
pybind11_add_module(mvp_python MODULE NO_EXTRAS
  src/module.cpp src/cameras.cpp src/detections.cpp src/frames.cpp src/generator.cpp
  src/voxelize.cpp)
set_target_properties(mvp_python PROPERTIES OUTPUT_NAME _core
                                            LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/mvp)
target_link_libraries(mvp_python PRIVATE mvp_tool_lib)
# The tool library's symbols stay inside the module (no clash with another copy in the process).
target_link_options(mvp_python PRIVATE -Wl,--exclude-libs,ALL)
mvp_target_warnings(mvp_python)
# pybind11, numpy and Eigen, parsed once for the six sources.
target_precompile_headers(mvp_python PRIVATE <pybind11/pybind11.h> <pybind11/numpy.h>
                          <pybind11/stl.h> <Eigen/Core> <Eigen/Geometry> <string> <vector>)

# The pure-Python files beside the extension, so that the build tree is a package.
set(_mvp_python_files mvp/__init__.py mvp/__init__.pyi mvp/py.typed)
foreach(_f ${_mvp_python_files})
  configure_file(${_f} ${CMAKE_CURRENT_BINARY_DIR}/${_f} COPYONLY)
endforeach()

if(MVP_INSTALL)
  set(MVP_PYTHON_INSTALL_DIR
      "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages" CACHE STRING
      "Where `cmake --install` puts the mvp package, relative to the prefix")
  install(TARGETS mvp_python LIBRARY DESTINATION ${MVP_PYTHON_INSTALL_DIR}/mvp COMPONENT python)
  install(FILES ${_mvp_python_files} DESTINATION ${MVP_PYTHON_INSTALL_DIR}/mvp COMPONENT python)
endif()

if(MVP_BUILD_TESTS)
  # The C++ library's pooling on .npy files, without the bindings: the oracle that
  # test_voxelize.py compares mvp.voxelize with.
  add_executable(mvp_pool_reference tests/pool_reference.cpp)
  target_link_libraries(mvp_pool_reference PRIVATE mvp::io)
  mvp_target_warnings(mvp_pool_reference)

  # One CTest test per python/tests/test_*.py (pytest from Debian's python3-pytest), run by the
  # interpreter the module was built for, on the build tree's package.
  file(GLOB _mvp_pytests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  set(_mvp_python_env
      "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1;MVP_DEFAULT_DATA_DIR=${MVP_DATA_DIR};MVP_TOOL=$<TARGET_FILE:mvp_cli>;MVP_POOL_REFERENCE=$<TARGET_FILE:mvp_pool_reference>;MVP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  foreach(_test ${_mvp_pytests})
    get_filename_component(_name ${_test} NAME_WE)
    add_test(NAME python_${_name}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-${_name} ${_test}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python_${_name} PROPERTIES ENVIRONMENT "${_mvp_python_env}")
  endforeach()
  # The examples (examples/python). They exit 77, which CTest reports as skipped, when their
  # optional package (torch, matplotlib) is missing.
  set(_mvp_frames ${MVP_DATA_DIR}/kitti/000000 ${MVP_DATA_DIR}/kitti/000001
      ${MVP_DATA_DIR}/kitti/000002 ${MVP_DATA_DIR}/kitti/000008
      ${MVP_DATA_DIR}/nuscenes/ca9a282c9e77460f8360f564131a8af5)
  add_test(NAME python_example_torch_dataset
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/torch_dataset.py
                   ${_mvp_frames} --check --workers 2)
  add_test(NAME python_example_compare_strategies
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_compare_strategies.py
                   ${CMAKE_CURRENT_BINARY_DIR}/example_compare_strategies)
  set_tests_properties(python_example_torch_dataset python_example_compare_strategies PROPERTIES
                       ENVIRONMENT "${_mvp_python_env}" SKIP_RETURN_CODE 77)
endif()
