find_package(ZLIB REQUIRED)

hairgraph_add_node(NAME export
  SOURCES export.cpp apx.cpp fbx.cpp tfx.cpp usda.cpp
  PLUGIN plugin.cpp
  TESTS tests/export_test.cpp tests/apx_test.cpp tests/fbx_test.cpp tests/tfx_usda_test.cpp tests/plugin_test.cpp
  LIBS ZLIB::ZLIB)

# The Blender import check runs the real importer; it skips itself when blender is absent.
target_compile_definitions(export_test PRIVATE
  HAIRGRAPH_EXPORT_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# GCC 12 reports a false -Wmaybe-uninitialized inside OpenMesh's property vectors (libstdc++'s
# new_allocator.h) when the tests build meshes with add_vertex; it is not in our code.
target_compile_options(export_test PRIVATE -Wno-maybe-uninitialized)
add_dependencies(export_test hairgraph_node_export)  # the plugin test loads it
