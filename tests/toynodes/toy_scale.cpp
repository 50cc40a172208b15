// toy_scale: per-view image -> image, every value times `factor` plus `offset`, clamped.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "toy_image.h"

// tests/CMakeLists.txt also builds this node as version 2 (tests/plugins_v2): a rebuilt plugin.
#ifndef TOY_SCALE_VERSION
#define TOY_SCALE_VERSION 1
#endif

namespace hairgraph {
namespace {

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec s;
    s.doc = "Toy node for tests: scales the values of an image.";
    s.inputs = {{"image", port::kImage, "the photo", false, false, ""}};
    s.outputs = {{"image", port::kImage, "scaled image", false, false, ".png"}};
    ParamSpec factor{"factor", ParamType::Float, "1", 0.0, 10.0, "multiplier", {}};
    ParamSpec offset{"offset", ParamType::Int, "0", -255, 255, "added after scaling", {}};
    ParamSpec invert{"invert", ParamType::Bool, "false", -1e300, 1e300, "255 - value first", {}};
    s.params = {factor, offset, invert};
    return s;
  }();
  return s;
}

void run(NodeContext& ctx) {
  toy::Image img = toy::readImage(ctx.input("image"));
  double f = ctx.params().getFloat("factor");
  long long off = ctx.params().getInt("offset");
  bool inv = ctx.params().getBool("invert");
  for (auto& p : img.pixels) {
    double v = inv ? 255 - p : p;
    p = (unsigned char)std::clamp(std::lround(v * f + off), 0L, 255L);
  }
  toy::writeImage(ctx.output("image"), img);
  toy::writeImage(ctx.pictureDir() + "/scaled.png", img);
  ctx.progress(1.0, "done");
}

const NodeDescriptor kDescriptor{kAbiVersion, "toy_scale", TOY_SCALE_VERSION, &spec, &run};

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY { return &hairgraph::kDescriptor; }
