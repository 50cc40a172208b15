# The worked example of docs/plugins.md, built and tested with the tree so that the guide
# stays true (tests/docs/plugins_doc_test.py checks that the guide quotes these files).
# Its plugin goes to build/docs/plugins, outside the product's node folder.
set(HAIRGRAPH_PLUGIN_DIR ${CMAKE_BINARY_DIR}/docs/plugins)
add_subdirectory(blur)
