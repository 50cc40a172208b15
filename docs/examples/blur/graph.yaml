# The worked example of docs/plugins.md: every view's photo blurred, inside its mask when the
# capture brings one. Run with the example's plugin folder on the search path:
#   HAIRGRAPH_PLUGIN_PATH=build/docs/plugins build/bin/hairgraph run \
#       docs/examples/blur/graph.yaml --capture samples/bob --out /tmp/blurred
version: 1
description: every view's photo blurred (the plugin guide's example)
nodes:
  blur:
    type: blur
    foreach: views                 # one instance per view: blur[000], blur[045], ...
    inputs: { image: capture.image, mask: capture.mask }
    params: { sigma: 3 }
outputs:
  blurred/{view}.png: blur.image
