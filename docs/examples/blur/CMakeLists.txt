hairgraph_add_node(NAME blur
                   SOURCES blur.cpp           # the algorithm: static library hairgraph_blur
                   PLUGIN plugin.cpp          # -> blur.so in the plugin folder
                   TESTS blur_test.cpp plugin.cpp)
