// overlay node: one view's photo with the strands drawn over it through the view's camera.
#include "hairgraph/camera.h"
#include "hairgraph/image.h"
#include "hairgraph/node.h"
#include "hairgraph/spec.h"
#include "hairgraph/strands.h"
#include "overlay.h"

namespace {
using namespace hairgraph;

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec n;
    n.doc =
        "Draws the strands (world frame) over one view's photo through that view's camera "
        "(nominal unless a cameras file is connected): a picture for checking the result.";
    n.inputs = {
        inputPort("photo", port::kImage, "the view's photo at working height (segment.photo)"),
        inputPort("strands", port::kStrands, "strands in the world frame (trace/trim)"),
        optionalInput("cameras", port::kCameras, "view cameras (default: nominal)")};
    n.outputs = {
        outputPort("picture", port::kImage, "the photo, dimmed, with the strands over it", ".png")};
    n.params = {
        paramSpec("thickness", ParamType::Int, "1", 1, 8, "line width in pixels"),
        paramSpec("dim", ParamType::Float, "0.6", 0, 1, "brightness of the photo under the lines")};
    return n;
  }();
  return s;
}

void run(NodeContext& ctx) {
  if (!ctx.view()) throw Error(ctx.id() + ": overlay runs per view (foreach: views)");
  const View& v = *ctx.view();
  const cv::Mat photo = readImageBgr(ctx.input("photo"));
  const Strands strands = readStrands(ctx.input("strands"));
  const Camera cam = ctx.hasInput("cameras")
                         ? readCameras(ctx.input("cameras")).find(v.name)
                         : Camera::nominal(v.name, v.azimuth_deg, photo.cols, photo.rows);
  OverlayStyle style;
  style.thickness = static_cast<int>(ctx.params().getInt("thickness"));
  style.dim = ctx.params().getFloat("dim");
  // A picture for people: stored, not compressed (writePicture).
  writePicture(ctx.output("picture"), drawStrandsOver(photo, strands, cam, style));
}
}  // namespace

HAIRGRAPH_NODE_ENTRY {
  static const NodeDescriptor d{kAbiVersion, "overlay", 2, &spec, &run};
  return &d;
}
