find_package(benchmark REQUIRED)
# Comparison libraries are optional: a benchmark that compares against one builds its
# comparison only when the library is found (MVP_HAVE_NANOFLANN / MVP_HAVE_PCL).
find_package(nanoflann QUIET)
find_package(PCL 1.10 QUIET COMPONENTS common filters)

# One executable per bench/bench_*.cpp (bench_generator needs the tool's frame loader).
file(GLOB _mvp_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(NOT TARGET mvp_tool_lib)
  list(FILTER _mvp_bench_sources EXCLUDE REGEX ".*/bench_generator\\.cpp$")
endif()
foreach(_src ${_mvp_bench_sources})
  get_filename_component(_name ${_src} NAME_WE)
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE mvp::mvp benchmark::benchmark)
  # tests/ for support/allocation_counter.hpp (bench_generator counts allocations per sweep).
  target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${_name} PRIVATE MVP_DATA_DIR="${MVP_DATA_DIR}")
  if(TARGET mvp::io)
    target_link_libraries(${_name} PRIVATE mvp::io)
  endif()
  if(TARGET mvp_tool_lib)
    target_link_libraries(${_name} PRIVATE mvp_tool_lib)
  endif()
  if(TARGET nanoflann::nanoflann)
    target_link_libraries(${_name} PRIVATE nanoflann::nanoflann)
    target_compile_definitions(${_name} PRIVATE MVP_HAVE_NANOFLANN=1)
  endif()
  mvp_target_warnings(${_name})
endforeach()

# PCL only for the pooling benchmark (it is heavy and brings its own flags).
if(PCL_FOUND AND TARGET bench_pooling)
  target_include_directories(bench_pooling SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_pooling PRIVATE ${PCL_LIBRARIES})
  target_compile_definitions(bench_pooling PRIVATE MVP_HAVE_PCL=1)
endif()

# The Python module's overhead (bench/python).
if(TARGET mvp_python)
  add_subdirectory(python)
endif()
