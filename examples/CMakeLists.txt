# The examples (README, "Examples"): each a single source file over the installed headers.
add_executable(readme_example readme_example.cpp)
target_link_libraries(readme_example PRIVATE mvp::mvp)
mvp_target_warnings(readme_example)

add_executable(compare_strategies compare_strategies.cpp)
target_link_libraries(compare_strategies PRIVATE mvp::mvp)
mvp_target_warnings(compare_strategies)

# embed_in_detector counts heap allocations with the tests' replaced operator new.
add_executable(embed_in_detector embed_in_detector.cpp)
target_link_libraries(embed_in_detector PRIVATE mvp::mvp)
target_include_directories(embed_in_detector PRIVATE ${PROJECT_SOURCE_DIR}/tests)
mvp_target_warnings(embed_in_detector)

if(MVP_BUILD_TESTS)
  add_test(NAME readme_example COMMAND readme_example)
  # A few sweeps each (the default runs are 1,000 sweeps and 9 repeats).
  add_test(NAME example_compare_strategies COMMAND compare_strategies --repeats 1)
  add_test(NAME example_embed_in_detector COMMAND embed_in_detector --sweeps 5 --distinct 2)
endif()
