// Segmentation on views rendered here by tools/synth (hairgraph-synth's library), against
// their true masks: the curly capture's profiles, whose speckled skin under the frizz the
// texture cue takes for hair (issue 6: guides ran down past the jaw through that face).
#include "segment.h"
#include "synth.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "hairgraph/image.h"

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {

struct RenderedView {
  cv::Mat photo, truth, strokes;  ///< the stroke image as the capture writes it
};

/// The curly capture's (hairgraph-synth --style curly --seed 1) views at these azimuths:
/// the same pictures and strokes as in the full capture (both are seeded per view).
std::vector<RenderedView> curlyViews(const std::vector<double>& azimuths) {
  const fs::path dir = fs::temp_directory_path() / "hairgraph_segment_curly_capture";
  fs::remove_all(dir);
  SynthOptions o;
  o.style = "curly";
  o.seed = 1;
  o.azimuths = azimuths;
  makeSyntheticCapture(o, dir.string());
  std::vector<RenderedView> views;
  for (double a : azimuths) {
    const std::string base = (dir / viewName(a)).string();
    RenderedView v;
    v.photo = readImageBgr(base + ".jpg");
    v.truth = readMask((dir / "truth" / (viewName(a) + ".mask.png")).string()) >= 128;
    v.strokes = readImage(base + ".strokes.png");
    views.push_back(std::move(v));
  }
  fs::remove_all(dir);
  return views;
}

}  // namespace

// The profiles of curly hair: the face (no frontal face to detect) is textured by the skin's
// speckle and the frizz over it, so it started as hair and GrabCut kept it (13.8 % and 11.4 %
// of the true hair area extra in 090 / 270 before the colour check). With the capture's
// strokes, the colours of the red one on the face and of the blue ones on the hair tell it
// is not hair: 3.6 % / 2.7 % extra, IoU 0.81 / 0.83 -> 0.89 / 0.89.
TEST(SegmentCapture, CurlyProfileFaceIsNotHair) {
  const auto views = curlyViews({90, 270});
  for (size_t i = 0; i < views.size(); ++i) {
    const RenderedView& v = views[i];
    const char* name = i == 0 ? "090" : "270";
    const StrokeLabels labels = classifyStrokes(v.strokes, v.photo, 100);
    ASSERT_FALSE(labels.empty()) << name;
    SegmentOptions opt;
    opt.view = name;
    const cv::Mat mask = segmentHair(v.photo, labels, opt).mask;
    const double hair = cv::countNonZero(v.truth);
    const double extra = cv::countNonZero(mask & ~v.truth) / hair;
    const double iou = maskIoU(mask, v.truth);
    std::cout << name << ": IoU " << iou << ", extra " << 100 * extra << " % of the true hair\n";
    EXPECT_LT(extra, 0.06) << name;
    EXPECT_GE(iou, 0.87) << name;
  }
}
