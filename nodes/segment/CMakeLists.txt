find_package(dlib REQUIRED)
hairgraph_add_node(NAME segment
                   SOURCES segment.cpp lab.cpp
                   PLUGIN plugin.cpp
                   TESTS segment_test.cpp segment_plugin_test.cpp lab_test.cpp
                   LIBS dlib::dlib yaml-cpp)
add_dependencies(segment_test hairgraph_node_segment)  # the plugin test loads the plugin
add_dependencies(hairgraph_node_segment hairgraph_dlib_models)  # loads the decoded detector

# The Lab lattice's first build, cancelled midway: a process of its own (lab_cancel_test.cpp).
add_executable(lab_cancel_test lab_cancel_test.cpp)
target_link_libraries(lab_cancel_test PRIVATE hairgraph_segment GTest::gtest_main)
gtest_discover_tests(lab_cancel_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS segment)

# Segmentation on views rendered by tools/synth's library (the curly capture's profiles).
add_executable(segment_capture_test segment_capture_test.cpp)
target_link_libraries(segment_capture_test PRIVATE hairgraph_segment hairgraph_synth GTest::gtest_main)
gtest_discover_tests(segment_capture_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS segment)
add_dependencies(segment_test hairgraph_node_guess)  # the plugin test loads guess.so too
