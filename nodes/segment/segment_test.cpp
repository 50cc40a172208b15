// Tests of the segmentation algorithm on constructed scenes with a known hair mask, and
// (when present) on the synthetic samples' truth masks.
#include "segment.h"
#include "hairgraph/paths.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hairgraph/fs.h"
#include "hairgraph/image.h"
#include "hairgraph/node.h"

using namespace hairgraph;

namespace {

/// A drawn head: background, skin head + neck, dark textured hair cap with side locks.
struct Scene {
  cv::Mat photo, hair;
};

Scene makeScene(cv::Vec3b hair_colour = {30, 45, 70}) {
  const int W = 540, H = 720;
  Scene s;
  cv::RNG rng(7);
  s.photo = cv::Mat(H, W, CV_8UC3, cv::Scalar(200, 190, 180));
  cv::Mat noise(H, W, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 8);
  s.photo += noise;
  const cv::Scalar skin(140, 170, 220);
  cv::rectangle(s.photo, cv::Rect(215, 520, 110, 200), skin, cv::FILLED);
  cv::ellipse(s.photo, cv::Point(270, 380), cv::Size(130, 170), 0, 0, 360, skin, cv::FILLED);
  s.hair = cv::Mat::zeros(H, W, CV_8U);
  cv::ellipse(s.hair, cv::Point(270, 350), cv::Size(150, 190), 0, 0, 360, 255, cv::FILLED);
  cv::Mat face_window = cv::Mat::zeros(H, W, CV_8U);
  cv::rectangle(face_window, cv::Rect(170, 300, 200, 500), 255, cv::FILLED);
  s.hair.setTo(0, face_window);
  s.hair.rowRange(470, H).setTo(0);
  // Textured hair: strands of varying brightness.
  cv::Mat hair_img(H, W, CV_8UC3, cv::Scalar(hair_colour));
  for (int i = 0; i < 400; ++i) {
    const int x = rng.uniform(100, 440);
    const int d = rng.uniform(-18, 18);
    cv::line(hair_img, cv::Point(x, 150), cv::Point(x + rng.uniform(-60, 60), 480),
             cv::Scalar(hair_colour[0] + d, hair_colour[1] + d, hair_colour[2] + d), 1);
  }
  hair_img.copyTo(s.photo, s.hair);
  return s;
}

/// For people: the photo dimmed, missed hair (false negatives) blue, extra hair (false
/// positives) red, agreed hair green.
cv::Mat errorPicture(const cv::Mat& photo, const cv::Mat& mask, const cv::Mat& truth) {
  cv::Mat out = photo / 3;
  out.setTo(cv::Scalar(0, 160, 0), (mask >= 128) & (truth >= 128));
  out.setTo(cv::Scalar(255, 60, 0), (mask < 128) & (truth >= 128));
  out.setTo(cv::Scalar(0, 0, 255), (mask >= 128) & (truth < 128));
  return out;
}

cv::Mat jpegRoundTrip(const cv::Mat& img, int quality) {
  std::vector<uint8_t> buf;
  cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
  return cv::imdecode(buf, cv::IMREAD_COLOR);
}

}  // namespace

TEST(Segment, StrokesGiveAccurateMask) {
  Scene s = makeScene();
  cv::Mat strokes = cv::Mat::zeros(s.photo.size(), CV_8UC3);
  cv::line(strokes, {200, 200}, {340, 200}, cv::Scalar(palette::kHair), 8);  // hair
  cv::line(strokes, {150, 320}, {140, 430}, cv::Scalar(palette::kHair), 8);
  cv::line(strokes, {220, 400}, {320, 400}, cv::Scalar(palette::kNotHair), 8);  // face
  cv::line(strokes, {40, 100}, {40, 600}, cv::Scalar(palette::kNotHair), 8);    // background
  cv::line(strokes, {250, 600}, {290, 600}, cv::Scalar(palette::kNotHair), 8);  // neck
  StrokeLabels labels = classifyStrokes(jpegRoundTrip(strokes, 85), cv::Mat(), 100);
  SegmentOptions opt;
  opt.view = "000";
  opt.auto_guess = false;
  SegmentResult r = segmentHair(s.photo, labels, opt);
  const double iou = maskIoU(r.mask, s.hair);
  std::cout << "constructed scene, strokes, no guess: IoU " << iou << "\n";
  EXPECT_GE(iou, 0.95);
  opt.auto_guess = true;
  r = segmentHair(s.photo, labels, opt);
  const double iou2 = maskIoU(r.mask, s.hair);
  std::cout << "constructed scene, strokes + guess: IoU " << iou2 << "\n";
  EXPECT_GE(iou2, 0.95);
}

TEST(Segment, AutomaticGuessWithoutStrokes) {
  Scene s = makeScene();
  SegmentOptions opt;
  opt.view = "180";
  SegmentResult r = segmentHair(s.photo, StrokeLabels{}, opt);
  const double iou = maskIoU(r.mask, s.hair);
  std::cout << "constructed scene, no strokes: IoU " << iou << "\n";
  EXPECT_GE(iou, 0.85);
}

TEST(Segment, RectangleToolAlone) {
  Scene s = makeScene();
  cv::Mat strokes = cv::Mat::zeros(s.photo.size(), CV_8UC3);
  cv::rectangle(strokes, cv::Rect(100, 140, 340, 350), cv::Scalar(palette::kRect), 2);
  cv::line(strokes, {220, 400}, {320, 400}, cv::Scalar(palette::kNotHair), 8);
  StrokeLabels labels = classifyStrokes(strokes, cv::Mat(), 100);
  EXPECT_NEAR(labels.rect.x, 100, 1);
  EXPECT_NEAR(labels.rect.br().x, 440, 2);
  EXPECT_NEAR(labels.rect.br().y, 490, 2);
  SegmentOptions opt;
  opt.view = "000";
  SegmentResult r = segmentHair(s.photo, labels, opt);
  // Nothing outside the rectangle is hair.
  cv::Mat outside(s.photo.size(), CV_8U, cv::Scalar(255));
  outside(labels.rect).setTo(0);
  EXPECT_EQ(cv::countNonZero(r.mask & outside), 0);
  EXPECT_GE(maskIoU(r.mask, s.hair), 0.85);
}

TEST(Segment, FilledConvexShapesAndJpegColours) {
  cv::Mat strokes = cv::Mat::zeros(300, 300, CV_8UC3);
  // A cyan "C": its convex hull fills the opening.
  cv::ellipse(strokes, cv::Point(100, 150), cv::Size(60, 60), 0, 60, 300,
              cv::Scalar(palette::kHairShape), 6);
  cv::Mat yellow = strokes.clone();
  cv::rectangle(strokes, cv::Rect(220, 20, 40, 40), cv::Scalar(palette::kNotHairShape), 2);
  StrokeLabels l = classifyStrokes(jpegRoundTrip(strokes, 75), cv::Mat(), 100);
  EXPECT_EQ(l.hair.at<uint8_t>(150, 100), 255);     // centre of the C
  EXPECT_EQ(l.hair.at<uint8_t>(150, 125), 255);     // inside the hull near the opening
  EXPECT_EQ(l.hair.at<uint8_t>(150, 145), 0);       // beyond the hull's chord
  EXPECT_EQ(l.not_hair.at<uint8_t>(40, 240), 255);  // inside the yellow outline
  EXPECT_EQ(l.hair.at<uint8_t>(40, 240), 0);
  EXPECT_EQ(l.not_hair.at<uint8_t>(150, 100), 0);
  EXPECT_TRUE(l.rect.empty());
}

TEST(Segment, StrokesPaintedOverThePhoto) {
  Scene s = makeScene();
  // The photo has a saturated blue patch (a shirt) that is not a stroke.
  cv::rectangle(s.photo, cv::Rect(0, 650, 540, 70), cv::Scalar(250, 20, 10), cv::FILLED);
  cv::Mat painted = s.photo.clone();
  cv::line(painted, {200, 200}, {340, 200}, cv::Scalar(palette::kHair), 6);
  StrokeLabels l = classifyStrokes(jpegRoundTrip(painted, 90), jpegRoundTrip(s.photo, 90), 100);
  EXPECT_GT(cv::countNonZero(l.hair.rowRange(195, 206)), 140 * 4);
  EXPECT_EQ(cv::countNonZero(l.hair.rowRange(640, 720)), 0);
}

TEST(Segment, ResizingKeepsThinStrokes) {
  StrokeLabels l;
  l.hair = cv::Mat::zeros(1440, 1080, CV_8U);
  l.not_hair = cv::Mat::zeros(1440, 1080, CV_8U);
  cv::line(l.hair, {100, 100}, {900, 100}, 255, 1);
  l.rect = cv::Rect(100, 200, 800, 1000);
  StrokeLabels r = resizeLabels(l, cv::Size(540, 720));
  EXPECT_GE(cv::countNonZero(r.hair), 390);
  EXPECT_EQ(r.rect, cv::Rect(50, 100, 400, 500));
}

TEST(Segment, StrokeListYaml) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("hg_strokes_test_" + std::to_string(::getpid()) + ".yaml"))
                               .string();
  {
    std::ofstream f(path);
    f << "version: 1\nsize: [270, 360]\nstrokes:\n"
         "  - {tool: hair, width: 4, points: [[100, 100], [170, 100]]}\n"
         "  - {tool: not_hair, width: 4, points: [[135, 200]]}\n"
         "  - {tool: hair_shape, points: [[10, 10], [60, 10], [35, 50]]}\n"
         "  - {tool: rect, points: [[5, 5], [265, 300]]}\n";
  }
  StrokeList list = readStrokeList(path);
  ASSERT_EQ(list.strokes.size(), 4u);
  cv::Mat img = rasterizeStrokes(list, cv::Size(540, 720));
  StrokeLabels l = classifyStrokes(img, cv::Mat(), 100);
  EXPECT_EQ(l.hair.at<uint8_t>(200, 270), 255);
  EXPECT_EQ(l.not_hair.at<uint8_t>(400, 270), 255);
  EXPECT_EQ(l.hair.at<uint8_t>(40, 70), 255);
  EXPECT_NEAR(l.rect.x, 10, 2);
  EXPECT_NEAR(l.rect.br().y, 600, 2);
  {
    std::ofstream f(path);
    f << "strokes:\n  - {tool: brush, points: [[1, 2]]}\n";
  }
  try {
    readStrokeList(path);
    FAIL() << "bad tool accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("brush"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  std::filesystem::remove(path);
}

TEST(Segment, BadMasks) {
  cv::Mat all(100, 80, CV_8U, cv::Scalar(255));
  try {
    checkMask(all, "segment[045]");
    FAIL() << "all-hair mask accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("045"), std::string::npos);
  }
  auto w = checkMask(cv::Mat::zeros(100, 80, CV_8U), "segment[090]");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("090"), std::string::npos);
  // Strokes marking everything as hair is an error, not a silent all-hair mask.
  StrokeLabels l;
  l.hair = cv::Mat(100, 80, CV_8U, cv::Scalar(255));
  l.not_hair = cv::Mat::zeros(100, 80, CV_8U);
  SegmentOptions opt;
  opt.view = "135";
  opt.auto_guess = false;
  EXPECT_THROW(segmentHair(cv::Mat(100, 80, CV_8UC3, cv::Scalar(1, 2, 3)), l, opt), Error);
}

