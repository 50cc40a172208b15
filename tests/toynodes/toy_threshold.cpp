// toy_threshold: per-view image -> mask (first channel >= level).
#include "toy_image.h"

namespace hairgraph {
namespace {

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec s;
    s.doc = "Toy node for tests: thresholds an image into a mask.";
    s.inputs = {
        {"image", port::kImage, "image", false, false, ""},
        {"strokes", port::kStrokes, "ignored; tests optional capture inputs", true, false, ""}};
    s.outputs = {{"mask", port::kMask, "255 where value >= level", false, false, ".png"}};
    s.params = {{"level", ParamType::Int, "128", 0, 255, "threshold", {}}};
    return s;
  }();
  return s;
}

void run(NodeContext& ctx) {
  toy::Image img = toy::readImage(ctx.input("image"));
  toy::Image mask;
  mask.width = img.width, mask.height = img.height, mask.channels = 1;
  long long level = ctx.params().getInt("level");
  for (size_t i = 0; i < (size_t)img.width * img.height; ++i)
    mask.pixels.push_back(img.pixels[i * img.channels] >= level ? 255 : 0);
  toy::writeImage(ctx.output("mask"), mask);
}

const NodeDescriptor kDescriptor{kAbiVersion, "toy_threshold", 1, &spec, &run};

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY { return &hairgraph::kDescriptor; }
