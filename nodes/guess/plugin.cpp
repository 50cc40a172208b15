// guess node: the automatic first guess of one view's photo (face search, silhouette against
// the border colours, texture), which depends on the photo alone. segment reads it, so that a
// rerun after new strokes (or a stroke save in the studio) runs GrabCut without redoing it.
#include "hairgraph/image.h"
#include "hairgraph/node.h"
#include "hairgraph/spec.h"
#include "segment.h"

#include <opencv2/imgproc.hpp>

namespace {

using namespace hairgraph;

const NodeSpec& spec() {
  static const NodeSpec s{
      "The automatic first guess of one view's photo for segment (face, silhouette, texture "
      "cues and GrabCut's starting labels): it needs no strokes, so it stays cached when they "
      "change.",
      {
          inputPort("image", port::kImage, "the view's photo (EXIF orientation applied on read)"),
          optionalInput("mask", port::kMask,
                        "the view's ready mask, if any: segment then needs no guess, and an "
                        "empty one is written"),
      },
      {
          outputPort("guess", port::kFile,
                     "CV_8U PNG at working height: bits 0-1 GrabCut's label, bit 2 textured, "
                     "bit 3 backdrop, bit 4 figure",
                     ".png"),
          outputPort("face", port::kFile, "the detected face box: face: [x, y, w, h] or []",
                     ".yaml"),
      },
      {
          paramSpec("working_height", ParamType::Int, "720", 64, 8192,
                    "photos are scaled to this many rows (aspect kept): segment's value"),
      }};
  return s;
}

void run(NodeContext& ctx) {
  AutoGuess g;
  if (ctx.hasInput("mask")) {
    // A ready mask bypasses GrabCut: a 1 x 1 guess, never read (segment checks sizes).
    g.trimap = cv::Mat(1, 1, CV_8U, cv::Scalar(cv::GC_BGD));
  } else {
    const cv::Mat photo =
        scaleToHeight(readImageBgr(ctx.input("image")), int(ctx.params().getInt("working_height")));
    ctx.progress(0.1, "photo read");
    g = autoGuess(photo, !ctx.view() || faceMayShow(ctx.view()->azimuth_deg));
  }
  writeGuess(g, ctx.output("guess"), ctx.output("face"));
  ctx.progress(1.0);
}

const NodeDescriptor kDescriptor{kAbiVersion, "guess", 2, &spec, &run};

}  // namespace

HAIRGRAPH_NODE_ENTRY { return &kDescriptor; }