// The colour check drops what is near the not-hair strokes' colours and far from the hair
// strokes' ones, and nothing when the two kinds of stroke sample the same colours.
TEST(Segment, OffHairColourFollowsTheStrokes) {
  const int W = 200, H = 100;
  cv::Mat img(H, W, CV_8UC3);
  cv::RNG rng(3);
  const cv::Vec3b hair(40, 50, 60), skin(120, 160, 210);  // BGR: dark brown, light skin
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const cv::Vec3b base = x < W / 2 ? hair : skin;
      const int d = rng.uniform(-6, 7);
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(base[0] + d),
                                          cv::saturate_cast<uint8_t>(base[1] + d),
                                          cv::saturate_cast<uint8_t>(base[2] + d));
    }
  cv::Mat hair_strokes = cv::Mat::zeros(H, W, CV_8U), skin_strokes = hair_strokes.clone();
  cv::line(hair_strokes, {10, 50}, {80, 50}, 255, 5);
  cv::line(skin_strokes, {120, 50}, {190, 50}, 255, 5);
  const cv::Mat all(H, W, CV_8U, cv::Scalar(255));
  const cv::Mat dropped = offHairColour(img, hair_strokes, skin_strokes, all);
  EXPECT_EQ(cv::countNonZero(dropped.colRange(0, W / 2)), 0);
  EXPECT_GT(cv::countNonZero(dropped.colRange(W / 2, W)), 0.99 * H * W / 2);
  // Only candidates are dropped.
  cv::Mat some = cv::Mat::zeros(H, W, CV_8U);
  some.colRange(W / 2, W / 2 + 10).setTo(255);
  EXPECT_EQ(cv::countNonZero(offHairColour(img, hair_strokes, skin_strokes, some)), 10 * H);
  // Not-hair strokes that also sample the hair's colour: the colours do not tell, no drop.
  cv::Mat mixed = skin_strokes.clone();
  cv::line(mixed, {10, 80}, {80, 80}, 255, 5);
  EXPECT_EQ(cv::countNonZero(offHairColour(img, hair_strokes, mixed, all)), 0);
  // Too few stroke pixels: no drop.
  cv::Mat dab = cv::Mat::zeros(H, W, CV_8U);
  cv::circle(dab, {150, 20}, 3, 255, cv::FILLED);
  EXPECT_EQ(cv::countNonZero(offHairColour(img, hair_strokes, dab, all)), 0);
}

namespace {

// The unmixing tests' colours (BGR) and a pixel a share `a` covered by colour f over b, mixed in
// linear light as light mixes.
const cv::Vec3b kMixBackdrop(185, 180, 180), kMixHair(40, 55, 80), kMixSkin(130, 160, 210);
cv::Vec3b mix(const cv::Vec3b& f, const cv::Vec3b& b, double a) {
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    const double lf = std::pow(f[c] / 255.0, 2.2), lb = std::pow(b[c] / 255.0, 2.2);
    out[c] = cv::saturate_cast<uint8_t>(255.0 * std::pow(a * lf + (1 - a) * lb, 1 / 2.2));
  }
  return out;
}

/// Dense hair in `r`: the hair's colour with +-10 of noise per pixel (row by row from `rng`),
/// marked in `mask`.
void paintDenseHair(cv::Mat& img, cv::Mat& mask, const cv::Rect& r, const cv::Vec3b& hair,
                    cv::RNG& rng) {
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) {
      const int d = rng.uniform(-10, 11);
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(hair[0] + d),
                                          cv::saturate_cast<uint8_t>(hair[1] + d),
                                          cv::saturate_cast<uint8_t>(hair[2] + d));
      mask.at<uint8_t>(y, x) = 255;
    }
}

/// A pixel's colour with the same noise on its three channels, uniform in [-amplitude,
/// amplitude] from `rng`.
cv::Vec3b noisy(cv::RNG& rng, const cv::Vec3b& c, int amplitude) {
  const int d = rng.uniform(-amplitude, amplitude + 1);
  return cv::Vec3b(cv::saturate_cast<uint8_t>(c[0] + d), cv::saturate_cast<uint8_t>(c[1] + d),
                   cv::saturate_cast<uint8_t>(c[2] + d));
}

/// The unmixing tests' cues: the backdrop is the image's 20 leftmost columns, the figure the
/// rest, and the mask's pixels are textured.
StrandCues leftBackdropCues(const cv::Mat& mask) {
  StrandCues cues;
  cues.backdrop = cv::Mat::zeros(mask.size(), CV_8U);
  cues.backdrop.colRange(0, 20).setTo(255);
  cues.silhouette = ~cues.backdrop;
  cues.textured = mask.clone();
  return cues;
}

}  // namespace

// Sparse strands over the plain background: a pixel at least half covered by hair (the
// truth's rule) is added, one less covered is not, and neither is the edge of smooth skin
// against the backdrop (a mix of two colours, neither of them the hair's).
TEST(Segment, StrandsOverTheBackdropAreAddedByTheirCoverage) {
  const int W = 200, H = 200;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8U), dense = mask.clone(), thin = mask.clone(),
          sparse = mask.clone(), skin_disc = mask.clone();
  cv::RNG rng(5);
  paintDenseHair(img, mask, cv::Rect(40, 40, 60, 120), hair, rng);
  for (int y = 40; y < 160; ++y) {
    for (int x = 104; x < 136; x += 4) {  // one-pixel strands: 80 % and 30 % covered
      const bool full = (x / 4) % 2 == 0;
      img.at<cv::Vec3b>(y, x) = mix(hair, bg, full ? 0.8 : 0.3);
      (full ? thin : sparse).at<uint8_t>(y, x) = 255;
    }
  }
  // A smooth skin disc beside the strands, its outline a half-and-half mix with the backdrop.
  cv::circle(skin_disc, {168, 100}, 24, 255, cv::FILLED);
  cv::Mat ring;
  cv::dilate(skin_disc, ring, cv::Mat());
  ring &= ~skin_disc;
  img.setTo(cv::Scalar(skin[0], skin[1], skin[2]), skin_disc);
  const cv::Vec3b edge = mix(skin, bg, 0.5);
  img.setTo(cv::Scalar(edge[0], edge[1], edge[2]), ring);
  cv::Mat skin_inner;
  cv::erode(skin_disc, skin_inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));

  StrandCues cues;
  cues.silhouette = mask | skin_disc | ring;
  cues.backdrop = ~(cues.silhouette | thin | sparse);
  cues.textured = ~skin_inner;  // hair and every outline are textured, the skin is smooth
  cues.guess = cv::Mat::zeros(H, W, CV_8U);
  cues.guess(cv::Rect(40, 40, 160, 120)).setTo(255);  // the guess reaches over the skin's edge
  const cv::Mat out = addStrandsOverBackdrop(img, mask, cues);
  EXPECT_EQ(cv::countNonZero(out & mask), cv::countNonZero(mask));  // only adds
  EXPECT_GT(cv::countNonZero(out & thin), 0.95 * cv::countNonZero(thin));
  EXPECT_EQ(cv::countNonZero(out & sparse), 0);
  EXPECT_EQ(cv::countNonZero(out & (ring | skin_disc)), 0);
  EXPECT_EQ(cv::countNonZero(out & cues.backdrop), 0);
  // The user's not-hair strokes win.
  cues.not_hair = thin.clone();
  EXPECT_EQ(cv::countNonZero(addStrandsOverBackdrop(img, mask, cues) & thin), 0);
}

// The reach (param `reach`, off by default): sparse tips beyond the near band, over the backdrop,
// each pixel 80 % covered with a 2 px gap to the next, are added when a chain of them links them to
// the hair; a tuft as well covered but with 5 px gaps to everything, tips beyond 30 px, and a
// skin block's outline against the backdrop (half and half, within the reach) are not.
TEST(Segment, SparseTipsLinkedToTheHairAreAdded) {
  const int W = 220, H = 220;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8U), tips = mask.clone(), tuft = mask.clone(),
          far = mask.clone(), block = mask.clone();
  cv::RNG rng(7);
  paintDenseHair(img, mask, cv::Rect(40, 40, 60, 100), hair, rng);
  auto tip = [&](cv::Mat& which, int x, int y) {
    img.at<cv::Vec3b>(y, x) = mix(hair, bg, 0.8);
    which.at<uint8_t>(y, x) = 255;
  };
  // Chains of one-pixel tips hanging right of the hair, every third pixel up to 27 px out.
  for (int y = 50; y < 130; y += 10)
    for (int x = 102; x <= 127; x += 3) tip(tips, x, y);
  // A tuft 7 px beyond the end of the chains (and 6 px from the next chain): not linked.
  for (int y = 84; y < 87; ++y)
    for (int x = 135; x < 138; ++x) tip(tuft, x, y);
  // Below the hair: a chain that goes on past 30 px from the mask as the first pass leaves it
  // (its near band takes the chain's first pixel, y 141), linked all the way.
  for (int y = 141; y <= 171; y += 3) tip(tips, 70, y);
  for (int y = 175; y <= 181; y += 3) tip(far, 70, y);
  // A smooth skin block beside the hair's bottom, its outline half skin, half backdrop.
  block(cv::Rect(110, 150, 80, 50)).setTo(255);
  cv::Mat ring;
  cv::dilate(block, ring, cv::Mat());
  ring &= ~block;
  img.setTo(cv::Scalar(skin[0], skin[1], skin[2]), block);
  const cv::Vec3b edge = mix(skin, bg, 0.5);
  img.setTo(cv::Scalar(edge[0], edge[1], edge[2]), ring);

  StrandCues cues;
  cues.silhouette = mask | block | ring;
  cues.backdrop = ~(cues.silhouette | tips | tuft | far);
  cues.textured = mask | ring;  // the skin is smooth, its outline an edge
  cues.guess = mask.clone();
  cv::Mat reached, near;  // the near band: within 4 px of the mask
  cv::dilate(mask, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
  const cv::Mat out = addStrandsOverBackdrop(img, mask, cues, true, &reached);
  // Without the reach only the near band's are taken (version 14).
  EXPECT_EQ(cv::countNonZero(addStrandsOverBackdrop(img, mask, cues, false) & tips & ~near), 0);
  EXPECT_EQ(cv::countNonZero(out & mask), cv::countNonZero(mask));  // only adds
  const cv::Mat beyond = tips & ~near;
  ASSERT_GT(cv::countNonZero(beyond), 60);
  EXPECT_EQ(cv::countNonZero(out & beyond), cv::countNonZero(beyond));
  EXPECT_EQ(cv::countNonZero(reached & beyond), cv::countNonZero(beyond));
  EXPECT_EQ(cv::countNonZero(out & tuft), 0);
  EXPECT_EQ(cv::countNonZero(out & far), 0);
  EXPECT_EQ(cv::countNonZero(out & (ring | block)), 0);
  EXPECT_EQ(cv::countNonZero(out & cues.backdrop), 0);
  // linkedTo: the tips join the hair, the tuft does not.
  const cv::Mat linked = linkedTo(tips | tuft, mask, 2);
  EXPECT_EQ(cv::countNonZero(linked & tuft), 0);
  EXPECT_EQ(cv::countNonZero(linked & tips), cv::countNonZero(tips));
  // The user's not-hair strokes win.
  cues.not_hair = tips.clone();
  EXPECT_EQ(cv::countNonZero(addStrandsOverBackdrop(img, mask, cues) & tips), 0);
  // What only the strokes' colours call not hair: the tips, on the hair-backdrop line, are
  // taken; tips tinted half way to the skin (off that line) are not, though they are
  // taken when nothing calls them not hair.
  cv::Mat tinted_img = img.clone(), tinted = cv::Mat::zeros(H, W, CV_8U);
  for (int y = 50; y < 130; y += 20)
    for (int x = 102; x <= 127; x += 3) {
      tinted_img.at<cv::Vec3b>(y, x) = mix(mix(hair, skin, 0.6), bg, 0.8);
      tinted.at<uint8_t>(y, x) = 255;
    }
  cues.not_hair = tips | ring;
  cues.off_colour = cues.not_hair.clone();
  const cv::Mat by_colour = addStrandsOverBackdrop(img, mask, cues, true);
  EXPECT_EQ(cv::countNonZero(by_colour & beyond), cv::countNonZero(beyond));
  EXPECT_EQ(cv::countNonZero(by_colour & ring), 0);
  const cv::Mat tinted_off = addStrandsOverBackdrop(tinted_img, mask, cues, true);
  EXPECT_EQ(cv::countNonZero(tinted_off & tinted & ~near), 0);
  EXPECT_GT(cv::countNonZero(tinted_off & beyond & ~tinted),
            0.5 * cv::countNonZero(beyond & ~tinted));
  StrandCues free = cues;
  free.not_hair = cv::Mat();
  free.off_colour = cv::Mat();
  const cv::Mat tinted_free = addStrandsOverBackdrop(tinted_img, mask, free, true);
  EXPECT_GT(cv::countNonZero(tinted_free & tinted & ~near), 0.5 * cv::countNonZero(tinted & ~near));
}

