// Segmentation on views rendered here by tools/synth (hairgraph-synth's library), against
// their true masks: the curly capture's profiles, whose speckled skin under the frizz the
// texture cue takes for hair (issue 6: guides ran down past the jaw through that face), and
// the long capture's front views, whose neck and chest under sparse strands it took for hair
// (issue 4), and the back of wavy hair, whose shirt under the lower locks it took for hair,
// and the sparse strands of wavy hair's front views over the backdrop, which GrabCut lost,
// and the frizz over curly hair's turned face, which it took with the skin behind.
#include "segment.h"
#include "synth.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <string>

#include "hairgraph/image.h"

#include <unistd.h>

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {

struct RenderedView {
  cv::Mat photo, truth, strokes;  ///< the stroke image as the capture writes it
};

/// A capture's (hairgraph-synth --style `style` --seed 1) views at these azimuths: the same
/// pictures and strokes as in the full capture (both are seeded per view).
std::vector<RenderedView> renderViews(const std::string& style,
                                      const std::vector<double>& azimuths) {
  // One folder per process: other checkouts' test runs on the machine render the same views.
  const fs::path dir = fs::temp_directory_path() /
                       ("hairgraph_segment_" + style + "_capture_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  SynthOptions o;
  o.style = style;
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

// A mask against the truth: IoU, and the hair missed and the extra hair as shares of the true
// hair's area.
struct MaskErrors {
  double iou, missed, extra;
};
MaskErrors maskErrors(const cv::Mat& mask, const cv::Mat& truth) {
  const double hair = cv::countNonZero(truth);
  return {maskIoU(mask, truth), cv::countNonZero(truth & ~mask) / hair,
          cv::countNonZero(mask & ~truth) / hair};
}

}  // namespace

// The profiles of curly hair: the face (no frontal face to detect) is textured by the skin's
// speckle and the frizz over it, so it started as hair and GrabCut kept it (13.8 % and 11.4 %
// of the true hair area extra in 090 / 270 before the colour check). With the capture's
// strokes, the colours of the red one on the face and of the blue ones on the hair tell it
// is not hair: 3.6 % / 2.7 % extra, IoU 0.81 / 0.83 -> 0.89 / 0.89.
TEST(SegmentCapture, CurlyProfileFaceIsNotHair) {
  const auto views = renderViews("curly", {90, 270});
  for (size_t i = 0; i < views.size(); ++i) {
    const RenderedView& v = views[i];
    const char* name = i == 0 ? "090" : "270";
    const StrokeLabels labels = classifyStrokes(v.strokes, v.photo, 100);
    ASSERT_FALSE(labels.empty()) << name;
    SegmentOptions opt;
    opt.view = name;
    const cv::Mat mask = segmentHair(v.photo, labels, opt).mask;
    const MaskErrors e = maskErrors(mask, v.truth);
    const double extra = e.extra, iou = e.iou;
    std::cout << name << ": IoU " << iou << ", extra " << 100 * extra << " % of the true hair\n";
    EXPECT_LT(extra, 0.06) << name;
    EXPECT_GE(iou, 0.87) << name;
  }
}

// The front views of long hair: between the locks, sparse strands hang over the neck, the
// chest and the shirt, whose strand texture started them as probable hair, and GrabCut kept
// them (extra hair 32.7 % / 15.9 % of the true hair in 000 / 315, IoU 0.71 / 0.83). Under
// the detected face, the neck's middle and whatever is far from the crown's hair colours
// start as probably not hair: 14.5 % / 7.3 % extra, IoU 0.82 / 0.89. Without strokes (the
// capture's strokes give the same figures: none is on the neck).
TEST(SegmentCapture, LongFrontNeckAndChestAreNotHair) {
  const auto views = renderViews("long", {0, 315, 45});
  for (size_t i = 0; i < 2; ++i) {
    const RenderedView& v = views[i];
    const char* name = i == 0 ? "000" : "315";
    SegmentOptions opt;
    opt.view = name;
    const SegmentResult res = segmentHair(v.photo, StrokeLabels{}, opt);
    ASSERT_TRUE(res.face_found) << name;
    const MaskErrors e = maskErrors(res.mask, v.truth);
    const double extra = e.extra, iou = e.iou;
    std::cout << name << ": IoU " << iou << ", extra " << 100 * extra << " % of the true hair\n";
    EXPECT_LT(extra, i == 0 ? 0.20 : 0.10) << name;
    EXPECT_GE(iou, i == 0 ? 0.80 : 0.87) << name;
  }
  // 045: the far side's lock left of the neck, dark and smooth in the face's shadow, started
  // as probably not hair and GrabCut's background model learnt its colour (version 11: 8.8 %
  // of the true hair missed, IoU 0.83). Darker than the core's first lightness quartile, as
  // saturated as the hair's shadows and touching the mask, it is added back (`dark_locks`):
  // 2.8 %, 0.88.
  SegmentOptions opt;
  opt.view = "045";
  opt.dark_locks = true;
  const SegmentResult res = segmentHair(views[2].photo, StrokeLabels{}, opt);
  const MaskErrors e = maskErrors(res.mask, views[2].truth);
  std::cout << "045: IoU " << e.iou << ", missed " << 100 * e.missed << " %, extra "
            << 100 * e.extra << " % of the true hair\n";
  EXPECT_LT(e.missed, 0.05);
  EXPECT_GE(e.iou, 0.87);
}

// The back of wavy hair: the shirt shows under and between the lower locks, and the sparse
// strands over it gave it a strand texture, so it started as probable hair and GrabCut kept
// it (extra hair 26.6 % of the true hair, IoU 0.74). No face is found; the shirt's hue is
// far from every colour of the crown, and the large region of it starts as probably not
// hair: 2.5 % extra, IoU 0.85. Without strokes (the capture's give the same figures).
TEST(SegmentCapture, WavyBackShirtIsNotHair) {
  const auto views = renderViews("wavy", {180});
  ASSERT_EQ(views.size(), 1u);
  const RenderedView& v = views[0];
  SegmentOptions opt;
  opt.view = "180";
  opt.find_face = false;  // as the node runs it: no face can show behind the head
  const cv::Mat mask = segmentHair(v.photo, StrokeLabels{}, opt).mask;
  const MaskErrors e = maskErrors(mask, v.truth);
  const double extra = e.extra, iou = e.iou;
  std::cout << "180: IoU " << iou << ", extra " << 100 * extra << " % of the true hair\n";
  EXPECT_LT(extra, 0.08);
  EXPECT_GE(iou, 0.82);
}

// The front views of wavy hair: the locks hang beside the neck over the plain background,
// their lower strands sparse, and GrabCut's colour models gave those to the background
// (missed hair 16.8 % / 16.1 % of the true hair in 000 / 315, IoU 0.81 / 0.83). Unmixed into
// the hair's and the backdrop's colours, the pixels at least half hair are added back:
// missed 11.1 % / 10.6 %, IoU 0.86 / 0.87, extra hair still under 5 %. Without strokes.
TEST(SegmentCapture, WavyFrontStrandsOverTheBackdropAreHair) {
  const auto views = renderViews("wavy", {0, 315});
  for (size_t i = 0; i < views.size(); ++i) {
    const RenderedView& v = views[i];
    const char* name = i == 0 ? "000" : "315";
    SegmentOptions opt;
    opt.view = name;
    const cv::Mat mask = segmentHair(v.photo, StrokeLabels{}, opt).mask;
    const MaskErrors e = maskErrors(mask, v.truth);
    const double missed = e.missed, extra = e.extra, iou = e.iou;
    std::cout << name << ": IoU " << iou << ", missed " << 100 * missed << " %, extra "
              << 100 * extra << " % of the true hair\n";
    EXPECT_LT(missed, 0.13) << name;
    EXPECT_LT(extra, 0.05) << name;
    EXPECT_GE(iou, 0.85) << name;
  }
}

// Curly hair turned 45 deg: frizz hangs over the far cheek, the jaw and the neck, less than
// half of each pixel, and its texture started the skin there as probable hair, which GrabCut
// kept (extra hair 28.6 % of the true hair, IoU 0.61). Unmixed into the hair's colour and the
// face's skin (only smooth pixels of the face's skin colours count as skin), the pixels less
// than half hair are dropped: 16.2 % extra, IoU 0.67. Without strokes.
TEST(SegmentCapture, CurlyTurnedFaceUnderFrizzIsNotHair) {
  const auto views = renderViews("curly", {45});
  ASSERT_EQ(views.size(), 1u);
  const RenderedView& v = views[0];
  SegmentOptions opt;
  opt.view = "045";
  const SegmentResult res = segmentHair(v.photo, StrokeLabels{}, opt);
  ASSERT_TRUE(res.face_found);
  const MaskErrors e = maskErrors(res.mask, v.truth);
  std::cout << "045: IoU " << e.iou << ", missed " << 100 * e.missed << " %, extra "
            << 100 * e.extra << " % of the true hair\n";
  EXPECT_LT(e.extra, 0.20);
  EXPECT_GE(e.iou, 0.65);
  // With the capture's strokes: the dark far-side curls beside the face, smooth in its shadow,
  // which GrabCut gave to the background (version 11: 22.1 % of the true hair missed, IoU
  // 0.72), are added back as a dark lock touching the mask (`dark_locks`): 9.5 %, 0.82.
  const StrokeLabels labels = classifyStrokes(v.strokes, v.photo, 100);
  ASSERT_FALSE(labels.empty());
  opt.dark_locks = true;
  const MaskErrors s = maskErrors(segmentHair(v.photo, labels, opt).mask, v.truth);
  std::cout << "045 with strokes: IoU " << s.iou << ", missed " << 100 * s.missed << " %, extra "
            << 100 * s.extra << " % of the true hair\n";
  EXPECT_LT(s.missed, 0.13);
  EXPECT_GE(s.iou, 0.80);
}
