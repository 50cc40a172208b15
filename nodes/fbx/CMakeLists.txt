# The fbx node: the growth mesh (+ the template head) as binary FBX 7.4, through export's FBX
# writer (nodes/export/fbx.h). A node of its own because it needs no strands: a rerun after
# new strokes keeps it cached.
hairgraph_add_node(NAME fbx
  PLUGIN plugin.cpp
  TESTS plugin_test.cpp
  LIBS hairgraph_export)
add_dependencies(fbx_test hairgraph_node_fbx)  # the test loads the plugin file