namespace {
/// `c` in linear light scaled by `s` (shading), back to 8 bits.
cv::Vec3b shade(const cv::Vec3b& c, double s) {
  cv::Vec3b out;
  for (int k = 0; k < 3; ++k)
    out[k] = cv::saturate_cast<uint8_t>(255.0 * std::pow(s * std::pow(c[k] / 255.0, 2.2), 1 / 2.2));
  return out;
}
}  // namespace

// The neck's middle under the face box, seen through a veil of strands: probable hair there
// lighter than the crown's median and far from the backdrop becomes definitely not hair (left
// probable, GrabCut's hair model took the lit veil and the whole neck with it: long 000); a
// dark lock there, the veil near the backdrop (a far-side lock behind a turned face's jaw)
// and the probable hair beside the middle are not made definite.
TEST(Segment, NeckThroughAVeilIsDefinitelyNotHair) {
  const int W = 200, H = 260;
  const cv::Rect face(60, 40, 80, 80);  // middle (0.3 of its width off each side): x 84-115
  cv::Mat lab(H, W, CV_32FC3, cv::Scalar(70, 8, 12));  // skin
  cv::Mat trimap(H, W, CV_8U, cv::Scalar(cv::GC_PR_BGD));
  auto paint = [&](const cv::Rect& r, float l, uint8_t label) {
    for (int y = r.y; y < r.br().y; ++y)
      for (int x = r.x; x < r.br().x; ++x) {
        const float n = float((x * 7 + y * 3) % 5) - 2.0f;  // a spread for the colour model
        lab.at<cv::Vec3f>(y, x) = cv::Vec3f(l + n, 5.0f + 0.3f * n, 14.0f + 0.5f * n);
        trimap.at<uint8_t>(y, x) = label;
      }
  };
  paint(cv::Rect(30, 0, 140, 50), 40, cv::GC_PR_FGD);   // the crown's hair, median L 40
  paint(cv::Rect(60, 130, 80, 60), 62, cv::GC_PR_FGD);  // the lit veil under the face box
  paint(cv::Rect(60, 200, 80, 40), 30, cv::GC_PR_FGD);  // a dark lock under it
  const cv::Mat start = trimap.clone();
  const cv::Rect veil_core(84, 130, 32, 60), lock_core(84, 200, 32, 40);
  const cv::Mat far_backdrop = cv::Mat::zeros(H, W, CV_8U);  // no backdrop near
  detail::markNeckAndChest(lab, face, far_backdrop, trimap);
  EXPECT_EQ(cv::countNonZero(trimap(veil_core) == cv::GC_BGD), veil_core.area());
  EXPECT_EQ(cv::countNonZero(trimap(lock_core) == cv::GC_PR_BGD), lock_core.area());
  // Definite only in the middle: beside it the veil is at most probably not hair.
  cv::Mat outside = cv::Mat(H, W, CV_8U, cv::Scalar(255));
  outside(veil_core).setTo(0);
  EXPECT_EQ(cv::countNonZero((trimap == cv::GC_BGD) & outside), 0);
  // The backdrop within 60 px of the middle: the veil there stays probable.
  cv::Mat near_backdrop = cv::Mat::zeros(H, W, CV_8U);
  near_backdrop(cv::Rect(0, 0, 60, H)).setTo(255);  // 25-56 px from the middle
  trimap = start.clone();
  detail::markNeckAndChest(lab, face, near_backdrop, trimap);
  EXPECT_EQ(cv::countNonZero(trimap == cv::GC_BGD), 0);
  EXPECT_EQ(cv::countNonZero(trimap(veil_core) == cv::GC_PR_BGD), veil_core.area());
}

// Islands apart from the hair whose filled holes exceed 1.5 times their area are outlines
// round dark shapes (sintel 000's straps), dropped unless the user's stroke touches them; a
// lock with a small hole and the largest component (whatever its holes) stay; specks go.
TEST(Segment, OutlinesApartFromTheHairAreDropped) {
  cv::Mat mask(200, 200, CV_8U, cv::Scalar(0));
  mask(cv::Rect(10, 10, 100, 60)).setTo(255);  // the hair, the largest component
  cv::Mat ring = mask.clone() * 0;
  ring(cv::Rect(20, 120, 40, 40)).setTo(255);  // a ring round a dark shape: 700 px, 1600 filled
  ring(cv::Rect(25, 125, 30, 30)).setTo(0);
  mask |= ring;
  mask(cv::Rect(120, 75, 30, 30)).setTo(255);  // a lock with a small hole: 875 px, 900 filled
  mask(cv::Rect(130, 85, 5, 5)).setTo(0);
  mask(cv::Rect(140, 20, 40, 40)).setTo(255);  // a ring as large as the hair's holes allow...
  mask(cv::Rect(144, 24, 32, 32)).setTo(0);
  mask(cv::Rect(30, 30, 60, 20)).setTo(0);  // ...and a hole in the largest: never dropped
  cv::Mat keep(mask.size(), CV_8U, cv::Scalar(0));
  keep.at<uint8_t>(22, 142) = 255;  // the user's hair stroke on the second ring
  const cv::Mat out = dropIslands(mask, keep, 0);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(20, 120, 40, 40))), 0);            // the ring: dropped
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(120, 75, 30, 30))), 875);          // the lock: kept
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(140, 20, 40, 40))), 1600 - 1024);  // stroked: kept
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(10, 10, 100, 60))), 6000 - 1200);  // the hair: kept
  // Without the stroke the second ring goes too; an empty keep is allowed.
  EXPECT_EQ(cv::countNonZero(dropIslands(mask, cv::Mat(), 0)(cv::Rect(140, 20, 40, 40))), 0);
  // Specks under min_fraction of the largest go too, stroked or not; the largest never.
  cv::Mat speck = mask.clone();
  speck(cv::Rect(180, 180, 5, 5)).setTo(255);
  keep.at<uint8_t>(182, 182) = 255;
  const cv::Mat no_specks = dropIslands(speck, keep, 0.02);
  EXPECT_EQ(cv::countNonZero(no_specks(cv::Rect(180, 180, 5, 5))), 0);
  EXPECT_EQ(cv::countNonZero(no_specks(cv::Rect(120, 75, 30, 30))), 875);
}

// Islands far from the hair (farther than 0.3 of its box's longer side) are something else's
// outlines (sintel 000's straps over the shoulders, 0.47-0.52 of it away), unless the user's
// hair stroke touches them; a lock nearer (the far side's, past the neck: 0.10-0.14) stays.
TEST(Segment, IslandsFarFromTheHairAreDropped) {
  cv::Mat mask(320, 300, CV_8U, cv::Scalar(0));
  mask(cv::Rect(50, 20, 200, 100)).setTo(255);  // the hair: 200 px wide, so 60 px
  mask(cv::Rect(60, 160, 30, 30)).setTo(255);   // a lock 41 px below it
  mask(cv::Rect(200, 200, 30, 30)).setTo(255);  // a patch 81 px below it
  mask(cv::Rect(120, 260, 30, 30)).setTo(255);  // another, 141 px below, stroked
  cv::Mat keep(mask.size(), CV_8U, cv::Scalar(0));
  keep.at<uint8_t>(270, 130) = 255;
  const cv::Mat out = dropIslands(mask, keep, 0.02);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(60, 160, 30, 30))), 900);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(200, 200, 30, 30))), 0);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(120, 260, 30, 30))), 900);
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(50, 20, 200, 100))), 20000);
  // The gap scales with the hair: at half the hair's width the lock 41 px away goes too.
  cv::Mat small = mask.clone();
  small(cv::Rect(150, 20, 100, 100)).setTo(0);  // the hair 100 x 100: 30 px
  EXPECT_EQ(cv::countNonZero(dropIslands(small, keep, 0.02)(cv::Rect(60, 160, 30, 30))), 0);
}

// A dark lock beside the hair that GrabCut gave to the background (the far side's, in the
// face's shadow) is added back: it touches the mask, is darker than the core's first
// lightness quartile and has the saturation of the hair's shadows. Shaded skin as dark beside
// it (less saturated), a dark shirt (another hue), a dark lock off the mask and the backdrop
// stay out, and so does what the user marked not hair.
TEST(Segment, DarkLocksBesideTheMaskAreAdded) {
  const int W = 240, H = 200;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin, shirt(60, 30, 20);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8U), lock = mask.clone(), shaded = mask.clone(),
          cloth = mask.clone(), apart = mask.clone();
  cv::RNG rng(7);
  for (int y = 20; y < 180; ++y)
    for (int x = 80; x < 160; ++x) {  // the hair, lit to shaded
      img.at<cv::Vec3b>(y, x) = shade(hair, rng.uniform(0.3, 1.5));
      mask.at<uint8_t>(y, x) = 255;
    }
  lock(cv::Rect(50, 40, 30, 140)).setTo(255);     // left of the hair, touching it
  shaded(cv::Rect(160, 40, 30, 140)).setTo(255);  // right of it: skin in the hair's shadow
  cloth(cv::Rect(80, 180, 80, 20)).setTo(255);    // under it: a dark shirt
  apart(cv::Rect(10, 40, 20, 140)).setTo(255);    // a dark lock 20 px off the mask
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double n = rng.uniform(0.9, 1.1);
      if (lock.at<uint8_t>(y, x) || apart.at<uint8_t>(y, x))
        img.at<cv::Vec3b>(y, x) = shade(hair, 0.2 * n);
      else if (shaded.at<uint8_t>(y, x))
        img.at<cv::Vec3b>(y, x) = shade(skin, 0.03 * n);
      else if (cloth.at<uint8_t>(y, x))
        img.at<cv::Vec3b>(y, x) = shade(shirt, 0.6 * n);
    }
  StrandCues cues;
  cues.backdrop = ~(mask | lock | shaded | cloth | apart);
  const cv::Mat out = addDarkLocks(img, mask, cues);
  const double n_lock = cv::countNonZero(lock);
  EXPECT_EQ(cv::countNonZero(out & mask), cv::countNonZero(mask));  // only adds
  EXPECT_GT(cv::countNonZero(out & lock), 0.95 * n_lock);
  EXPECT_EQ(cv::countNonZero(out & shaded), 0);
  EXPECT_EQ(cv::countNonZero(out & cloth), 0);
  EXPECT_EQ(cv::countNonZero(out & apart), 0);
  EXPECT_EQ(cv::countNonZero(out & cues.backdrop), 0);
  // The user's not-hair strokes win (the lock's upper half; its lower half still touches).
  cues.not_hair = cv::Mat::zeros(H, W, CV_8U);
  cues.not_hair(cv::Rect(50, 40, 30, 70)).setTo(255);
  const cv::Mat stroked = addDarkLocks(img, mask, cues);
  EXPECT_EQ(cv::countNonZero(stroked & cues.not_hair), 0);
  EXPECT_GT(cv::countNonZero(stroked & lock & ~cues.not_hair), 0.95 * n_lock / 2);
}

