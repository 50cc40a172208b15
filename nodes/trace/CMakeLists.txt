hairgraph_add_node(NAME trace
                   SOURCES trace.cpp trace_picture.cpp head_depth.cpp
                   PLUGIN plugin.cpp
                   TESTS trace_test.cpp trace_quality_test.cpp plugin_test.cpp plugin.cpp)

# trace + trim on the volume chain of a synthetic capture (skipped when samples/ has none).
if(EXISTS ${CMAKE_SOURCE_DIR}/nodes/diffuse/CMakeLists.txt AND
   EXISTS ${CMAKE_SOURCE_DIR}/nodes/orient3d/CMakeLists.txt)
  add_executable(trace_pipeline_test trace_pipeline_test.cpp)
  target_link_libraries(trace_pipeline_test PRIVATE hairgraph_trace hairgraph_trim
                        hairgraph_diffuse hairgraph_orient3d hairgraph_hull hairgraph_eval
                        GTest::gtest_main)
  gtest_discover_tests(trace_pipeline_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                       DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "trace;quality")
endif()
