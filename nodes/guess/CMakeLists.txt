# The guess node: segment's automatic first guess of one view's photo (nodes/segment's
# autoGuess). A node of its own because it needs no strokes: a rerun after new strokes keeps
# it cached. Its tests are segment's (the same masks with and without it, bad guess files).
hairgraph_add_node(NAME guess
  PLUGIN plugin.cpp
  LIBS hairgraph_segment)
add_dependencies(hairgraph_node_guess hairgraph_dlib_models)  # loads the decoded detector