// A veil of strands over the skin that GrabCut took whole: its pixels less than half hair and
// the skin between the strands are dropped; the dense hair and strands more than half
// covering their pixels stay, and so does what the user marked hair.
TEST(Segment, SkinUnderAVeilOfStrandsIsDropped) {
  const int W = 200, H = 200;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(skin[0], skin[1], skin[2]));
  img.colRange(0, 20).setTo(cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat dense = cv::Mat::zeros(H, W, CV_8U), veil = dense.clone(), covered = dense.clone(),
          between = dense.clone();
  cv::RNG rng(9);
  paintDenseHair(img, dense, cv::Rect(20, 20, 80, 160), hair, rng);  // beside the backdrop
  for (int y = 80; y < 120; ++y) {     // the veil, skin above and below it within 40 px
    for (int x = 100; x < 140; ++x) {  // strands 30 % over their pixels, every other column
      if (x % 2 == 0) img.at<cv::Vec3b>(y, x) = mix(hair, skin, 0.3);
      veil.at<uint8_t>(y, x) = 255;
    }
    for (int x = 140; x < 160; ++x) {  // strands 80 % over theirs, every fourth column
      const bool strand = x % 4 == 0;
      if (strand) img.at<cv::Vec3b>(y, x) = mix(hair, skin, 0.8);
      (strand ? covered : between).at<uint8_t>(y, x) = 255;
    }
  }
  const cv::Mat mask = dense | veil | covered | between;
  StrandCues cues = leftBackdropCues(mask);  // the strands' texture: the whole veil started as hair
  const cv::Mat out = dropSkinMixes(img, mask, cues, cv::Mat());
  EXPECT_EQ(cv::countNonZero(out & ~mask), 0);  // only removes
  EXPECT_EQ(cv::countNonZero(out & dense), cv::countNonZero(dense));
  EXPECT_EQ(cv::countNonZero(out & veil), 0);
  EXPECT_GT(cv::countNonZero(out & covered), 0.95 * cv::countNonZero(covered));
  EXPECT_LT(cv::countNonZero(out & between), 0.05 * cv::countNonZero(between));
  // The user's hair is never dropped.
  EXPECT_EQ(cv::countNonZero(dropSkinMixes(img, mask, cues, veil) & veil), cv::countNonZero(veil));
}

// A veil wider than the skin's neighbourhood (40 px): the skin shows only beside its far
// edge, so one pass reaches 30 px into it; each further pass takes the skin colour the last
// one unmixed as its samples (harolongo 090: the veil behind the ear, 0.69 -> 0.74). The
// strands 80 % over their pixels beyond it and the dense hair stay.
TEST(Segment, AWideVeilOverTheSkinIsDroppedInPasses) {
  const int W = 300, H = 160;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(skin[0], skin[1], skin[2]));
  img.colRange(0, 20).setTo(cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat dense = cv::Mat::zeros(H, W, CV_8U), covered = dense.clone(), veil = dense.clone();
  cv::RNG rng(13);
  paintDenseHair(img, dense, cv::Rect(20, 0, 140, H), hair, rng);  // the full height
  for (int y = 0; y < H; ++y) {
    for (int x = 160; x < 180; x += 2) {  // strands 80 % over their pixels, every other column
      img.at<cv::Vec3b>(y, x) = mix(hair, skin, 0.8);
      img.at<cv::Vec3b>(y, x + 1) = mix(hair, skin, 0.8);
      covered.at<uint8_t>(y, x) = covered.at<uint8_t>(y, x + 1) = 255;
    }
    for (int x = 180; x < 260; ++x) {  // the veil: strands 30 % over theirs, skin beyond x 260
      if (x % 2 == 0) img.at<cv::Vec3b>(y, x) = mix(hair, skin, 0.3);
      veil.at<uint8_t>(y, x) = 255;
    }
  }
  const cv::Mat mask = dense | covered | veil;
  StrandCues cues = leftBackdropCues(mask);
  const cv::Mat out = dropSkinMixes(img, mask, cues, cv::Mat());
  EXPECT_EQ(cv::countNonZero(out & ~mask), 0);  // only removes
  EXPECT_EQ(cv::countNonZero(out & dense), cv::countNonZero(dense));
  EXPECT_GT(cv::countNonZero(out & covered), 0.95 * cv::countNonZero(covered));
  EXPECT_LT(cv::countNonZero(out & veil), 0.05 * cv::countNonZero(veil));
}

// The region step after the passes: an ear (skin in the mask, textured) beside only a thin strip
// of smooth skin (7 % of the passes' 81 x 81 box, under their 15 % floor) unmixes, its colour
// averaged over a few pixels, as skin and is dropped; a dark lock beside a smooth patch of the
// hair's own shadow (darker than the hair, so no skin seen through strands) stays, as does the
// dense hair round both.
TEST(Segment, SkinRegionsBesideLittleSmoothSkinAreDropped) {
  const int W = 320, H = 220;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin, shadow(20, 28, 40);
  const cv::Vec3b dark = mix(hair, shadow, 0.2);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8U), strip = mask.clone(), ear = mask.clone(),
          patch = mask.clone(), lock = mask.clone();
  strip(cv::Rect(150, 0, 6, H)).setTo(255);
  ear(cv::Rect(156, 60, 30, 80)).setTo(255);
  patch(cv::Rect(260, 150, 20, 20)).setTo(255);
  lock(cv::Rect(280, 140, 20, 40)).setTo(255);
  mask.colRange(20, W).setTo(255);
  mask &= ~(strip | patch);
  const cv::Mat dense = mask & ~(ear | lock);
  cv::RNG rng(17);
  auto noisy = [&](const cv::Vec3b& c) { return ::noisy(rng, c, 8); };
  for (int y = 0; y < H; ++y)
    for (int x = 20; x < W; ++x) {
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      if (strip.at<uint8_t>(y, x))
        p = skin;
      else if (patch.at<uint8_t>(y, x))
        p = shadow;
      else if (ear.at<uint8_t>(y, x))
        p = noisy(skin);
      else if (lock.at<uint8_t>(y, x))
        p = noisy(dark);
      else
        p = noisy(hair);
    }
  StrandCues cues = leftBackdropCues(mask);
  const cv::Mat out = dropSkinMixes(img, mask, cues, cv::Mat());
  EXPECT_EQ(cv::countNonZero(out & ~mask), 0);  // only removes
  EXPECT_LT(cv::countNonZero(out & ear), 0.2 * cv::countNonZero(ear));
  EXPECT_EQ(cv::countNonZero(out & lock), cv::countNonZero(lock));
  EXPECT_GT(cv::countNonZero(out & dense), 0.97 * cv::countNonZero(dense));
  // The user's hair stays.
  const cv::Mat kept = dropSkinMixes(img, mask, cues, ear);
  EXPECT_EQ(cv::countNonZero(kept & ear), cv::countNonZero(ear));
}

// A veil between a quarter and a half hair beside little smooth skin (strands 35 % over
// the skin, a region of them): the silhouette keeps it (its strands are real, and the hull
// would carve them), the truer mask drops it (the truth's half-coverage rule): it comes back
// as `veil`, and asking for it leaves the silhouette as it was.
TEST(Segment, AVeilUnderHalfHairIsTheMasksNotTheSilhouettes) {
  const int W = 320, H = 220;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8U), strip = mask.clone(), thin = mask.clone();
  strip(cv::Rect(150, 0, 6, H)).setTo(255);
  thin(cv::Rect(156, 60, 30, 100)).setTo(255);
  mask.colRange(20, W).setTo(255);
  mask &= ~strip;
  const cv::Mat dense = mask & ~thin;
  cv::RNG rng(23);
  auto noisy = [&](const cv::Vec3b& c) { return ::noisy(rng, c, 6); };
  for (int y = 0; y < H; ++y)
    for (int x = 20; x < W; ++x) {
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      if (strip.at<uint8_t>(y, x))
        p = skin;
      else if (thin.at<uint8_t>(y, x))
        p = noisy(mix(hair, skin, 0.35));
      else
        p = noisy(hair);
    }
  StrandCues cues = leftBackdropCues(mask);
  const cv::Mat plain = dropSkinMixes(img, mask, cues, cv::Mat());
  cv::Mat veil;
  const cv::Mat out = dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &veil, 0.5f, 0.3f);
  EXPECT_EQ(cv::countNonZero(out != plain), 0);  // the silhouette is the same
  EXPECT_GT(cv::countNonZero(out & thin), 0.9 * cv::countNonZero(thin));
  EXPECT_EQ(cv::countNonZero(veil & ~out), 0);  // what the mask drops beyond it
  EXPECT_GT(cv::countNonZero(veil & thin), 0.8 * cv::countNonZero(thin));
  EXPECT_LT(cv::countNonZero(veil & dense), 0.01 * cv::countNonZero(dense));
  // Under a quarter, the silhouette drops the same region itself.
  cv::Mat sparse = img.clone();
  for (int y = 60; y < 160; ++y)
    for (int x = 156; x < 186; ++x) sparse.at<cv::Vec3b>(y, x) = noisy(mix(hair, skin, 0.1));
  EXPECT_LT(cv::countNonZero(dropSkinMixes(sparse, mask, cues, cv::Mat()) & thin),
            0.2 * cv::countNonZero(thin));
}

