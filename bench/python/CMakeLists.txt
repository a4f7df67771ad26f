# bench_python: the Python module against the C++ library in one process (the interpreter is
# embedded; the module is imported from the build tree). Needs libpython (python3-dev).
find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module Development.Embed)
find_package(pybind11 2.10 CONFIG REQUIRED)
add_executable(bench_python bench_python.cpp)
# Python::Python explicitly: pybind11::embed carries libpython only when pybind11 was first found
# after Development.Embed, and python/ finds it first with Development.Module alone.
target_link_libraries(bench_python PRIVATE pybind11::embed Python::Python mvp_tool_lib
                                           benchmark::benchmark)
target_include_directories(bench_python PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_compile_definitions(bench_python PRIVATE MVP_DATA_DIR="${MVP_DATA_DIR}"
                                                MVP_PYTHON_DIR="${PROJECT_BINARY_DIR}/python")
add_dependencies(bench_python mvp_python)
mvp_target_warnings(bench_python)
