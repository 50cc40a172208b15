#include "blur.h"

#include "hairgraph/image.h"
#include "hairgraph/node.h"

namespace hairgraph {
namespace {

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec s;
    s.doc = "Gaussian blur of an image (one view), optionally only inside a mask.";
    // Ports: {name, type, doc, optional, list, extension of the file}.
    s.inputs = {{"image", port::kImage, "photo to blur", false, false, ""},
                {"mask", port::kMask, "only inside this", true, false, ""}};
    s.outputs = {{"image", port::kImage, "blurred photo", false, false, ".png"}};
    // Parameters: {name, type, default, min, max, doc, choices}.
    s.params = {{"sigma", ParamType::Float, "2.0", 0.1, 50.0, "standard deviation in pixels", {}}};
    return s;
  }();
  return s;
}

void run(NodeContext& ctx) {
  const cv::Mat image = readImage(ctx.input("image"));
  const cv::Mat mask = ctx.hasInput("mask") ? readMask(ctx.input("mask")) : cv::Mat();
  const double sigma = ctx.params().getFloat("sigma");  // validated against the spec already
  cv::Mat out;
  try {
    out = blurInside(image, mask, sigma);
  } catch (const Error& e) {
    throw Error(ctx.input("mask") + ": " + e.what());  // name the file that is wrong
  }
  ctx.progress(0.9, "writing");
  writeImage(ctx.output("image"), out);
  writeImage(ctx.pictureDir() + "/blurred.png", out);  // copied to OUT/pictures/blur[045]/
}

const NodeDescriptor kDescriptor{kAbiVersion, "blur", 1, &spec, &run};

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY { return &hairgraph::kDescriptor; }