namespace {

/// The far-veil tests' scene: dense hair from column 20 (the backdrop left of it) but for a
/// 6 px strip of smooth skin at 150; 35-50 px right of it, a band of one-pixel strands every
/// fourth column over skin of `gap`'s colour (noise `gap_noise`), with a pixel of `*edge`'s
/// colour right of each strand when `edge` is given; below the band, a patch of lit hair
/// lighter than half way to the skin but bluer than the line from hair to skin (a blond light).
struct VeilBandScene {
  cv::Mat img, mask, band, strands, edges, lit, gaps, dense;
  StrandCues cues;
};

VeilBandScene veilBandScene(const cv::Vec3b& gap, int gap_noise, const cv::Vec3b* edge,
                            uint64_t seed) {
  const int W = 320, H = 220;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  VeilBandScene v;
  v.img = cv::Mat(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  v.mask = cv::Mat::zeros(H, W, CV_8U);
  v.band = v.mask.clone();
  v.strands = v.mask.clone();
  v.edges = v.mask.clone();
  v.lit = v.mask.clone();
  cv::Mat strip = v.mask.clone();
  strip(cv::Rect(150, 0, 6, H)).setTo(255);
  v.band(cv::Rect(191, 40, 16, 110)).setTo(255);
  for (int x = 191; x < 207; x += 4) {
    v.strands(cv::Rect(x, 40, 1, 110)).setTo(255);
    if (edge) v.edges(cv::Rect(x + 1, 40, 1, 110)).setTo(255);
  }
  v.lit(cv::Rect(191, 165, 16, 30)).setTo(255);
  v.mask.colRange(20, W).setTo(255);
  v.mask &= ~strip;
  v.gaps = v.band & ~v.strands & ~v.edges;
  v.dense = v.mask & ~v.band & ~v.lit;
  const cv::Vec3b light = mix(hair, skin, 0.3),
                  blond(uint8_t(std::min(255, light[0] + 40)), light[1], uint8_t(light[2] - 30));
  cv::RNG rng(seed);
  for (int y = 0; y < H; ++y)
    for (int x = 20; x < W; ++x) {
      cv::Vec3b& p = v.img.at<cv::Vec3b>(y, x);
      if (strip.at<uint8_t>(y, x))
        p = skin;
      else if (v.gaps.at<uint8_t>(y, x))
        p = noisy(rng, gap, gap_noise);
      else if (v.edges.at<uint8_t>(y, x))
        p = noisy(rng, *edge, 3);
      else if (v.lit.at<uint8_t>(y, x))
        p = noisy(rng, blond, 6);
      else
        p = noisy(rng, hair, 6);
    }
  v.cues.backdrop = cv::Mat::zeros(H, W, CV_8U);
  v.cues.backdrop.colRange(0, 20).setTo(255);
  v.cues.silhouette = ~v.cues.backdrop;
  v.cues.textured = v.mask.clone();
  return v;
}

}  // namespace

// A veil beyond the veil rule's skin reach (35-50 px from a 6 px strip of smooth skin, under
// 2 % of it at sigma 15 px): strands every fourth column over the skin, as behind a profile's
// ear. With `veil_far` the mask drops the skin between the strands, pixel by pixel (the
// truth's rule: those pixels hold no hair), keeps the strands, the dense hair and a patch of
// lit hair as light as the skin's side but off the hair-skin line (a blond light); the
// silhouette stays as it was, and without `veil_far` nothing more goes.
TEST(Segment, AFarVeilsSkinIsTheMasksNotTheSilhouettes) {
  const VeilBandScene v = veilBandScene(kMixSkin, 6, nullptr, 29);
  const cv::Mat &img = v.img, &mask = v.mask, &band = v.band, &strands = v.strands, &lit = v.lit,
                &gaps = v.gaps, &dense = v.dense;
  const StrandCues& cues = v.cues;
  const cv::Mat plain = dropSkinMixes(img, mask, cues, cv::Mat());
  cv::Mat veil, near_veil;
  const cv::Mat near_out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &near_veil, 0.5f, 0.3f, false);
  const cv::Mat out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &veil, 0.5f, 0.3f, true);
  EXPECT_EQ(cv::countNonZero(out != plain), 0);  // the silhouette is the same
  EXPECT_EQ(cv::countNonZero(near_out != plain), 0);
  EXPECT_EQ(cv::countNonZero(out & band), cv::countNonZero(band));  // the silhouette keeps the veil
  EXPECT_LT(cv::countNonZero(near_veil & band), 0.05 * cv::countNonZero(band));
  EXPECT_GT(cv::countNonZero(veil & gaps), 0.9 * cv::countNonZero(gaps));
  EXPECT_LT(cv::countNonZero(veil & strands), 0.05 * cv::countNonZero(strands));
  EXPECT_LT(cv::countNonZero(veil & lit), 0.05 * cv::countNonZero(lit));
  EXPECT_LT(cv::countNonZero(veil & dense), 0.01 * cv::countNonZero(dense));
}

// The far veil again, over skin in the strands' shade (0.35 hair by the far skin's line): the
// strands' edges, 30 % strand over that skin, unmix against the far skin as over half hair,
// so the far test keeps them; against the lightest pixel beside them (the shaded skin of the
// gap) they are under half. With `veil_local` the mask drops them (the truth's rule), and keeps
// the strands, the dense hair and a lit patch off the hair-skin line; the silhouette is the
// same, and without `veil_local` the edges stay.
TEST(Segment, ALocalVeilsEdgesAreUnmixedAgainstTheSkinBesideThem) {
  const cv::Vec3b shaded = mix(kMixHair, kMixSkin, 0.35), edge_colour = mix(kMixHair, shaded, 0.3);
  const VeilBandScene v = veilBandScene(shaded, 3, &edge_colour, 31);
  const cv::Mat &img = v.img, &mask = v.mask, &strands = v.strands, &edges = v.edges, &lit = v.lit,
                &gaps = v.gaps, &dense = v.dense;
  const StrandCues& cues = v.cues;
  const cv::Mat plain = dropSkinMixes(img, mask, cues, cv::Mat());
  cv::Mat veil, far_veil;
  const cv::Mat far_out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &far_veil, 0.5f, 0.3f, true, false);
  const cv::Mat out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &veil, 0.5f, 0.3f, true, true);
  EXPECT_EQ(cv::countNonZero(out != plain), 0);  // the silhouette is the same
  EXPECT_EQ(cv::countNonZero(far_out != plain), 0);
  EXPECT_LT(cv::countNonZero(far_veil & edges), 0.1 * cv::countNonZero(edges));
  EXPECT_GT(cv::countNonZero(veil & edges), 0.9 * cv::countNonZero(edges));
  EXPECT_GT(cv::countNonZero(veil & gaps), 0.9 * cv::countNonZero(gaps));
  EXPECT_LT(cv::countNonZero(veil & strands), 0.05 * cv::countNonZero(strands));
  EXPECT_LT(cv::countNonZero(veil & lit), 0.05 * cv::countNonZero(lit));
  EXPECT_LT(cv::countNonZero(veil & dense), 0.01 * cv::countNonZero(dense));
}

// A veil beside skin shaded as dark as the hair (a jaw's underside next to the neck): the
// skin's mean within reach is too dark to unmix against, so the veil rule lets the veil be.
// The far veil judges it against the wider mean, which takes in the lit skin 60 px on: the
// skin between the strands (between the shade and the light) goes from the mask, the
// strands and the dense hair stay, the silhouette is the same; without `veil_far` it stays.
TEST(Segment, AVeilBesideShadedSkinIsJudgedAgainstTheLitSkin) {
  const int W = 320, H = 200;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  // Shaded: an eighth of the skin's light, darker than the hair; medium: the skin behind the
  // veil, between the shade and the light.
  const cv::Vec3b shaded = mix(cv::Vec3b(0, 0, 0), skin, 0.88), medium = mix(shaded, skin, 0.7);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8U), dark = mask.clone(), lit = mask.clone();
  cv::Mat band = mask.clone(), strands = mask.clone();
  dark(cv::Rect(150, 0, 8, H)).setTo(255);
  lit(cv::Rect(236, 0, 8, H)).setTo(255);
  band(cv::Rect(162, 30, 16, 140)).setTo(255);
  for (int x = 162; x < 178; x += 4) strands(cv::Rect(x, 30, 1, 140)).setTo(255);
  mask.colRange(20, W).setTo(255);
  mask &= ~dark & ~lit;
  const cv::Mat gaps = band & ~strands, dense = mask & ~band;
  cv::RNG rng(37);
  for (int y = 0; y < H; ++y)
    for (int x = 20; x < W; ++x) {
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      if (dark.at<uint8_t>(y, x))
        p = shaded;
      else if (lit.at<uint8_t>(y, x))
        p = skin;
      else if (gaps.at<uint8_t>(y, x))
        p = noisy(rng, medium, 2);
      else
        p = noisy(rng, hair, 6);
    }
  StrandCues cues = leftBackdropCues(mask);
  const cv::Mat plain = dropSkinMixes(img, mask, cues, cv::Mat());
  cv::Mat veil, near_veil;
  const cv::Mat near_out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &near_veil, 0.5f, 0.3f, false);
  const cv::Mat out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &veil, 0.5f, 0.3f, true);
  EXPECT_EQ(cv::countNonZero(out != plain), 0);  // the silhouette is the same
  EXPECT_EQ(cv::countNonZero(out & band), cv::countNonZero(band));
  EXPECT_LT(cv::countNonZero(near_veil & gaps), 0.05 * cv::countNonZero(gaps));
  EXPECT_GT(cv::countNonZero(veil & gaps), 0.9 * cv::countNonZero(gaps));
  EXPECT_LT(cv::countNonZero(veil & strands), 0.05 * cv::countNonZero(strands));
  EXPECT_LT(cv::countNonZero(veil & dense), 0.01 * cv::countNonZero(dense));
}

// A veil beyond any smooth skin's reach (290 px from the only smooth patch), beside a bald
// scalp that the strands texture (off the mask, but not smooth: no skin by the veil rule), as
// at a profile's crown. With `veil_local` the figure off the mask, 4 px and more from it, is
// the far colour: the skin between the strands goes from the mask, the strands and the dense
// hair stay; the silhouette is the same, and without `veil_local` the skin stays.
TEST(Segment, ACrownsVeilBesideATexturedScalpIsTheMasks) {
  const int W = 420, H = 160;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8U), band = mask.clone(), strands = mask.clone();
  mask.colRange(40, 346).setTo(255);
  band(cv::Rect(330, 0, 16, H)).setTo(255);
  for (int x = 330; x < 346; x += 4) strands(cv::Rect(x, 0, 1, H)).setTo(255);
  const cv::Mat gaps = band & ~strands, dense = mask & ~band;
  cv::RNG rng(41);
  for (int y = 0; y < H; ++y)
    for (int x = 20; x < W; ++x) {
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      if (x < 40 || (x >= 346 && (x + y) % 9 != 0))
        p = noisy(rng, skin, x < 40 ? 0 : 3);  // the smooth patch; the scalp
      else if (x >= 346 || strands.at<uint8_t>(y, x) || !band.at<uint8_t>(y, x))
        p = noisy(rng, hair, 6);  // a strand over the scalp, the veil's, the dense hair
      else
        p = noisy(rng, skin, 3);
    }
  StrandCues cues;
  cues.backdrop = cv::Mat::zeros(H, W, CV_8U);
  cues.backdrop.colRange(0, 20).setTo(255);
  cues.silhouette = ~cues.backdrop;
  cues.textured = cues.silhouette.clone();
  cues.textured.colRange(20, 40).setTo(0);  // the one smooth patch
  const cv::Mat plain = dropSkinMixes(img, mask, cues, cv::Mat());
  cv::Mat veil, far_veil;
  const cv::Mat far_out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &far_veil, 0.5f, 0.3f, true, false);
  const cv::Mat out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &veil, 0.5f, 0.3f, true, true);
  EXPECT_EQ(cv::countNonZero(out != plain), 0);  // the silhouette is the same
  EXPECT_EQ(cv::countNonZero(far_out != plain), 0);
  EXPECT_EQ(cv::countNonZero(out & band), cv::countNonZero(band));
  EXPECT_LT(cv::countNonZero(far_veil & gaps), 0.05 * cv::countNonZero(gaps));
  EXPECT_GT(cv::countNonZero(veil & gaps), 0.9 * cv::countNonZero(gaps));
  EXPECT_LT(cv::countNonZero(veil & strands), 0.05 * cv::countNonZero(strands));
  EXPECT_LT(cv::countNonZero(veil & dense), 0.01 * cv::countNonZero(dense));
}

