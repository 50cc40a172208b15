# hairgraph-eval: metrics of a run against a synthetic capture's truth (issue 3).
add_library(hairgraph_eval STATIC eval.cpp)
target_include_directories(hairgraph_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hairgraph_eval PUBLIC hairgraph_core)

add_executable(hairgraph-eval main.cpp)
target_link_libraries(hairgraph-eval PRIVATE hairgraph_eval)

add_executable(eval_test eval_test.cpp)
target_link_libraries(eval_test PRIVATE hairgraph_eval GTest::gtest_main)
gtest_discover_tests(eval_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS core)
add_dependencies(hairgraph_eval hairgraph_core_modules)  # loaded at run time by core
