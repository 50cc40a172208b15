find_package(dlib REQUIRED)
hairgraph_add_node(NAME segment
                   SOURCES segment.cpp
                   PLUGIN plugin.cpp
                   TESTS segment_test.cpp segment_plugin_test.cpp
                   LIBS dlib::dlib yaml-cpp)
add_dependencies(segment_test hairgraph_node_segment)  # the plugin test loads the plugin
add_dependencies(hairgraph_node_segment hairgraph_dlib_models)  # loads the decoded detector