// Shaded skin within the skin's reach (an ear's fold: the skin at half its light) unmixes as
// over half hair, but it is smooth and lighter than the hair: with `veil_smooth` the mask drops
// it; the dense (textured) hair beside it and a smooth patch of the hair's own colour stay, and
// the silhouette is the same. Without `veil_smooth` the fold stays.
TEST(Segment, SmoothShadedSkinIsTheMasksNotTheSilhouettes) {
  const int W = 260, H = 160;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  const cv::Vec3b shaded = mix(cv::Vec3b(0, 0, 0), skin, 0.5);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(skin[0], skin[1], skin[2]));
  img.colRange(0, 20).setTo(cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat fold = cv::Mat::zeros(H, W, CV_8U), lock = fold.clone(), dense = fold.clone();
  fold(cv::Rect(100, 40, 24, 80)).setTo(255);
  lock(cv::Rect(50, 40, 24, 80)).setTo(255);
  cv::RNG rng(37);
  paintDenseHair(img, dense, cv::Rect(124, 0, W - 124, H), hair, rng);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (fold.at<uint8_t>(y, x)) img.at<cv::Vec3b>(y, x) = noisy(rng, shaded, 1);
      if (lock.at<uint8_t>(y, x)) img.at<cv::Vec3b>(y, x) = noisy(rng, hair, 1);
    }
  const cv::Mat mask = fold | lock | dense;
  StrandCues cues = leftBackdropCues(mask);
  cv::Mat inner;  // the fold away from its edges, whose contrast is detail
  cv::erode(fold, inner, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(7, 7)));
  const cv::Mat plain = dropSkinMixes(img, mask, cues, cv::Mat());
  cv::Mat veil, rough_veil;
  const cv::Mat rough_out = dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &rough_veil, 0.5f,
                                          0.3f, true, true, false);
  const cv::Mat out =
      dropSkinMixes(img, mask, cues, cv::Mat(), cv::Rect(), &veil, 0.5f, 0.3f, true, true, true);
  EXPECT_EQ(cv::countNonZero(out != plain), 0);  // the silhouette is the same
  EXPECT_EQ(cv::countNonZero(rough_out != plain), 0);
  EXPECT_EQ(cv::countNonZero(out & fold), cv::countNonZero(fold));  // the veil rule keeps it
  EXPECT_LT(cv::countNonZero(rough_veil & fold), 0.1 * cv::countNonZero(fold));
  EXPECT_GT(cv::countNonZero(veil & inner), 0.95 * cv::countNonZero(inner));
  EXPECT_LT(cv::countNonZero(veil & lock), 0.05 * cv::countNonZero(lock));
  EXPECT_LT(cv::countNonZero(veil & dense), 0.01 * cv::countNonZero(dense));
}

// Strands over a dark shirt: the shirt under them is textured by them, so its colour comes
// from its own dark pixels. A strand pixel unmixes as all hair against it and joins the
// mask; the shirt between the strands, the strands beyond the reach and those under a
// not-hair stroke stay out, and a lit skin patch beside the hair is not "clothes".
TEST(Segment, StrandsOverDarkClothesAreAdded) {
  const int W = 300, H = 200;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin, shirt(40, 15, 8);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat mask = cv::Mat::zeros(H, W, CV_8U), near = mask.clone(), far = mask.clone();
  cv::Mat gaps = mask.clone(), struck = mask.clone(), skin_patch = mask.clone();
  mask(cv::Rect(20, 0, 100, H)).setTo(255);
  skin_patch(cv::Rect(120, 0, 30, 40)).setTo(255);
  for (int x = 120; x < 146; x += 3) near(cv::Rect(x, 60, 1, H - 60)).setTo(255);
  for (int x = 220; x < 240; x += 3) far(cv::Rect(x, 60, 1, H - 60)).setTo(255);
  for (int x = 120; x < 146; x += 3) struck(cv::Rect(x, 150, 1, 20)).setTo(255);
  cv::Mat shirt_area = cv::Mat::zeros(H, W, CV_8U);
  shirt_area(cv::Rect(120, 60, W - 140, H - 60)).setTo(255);
  gaps = shirt_area & ~near & ~far;
  const cv::Mat not_hair = struck.clone();
  cv::RNG rng(31);
  for (int y = 0; y < H; ++y)
    for (int x = 20; x < W - 20; ++x) {
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      cv::Vec3b c = skin;
      if (mask.at<uint8_t>(y, x) || near.at<uint8_t>(y, x) || far.at<uint8_t>(y, x))
        c = hair;
      else if (shirt_area.at<uint8_t>(y, x))
        c = shirt;
      const int d = rng.uniform(-5, 6);
      p = cv::Vec3b(cv::saturate_cast<uint8_t>(c[0] + d), cv::saturate_cast<uint8_t>(c[1] + d),
                    cv::saturate_cast<uint8_t>(c[2] + d));
    }
  StrandCues cues;
  cues.backdrop = cv::Mat::zeros(H, W, CV_8U);
  cues.backdrop.colRange(0, 20).setTo(255);
  cues.backdrop.colRange(W - 20, W).setTo(255);
  cues.silhouette = ~cues.backdrop;
  cues.textured = mask | shirt_area;
  cues.not_hair = not_hair;
  const cv::Mat out = addStrandsOverClothes(img, mask, cues);
  EXPECT_EQ(cv::countNonZero(mask & ~out), 0);  // only adds
  const cv::Mat added = out & ~mask;
  const cv::Mat near_free = near & ~struck;
  EXPECT_GT(cv::countNonZero(added & near_free), 0.9 * cv::countNonZero(near_free));
  EXPECT_LT(cv::countNonZero(added & gaps), 0.02 * cv::countNonZero(gaps));
  EXPECT_EQ(cv::countNonZero(added & far), 0);
  EXPECT_EQ(cv::countNonZero(added & struck), 0);
  EXPECT_LT(cv::countNonZero(added & skin_patch), 0.02 * cv::countNonZero(skin_patch));
  // Nothing dark to unmix against: nothing added.
  cv::Mat plain = img.clone();
  plain.setTo(cv::Scalar(skin[0], skin[1], skin[2]), shirt_area & ~near & ~far);
  EXPECT_EQ(cv::countNonZero(addStrandsOverClothes(plain, mask, cues) != mask), 0);
}

// The face's rim against the backdrop, shaded at the silhouette's edge: one by one its pixels
// are as dark as half hair, but beside the backdrop the pixel's own colour is no test (the
// mix there holds the backdrop), and its region unmixes as skin and backdrop: dropped
// (harolongo 135's jaw line, 0.832 -> 0.835). The dense hair beyond the skin stays.
TEST(Segment, ShadedRimAgainstTheBackdropIsDropped) {
  const int W = 140, H = 100;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin;
  const cv::Vec3b shaded = mix(cv::Vec3b(0, 0, 0), skin, 0.55);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(skin[0], skin[1], skin[2]));
  img.colRange(0, 20).setTo(cv::Scalar(bg[0], bg[1], bg[2]));
  img.colRange(20, 23).setTo(cv::Scalar(shaded[0], shaded[1], shaded[2]));
  cv::Mat rim = cv::Mat::zeros(H, W, CV_8U), dense = rim.clone();
  rim.colRange(20, 23).setTo(255);
  dense.colRange(80, W).setTo(255);
  cv::RNG rng(19);
  for (int y = 0; y < H; ++y)
    for (int x = 80; x < W; ++x) {
      const int d = rng.uniform(-8, 9);
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(hair[0] + d),
                                          cv::saturate_cast<uint8_t>(hair[1] + d),
                                          cv::saturate_cast<uint8_t>(hair[2] + d));
    }
  const cv::Mat mask = rim | dense;
  StrandCues cues = leftBackdropCues(mask);  // the edge gives the rim texture
  const cv::Mat out = dropSkinMixes(img, mask, cues, cv::Mat());
  EXPECT_LT(cv::countNonZero(out & rim), 0.2 * cv::countNonZero(rim));
  EXPECT_GT(cv::countNonZero(out & dense), 0.97 * cv::countNonZero(dense));
}

// In a front view the face's skin colours say what skin is: a smooth patch of lit hair inside a
// lock (GrabCut left it out of the mask) is no skin, so the lock's pixels beside it, mixes of
// the lock's shadowed and lit colours, stay; the fringe over the face's skin still goes
// (harolongo 000 lost its lock's edge, 0.79 -> 0.75, when every smooth pixel counted).
TEST(Segment, SkinUnderAVeilInAFrontViewIsTheFacesSkin) {
  const int W = 260, H = 200;
  const cv::Vec3b bg = kMixBackdrop, hair = kMixHair, skin = kMixSkin, lit(95, 125, 165);
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(skin[0], skin[1], skin[2]));
  img.colRange(0, 20).setTo(cv::Scalar(bg[0], bg[1], bg[2]));
  cv::Mat lock = cv::Mat::zeros(H, W, CV_8U), patch = lock.clone(), edge = lock.clone(),
          veil = lock.clone();
  cv::RNG rng(11);
  paintDenseHair(img, lock, cv::Rect(20, 0, 110, H), hair, rng);  // the lock, beside the backdrop
  // Inside it a smooth lit patch (off the mask) and, beside it, pixels 30 % shadowed hair.
  patch(cv::Rect(35, 70, 30, 60)).setTo(255);
  img.setTo(cv::Scalar(lit[0], lit[1], lit[2]), patch);
  edge(cv::Rect(65, 70, 6, 60)).setTo(255);
  img.setTo(cv::Scalar(mix(hair, lit, 0.3)[0], mix(hair, lit, 0.3)[1], mix(hair, lit, 0.3)[2]),
            edge);
  lock &= ~patch;
  for (int y = 30; y < 70; ++y)  // the fringe: strands 30 % over the skin, every other column
    for (int x = 130; x < 170; ++x) {
      if (x % 2 == 0) img.at<cv::Vec3b>(y, x) = mix(hair, skin, 0.3);
      veil.at<uint8_t>(y, x) = 255;
    }
  const cv::Mat mask = lock | veil;
  const cv::Rect face(180, 100, 70, 80);     // the face's skin: cheeks, nose and mouth below
  StrandCues cues = leftBackdropCues(mask);  // the patch is smooth, like the skin
  // Without the face, the patch serves as skin and the lock's edge beside it is dropped.
  const cv::Mat blind = dropSkinMixes(img, mask, cues, cv::Mat());
  EXPECT_LT(cv::countNonZero(blind & edge), 0.5 * cv::countNonZero(edge));
  const cv::Mat out = dropSkinMixes(img, mask, cues, cv::Mat(), face);
  EXPECT_EQ(cv::countNonZero(out & ~mask), 0);  // only removes
  EXPECT_EQ(cv::countNonZero(out & edge), cv::countNonZero(edge));
  EXPECT_EQ(cv::countNonZero(out & lock), cv::countNonZero(lock));
  EXPECT_LT(cv::countNonZero(out & veil), 0.05 * cv::countNonZero(veil));
}

