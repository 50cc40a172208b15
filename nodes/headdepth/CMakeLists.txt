# The headdepth node: the posed head's depth buffer in every view, through trace's rasteriser
# (nodes/trace/head_depth.h). A node of its own because it needs no masks: a rerun after new
# strokes keeps it cached and trace reads the buffers instead of rasterising the head.
hairgraph_add_node(NAME headdepth
  PLUGIN plugin.cpp
  TESTS headdepth_test.cpp
  LIBS hairgraph_trace)