// The overlay tints the mask's own pixels and the silhouette's own apart from the hair of
// both, and dims the rest.
TEST(Segment, OverlayShowsWhereMaskAndSilhouetteDiffer) {
  const cv::Mat photo(40, 40, CV_8UC3, cv::Scalar(100, 100, 100));
  cv::Mat mask = cv::Mat::zeros(40, 40, CV_8U), sil = mask.clone();
  mask(cv::Rect(5, 5, 20, 30)).setTo(255);  // both: x 5-14; the mask's own: x 15-24
  sil(cv::Rect(5, 5, 10, 30)).setTo(255);
  sil(cv::Rect(28, 5, 8, 30)).setTo(255);  // the silhouette's own
  const cv::Mat out = overlayPicture(photo, mask, {}, sil);
  // 70 % of the photo's 100 and 30 % of the tint, to a grey level (rounding).
  auto tinted = [](const cv::Vec3b& p, const cv::Vec3b& c) {
    for (int k = 0; k < 3; ++k)
      if (std::abs(p[k] - (70 + 0.3 * c[k])) > 1) return false;
    return true;
  };
  EXPECT_TRUE(tinted(out.at<cv::Vec3b>(20, 10), overlay_colour::kHair));
  EXPECT_TRUE(tinted(out.at<cv::Vec3b>(20, 20), overlay_colour::kMaskOnly));
  EXPECT_TRUE(tinted(out.at<cv::Vec3b>(20, 32), overlay_colour::kSilhouetteOnly));
  EXPECT_EQ(out.at<cv::Vec3b>(20, 38), cv::Vec3b(33, 33, 33));
  // Without a silhouette, the mask's pixels are all hair.
  EXPECT_TRUE(tinted(overlayPicture(photo, mask, {}).at<cv::Vec3b>(20, 20), overlay_colour::kHair));
}

TEST(Segment, BrightnessPresets) {
  cv::Mat img(10, 10, CV_8UC3, cv::Scalar(60, 60, 60));
  EXPECT_GT(applyBrightness(img, Brightness::Brighten).at<cv::Vec3b>(0, 0)[0], 60);
  EXPECT_LT(applyBrightness(img, Brightness::Darken).at<cv::Vec3b>(0, 0)[0], 60);
  EXPECT_EQ(applyBrightness(img, Brightness::None).at<cv::Vec3b>(0, 0)[0], 60);
  EXPECT_THROW(parseBrightness("sepia"), Error);
}

namespace {

// The synthetic capture (tools/synth) with its true masks: samples/bob, or the folder in
// $HAIRGRAPH_CAPTURE.
std::string syntheticCaptureDir() {
  if (const char* c = std::getenv("HAIRGRAPH_CAPTURE")) return c;
  return std::string(HAIRGRAPH_SOURCE_DIR) + "/samples/bob";
}

/// One view of that capture at the working height: photo, true mask, and its strokes (if any).
struct TruthView {
  std::string view;
  cv::Mat photo, truth;
  bool has_strokes = false;
  StrokeLabels strokes;
};

/// Every view of `dir` that has a photo.
std::vector<TruthView> truthViews(const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<TruthView> views;
  for (const char* view : {"000", "045", "090", "135", "180", "225", "270", "315"}) {
    const std::string photo_path = dir + "/" + view + ".jpg";
    if (!fs::exists(photo_path)) continue;
    TruthView v;
    v.view = view;
    v.photo = scaleToHeight(readImageBgr(photo_path), 720);
    v.truth = readMask(dir + "/truth/" + view + ".mask.png");
    cv::resize(v.truth, v.truth, v.photo.size(), 0, 0, cv::INTER_NEAREST);
    const std::string strokes = dir + "/" + view + ".strokes.png";
    v.has_strokes = fs::exists(strokes);
    if (v.has_strokes)
      v.strokes = resizeLabels(classifyStrokes(readImage(strokes), cv::Mat(), 100), v.photo.size());
    views.push_back(std::move(v));
  }
  return views;
}

}  // namespace

// The synthetic capture against its true masks, without and with its strokes. Pictures go to
// $HAIRGRAPH_SEGMENT_PICTURES when set.
TEST(Segment, SyntheticCaptureAgainstTruth) {
  namespace fs = std::filesystem;
  const std::string dir = syntheticCaptureDir();
  if (!fs::exists(dir + "/truth")) GTEST_SKIP() << "no synthetic capture with truth at " << dir;
  const char* pictures = std::getenv("HAIRGRAPH_SEGMENT_PICTURES");
  double worst_strokes = 1, worst_auto = 1, sum_s = 0, sum_a = 0;
  int n = 0;
  std::map<std::string, std::pair<double, double>> per_view;  // view -> (no strokes, strokes)
  const std::map<std::string, double> kFloorAuto = {{"000", 0.93}, {"045", 0.88}, {"090", 0.93},
                                                    {"135", 0.96}, {"180", 0.95}, {"225", 0.975},
                                                    {"270", 0.95}, {"315", 0.94}};
  const std::map<std::string, double> kFloorStrokes = {{"000", 0.93}, {"045", 0.88}, {"090", 0.95},
                                                       {"135", 0.96}, {"180", 0.95}, {"225", 0.975},
                                                       {"270", 0.95}, {"315", 0.94}};
  for (const TruthView& tv : truthViews(dir)) {
    const std::string& view = tv.view;
    const cv::Mat &photo = tv.photo, &truth = tv.truth;
    SegmentOptions opt;
    opt.view = view;
    if (std::getenv("HAIRGRAPH_SEGMENT_SHIPPED")) {
      // As the shipped graphs run it: dark locks on, the face searched near the front only,
      // the reach and the veil's half rule in the mask.
      opt.dark_locks = true;
      opt.find_face = faceMayShow(std::stod(view));
      opt.reach = true;
      opt.veil_share = 0.5f;
      opt.veil_face_share = 0.3f;
      opt.veil_far = true;
      opt.veil_local = !std::getenv("HAIRGRAPH_SEGMENT_NO_LOCAL");
      opt.veil_smooth = !std::getenv("HAIRGRAPH_SEGMENT_NO_SMOOTH");
      opt.clothes = true;
    }
    if (std::getenv("HAIRGRAPH_SEGMENT_REACH")) opt.reach = true;  // the reach (off by default)
    if (const char* v = std::getenv("HAIRGRAPH_SEGMENT_VEIL"))     // "share,face share"
      std::sscanf(v, "%f,%f", &opt.veil_share, &opt.veil_face_share);
    SegmentResult a = segmentHair(photo, StrokeLabels{}, opt);
    const double iou_a = maskIoU(a.mask, truth);
    double iou_s = iou_a;
    cv::Mat stroked = a.mask;
    if (tv.has_strokes) {
      stroked = segmentHair(photo, tv.strokes, opt).mask;
      iou_s = maskIoU(stroked, truth);
    }
    // Missed / extra hair in % of the true hair area: which way a view goes wrong.
    auto errors = [&](const cv::Mat& m) {
      const double t = std::max(1, cv::countNonZero(truth >= 128)) / 100.0;
      char buf[64];
      std::snprintf(buf, sizeof buf, " (missed %.1f %%, extra %.1f %%)",
                    cv::countNonZero((m < 128) & (truth >= 128)) / t,
                    cv::countNonZero((m >= 128) & (truth < 128)) / t);
      return std::string(buf);
    };
    std::cout << view << ": IoU no strokes " << iou_a << errors(a.mask) << " (face "
              << (a.face_found ? "yes" : "no") << "), strokes " << iou_s << errors(stroked)
              << ", silhouette no strokes " << maskIoU(a.silhouette, truth) << "\n";
    per_view[view] = {iou_a, iou_s};
    worst_auto = std::min(worst_auto, iou_a);
    worst_strokes = std::min(worst_strokes, iou_s);
    sum_a += iou_a;
    sum_s += iou_s;
    ++n;
    if (pictures) {
      fs::create_directories(pictures);
      writeImage(std::string(pictures) + "/" + view + "_auto.png",
                 overlayPicture(photo, a.mask, {}));
      if (std::getenv("HAIRGRAPH_SEGMENT_DUMP")) {
        writeImage(std::string(pictures) + "/" + view + "_mask.png", a.mask);
        writeImage(std::string(pictures) + "/" + view + "_sil.png", a.silhouette);
      }
      writeImage(std::string(pictures) + "/" + view + "_auto_err.png",
                 errorPicture(photo, a.mask, truth));
      writeImage(std::string(pictures) + "/" + view + "_strokes_err.png",
                 errorPicture(photo, stroked, truth));
      cv::Mat tri = a.trimap * 80;
      writeImage(std::string(pictures) + "/" + view + "_trimap.png", tri);
    }
  }
  ASSERT_GT(n, 0);
  std::cout << "mean IoU: no strokes " << sum_a / n << ", strokes " << sum_s / n << "\n";
  std::cout << "worst view: no strokes " << worst_auto << ", strokes " << worst_strokes
            << " (targets 0.85 / 0.95)\n";
  if (std::getenv("HAIRGRAPH_CAPTURE")) return;  // another capture: figures only
  // The bundled sample: every view's floor, 0.01 under what it measures (README's table).
  for (const auto& [view, iou] : per_view) {
    EXPECT_GE(iou.first, kFloorAuto.at(view)) << "view " << view << " without strokes";
    EXPECT_GE(iou.second, kFloorStrokes.at(view)) << "view " << view << " with its strokes";
  }
  EXPECT_GE(sum_a / n, 0.94);
  EXPECT_GE(sum_s / n, 0.94);
}

// The guess node's file form keeps every bit of the automatic guess, and segmentHair given
// the guess read back gives the mask it makes from scratch: a front view (face found) and a
// back view (none), with the sample's strokes.
// The mask and the silhouette on the bundled sample: with the reach and the veil's half rule
// the silhouette is the node's default mask bit for bit (what the 3D stages were tuned on),
// and the mask, which takes the tips and drops the veil, is nearer the truth.
TEST(Segment, SilhouetteIsTheDefaultMaskAndTheMaskIsTruer) {
  namespace fs = std::filesystem;
  const std::string dir = syntheticCaptureDir();
  if (!fs::exists(dir + "/truth")) GTEST_SKIP() << "no synthetic capture with truth at " << dir;
  double sum_mask = 0, sum_silhouette = 0;
  int changed = 0;
  for (const TruthView& tv : truthViews(dir)) {
    if (tv.view != "000" && tv.view != "090" && tv.view != "180") continue;
    SegmentOptions base;
    base.view = tv.view;
    base.dark_locks = true;
    SegmentOptions truer = base;
    truer.reach = true;
    truer.veil_share = 0.5f;
    truer.veil_face_share = 0.3f;
    truer.veil_far = true;  // the shipped graphs' mask rules, all of them
    truer.veil_local = true;
    truer.veil_smooth = true;
    truer.clothes = true;
    const SegmentResult a = segmentHair(tv.photo, StrokeLabels{}, base);
    const SegmentResult b = segmentHair(tv.photo, StrokeLabels{}, truer);
    EXPECT_EQ(cv::countNonZero(a.mask != a.silhouette), 0) << tv.view;
    EXPECT_EQ(cv::countNonZero(b.silhouette != a.mask), 0) << tv.view;
    changed += cv::countNonZero(b.mask != b.silhouette);
    const double im = maskIoU(b.mask, tv.truth), is = maskIoU(b.silhouette, tv.truth);
    EXPECT_GE(im, is - 0.002) << tv.view;
    sum_mask += im;
    sum_silhouette += is;
  }
  EXPECT_GT(changed, 0);
  EXPECT_GT(sum_mask, sum_silhouette);
}

TEST(Segment, GuessReadBackGivesTheSameMask) {
  namespace fs = std::filesystem;
  const std::string dir = std::string(HAIRGRAPH_SOURCE_DIR) + "/samples/bob";
  const fs::path tmp = fs::temp_directory_path() / ("segment_guess_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  int checked = 0;
  for (const TruthView& tv : truthViews(dir)) {
    if (tv.view != "000" && tv.view != "180") continue;
    const bool front = tv.view == "000";
    const AutoGuess g = autoGuess(tv.photo, faceMayShow(front ? 0.0 : 180.0));
    EXPECT_EQ(g.face_found, front) << tv.view;
    const std::string png = (tmp / (tv.view + ".png")).string();
    const std::string face = (tmp / (tv.view + ".yaml")).string();
    writeGuess(g, png, face);
    const AutoGuess r = readGuess(png, face);
    auto same = [](const cv::Mat& a, const cv::Mat& b) {
      return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
    };
    EXPECT_TRUE(same(r.trimap, g.trimap)) << tv.view;
    EXPECT_TRUE(same(r.support, g.support)) << tv.view;
    EXPECT_TRUE(same(r.backdrop, g.backdrop)) << tv.view;
    EXPECT_TRUE(same(r.silhouette, g.silhouette)) << tv.view;
    EXPECT_EQ(r.face_found, g.face_found) << tv.view;
    EXPECT_EQ(r.face, g.face) << tv.view;
    SegmentOptions opt;
    opt.view = tv.view;
    opt.find_face = front;
    const SegmentResult fresh = segmentHair(tv.photo, tv.strokes, opt);
    const SegmentResult given = segmentHair(tv.photo, tv.strokes, opt, &r);
    EXPECT_TRUE(same(given.mask, fresh.mask)) << tv.view;
    EXPECT_TRUE(same(given.trimap, fresh.trimap)) << tv.view;
    EXPECT_GE(maskIoU(given.mask, tv.truth), 0.9) << tv.view;
    ++checked;
  }
  EXPECT_EQ(checked, 2);
  // A guess of another size (the guess node at another working_height) is an error.
  AutoGuess small;
  small.trimap = cv::Mat(10, 10, CV_8U, cv::Scalar(cv::GC_PR_FGD));
  SegmentOptions opt;
  opt.view = "045";
  try {
    segmentHair(cv::Mat(20, 20, CV_8UC3, cv::Scalar(0, 0, 0)), StrokeLabels{}, opt, &small);
    ADD_FAILURE() << "a guess of the wrong size was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("10x10"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("20x20"), std::string::npos) << e.what();
  }
  // A damaged face file names itself.
  const std::string bad_face = (tmp / "bad.yaml").string();
  writeFileAtomic(bad_face, "face: [1, 2, 3]\n");
  try {
    readGuess((tmp / "000.png").string(), bad_face);
    ADD_FAILURE() << "a three-number face box was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(bad_face), std::string::npos) << e.what();
  }
  // A picture that is not a packed guess names itself.
  const std::string not_guess = (tmp / "photo.png").string();
  writeImage(not_guess, cv::Mat(8, 8, CV_8U, cv::Scalar(200)));
  try {
    readGuess(not_guess, (tmp / "000.yaml").string());
    ADD_FAILURE() << "a grey picture was read as a guess";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(not_guess), std::string::npos) << e.what();
  }
  fs::remove_all(tmp);
}

// The steps after GrabCut (coverage refinement, strands over the backdrop, skin under a
// veil) work on rows and independent filters in parallel: on four threads they give the
// masks of one thread, bit for bit, in a front view of the sample (face found) and a back
// view (none), with its strokes and without.
TEST(Segment, PostGrabCutStepsInParallelGiveTheSerialMasks) {
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 4);
  tbb::task_arena one(1), four(4);
  int checked = 0;
  for (const TruthView& tv : truthViews(std::string(HAIRGRAPH_SOURCE_DIR) + "/samples/bob")) {
    if (tv.view != "000" && tv.view != "180") continue;
    const double az = std::stod(tv.view);
    const AutoGuess g = autoGuess(tv.photo, faceMayShow(az));
    SegmentOptions opt;
    opt.view = tv.view;
    opt.find_face = faceMayShow(az);
    for (bool strokes : {true, false}) {
      const StrokeLabels labels = strokes ? tv.strokes : StrokeLabels{};
      SegmentResult serial, parallel;
      int threads = 0;
      one.execute([&] { serial = segmentHair(tv.photo, labels, opt, &g); });
      four.execute([&] {
        threads = tbb::this_task_arena::max_concurrency();
        parallel = segmentHair(tv.photo, labels, opt, &g);
      });
      ASSERT_EQ(threads, 4);
      ASSERT_EQ(serial.mask.size(), parallel.mask.size()) << tv.view;
      EXPECT_EQ(cv::countNonZero(serial.mask != parallel.mask), 0)
          << tv.view << (strokes ? " with strokes" : " without strokes");
      EXPECT_GT(cv::countNonZero(serial.mask), 1000) << tv.view;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4);
}

// The face detector runs only where a face can show: the front half of the circle.
TEST(Segment, FaceDetectorOnlyOnViewsThatSeeTheFace) {
  for (double a : {0.0, 45.0, 90.0, 270.0, 315.0, -45.0, 360.0}) EXPECT_TRUE(faceMayShow(a)) << a;
  for (double a : {135.0, 180.0, 225.0, -180.0, 540.0}) EXPECT_FALSE(faceMayShow(a)) << a;
}

namespace {

/// What a careful user does after looking at the overlay: one brush stroke (3 px wide, up to
/// 80 px long) along the largest wrongly labelled region, inside it only: red on hair that
/// is not hair, blue on hair that was missed. False when no region is wide enough to stroke
/// (at least 4 px across: slivers along the outline are not worth a stroke).
bool addCorrectiveStroke(const cv::Mat& mask, const cv::Mat& truth, StrokeLabels& labels) {
  const cv::Mat extra = (mask >= 128) & (truth < 128), missed = (mask < 128) & (truth >= 128);
  cv::Mat best_region;
  bool best_is_extra = true;
  int best_area = 0;
  for (const bool is_extra : {true, false}) {
    cv::Mat cc, stats, centroids;
    const int n = cv::connectedComponentsWithStats(is_extra ? extra : missed, cc, stats, centroids);
    for (int i = 1; i < n; ++i) {
      const int area = stats.at<int>(i, cv::CC_STAT_AREA);
      if (area <= best_area) continue;
      best_area = area;
      best_region = cc == i;
      best_is_extra = is_extra;
    }
  }
  if (best_area == 0) return false;
  cv::Mat dist;
  cv::distanceTransform(best_region, dist, cv::DIST_L2, 3);
  double dmax = 0;
  cv::Point p;
  cv::minMaxLoc(dist, nullptr, &dmax, nullptr, &p, best_region);
  if (dmax < 2.0) return false;
  // Along the region's main axis through its deepest point.
  std::vector<cv::Point> pts;
  cv::findNonZero(best_region, pts);
  cv::Mat data(int(pts.size()), 2, CV_64F);
  for (size_t i = 0; i < pts.size(); ++i) {
    data.at<double>(int(i), 0) = pts[i].x;
    data.at<double>(int(i), 1) = pts[i].y;
  }
  const cv::PCA pca(data, cv::Mat(), cv::PCA::DATA_AS_ROW, 1);
  const cv::Point2d dir(pca.eigenvectors.at<double>(0, 0), pca.eigenvectors.at<double>(0, 1));
  auto walk = [&](double sign) {
    cv::Point2d q(p);
    for (int k = 0; k < 40; ++k) {
      const cv::Point2d next = q + sign * dir;
      const cv::Point r(int(std::lround(next.x)), int(std::lround(next.y)));
      if (r.x < 0 || r.y < 0 || r.x >= dist.cols || r.y >= dist.rows || dist.at<float>(r) < 2.0f)
        break;
      q = next;
    }
    return cv::Point(int(std::lround(q.x)), int(std::lround(q.y)));
  };
  cv::Mat stroke = cv::Mat::zeros(mask.size(), CV_8U);
  cv::line(stroke, walk(-1), walk(1), cv::Scalar(255), 3);
  stroke &= best_region;
  cv::Mat& target = best_is_extra ? labels.not_hair : labels.hair;
  if (target.empty()) target = cv::Mat::zeros(mask.size(), CV_8U);
  target |= stroke;
  if (std::getenv("HAIRGRAPH_STROKE_LOG"))
    std::cout << (best_is_extra ? " [red " : " [blue ") << cv::countNonZero(stroke) << " px at "
              << p << " in " << best_area << "]";
  return true;
}

}  // namespace

// The paper's segmentation is interactive: the user adds a stroke where the overlay is wrong
// and GrabCut runs again. A simulated user (addCorrectiveStroke) corrects up to five times
// from the capture's own strokes. On the bundled sample no correction may hurt and every view
// must reach the 0.95 (045, the worst, needs four strokes; 000 and 180 one); with
// HAIRGRAPH_CAPTURE=DIR it prints the figures for another capture (HAIRGRAPH_STROKE_LOG=1
// says where each stroke went, HAIRGRAPH_SEGMENT_PICTURES=DIR draws each round's errors).
TEST(Segment, CorrectiveStrokesImproveEveryView) {
  namespace fs = std::filesystem;
  const std::string dir = syntheticCaptureDir();
  if (!fs::exists(dir + "/truth")) GTEST_SKIP() << "no synthetic capture with truth at " << dir;
  constexpr int kRounds = 5;
  double sum_first = 0, sum_last = 0;
  int n = 0, reached = 0;
  for (const TruthView& tv : truthViews(dir)) {
    const std::string& view = tv.view;
    const cv::Mat &photo = tv.photo, &truth = tv.truth;
    // Our own pixels: the corrective strokes are drawn into these.
    StrokeLabels labels = tv.strokes;
    labels.hair = tv.strokes.hair.clone();
    labels.not_hair = tv.strokes.not_hair.clone();
    SegmentOptions opt;
    opt.view = view;
    cv::Mat mask = segmentHair(photo, labels, opt).mask;
    const double first = maskIoU(mask, truth);
    double iou = first;
    std::cout << view << ": IoU " << first;
    int used = 0;
    for (; used < kRounds && iou < 0.95; ++used) {
      if (!addCorrectiveStroke(mask, truth, labels)) break;
      mask = segmentHair(photo, labels, opt).mask;
      const double next = maskIoU(mask, truth);
      std::cout << " -> " << next;
      if (const char* pictures = std::getenv("HAIRGRAPH_SEGMENT_PICTURES")) {
        fs::create_directories(pictures);
        writeImage(
            std::string(pictures) + "/" + view + "_corrected" + std::to_string(used + 1) + ".png",
            errorPicture(photo, mask, truth));
      }
      // A stroke only ever marks wrongly labelled pixels: on the bundled sample GrabCut must
      // not get worse for it. (Elsewhere it can: a blue stroke on dark curls beside skin of
      // nearly their colour pulls the skin in, until the next red stroke on it.)
      if (!std::getenv("HAIRGRAPH_CAPTURE")) {
        EXPECT_GE(next, iou - 0.005) << "view " << view << ", corrective stroke " << used + 1;
      }
      iou = next;
    }
    std::cout << " (" << used << " corrective strokes)\n";
    sum_first += first;
    sum_last += iou;
    reached += iou >= 0.95;
    ++n;
    if (!std::getenv("HAIRGRAPH_CAPTURE")) {
      EXPECT_GE(iou, 0.95) << "view " << view << " after " << used << " corrective strokes";
    }
  }
  ASSERT_GT(n, 0);
  std::cout << "mean IoU: capture's strokes " << sum_first / n << ", after up to " << kRounds
            << " corrective strokes " << sum_last / n << "; " << reached << " of " << n
            << " views at >= 0.95\n";
  EXPECT_GT(sum_last / n, sum_first / n);
}
