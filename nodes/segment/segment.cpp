// Hair segmentation: stroke images and lists -> GrabCut labels, the automatic first guess,
// GrabCut itself, and the pictures. See segment.h and README.md.
#include "segment.h"

#include "lab.h"

#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_group.h>

#include "hairgraph/dlib_models.h"
#include "hairgraph/face_detect.h"
#include "hairgraph/fs.h"
#include "hairgraph/image.h"
#include "hairgraph/node.h"

namespace hairgraph {

namespace detail {

// Coverage refinement (tuned on the synthetic short, bob and long captures, see README).
constexpr double kCoverageBlur = 1.0;          ///< colour smoothing (px): strands are sub-pixel
constexpr int kCoverageCore = 6;               ///< samples lie this far inside / outside the mask
constexpr int kCoverageBand = 8;               ///< pixels this close to the boundary are settled
constexpr int kCoverageRadius = 14;            ///< neighbourhood of the colour samples (px)
constexpr float kCoverageMinContrast = 1e-3f;  ///< squared linear RGB distance hair-background
constexpr int kCoveragePasses = 2;
/// Detail energy (mean |grey - blur|) that skin and plain clothes stay under.
constexpr double kMaxSmoothDetail = 2.0;
// Colour check against the user's strokes (tuned on the synthetic curly capture, see README).
constexpr float kColourGate = 3.0f;  ///< "near" a colour model: within 3 cluster spreads
/// A mask island whose holes, filled, make it more than this many times its area is an
/// outline round a dark shape, not hair (dropIslands).
constexpr double kOutlineFill = 1.5;
/// An island farther than this share of the hair's size (its box's longer side) from the
/// largest component is not hair (dropIslands).
constexpr double kIslandGap = 0.3;
constexpr double kColourOverlap = 0.1;  ///< max share of one stroke kind near the other's model
constexpr int kColourMinSamples = 200;  ///< fewer stroke pixels of either kind: no check
// Neck and chest under the face box (tuned on the synthetic long, wavy and curly captures).
constexpr double kNeckCore = 0.3;    ///< this share of the box's width off each side: the neck
constexpr double kCrownRows = 0.15;  ///< the crown's hair samples: above this share of the box
/// The neck's lit veil is definitely not hair only this far (px) from the backdrop: nearer,
/// a turned face's far-side lock hangs behind the jaw (curly 315).
constexpr float kNeckBackdropGap = 60.0f;
// Off-hair chromaticity where no face was found (tuned on the synthetic captures).
constexpr double kCrownShare = 0.1;       ///< crown: this top share of the silhouette's rows
constexpr double kOffHairMinArea = 0.01;  ///< regions under this share of the image stay
// Strands over the plain background (tuned on the synthetic captures and harolongo, see README).
constexpr int kStrandRadius = 40;         ///< neighbourhood of the background / skin colours (px)
constexpr int kStrandNear = 4;            ///< added only this close to the guess's hair (px)
constexpr float kStrandMinShare = 0.05f;  ///< least share of background pixels in that box
constexpr float kStrandResidual = 0.1f;   ///< max squared misfit of the mix, per |hair - bg|^2
constexpr float kStrandDistRatio = 2.0f;  ///< backdrop at most this much farther than skin
constexpr float kStrandReach = 30.0f;     ///< the reach: this far from the guess's hair (px)
constexpr int kStrandBridge = 2;          ///< its tips link through gaps of twice this (px)
constexpr float kStrandGuard = 3.0f;      ///< beyond the near band, this far from the non-hair
constexpr int kStrandSpeck = 100;         ///< smooth specks (px) under this are gaps, not skin
/// A pixel only the strokes' colours call not hair is taken when its colour lies this near
/// the hair-backdrop line (squared misfit per |hair - backdrop|^2; curly 000 and 090 with
/// strokes +0.034 and +0.008 at 0.01, 090 -0.009 at 0.05).
constexpr float kOffColourMisfit = 0.01f;
/// Least share of smooth skin in that box for dropSkinMixes: smaller smooth patches are holes
/// in the hair as often as skin.
constexpr float kSkinMinShare = 0.15f;
// Dark locks beside the mask (tuned on the synthetic captures and harolongo, see README).
constexpr int kDarkMargin = 60;         ///< looked for this far around the mask (px)
constexpr double kDarkQuantile = 0.25;  ///< darker than this quantile of the core's lightness
constexpr int kDarkMinArea = 100;       ///< regions (px) under this stay
/// A region's mean b / L (Lab) at least the core's dark pixels' median less this: shaded skin
/// and the backdrop's mixes are less saturated than the hair's shadows.
constexpr float kDarkRatioSlack = 0.05f;
constexpr float kDarkMinL = 3.0f;  ///< darker pixels' b / L is noise
/// Passes of dropSkinMixes: each reaches kStrandRadius further into a veil over the skin.
constexpr int kSkinPasses = 3;
// The veil judged as a region after those passes (tuned on the seven captures, see README).
constexpr double kVeilSkinSigma = 15.0;    ///< skin and backdrop colours: Gaussian means (px)
constexpr double kVeilWindow = 3.0;        ///< each pixel's colour averaged at this sigma (px)
constexpr float kVeilMinSkin = 0.02f;      ///< least Gaussian share of skin around a pixel
constexpr float kVeilMinBackdrop = 0.01f;  ///< least share of backdrop to be the third colour
/// Hair share under which a pixel's region is dropped: what is mostly skin (the ear, the
/// scalp through the crown, the face's rim, the jaw under a few strands). Not the truth's
/// half: the veil's strands are real, and the hull carves them where a view drops them
/// (harolongo's strands lost F1 @5 mm 0.017-0.049 at 0.5).
constexpr float kVeilShare = 0.25f;
/// The same where a face was found: the lit edge of a lock beside the lit face is darker than
/// the skin by less than the hair's mean is.
constexpr float kVeilFaceShare = 0.15f;
/// No region step when the hair's mean lightness is above this share of the skin's: the
/// "skin" is then a dark shirt or a shadowed neck, not skin lighter than the strands over it.
constexpr double kVeilMaxHairToSkin = 0.9;
/// The pixel's own colour is tested too only where the backdrop's Gaussian share is under this.
constexpr float kVeilOwnColourBackdrop = 0.1f;
/// The mask's far veil (`veil_far`): beyond kVeilMinSkin's reach, the skin's Gaussian mean at
/// this sigma (px), where it holds kVeilMinSkin of skin (a veil wider than the skin's
/// neighbourhood: behind a profile's ear, the sparse crown, a back view's nape).
constexpr double kVeilFarSigma = 45.0;
/// ... a pixel whose own colour lies this near the hair-skin line (squared misfit per
/// |hair - skin|^2) and under half hair goes: lit strands are off that line in chromaticity
/// (wavy 270's blond lights, 0.919 -> 0.907 without it), skin between strands on it.
constexpr float kVeilFarMisfit = 0.002f;
/// The far veil where the skin within reach is as dark as the hair (shaded): the pixel's own
/// colour against the far skin mean, on its line within this squared misfit (the shading
/// between puts it off the line more than between strands; harolongo 135 +0.0019, sintel 225
/// +0.0016 at 0.02; sintel 135 -0.0011 at 0.05).
constexpr float kVeilShadedMisfit = 0.02f;
/// The mask's local veil (`veil_local`): where the far veil's test keeps a pixel, its colour is
/// unmixed again against the lightest figure pixel within this radius (px) instead of the far
/// skin mean (the skin's shading changes over the 45 px of that mean; between dense strands
/// the nearest gap shows the skin behind them best) ...
constexpr int kVeilLocalRadius = 2;
/// ... when that pixel is skin by the far test's line: under this share of hair against the far
/// skin mean (a lit strand nearer the hair end is no skin) ...
constexpr float kVeilLocalSkinShare = 0.4f;
/// ... and this near the hair-skin line (squared misfit per |hair - skin|^2; wider than
/// kVeilFarMisfit, as the gap's colour mixes in its strands' edges).
constexpr float kVeilLocalMisfit = 0.005f;
/// Beyond the far mean's reach too (the crown's scalp through sparse strands, whose bald part
/// is textured by them, so no smooth skin is near), the local veil's far colour is the mean at
/// kVeilFarSigma of the figure off the mask, at least this far from it (px: the hair the mask
/// missed lies beside it) and lighter than the hair by the veil's test.
constexpr int kVeilLocalFigureGap = 4;
/// The mask's smooth veil (`veil_smooth`): shaded skin (an ear's folds and shadow, a face's
/// rim) unmixes as half hair or more against the lit skin near it, but it is smooth where
/// strands are fine texture: a pixel whose fine detail (grey minus its Gaussian blur at 1 px,
/// averaged over 5 x 5 px) is under this many grey levels ...
constexpr float kVeilSmoothDetail = 3.0f;
constexpr int kVeilSmoothWindow = 5;
/// ... and whose region unmixes as under this share of hair (lighter than the hair's mean;
/// smooth hair is hair's colour) goes from the mask, or whose own colour alone said hair.
constexpr float kVeilSmoothShare = 1.0f;
/// ... this with a face found (the smooth lit locks round a lit face: long 000 -0.002, long 315
/// -0.0045 at 1.0).
constexpr float kVeilSmoothFaceShare = 0.7f;
// Strands over dark clothes (`clothes`; tuned on the seven captures, see README).
constexpr float kClothesDark = 0.35f;   ///< clothes: darker than this share of the hair's mean
constexpr double kClothesSigma = 15.0;  ///< the clothes' and the hair's local Gaussian means (px)
constexpr float kClothesReach = 30.0f;  ///< candidates this near the mask (px)
/// ... whose colour lies this near the hair-clothes line (squared misfit per |hair - clothes|^2).
constexpr float kClothesMisfit = 0.05f;

/// Largest detected face (image coordinates), or an empty rect. Retries on a 2x image when
/// the face is small.
cv::Rect detectFace(const cv::Mat& bgr) {
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  // The most confident face: false positives on clothes can be larger than the face.
  auto best = [](const cv::Mat& img, double f) {
    // landmarks searches the same pixels of the front views again: detectFaces remembers.
    const std::vector<dlib::rect_detection> faces = detectFaces(img);
    cv::Rect r;
    double score = -1e30;
    for (const auto& d : faces) {
      if (d.detection_confidence <= score) continue;
      score = d.detection_confidence;
      r = cv::Rect(int(d.rect.left() / f), int(d.rect.top() / f), int(d.rect.width() / f),
                   int(d.rect.height() / f));
    }
    return r;
  };
  cv::Rect r = best(grey, 1.0);
  if (r.empty() && grey.rows < 1200) {
    cv::Mat up;
    cv::resize(grey, up, cv::Size(), 2.0, 2.0, cv::INTER_LINEAR);
    r = best(up, 2.0);
  }
  return r & cv::Rect(0, 0, bgr.cols, bgr.rows);
}

/// Colour clusters (k-means in Lab) with a per-cluster spread, for "how far from this
/// colour population" tests.
struct ColourModel {
  std::vector<cv::Vec3f> centres;
  std::vector<float> spread;
  bool empty() const { return centres.empty(); }
  /// Distance to the nearest cluster in units of its spread.
  float distance(const cv::Vec3f& p) const {
    float best = 1e30f;
    for (size_t k = 0; k < centres.size(); ++k) {
      cv::Vec3f d = p - centres[k];
      best = std::min(best, std::sqrt(d.dot(d)) / spread[k]);
    }
    return best;
  }
};

ColourModel fitColours(const std::vector<cv::Vec3f>& samples, int k, float min_spread) {
  ColourModel m;
  if (samples.size() < 16) return m;
  k = std::min<int>(k, int(samples.size() / 8));
  cv::Mat data(int(samples.size()), 3, CV_32F, const_cast<cv::Vec3f*>(samples.data()));
  cv::Mat labels, centres;
  cv::theRNG().state = 12345;  // deterministic output for the cache and the tests
  cv::kmeans(data, k, labels,
             cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 20, 0.5), 2,
             cv::KMEANS_PP_CENTERS, centres);
  std::vector<double> ss(k, 0.0);
  std::vector<int> n(k, 0);
  for (int i = 0; i < data.rows; ++i) {
    int l = labels.at<int>(i);
    cv::Vec3f d = samples[i] - centres.at<cv::Vec3f>(l);
    ss[l] += d.dot(d);
    ++n[l];
  }
  for (int j = 0; j < k; ++j) {
    if (n[j] < 4) continue;
    m.centres.push_back(centres.at<cv::Vec3f>(j));
    m.spread.push_back(std::max(min_spread, float(std::sqrt(ss[j] / n[j]))));
  }
  return m;
}

/// The face's skin colours: the cheeks, nose and mouth of the detector's box.
ColourModel faceSkinColours(const cv::Mat& lab, const cv::Rect& face) {
  std::vector<cv::Vec3f> sk;
  for (int y = face.y + int(0.45 * face.height); y < face.y + int(0.85 * face.height); ++y)
    for (int x = face.x + int(0.25 * face.width); x < face.x + int(0.75 * face.width); ++x)
      if (y >= 0 && y < lab.rows && x >= 0 && x < lab.cols) sk.push_back(lab.at<cv::Vec3f>(y, x));
  return fitColours(sk, 3, 3.0f);
}

// OpenCV's float Lab of bgr / 255, without its table set-up (lab.h).
cv::Mat toLab(const cv::Mat& bgr) { return bgrToLab(bgr); }

/// Keeps connected components of at least `fraction` of the largest one's area.
cv::Mat keepLargeComponents(const cv::Mat& mask, double fraction) {
  cv::Mat labels, stats, centroids;
  int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  int largest = 0;
  for (int i = 1; i < n; ++i) largest = std::max(largest, stats.at<int>(i, cv::CC_STAT_AREA));
  std::vector<uint8_t> keep(n, 0);
  for (int i = 1; i < n; ++i) keep[i] = stats.at<int>(i, cv::CC_STAT_AREA) >= fraction * largest;
  cv::Mat out(mask.size(), CV_8U);
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x)
      out.at<uint8_t>(y, x) = keep[labels.at<int>(y, x)] ? 255 : 0;
  return out;
}

/// Fills holes of a binary mask (regions not connected to the image border).
cv::Mat fillHoles(const cv::Mat& mask) {
  cv::Mat padded;
  cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::floodFill(padded, cv::Point(0, 0), 128);
  cv::Mat out = mask.clone();
  out.setTo(255, padded(cv::Rect(1, 1, mask.cols, mask.rows)) == 0);
  return out;
}

cv::Mat fillConvexComponents(const cv::Mat& mask, int min_area) {
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8U);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  for (const auto& c : contours) {
    cv::Rect bb = cv::boundingRect(c);
    if (bb.area() < min_area && cv::contourArea(c) < min_area) continue;
    std::vector<cv::Point> hull;
    cv::convexHull(c, hull);
    cv::fillConvexPoly(out, hull, 255);
  }
  return out;
}

cv::Mat removeSpecks(const cv::Mat& mask, int min_area) {
  cv::Mat labels, stats, centroids;
  int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  cv::Mat out = mask.clone();
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) < min_area) out.setTo(0, labels == i);
  return out;
}

/// GrabCut at half resolution, then one pass at full resolution with the coarse colour models
/// frozen, open only in a band around the upscaled boundary: the iterations cost a quarter,
/// the boundary keeps its full-resolution detail. `labels` (GC_* of `bgr`) becomes the result;
/// its definite labels stay.
void grabCutCoarseToFine(const cv::Mat& bgr, cv::Mat& labels, int iterations) {
  cv::Mat bgd_model, fgd_model;
  // Small images gain nothing from a coarse pass.
  if (std::min(bgr.rows, bgr.cols) < 160) {
    cv::grabCut(bgr, labels, cv::Rect(), bgd_model, fgd_model, iterations, cv::GC_INIT_WITH_MASK);
    return;
  }
  const cv::Size small_size((bgr.cols + 1) / 2, (bgr.rows + 1) / 2);
  cv::Mat small, small_labels, covered;
  cv::resize(bgr, small, small_size, 0, 0, cv::INTER_AREA);
  cv::resize(labels, small_labels, small_size, 0, 0, cv::INTER_NEAREST);
  // Thin hair strokes survive the downscale: any coverage keeps them.
  cv::resize(labels == cv::GC_FGD, covered, small_size, 0, 0, cv::INTER_AREA);
  small_labels.setTo(cv::GC_FGD, covered > 0);
  cv::grabCut(small, small_labels, cv::Rect(), bgd_model, fgd_model, iterations,
              cv::GC_INIT_WITH_MASK);

  cv::Mat fg;
  cv::resize((small_labels == cv::GC_FGD) | (small_labels == cv::GC_PR_FGD), fg, bgr.size(), 0, 0,
             cv::INTER_LINEAR);
  fg = fg >= 128;
  // A coarse pixel is two fine ones: the true boundary lies within a few pixels of this one.
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(9, 9));
  cv::Mat inner, outer;
  cv::erode(fg, inner, k);
  cv::dilate(fg, outer, k);
  const cv::Mat open = (labels == cv::GC_PR_FGD) | (labels == cv::GC_PR_BGD);
  labels.setTo(cv::GC_BGD, open & ~outer);
  labels.setTo(cv::GC_FGD, open & inner);
  const cv::Mat band = open & outer & ~inner;
  labels.setTo(cv::GC_PR_BGD, band & ~fg);
  labels.setTo(cv::GC_PR_FGD, band & fg);
  cv::grabCut(bgr, labels, cv::Rect(), bgd_model, fgd_model, 1, cv::GC_EVAL_FREEZE_MODEL);
}

/// Normalised convolution: the local mean of `img` over the pixels of `weight` (CV_32F 0/1)
/// in a (2 radius + 1)^2 box (running sums: cheap at any radius). `have` receives the share
/// of such pixels in the box (0 where none is close).
cv::Mat weightedMean(const cv::Mat& img, const cv::Mat& weight, int radius, cv::Mat& have) {
  const cv::Size k(2 * radius + 1, 2 * radius + 1);
  cv::Mat num, den, d3;
  // The two box filters are independent: one task each (the same values as one after the
  // other; the post-GrabCut steps run alone on a re-segmenting rerun's critical path).
  tbb::parallel_invoke(
      [&] {
        cv::Mat w3;
        cv::Mat ch[3] = {weight, weight, weight};
        cv::merge(ch, 3, w3);
        cv::boxFilter(img.mul(w3), num, CV_32F, k);
      },
      [&] { cv::boxFilter(weight, have, CV_32F, k); });
  cv::max(have, 1e-6f, den);
  cv::Mat dc[3] = {den, den, den};
  cv::merge(dc, 3, d3);
  return num / d3;
}

/// Below the chin lie the neck and chest, where sparse strands hanging between the locks
/// give the skin and the shirt a strand texture: the texture cue started them as probable
/// hair and GrabCut's hair model learnt their colours (long hair's front views: 16-33 % of
/// the true hair extra). Under the face box, its middle (`kNeckCore` of its width off each
/// side) starts probably not hair; the rest of its width only where the colour is far from
/// the hair's above the face (locks of the far side hang there in turned views). In the
/// middle, what is lighter than the crown's median lightness and farther than
/// `kNeckBackdropGap` from the backdrop is the neck's skin through a veil of strands, and
/// definitely not hair: left probable, GrabCut's hair model took the lit veil from the
/// probable hair beside it and with it the whole neck (long 000: 14.8 % of the true hair
/// extra). A darker pixel can be a lock in the face's shadow, one near the backdrop the far
/// side's lock behind a turned face's jaw: those stay probable.
void markNeckAndChest(const cv::Mat& lab, const cv::Rect& face, const cv::Mat& backdrop,
                      cv::Mat& trimap) {
  const int W = trimap.cols, H = trimap.rows;
  // The hair's colours: the textured pixels of the crown, above the face's top rows.
  std::vector<cv::Vec3f> crown;
  const int cx0 = std::max(0, face.x - face.width / 4);
  const int cx1 = std::min(W, face.br().x + face.width / 4);
  const int cy1 = std::min(H, face.y + int(kCrownRows * face.height));
  for (int y = 0; y < cy1; ++y)
    for (int x = cx0; x < cx1; ++x)
      if (trimap.at<uint8_t>(y, x) == cv::GC_PR_FGD) crown.push_back(lab.at<cv::Vec3f>(y, x));
  const ColourModel hair = fitColours(crown, 5, 2.5f);
  std::vector<float> crown_light;
  for (const cv::Vec3f& c : crown) crown_light.push_back(c[0]);
  float lit = 1e30f;  // no crown: no veil test
  if (!crown_light.empty()) {
    std::nth_element(crown_light.begin(), crown_light.begin() + crown_light.size() / 2,
                     crown_light.end());
    lit = crown_light[crown_light.size() / 2];
  }
  cv::Mat to_backdrop;  // empty: no backdrop, every pixel far from it
  if (!backdrop.empty()) cv::distanceTransform(~backdrop, to_backdrop, cv::DIST_L2, 3);
  const int x0 = std::max(0, face.x), x1 = std::min(W, face.br().x);
  const double core0 = face.x + kNeckCore * face.width,
               core1 = face.br().x - kNeckCore * face.width;
  for (int y = std::max(0, face.br().y); y < H; ++y)
    for (int x = x0; x < x1; ++x) {
      uint8_t& t = trimap.at<uint8_t>(y, x);
      if (t != cv::GC_PR_FGD) continue;
      const bool core = x >= core0 && x < core1;
      if (core && lab.at<cv::Vec3f>(y, x)[0] > lit &&
          (to_backdrop.empty() || to_backdrop.at<float>(y, x) >= kNeckBackdropGap))
        t = cv::GC_BGD;
      else if (core || (!hair.empty() && hair.distance(lab.at<cv::Vec3f>(y, x)) > kColourGate))
        t = cv::GC_PR_BGD;
    }
}

/// Where no face was found (profiles, back views), the shirt shows between and under the
/// lower locks, and sparse strands over it give it a strand texture: the texture cue started
/// it as probable hair and GrabCut kept it (wavy 180: 26.6 % of the true hair extra). The top
/// of the silhouette is the crown's hair; large regions of probable hair whose chromaticity
/// (Lab a, b: brown hair, its shadows and skin differ in lightness, the shirt in hue) is far
/// from every crown colour start probably not hair. Small ones are left: a collar's edge
/// moved to the background shifts GrabCut's colour models enough to give it a jaw's outline.
void markOffHairChroma(const cv::Mat& lab, int sil_top, int sil_bottom, cv::Mat& trimap) {
  if (sil_bottom <= sil_top) return;
  const int W = trimap.cols, H = trimap.rows;
  auto chroma = [&](int y, int x) {
    cv::Vec3f c = lab.at<cv::Vec3f>(y, x);
    c[0] = 0.0f;
    return c;
  };
  std::vector<cv::Vec3f> crown;
  const int crown_end = sil_top + int(kCrownShare * (sil_bottom - sil_top));
  for (int y = sil_top; y < crown_end; ++y)
    for (int x = 0; x < W; ++x)
      if (trimap.at<uint8_t>(y, x) == cv::GC_PR_FGD) crown.push_back(chroma(y, x));
  const ColourModel hair = fitColours(crown, 5, 2.5f);
  if (hair.empty()) return;
  cv::Mat far = cv::Mat::zeros(trimap.size(), CV_8U);
  for (int y = sil_top; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (trimap.at<uint8_t>(y, x) == cv::GC_PR_FGD && hair.distance(chroma(y, x)) > kColourGate)
        far.at<uint8_t>(y, x) = 255;
  cv::Mat cc, stats, centroids;
  const int n = cv::connectedComponentsWithStats(far, cc, stats, centroids, 8, CV_32S);
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= kOffHairMinArea * W * H)
      trimap.setTo(cv::GC_PR_BGD, cc == i);
}

}  // namespace detail

using namespace detail;

void warmLabTables() { bgrToLab(cv::Mat(1, 1, CV_8UC3, cv::Scalar(128, 128, 128))); }

cv::Mat offHairColour(const cv::Mat& bgr, const cv::Mat& hair_samples, const cv::Mat& other_samples,
                      const cv::Mat& candidates) {
  cv::Mat out = cv::Mat::zeros(bgr.size(), CV_8U);
  if (hair_samples.empty() || other_samples.empty() ||
      cv::countNonZero(hair_samples) < kColourMinSamples ||
      cv::countNonZero(other_samples) < kColourMinSamples)
    return out;
  const cv::Mat lab = toLab(bgr);
  auto model = [&](const cv::Mat& where) {
    std::vector<cv::Vec3f> samples;
    for (int y = 0; y < bgr.rows; ++y)
      for (int x = 0; x < bgr.cols; ++x)
        if (where.at<uint8_t>(y, x)) samples.push_back(lab.at<cv::Vec3f>(y, x));
    return fitColours(samples, 5, 2.5f);
  };
  const ColourModel hair = model(hair_samples), other = model(other_samples);
  if (hair.empty() || other.empty()) return out;
  // Only where the two kinds of stroke tell different colours: brown hair beside skin
  // differs from it in lightness only, and there GrabCut's models are the better judge.
  int hair_n = 0, hair_near_other = 0, other_n = 0, other_near_hair = 0;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3f c = lab.at<cv::Vec3f>(y, x);
      if (hair_samples.at<uint8_t>(y, x)) {
        ++hair_n;
        hair_near_other += other.distance(c) < kColourGate;
      } else if (other_samples.at<uint8_t>(y, x)) {
        ++other_n;
        other_near_hair += hair.distance(c) < kColourGate;
      }
    }
  if (hair_near_other > kColourOverlap * hair_n || other_near_hair > kColourOverlap * other_n)
    return out;
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x) {
      if (!candidates.at<uint8_t>(y, x)) continue;
      const cv::Vec3f c = lab.at<cv::Vec3f>(y, x);
      const float d_hair = hair.distance(c), d_other = other.distance(c);
      if (d_hair > kColourGate && d_other < kColourGate && d_other < d_hair)
        out.at<uint8_t>(y, x) = 255;
    }
  return out;
}

/// Drops the mask's boundary pixels that are less than half hair: each pixel's (slightly
/// blurred, linear) colour is a mix of the hair colour and the colour behind it, both taken
/// from nearby pixels well inside / outside the mask, and the truth's rule counts a pixel as
/// hair when at least half of it is covered. GrabCut's smoothness gives the hair the sparse
/// strands (and strand shadows) next to it. Only removes: adding pixels took shadowed skin
/// beside the hair (measured on the synthetic short, bob and long captures, see README).
/// Linear-light copy of an 8-bit image (colours mix linearly there).
cv::Mat linearLight(const cv::Mat& bgr) {
  cv::Mat lut(1, 256, CV_32F);
  for (int i = 0; i < 256; ++i) lut.at<float>(i) = float(std::pow(i / 255.0, 2.2));
  cv::Mat lin;
  cv::LUT(bgr, lut, lin);
  return lin;
}

cv::Mat refineByCoverage(const cv::Mat& bgr, const cv::Mat& mask, const cv::Mat& keep,
                         cv::Mat* alpha_out) {
  cv::Mat out = mask >= 128;
  cv::Mat alpha(bgr.size(), CV_32F, cv::Scalar(-1));
  // Only around the hair: samples come from at most core + radius pixels away.
  const int m = kCoverageCore + kCoverageRadius + 2;
  const cv::Rect hair = cv::boundingRect(out);
  const cv::Rect roi = cv::Rect(hair.x - m, hair.y - m, hair.width + 2 * m, hair.height + 2 * m) &
                       cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (hair.empty()) {
    if (alpha_out) *alpha_out = alpha;
    return out;
  }
  const cv::Mat lin = linearLight(bgr(roi));
  cv::Mat smooth;
  cv::GaussianBlur(lin, smooth, cv::Size(0, 0), kCoverageBlur);
  const cv::Mat kcore = cv::getStructuringElement(
      cv::MORPH_ELLIPSE, cv::Size(2 * kCoverageCore + 1, 2 * kCoverageCore + 1));
  const cv::Mat kband = cv::getStructuringElement(
      cv::MORPH_ELLIPSE, cv::Size(2 * kCoverageBand + 1, 2 * kCoverageBand + 1));
  cv::Mat sub = out(roi).clone();
  cv::Mat a_sub = alpha(roi);
  for (int pass = 0; pass < kCoveragePasses; ++pass) {
    cv::Mat F, B, have_f, have_b, inner;
    // The hair's and the background's sides, and the settled core, are independent tasks.
    tbb::parallel_invoke(
        [&] {
          cv::Mat in_core, wf;
          cv::erode(sub, in_core, kcore, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
          in_core.convertTo(wf, CV_32F, 1.0 / 255);
          F = weightedMean(smooth, wf, kCoverageRadius, have_f);
        },
        [&] {
          // Outside the image counts as background for the erosion of the complement.
          cv::Mat out_core, wb;
          cv::erode(~sub, out_core, kcore, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
                    cv::Scalar(255));
          out_core.convertTo(wb, CV_32F, 1.0 / 255);
          B = weightedMean(smooth, wb, kCoverageRadius, have_b);
        },
        [&] { cv::erode(sub, inner, kband); });
    cv::Mat next = sub.clone();
    // Each pixel reads the pass's inputs and writes only itself: rows in parallel.
    tbb::parallel_for(0, sub.rows, [&](int y) {
      for (int x = 0; x < sub.cols; ++x) {
        if (!sub.at<uint8_t>(y, x) || inner.at<uint8_t>(y, x)) continue;
        if (have_f.at<float>(y, x) < 0.02f || have_b.at<float>(y, x) < 0.02f) continue;
        const cv::Vec3f f = F.at<cv::Vec3f>(y, x), b = B.at<cv::Vec3f>(y, x);
        const cv::Vec3f fb = f - b;
        const float n2 = fb.dot(fb);
        if (n2 < kCoverageMinContrast) continue;  // hair and background alike: keep GrabCut's
        const float a = (smooth.at<cv::Vec3f>(y, x) - b).dot(fb) / n2;
        a_sub.at<float>(y, x) = a;
        if (a < 0.5f) next.at<uint8_t>(y, x) = 0;
      }
    });
    sub = next;
  }
  sub.copyTo(out(roi));
  if (!keep.empty()) out.setTo(255, keep & (mask >= 128));
  if (alpha_out) *alpha_out = alpha;
  return out;
}

namespace detail {

/// The mask's core: `m` eroded by kCoverageCore px (its boundary pixels are mixes already).
cv::Mat maskCore(const cv::Mat& m) {
  cv::Mat core;
  cv::erode(m, core,
            cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                      cv::Size(2 * kCoverageCore + 1, 2 * kCoverageCore + 1)));
  return core;
}

/// The colours a pixel near the hair mixes: the hair's (the mean over the mask's core: its
/// boundary pixels are mixes already) and, around each pixel, the backdrop's and the
/// figure's smooth non-hair's (skin, clothes; only `skin_allowed`'s pixels when that is
/// given), with their shares of the neighbourhood.
struct MixColours {
  cv::Mat core;  ///< the mask's core, where the hair's colour is sampled
  cv::Vec3f hair;
  cv::Mat backdrop, skin, have_backdrop, have_skin;
};

/// False when the mask's core is too small to give the hair's colour.
bool mixColours(const cv::Mat& lin, const cv::Mat& hair0, const cv::Mat& silhouette,
                const cv::Mat& textured, const cv::Mat& backdrop, MixColours& mc,
                const cv::Mat& skin_allowed = cv::Mat()) {
  mc.core = maskCore(hair0);
  if (cv::countNonZero(mc.core) < 200) return false;
  const cv::Scalar hair_mean = cv::mean(lin, mc.core);
  mc.hair = {float(hair_mean[0]), float(hair_mean[1]), float(hair_mean[2])};
  cv::Mat skin = silhouette & ~textured & ~hair0 & ~backdrop;
  if (!skin_allowed.empty()) skin &= skin_allowed;
  tbb::parallel_invoke(
      [&] {
        cv::Mat wb;
        backdrop.convertTo(wb, CV_32F, 1.0 / 255);
        mc.backdrop = weightedMean(lin, wb, kStrandRadius, mc.have_backdrop);
      },
      [&] {
        cv::Mat ws;
        skin.convertTo(ws, CV_32F, 1.0 / 255);
        mc.skin = weightedMean(lin, ws, kStrandRadius, mc.have_skin);
      });
  return true;
}

/// Normalised Gaussian convolution: the local mean colour of `lin` (CV_32FC3) over the pixels
/// of `m8` (CV_8U), the weights falling off at `sigma` px; `share` receives their weighted
/// share (near 0 far from any such pixel). With `step` > 1 the blur runs at 1 / `step` of the
/// resolution, for wide sigmas (a 45 px Gaussian at full resolution cost 180-240 ms a view;
/// the mean is smooth at that scale anyway).
cv::Mat gaussianMean(const cv::Mat& lin, const cv::Mat& m8, double sigma, cv::Mat& share,
                     int step = 1) {
  cv::Mat w, w3, num, d3;
  m8.convertTo(w, CV_32F, 1.0 / 255);
  cv::Mat ch[3] = {w, w, w};
  cv::merge(ch, 3, w3);
  if (step > 1) {
    const cv::Size small((lin.cols + step - 1) / step, (lin.rows + step - 1) / step);
    cv::Mat den;
    cv::resize(lin.mul(w3), num, small, 0, 0, cv::INTER_AREA);
    cv::resize(w, den, small, 0, 0, cv::INTER_AREA);
    cv::GaussianBlur(num, num, cv::Size(0, 0), sigma / step);
    cv::GaussianBlur(den, den, cv::Size(0, 0), sigma / step);
    cv::resize(num, num, lin.size(), 0, 0, cv::INTER_LINEAR);
    cv::resize(den, share, lin.size(), 0, 0, cv::INTER_LINEAR);
  } else {
    cv::GaussianBlur(w, share, cv::Size(0, 0), sigma);
    cv::GaussianBlur(lin.mul(w3), num, cv::Size(0, 0), sigma);
  }
  const cv::Mat den = cv::max(share, 1e-12f);
  cv::Mat dc[3] = {den, den, den};
  cv::merge(dc, 3, d3);
  return num / d3;
}

/// The hair's share a of colour c, by least squares c - p = a (hair - p) [+ t (q - p)]: p the
/// colour behind the hair, q a third colour of the mix when `use_q`. False when hair and p
/// are too alike to tell; `r2` is the residual's squared length, `n2` |hair - p|^2.
bool hairShare(const cv::Vec3f& c, const cv::Vec3f& hair, const cv::Vec3f& p, const cv::Vec3f& q,
               bool use_q, float& a, float& r2, float& n2) {
  const cv::Vec3f fp = hair - p, cp = c - p;
  n2 = fp.dot(fp);
  if (n2 < kCoverageMinContrast) return false;
  a = cp.dot(fp) / n2;
  cv::Vec3f r = cp - a * fp;
  if (use_q) {
    const cv::Vec3f qp = q - p;
    const float m12 = fp.dot(qp), m22 = qp.dot(qp);
    const float det = n2 * m22 - m12 * m12;
    if (det > 1e-3f * n2 * m22) {
      const float b1 = cp.dot(fp), b2 = cp.dot(qp);
      a = (b1 * m22 - b2 * m12) / det;
      const float t = (n2 * b2 - m12 * b1) / det;
      r = cp - a * fp - t * qp;
    }
  }
  r2 = r.dot(r);
  return true;
}

}  // namespace detail

namespace {

/// The local veil's test (`veil_local`) of the pixel (x, y) of `lin`: the lightest pixel off
/// `backdrop` within kVeilLocalRadius is the skin behind it when it lies on the line from
/// `hair` to the far skin mean `far` near the skin end; the pixel goes when it unmixes into
/// `hair` and that skin as under half hair.
bool localVeilSkin(const cv::Mat& lin, const cv::Mat& backdrop, int x, int y, const cv::Vec3f& hair,
                   const cv::Vec3f& far) {
  float best = -1.0f;
  cv::Vec3f light;
  for (int v = std::max(0, y - kVeilLocalRadius); v <= std::min(lin.rows - 1, y + kVeilLocalRadius);
       ++v)
    for (int u = std::max(0, x - kVeilLocalRadius);
         u <= std::min(lin.cols - 1, x + kVeilLocalRadius); ++u) {
      if (backdrop.at<uint8_t>(v, u)) continue;
      const cv::Vec3f& c = lin.at<cv::Vec3f>(v, u);
      const float sum = c[0] + c[1] + c[2];
      if (sum > best) {
        best = sum;
        light = c;
      }
    }
  if (best < 0.0f) return false;
  float a, r2, n2;
  if (!detail::hairShare(light, hair, far, far, false, a, r2, n2) || a >= kVeilLocalSkinShare ||
      r2 >= kVeilLocalMisfit * n2)
    return false;
  return detail::hairShare(lin.at<cv::Vec3f>(y, x), hair, light, light, false, a, r2, n2) &&
         a < 0.5f && r2 < kStrandResidual * n2;
}

/// The last step of dropSkinMixes: the truth's half-coverage rule at the scale of a region.
/// Pixel by pixel, the strands of a veil and the skin between them differ in lightness only,
/// and the box means need 15 % of smooth skin around a pixel; here each mask pixel's colour
/// is averaged over a few pixels (the veil's density there) and unmixed into the hair's mean,
/// the skin's Gaussian mean (reaching wherever some smooth skin is within a few sigma) and
/// the backdrop's; under kVeilShare hair (kVeilFaceShare where a face was found), with the
/// pixel's own colour under half hair too, it is dropped.
/// `sub` is the mask (modified), `skin_allowed` the face's skin colours (may be empty); `veil`
/// (may be null; the size of `sub`) gets the pixels kept whose share is under `veil_share`.
void dropVeilRegions(const cv::Mat& lin, const cv::Mat& bgr, cv::Mat& sub,
                     const cv::Mat& silhouette, const cv::Mat& textured, const cv::Mat& backdrop,
                     const cv::Mat& skin_allowed, const cv::Mat& kept, bool face_found,
                     cv::Mat* veil, float veil_share, bool veil_far, bool veil_local,
                     bool veil_smooth) {
  cv::Mat skin = silhouette & ~textured & ~sub & ~backdrop;
  if (!skin_allowed.empty()) skin &= skin_allowed;
  const cv::Mat core = detail::maskCore(sub);
  if (cv::countNonZero(core) < 200 || cv::countNonZero(skin) < 200) return;
  const cv::Scalar hm = cv::mean(lin, core), sm = cv::mean(lin, skin);
  // Skin seen through strands is lighter than they are; where the smooth "skin" is as dark as
  // the hair (a shirt, a neck in the hair's shadow: back views), there is nothing to unmix.
  if (hm[0] + hm[1] + hm[2] > kVeilMaxHairToSkin * (sm[0] + sm[1] + sm[2])) return;
  const cv::Vec3f hair{float(hm[0]), float(hm[1]), float(hm[2])};
  const float hair_sum = hair[0] + hair[1] + hair[2];
  cv::Mat have_skin, have_backdrop, skin_mean, backdrop_mean, colour, have_far, far_mean, fine;
  // The far veil is the mask's only (the hull would carve its strands) and not beside a
  // found face (the lit locks round a lit face: wavy 315 -0.004, long 315 -0.004 with it).
  const bool far = veil && veil_far && !face_found;
  tbb::parallel_invoke(
      [&] { skin_mean = detail::gaussianMean(lin, skin, kVeilSkinSigma, have_skin); },
      [&] { backdrop_mean = detail::gaussianMean(lin, backdrop, kVeilSkinSigma, have_backdrop); },
      [&] { cv::GaussianBlur(lin, colour, cv::Size(0, 0), kVeilWindow); },
      [&] {
        if (far) far_mean = detail::gaussianMean(lin, skin, kVeilFarSigma, have_far, 4);
      },
      [&] {
        if (!veil || !veil_smooth) return;
        cv::Mat grey, blurred;
        cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
        grey.convertTo(grey, CV_32F);
        cv::GaussianBlur(grey, blurred, cv::Size(0, 0), 1.0);
        cv::absdiff(grey, blurred, fine);
        cv::blur(fine, fine, cv::Size(kVeilSmoothWindow, kVeilSmoothWindow));
      });
  const float smooth_share = face_found ? kVeilSmoothFaceShare : kVeilSmoothShare;
  const float share = face_found ? kVeilFaceShare : kVeilShare;
  const float cut = veil ? std::max(share, veil_share) : share;
  const cv::Mat before = sub.clone();
  // The far veil's test of one pixel against the skin's mean at kVeilFarSigma: its own colour
  // under half hair on the hair-skin line (squared misfit under `misfit`), or skin by the
  // local veil; such a pixel joins `veil`.
  auto farVeil = [&](int x, int y, float misfit) {
    if (!far || have_far.at<float>(y, x) < kVeilMinSkin) return;
    const cv::Vec3f s = far_mean.at<cv::Vec3f>(y, x);
    if (hair_sum > kVeilMaxHairToSkin * (s[0] + s[1] + s[2])) return;
    float a, r2, n2;
    if ((detail::hairShare(lin.at<cv::Vec3f>(y, x), hair, s, backdrop_mean.at<cv::Vec3f>(y, x),
                           have_backdrop.at<float>(y, x) > kVeilMinBackdrop, a, r2, n2) &&
         a < 0.5f && r2 < misfit * n2) ||
        (veil_local && localVeilSkin(lin, backdrop, x, y, hair, s)))
      veil->at<uint8_t>(y, x) = 255;
  };
  // Each pixel reads the inputs and writes only itself: rows in parallel.
  tbb::parallel_for(0, sub.rows, [&](int y) {
    for (int x = 0; x < sub.cols; ++x) {
      if (!before.at<uint8_t>(y, x) || kept.at<uint8_t>(y, x)) continue;
      if (have_skin.at<float>(y, x) < kVeilMinSkin) {
        // Beyond the skin's reach the region's colour says little (the skin mean is far), so
        // the far veil is judged pixel by pixel: a pixel of skin colour between strands goes.
        farVeil(x, y, kVeilFarMisfit);
        continue;
      }
      // The same test locally: smooth patches of the hair's own shadows pass for skin in a
      // turned view (the face's skin colours hold the hair's browns), and a dark lock beside
      // one unmixes as all "skin" (sintel 315's far lock, 0.920 -> 0.830 without this).
      const cv::Vec3f s = skin_mean.at<cv::Vec3f>(y, x);
      if (hair_sum > kVeilMaxHairToSkin * (s[0] + s[1] + s[2])) {
        // The skin near is shaded as dark as the hair (a jaw's underside beside the neck):
        // the far veil judges the pixel against the wider, lit skin instead.
        farVeil(x, y, kVeilShadedMisfit);
        continue;
      }
      float a, r2, n2;
      if (!detail::hairShare(colour.at<cv::Vec3f>(y, x), hair, s, backdrop_mean.at<cv::Vec3f>(y, x),
                             have_backdrop.at<float>(y, x) > kVeilMinBackdrop, a, r2, n2))
        continue;  // hair and skin alike: no telling
      if (r2 >= kStrandResidual * n2) continue;
      // Shaded skin is smooth where strands, even dense, are fine texture. A smooth pixel's own
      // colour is its region's, so it is judged by that (the region's colour at 3 px mixes in
      // the skin beside a smooth lock's edge).
      float as, rs, ns;
      const bool smooth_skin =
          !fine.empty() && fine.at<float>(y, x) < kVeilSmoothDetail &&
          detail::hairShare(lin.at<cv::Vec3f>(y, x), hair, s, backdrop_mean.at<cv::Vec3f>(y, x),
                            have_backdrop.at<float>(y, x) > kVeilMinBackdrop, as, rs, ns) &&
          as < smooth_share && rs < kStrandResidual * ns;
      if (a >= cut) {
        if (smooth_skin) veil->at<uint8_t>(y, x) = 255;
        continue;
      }
      // A strand on its own, among sparse ones, is hair by the truth's rule even where its
      // region is mostly skin: the pixel's own colour must say skin too. Not beside the
      // backdrop: the face's rim there is shaded as dark as half hair, pixel by pixel.
      float a1, r1, m1;
      if (have_backdrop.at<float>(y, x) < kVeilOwnColourBackdrop &&
          detail::hairShare(lin.at<cv::Vec3f>(y, x), hair, s, backdrop_mean.at<cv::Vec3f>(y, x),
                            have_backdrop.at<float>(y, x) > kVeilMinBackdrop, a1, r1, m1) &&
          a1 >= 0.5f) {
        if (smooth_skin) veil->at<uint8_t>(y, x) = 255;  // a shaded fold, not a strand
        continue;
      }
      if (a < share)
        sub.at<uint8_t>(y, x) = 0;
      else
        veil->at<uint8_t>(y, x) = 255;
    }
  });
  if (!far || !veil_local) return;
  // Where no smooth skin is near at all, the local veil's far colour is the figure's off the
  // mask, as the loop above left it (the bald scalp above a crown was in the mask until then).
  cv::Mat near_mask, lighter, have_figure;
  cv::dilate(sub, near_mask,
             cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * kVeilLocalFigureGap + 1,
                                                                   2 * kVeilLocalFigureGap + 1)));
  cv::transform(lin, lighter, cv::Matx13f(1, 1, 1));
  const cv::Mat figure =
      silhouette & ~backdrop & ~near_mask & (lighter > hair_sum / kVeilMaxHairToSkin);
  const cv::Mat figure_mean = detail::gaussianMean(lin, figure, kVeilFarSigma, have_figure, 4);
  tbb::parallel_for(0, sub.rows, [&](int y) {
    for (int x = 0; x < sub.cols; ++x) {
      if (!sub.at<uint8_t>(y, x) || kept.at<uint8_t>(y, x) || veil->at<uint8_t>(y, x) ||
          have_skin.at<float>(y, x) >= kVeilMinSkin || have_far.at<float>(y, x) >= kVeilMinSkin ||
          have_figure.at<float>(y, x) < kVeilMinSkin)
        continue;
      const cv::Vec3f f = figure_mean.at<cv::Vec3f>(y, x);
      if (hair_sum <= kVeilMaxHairToSkin * (f[0] + f[1] + f[2]) &&
          localVeilSkin(lin, backdrop, x, y, hair, f))
        veil->at<uint8_t>(y, x) = 255;
    }
  });
}

}  // namespace

cv::Mat dropSkinMixes(const cv::Mat& bgr, const cv::Mat& mask, const StrandCues& cues,
                      const cv::Mat& keep, const cv::Rect& face, cv::Mat* veil, float veil_share,
                      float veil_face_share, bool veil_far, bool veil_local, bool veil_smooth) {
  cv::Mat out = mask >= 128;
  if (veil) *veil = cv::Mat::zeros(out.size(), CV_8U);
  if (cues.backdrop.empty() || cues.silhouette.empty() || cues.textured.empty()) return out;
  const cv::Rect hair = cv::boundingRect(out);
  if (hair.empty()) return out;
  // Colours come from at most kStrandRadius px away: the mask's box and that margin (twice,
  // so that the box filters' borders lie beyond every pixel judged).
  const int m = 2 * kStrandRadius;
  const cv::Rect roi = cv::Rect(hair.x - m, hair.y - m, hair.width + 2 * m, hair.height + 2 * m) &
                       cv::Rect(0, 0, bgr.cols, bgr.rows);
  cv::Mat sub = out(roi);  // a view: the drops land in `out`
  const cv::Mat hair0 = sub.clone(), backdrop = cues.backdrop(roi);
  const cv::Mat lin = linearLight(bgr(roi));
  detail::MixColours mc;
  // In a front view, the face's skin colours tell skin from the smooth patches of lit hair.
  cv::Mat allowed;
  if (!face.empty()) {
    const cv::Mat lab = toLab(bgr(roi).clone());
    const ColourModel skin = faceSkinColours(lab, cv::Rect(face.tl() - roi.tl(), face.size()));
    if (skin.empty()) return out;
    allowed = cv::Mat::zeros(sub.size(), CV_8U);
    tbb::parallel_for(0, sub.rows, [&](int y) {
      for (int x = 0; x < sub.cols; ++x)
        allowed.at<uint8_t>(y, x) = skin.distance(lab.at<cv::Vec3f>(y, x)) < kColourGate ? 255 : 0;
    });
  }
  const cv::Mat face_skin = allowed.clone();  // the passes below widen `allowed`
  const cv::Mat kept = keep.empty() ? cv::Mat::zeros(sub.size(), CV_8U) : cv::Mat(keep(roi));
  // A veil wider than the skin's neighbourhood is peeled in passes: each pass's dropped
  // pixels join the skin, sampled as the skin colour their unmixing used (their own colour
  // holds a share of hair, and skin darkened by it would make the next pass drop lit hair).
  cv::Mat textured = cues.textured(roi).clone(), samples = lin.clone();
  for (int pass = 0; pass < kSkinPasses; ++pass) {
    const cv::Mat before = sub.clone();
    if (!detail::mixColours(samples, before, cues.silhouette(roi), textured, backdrop, mc, allowed))
      return out;
    // Each pixel reads the pass's inputs and writes only itself: rows in parallel.
    tbb::parallel_for(0, sub.rows, [&](int y) {
      for (int x = 0; x < sub.cols; ++x) {
        if (!before.at<uint8_t>(y, x) || kept.at<uint8_t>(y, x)) continue;
        if (mc.have_skin.at<float>(y, x) < kSkinMinShare) continue;
        // Skin behind the strands, the backdrop as the mix's third colour where there is some.
        float a, r2, n2;
        if (!detail::hairShare(lin.at<cv::Vec3f>(y, x), mc.hair, mc.skin.at<cv::Vec3f>(y, x),
                               mc.backdrop.at<cv::Vec3f>(y, x),
                               mc.have_backdrop.at<float>(y, x) >= kStrandMinShare, a, r2, n2))
          continue;  // hair and skin alike: no telling
        if (a < 0.5f && r2 < kStrandResidual * n2) {
          sub.at<uint8_t>(y, x) = 0;
          samples.at<cv::Vec3f>(y, x) = mc.skin.at<cv::Vec3f>(y, x);
        }
      }
    });
    const cv::Mat dropped = before & ~sub;
    if (cv::countNonZero(dropped) == 0) break;
    textured &= ~dropped;
    if (!allowed.empty()) allowed |= dropped;
  }
  cv::Mat veil_roi = veil ? (*veil)(roi) : cv::Mat();  // a view: lands in `veil`
  dropVeilRegions(lin, bgr(roi), sub, cues.silhouette(roi), cues.textured(roi), backdrop, face_skin,
                  kept, !face.empty(), veil ? &veil_roi : nullptr,
                  face.empty() ? veil_share : veil_face_share, veil_far, veil_local, veil_smooth);
  return out;
}

cv::Mat addStrandsOverBackdrop(const cv::Mat& bgr, const cv::Mat& mask, const StrandCues& cues,
                               bool reach_on, cv::Mat* reached) {
  cv::Mat out = mask >= 128;
  if (cues.backdrop.empty() || cues.silhouette.empty() || cues.textured.empty() ||
      cues.guess.empty())
    return out;
  // Candidates lie near the guess's hair or the mask; the colours around them come from at
  // most kStrandRadius px away, and distances matter up to twice that (farther, the backdrop
  // is too rare in the box to count): the work is done on that region only.
  cv::Mat near_all;
  cv::dilate(cues.guess | out, near_all,
             cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                       cv::Size(2 * kStrandNear + 1, 2 * kStrandNear + 1)));
  const cv::Rect around = cv::boundingRect(near_all);
  if (around.empty()) return out;
  const int m = 2 * kStrandRadius;
  const cv::Rect roi =
      cv::Rect(around.x - m, around.y - m, around.width + 2 * m, around.height + 2 * m) &
      cv::Rect(0, 0, bgr.cols, bgr.rows);
  const cv::Mat near = near_all(roi), backdrop = cues.backdrop(roi), sil = cues.silhouette(roi),
                textured = cues.textured(roi), guess = cues.guess(roi);
  cv::Mat sub = out(roi);  // a view: additions land in `out`
  const cv::Mat hair0 = sub.clone();
  const cv::Mat lin = linearLight(bgr(roi));
  // The third colour of the mix is what else lies behind or beside the hair: smooth parts of
  // the figure off the mask (skin, clothes).
  detail::MixColours mc;
  const cv::Mat non_hair = sil & ~hair0 & ~backdrop & ~guess;
  cv::Mat d_backdrop, d_non_hair;
  bool mixed = false;
  // The mix's colours and the two distance maps are independent: three tasks.
  tbb::parallel_invoke([&] { mixed = detail::mixColours(lin, hair0, sil, textured, backdrop, mc); },
                       [&] { cv::distanceTransform(~backdrop, d_backdrop, cv::DIST_L2, 3); },
                       [&] { cv::distanceTransform(~non_hair, d_non_hair, cv::DIST_L2, 3); });
  if (!mixed) return out;
  // Candidates: near the guess's hair or the mask, textured (or off the figure), not where
  // the user said not hair, and nearer the backdrop than to the figure's non-hair (a smooth
  // cheek beside a lock is in the lock's shadow, darker, and near the hair's colour).
  cv::Mat allowed = near & (textured | ~sil);
  // What only the strokes' colours call not hair is a hair-backdrop mix all the same when
  // its colour lies on the line between the two: frizz over the backdrop whose mixes come
  // near a grey shirt's colours (curly 000 with strokes lost its frizz, 0.945 -> 0.903); the
  // skin of a profile under frizz is off that line.
  const cv::Mat off =
      cues.off_colour.empty() ? cv::Mat::zeros(sub.size(), CV_8U) : cv::Mat(cues.off_colour(roi));
  if (!cues.not_hair.empty()) allowed &= ~(cues.not_hair(roi) & ~off);
  auto onHairBackdropLine = [&](int y, int x, const cv::Vec3f& h) {
    float a, r2, n2;
    return detail::hairShare(lin.at<cv::Vec3f>(y, x), h, mc.backdrop.at<cv::Vec3f>(y, x), h, false,
                             a, r2, n2) &&
           a >= 0.5f && r2 < kOffColourMisfit * n2;
  };
  // Each pixel reads the inputs and writes only itself: rows in parallel.
  tbb::parallel_for(0, sub.rows, [&](int y) {
    for (int x = 0; x < sub.cols; ++x) {
      if (hair0.at<uint8_t>(y, x) || !allowed.at<uint8_t>(y, x)) continue;
      if (mc.have_backdrop.at<float>(y, x) < kStrandMinShare) continue;
      if (d_backdrop.at<float>(y, x) >= kStrandDistRatio * d_non_hair.at<float>(y, x)) continue;
      float a, r2, n2;
      if (!detail::hairShare(lin.at<cv::Vec3f>(y, x), mc.hair, mc.backdrop.at<cv::Vec3f>(y, x),
                             mc.skin.at<cv::Vec3f>(y, x),
                             mc.have_skin.at<float>(y, x) >= kStrandMinShare, a, r2, n2))
        continue;  // hair and background alike: no telling
      if (a >= 0.5f && r2 < kStrandResidual * n2 &&
          (!off.at<uint8_t>(y, x) || onHairBackdropLine(y, x, mc.hair)))
        sub.at<uint8_t>(y, x) = 255;
    }
  });
  if (!reach_on) return out;
  // The reach: the sparse tips beyond kStrandNear, over the backdrop, hang on the hair through
  // gaps of a few px; what unmixes as half hair and is linked to the mask so is added too.
  // Where the figure's smooth non-hair is, an outline against the backdrop unmixes as half
  // hair: beyond the near band, not within kStrandGuard px of it. Smooth specks among the
  // strands of the fringe (under kStrandSpeck px) are gaps, not skin: they do not count as
  // the figure's non-hair in the distance rule. A lit tip's colour lies off the line from the
  // core's mean to the backdrop: the mix is tried again with the hair's local colour.
  cv::Mat d_skin, d_seed, local_hair, have_local;
  tbb::parallel_invoke(
      [&] { cv::distanceTransform(~removeSpecks(non_hair, kStrandSpeck), d_skin, cv::DIST_L2, 3); },
      [&] { cv::distanceTransform(~(guess | sub), d_seed, cv::DIST_L2, 3); },
      [&] {
        cv::Mat wc;  // the core mixColours sampled the hair's mean in
        mc.core.convertTo(wc, CV_32F, 1.0 / 255);
        local_hair = weightedMean(lin, wc, kStrandRadius, have_local);
      });
  cv::Mat open = textured | ~sil;
  if (!cues.not_hair.empty()) open &= ~(cues.not_hair(roi) & ~off);
  cv::Mat candidate = cv::Mat::zeros(sub.size(), CV_8U);
  tbb::parallel_for(0, sub.rows, [&](int y) {
    for (int x = 0; x < sub.cols; ++x) {
      if (sub.at<uint8_t>(y, x) || !open.at<uint8_t>(y, x)) continue;
      if (!near.at<uint8_t>(y, x) &&
          (d_seed.at<float>(y, x) > kStrandReach || d_non_hair.at<float>(y, x) < kStrandGuard))
        continue;
      if (mc.have_backdrop.at<float>(y, x) < kStrandMinShare) continue;
      if (d_backdrop.at<float>(y, x) >= kStrandDistRatio * d_skin.at<float>(y, x)) continue;
      const cv::Vec3f c = lin.at<cv::Vec3f>(y, x), p = mc.backdrop.at<cv::Vec3f>(y, x),
                      q = mc.skin.at<cv::Vec3f>(y, x);
      const bool use_q = mc.have_skin.at<float>(y, x) >= kStrandMinShare;
      float a, r2, n2;
      bool half = detail::hairShare(c, mc.hair, p, q, use_q, a, r2, n2) && a >= 0.5f &&
                  r2 < kStrandResidual * n2;
      if (!half && have_local.at<float>(y, x) >= kStrandMinShare)
        half = detail::hairShare(c, local_hair.at<cv::Vec3f>(y, x), p, q, use_q, a, r2, n2) &&
               a >= 0.5f && r2 < kStrandResidual * n2;
      if (half && off.at<uint8_t>(y, x))
        half = onHairBackdropLine(y, x, mc.hair) ||
               (have_local.at<float>(y, x) >= kStrandMinShare &&
                onHairBackdropLine(y, x, local_hair.at<cv::Vec3f>(y, x)));
      if (half) candidate.at<uint8_t>(y, x) = 255;
    }
  });
  // Those in the near band are taken as the first pass takes its own.
  const cv::Mat first = candidate & near;
  const cv::Mat reach = first | linkedTo(candidate, sub | first, kStrandBridge);
  sub |= reach;
  if (reached) {
    *reached = cv::Mat::zeros(out.size(), CV_8U);
    (*reached)(roi).setTo(255, reach);
  }
  return out;
}

cv::Mat linkedTo(const cv::Mat& pixels, const cv::Mat& seeds, int bridge) {
  cv::Mat link, labels;
  cv::dilate(
      pixels, link,
      cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * bridge + 1, 2 * bridge + 1)));
  link |= seeds;
  const int n = cv::connectedComponents(link, labels, 8, CV_32S);
  std::vector<uint8_t> touch(size_t(n), 0);
  for (int y = 0; y < seeds.rows; ++y)
    for (int x = 0; x < seeds.cols; ++x)
      if (seeds.at<uint8_t>(y, x)) touch[size_t(labels.at<int>(y, x))] = 1;
  cv::Mat out = cv::Mat::zeros(pixels.size(), CV_8U);
  for (int y = 0; y < seeds.rows; ++y)
    for (int x = 0; x < seeds.cols; ++x)
      if (pixels.at<uint8_t>(y, x) && touch[size_t(labels.at<int>(y, x))])
        out.at<uint8_t>(y, x) = 255;
  return out;
}

cv::Mat dropIslands(const cv::Mat& mask, const cv::Mat& keep, double min_fraction) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask >= 128, labels, stats, centroids, 8, CV_32S);
  int largest = 0;  // label; 0: no component
  for (int i = 1; i < n; ++i)
    if (!largest || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(largest, cv::CC_STAT_AREA))
      largest = i;
  std::vector<uint8_t> kept(size_t(std::max(n, 1)), 0);
  // Hair hangs together: an island farther from the hair than kIslandGap of the hair's size
  // is something else's outline (sintel 000's straps, 0.47-0.52 of it; the far side's locks
  // seen past the neck lie within 0.10-0.14).
  cv::Mat to_largest;
  double gap = 0;
  if (largest && n > 2) {  // only where there are islands to measure
    cv::distanceTransform(labels != largest, to_largest, cv::DIST_L2, 3);
    gap = kIslandGap * std::max(stats.at<int>(largest, cv::CC_STAT_WIDTH),
                                stats.at<int>(largest, cv::CC_STAT_HEIGHT));
  }
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (i == largest) {
      kept[size_t(i)] = 1;
      continue;
    }
    if (area < min_fraction * stats.at<int>(largest, cv::CC_STAT_AREA)) continue;  // a speck
    kept[size_t(i)] = 1;
    const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                       stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
    const cv::Mat comp = labels(box) == i;
    if (!keep.empty() && cv::countNonZero(keep(box) & comp) > 0) continue;  // the user's hair
    if (cv::countNonZero(fillHoles(comp)) > kOutlineFill * area) {          // an outline
      kept[size_t(i)] = 0;
      continue;
    }
    double nearest = 0;
    cv::minMaxLoc(to_largest(box), &nearest, nullptr, nullptr, nullptr, comp);
    if (nearest > gap) kept[size_t(i)] = 0;  // far from the hair
  }
  cv::Mat out(mask.size(), CV_8U);
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x)
      out.at<uint8_t>(y, x) = kept[size_t(labels.at<int>(y, x))] ? 255 : 0;
  return out;
}

cv::Mat addDarkLocks(const cv::Mat& bgr, const cv::Mat& mask, const StrandCues& cues) {
  cv::Mat out = mask >= 128;
  if (cues.backdrop.empty()) return out;
  const cv::Rect hair = cv::boundingRect(out);
  if (hair.empty()) return out;
  const int m = kDarkMargin;
  const cv::Rect roi = cv::Rect(hair.x - m, hair.y - m, hair.width + 2 * m, hair.height + 2 * m) &
                       cv::Rect(0, 0, bgr.cols, bgr.rows);
  cv::Mat sub = out(roi);  // a view: additions land in `out`
  const cv::Mat lab = toLab(bgr(roi).clone());
  // The hair's chromaticities and its lightness quantile, from the mask's core.
  const cv::Mat core = detail::maskCore(sub);
  std::vector<cv::Vec3f> chroma;
  std::vector<float> light;
  for (int y = 0; y < sub.rows; y += 2)
    for (int x = 0; x < sub.cols; x += 2)
      if (core.at<uint8_t>(y, x)) {
        const cv::Vec3f c = lab.at<cv::Vec3f>(y, x);
        chroma.push_back({0.0f, c[1], c[2]});
        light.push_back(c[0]);
      }
  if (light.size() < 200) return out;
  const ColourModel model = fitColours(chroma, 5, 2.5f);
  if (model.empty()) return out;
  const size_t q = size_t(kDarkQuantile * double(light.size()));
  std::nth_element(light.begin(), light.begin() + q, light.end());
  const float dark = light[q];
  // The hair's shadows are more saturated than shaded skin: b / L (Lab; shading scales both
  // alike) of the core's dark pixels, their median.
  std::vector<float> ratio;
  for (int y = 0; y < sub.rows; y += 2)
    for (int x = 0; x < sub.cols; x += 2)
      if (core.at<uint8_t>(y, x)) {
        const cv::Vec3f c = lab.at<cv::Vec3f>(y, x);
        if (c[0] < dark && c[0] > kDarkMinL) ratio.push_back(c[2] / c[0]);
      }
  if (ratio.size() < 100) return out;
  std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
  const float min_ratio = ratio[ratio.size() / 2] - kDarkRatioSlack;
  cv::Mat cand = cv::Mat::zeros(sub.size(), CV_8U);
  const cv::Mat backdrop = cues.backdrop(roi);
  const cv::Mat not_hair = cues.not_hair.empty() ? cv::Mat() : cv::Mat(cues.not_hair(roi));
  tbb::parallel_for(0, sub.rows, [&](int y) {
    for (int x = 0; x < sub.cols; ++x) {
      if (sub.at<uint8_t>(y, x) || backdrop.at<uint8_t>(y, x)) continue;
      if (!not_hair.empty() && not_hair.at<uint8_t>(y, x)) continue;
      const cv::Vec3f c = lab.at<cv::Vec3f>(y, x);
      if (c[0] >= dark) continue;
      if (model.distance({0.0f, c[1], c[2]}) > kColourGate) continue;
      cand.at<uint8_t>(y, x) = 255;
    }
  });
  cv::Mat touch;
  cv::dilate(sub, touch, cv::Mat());
  cv::Mat cc, stats, centroids;
  const int n = cv::connectedComponentsWithStats(cand, cc, stats, centroids, 8, CV_32S);
  std::vector<uint8_t> add(size_t(n), 0);
  std::vector<double> sum_ratio(size_t(n), 0.0);
  std::vector<int> n_ratio(size_t(n), 0);
  for (int y = 0; y < sub.rows; ++y)
    for (int x = 0; x < sub.cols; ++x) {
      const int l = cc.at<int>(y, x);
      if (l == 0) continue;
      if (touch.at<uint8_t>(y, x) && stats.at<int>(l, cv::CC_STAT_AREA) >= kDarkMinArea)
        add[size_t(l)] = 1;
      const cv::Vec3f c = lab.at<cv::Vec3f>(y, x);
      if (c[0] > kDarkMinL) {
        sum_ratio[size_t(l)] += c[2] / c[0];
        ++n_ratio[size_t(l)];
      }
    }
  for (int l = 1; l < n; ++l)
    if (add[size_t(l)] &&
        (n_ratio[size_t(l)] == 0 || sum_ratio[size_t(l)] / n_ratio[size_t(l)] < min_ratio))
      add[size_t(l)] = 0;
  for (int y = 0; y < sub.rows; ++y)
    for (int x = 0; x < sub.cols; ++x)
      if (add[size_t(cc.at<int>(y, x))] && cc.at<int>(y, x) > 0) sub.at<uint8_t>(y, x) = 255;
  return out;
}

cv::Mat addStrandsOverClothes(const cv::Mat& bgr, const cv::Mat& mask, const StrandCues& cues) {
  cv::Mat out = mask >= 128;
  if (cues.backdrop.empty() || cues.silhouette.empty()) return out;
  const cv::Rect hair = cv::boundingRect(out);
  if (hair.empty()) return out;
  // Colours come from a few sigmas away: the mask's box and twice the reach.
  const int m = 2 * int(kClothesReach);
  const cv::Rect roi = cv::Rect(hair.x - m, hair.y - m, hair.width + 2 * m, hair.height + 2 * m) &
                       cv::Rect(0, 0, bgr.cols, bgr.rows);
  cv::Mat sub = out(roi);  // a view: additions land in `out`
  const cv::Mat hair0 = sub.clone(), backdrop = cues.backdrop(roi), sil = cues.silhouette(roi);
  const cv::Mat lin = linearLight(bgr(roi));
  const cv::Mat core = detail::maskCore(hair0);
  if (cv::countNonZero(core) < 200) return out;
  const cv::Scalar hm = cv::mean(lin, core);
  const cv::Vec3f hair_mean{float(hm[0]), float(hm[1]), float(hm[2])};
  const float dark = kClothesDark * (hair_mean[0] + hair_mean[1] + hair_mean[2]);
  // The clothes' colour: the figure's non-hair much darker than the hair, textured or not (a
  // shirt under strands is textured by them; skin is lighter than the strands over it, which
  // is the veil's side).
  cv::Mat clothes = sil & ~hair0 & ~backdrop;
  tbb::parallel_for(0, sub.rows, [&](int y) {
    const cv::Vec3f* c = lin.ptr<cv::Vec3f>(y);
    uint8_t* k = clothes.ptr<uint8_t>(y);
    for (int x = 0; x < sub.cols; ++x)
      if (k[x] && c[x][0] + c[x][1] + c[x][2] >= dark) k[x] = 0;
  });
  if (cv::countNonZero(clothes) < 200) return out;
  cv::Mat have_clothes, clothes_mean, have_hair, local_hair, d_hair;
  tbb::parallel_invoke(
      [&] { clothes_mean = detail::gaussianMean(lin, clothes, kClothesSigma, have_clothes, 2); },
      [&] { local_hair = detail::gaussianMean(lin, core, kClothesSigma, have_hair, 2); },
      [&] { cv::distanceTransform(~hair0, d_hair, cv::DIST_L2, 3); });
  cv::Mat open = sil & ~backdrop & ~hair0;
  if (!cues.not_hair.empty()) open &= ~cues.not_hair(roi);
  cv::Mat candidate = cv::Mat::zeros(sub.size(), CV_8U);
  // Each pixel reads the inputs and writes only itself: rows in parallel.
  tbb::parallel_for(0, sub.rows, [&](int y) {
    for (int x = 0; x < sub.cols; ++x) {
      if (!open.at<uint8_t>(y, x) || d_hair.at<float>(y, x) > kClothesReach) continue;
      if (have_clothes.at<float>(y, x) < kVeilMinSkin) continue;
      const cv::Vec3f h =
          have_hair.at<float>(y, x) >= kVeilMinSkin ? local_hair.at<cv::Vec3f>(y, x) : hair_mean;
      float a, r2, n2;
      if (detail::hairShare(lin.at<cv::Vec3f>(y, x), h, clothes_mean.at<cv::Vec3f>(y, x), h, false,
                            a, r2, n2) &&
          a >= 0.5f && r2 < kClothesMisfit * n2)
        candidate.at<uint8_t>(y, x) = 255;
    }
  });
  sub |= linkedTo(candidate, hair0, kStrandBridge);
  return out;
}

Brightness parseBrightness(const std::string& name) {
  if (name == "none") return Brightness::None;
  if (name == "brighten") return Brightness::Brighten;
  if (name == "darken") return Brightness::Darken;
  if (name == "contrast") return Brightness::Contrast;
  throw Error("unknown brightness preset '" + name + "' (none, brighten, darken, contrast)");
}

cv::Mat applyBrightness(const cv::Mat& bgr, Brightness preset) {
  if (preset == Brightness::None) return bgr.clone();
  cv::Mat out;
  if (preset == Brightness::Contrast) {
    cv::Mat lab;
    cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
    std::vector<cv::Mat> ch;
    cv::split(lab, ch);
    cv::createCLAHE(2.5, cv::Size(8, 8))->apply(ch[0], ch[0]);
    cv::merge(ch, lab);
    cv::cvtColor(lab, out, cv::COLOR_Lab2BGR);
    return out;
  }
  const double gamma = preset == Brightness::Brighten ? 0.6 : 1.6;
  cv::Mat lut(1, 256, CV_8U);
  for (int i = 0; i < 256; ++i)
    lut.at<uint8_t>(i) = cv::saturate_cast<uint8_t>(255.0 * std::pow(i / 255.0, gamma));
  cv::LUT(bgr, lut, out);
  return out;
}

StrokeList readStrokeList(const std::string& path) {
  StrokeList list;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw Error(path + ": not a readable YAML/JSON stroke list: " + e.what());
  }
  auto fail = [&](const YAML::Node& n, const std::string& what) {
    throw Error(path + ":" + std::to_string(n.Mark().line + 1) + ": " + what);
  };
  try {
    if (root["size"]) {
      const YAML::Node s = root["size"];
      if (!s.IsSequence() || s.size() != 2) fail(s, "size must be [width, height]");
      list.size = cv::Size(s[0].as<int>(), s[1].as<int>());
    }
    const YAML::Node strokes = root["strokes"];
    if (!strokes || !strokes.IsSequence()) fail(root, "no 'strokes' list");
    for (const YAML::Node& n : strokes) {
      Stroke s;
      const std::string tool = n["tool"] ? n["tool"].as<std::string>() : "";
      if (tool == "hair")
        s.tool = StrokeTool::Hair;
      else if (tool == "not_hair")
        s.tool = StrokeTool::NotHair;
      else if (tool == "hair_shape")
        s.tool = StrokeTool::HairShape;
      else if (tool == "not_hair_shape")
        s.tool = StrokeTool::NotHairShape;
      else if (tool == "rect")
        s.tool = StrokeTool::Rect;
      else
        fail(n,
             "tool '" + tool + "' is not one of hair, not_hair, hair_shape, not_hair_shape, rect");
      if (n["width"]) s.width = n["width"].as<double>();
      if (!n["points"] || !n["points"].IsSequence()) fail(n, "stroke without 'points'");
      for (const YAML::Node& p : n["points"]) {
        if (!p.IsSequence() || p.size() != 2) fail(p, "a point must be [x, y]");
        s.points.emplace_back(p[0].as<double>(), p[1].as<double>());
      }
      if (s.points.empty()) fail(n, "stroke with no points");
      if (s.tool == StrokeTool::Rect && s.points.size() != 2) fail(n, "rect needs two corners");
      list.strokes.push_back(std::move(s));
    }
  } catch (const YAML::Exception& e) {
    throw Error(path + ": bad stroke list: " + e.what());
  }
  return list;
}

cv::Mat rasterizeStrokes(const StrokeList& list, cv::Size size) {
  cv::Mat img = cv::Mat::zeros(size, CV_8UC3);
  double fx = 1.0, fy = 1.0;
  if (!list.size.empty()) {
    fx = double(size.width) / list.size.width;
    fy = double(size.height) / list.size.height;
  }
  auto pt = [&](const cv::Point2d& p) { return cv::Point(cvRound(p.x * fx), cvRound(p.y * fy)); };
  // Shapes first, brushes over them: the later tool wins where they overlap.
  for (int pass = 0; pass < 2; ++pass) {
    for (const Stroke& s : list.strokes) {
      const bool shape = s.tool == StrokeTool::HairShape || s.tool == StrokeTool::NotHairShape ||
                         s.tool == StrokeTool::Rect;
      if (shape != (pass == 0)) continue;
      std::vector<cv::Point> p;
      for (const auto& q : s.points) p.push_back(pt(q));
      const int w = std::max(1, int(std::lround(s.width * 0.5 * (fx + fy))));
      switch (s.tool) {
        case StrokeTool::Hair:
        case StrokeTool::NotHair: {
          cv::Scalar c = s.tool == StrokeTool::Hair ? cv::Scalar(palette::kHair)
                                                    : cv::Scalar(palette::kNotHair);
          if (p.size() == 1)
            cv::circle(img, p[0], w / 2, c, cv::FILLED);
          else
            cv::polylines(img, p, false, c, w, cv::LINE_8);
          break;
        }
        case StrokeTool::HairShape:
        case StrokeTool::NotHairShape: {
          std::vector<cv::Point> hull;
          cv::convexHull(p, hull);
          cv::fillConvexPoly(img, hull,
                             s.tool == StrokeTool::HairShape ? cv::Scalar(palette::kHairShape)
                                                             : cv::Scalar(palette::kNotHairShape));
          break;
        }
        case StrokeTool::Rect:
          cv::rectangle(img, p[0], p[1], cv::Scalar(palette::kRect), 2);
          break;
      }
    }
  }
  return img;
}

bool StrokeLabels::empty() const {
  return rect.empty() && (hair.empty() || cv::countNonZero(hair) == 0) &&
         (not_hair.empty() || cv::countNonZero(not_hair) == 0);
}

StrokeLabels classifyStrokes(const cv::Mat& strokes, const cv::Mat& photo, double threshold) {
  cv::Mat bgr, alpha;
  if (strokes.channels() == 4) {
    cv::extractChannel(strokes, alpha, 3);
    cv::cvtColor(strokes, bgr, cv::COLOR_BGRA2BGR);
  } else if (strokes.channels() == 3) {
    bgr = strokes;
  } else {
    cv::cvtColor(strokes, bgr, cv::COLOR_GRAY2BGR);
  }
  if (bgr.depth() != CV_8U) bgr.convertTo(bgr, CV_8U, bgr.depth() == CV_32F ? 255.0 : 1.0);
  const bool compare_photo =
      !photo.empty() && photo.size() == bgr.size() && photo.type() == CV_8UC3;
  const cv::Vec3b colours[5] = {palette::kHair, palette::kNotHair, palette::kHairShape,
                                palette::kNotHairShape, palette::kRect};
  cv::Mat cls[5];
  for (auto& c : cls) c = cv::Mat::zeros(bgr.size(), CV_8U);
  const double t2 = threshold * threshold;
  // Unpainted pixels of a stroke image painted over the photo equal the photo (up to JPEG).
  const double same2 = 0.25 * t2;
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      if (!alpha.empty() && alpha.at<uint8_t>(y, x) < 128) continue;
      const cv::Vec3b p = row[x];
      int best = -1;
      double bd = t2;
      for (int k = 0; k < 5; ++k) {
        double d = cv::normL2Sqr<uint8_t, double>(&p[0], &colours[k][0], 3);
        if (d < bd) bd = d, best = k;
      }
      if (best < 0) continue;
      if (compare_photo) {
        const cv::Vec3b q = photo.at<cv::Vec3b>(y, x);
        if (cv::normL2Sqr<uint8_t, double>(&p[0], &q[0], 3) < same2) continue;
      }
      cls[best].at<uint8_t>(y, x) = 255;
    }
  }
  // JPEG speckle: isolated palette-coloured pixels are not strokes.
  const int speck = 3;
  for (auto& c : cls) c = removeSpecks(c, speck);
  StrokeLabels out;
  cv::Mat hair_fill = fillConvexComponents(cls[2], 9);
  cv::Mat not_fill = fillConvexComponents(cls[3], 9);
  // Brush strokes win over filled shapes; two overlapping fills leave the pixel open.
  cv::Mat both = hair_fill & not_fill;
  hair_fill.setTo(0, both);
  not_fill.setTo(0, both);
  out.hair = (hair_fill | cls[0]) & ~cls[1];
  out.not_hair = (not_fill | cls[1]) & ~cls[0];
  if (cv::countNonZero(cls[4]) >= 8) {
    cv::Rect r = cv::boundingRect(cls[4]);
    if (r.width >= 8 && r.height >= 8) out.rect = r;
  }
  return out;
}

StrokeLabels resizeLabels(const StrokeLabels& labels, cv::Size size) {
  if (labels.hair.size() == size) return labels;
  StrokeLabels out;
  auto scale = [&](const cv::Mat& m) {
    cv::Mat r;
    cv::resize(m, r, size, 0, 0, cv::INTER_AREA);
    return r > 0;  // any coverage keeps thin strokes
  };
  out.hair = scale(labels.hair);
  out.not_hair = scale(labels.not_hair);
  cv::Mat conflict = out.hair & out.not_hair;
  out.hair.setTo(0, conflict);
  out.not_hair.setTo(0, conflict);
  if (!labels.rect.empty()) {
    const double fx = double(size.width) / labels.hair.cols;
    const double fy = double(size.height) / labels.hair.rows;
    out.rect = cv::Rect(cv::Point(int(labels.rect.x * fx), int(labels.rect.y * fy)),
                        cv::Point(int(std::ceil(labels.rect.br().x * fx)),
                                  int(std::ceil(labels.rect.br().y * fy)))) &
               cv::Rect(cv::Point(0, 0), size);
  }
  return out;
}

cv::Mat scaleToHeight(const cv::Mat& img, int height) {
  if (img.rows == height || height <= 0) return img.clone();
  const double f = double(height) / img.rows;
  cv::Mat out;
  cv::resize(img, out, cv::Size(std::max(1, int(std::lround(img.cols * f))), height), 0, 0,
             f < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

bool faceMayShow(double azimuth_deg) {
  const double a = std::remainder(azimuth_deg, 360.0);  // (-180, 180]
  return std::abs(a) <= 90.0 + 1e-9;
}

cv::Mat autoTrimap(const cv::Mat& bgr, bool* face_found, cv::Rect* face_out, cv::Mat* support,
                   bool find_face, cv::Mat* backdrop, cv::Mat* silhouette) {
  const int W = bgr.cols, H = bgr.rows;
  cv::Rect face;
  tbb::task_group face_search;
  if (find_face) face_search.run([&] { face = detectFace(bgr); });
  const cv::Mat lab = toLab(bgr);
  cv::Mat trimap(bgr.size(), CV_8U, cv::Scalar(cv::GC_PR_BGD));

  // 1. Background colours from the top, left and right borders (the body may touch the
  //    bottom one), then the silhouette: pixels far from every background colour.
  const int b = std::max(3, int(std::lround(0.03 * std::min(W, H))));
  std::vector<cv::Vec3f> border;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const bool in = y < b || ((x < b || x >= W - b) && y < 0.7 * H);
      if (in) border.push_back(lab.at<cv::Vec3f>(y, x));
    }
  ColourModel bg = fitColours(border, 5, 2.5f);
  cv::Mat bgdist(bgr.size(), CV_32F);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) bgdist.at<float>(y, x) = bg.distance(lab.at<cv::Vec3f>(y, x));
  cv::Mat sil = bgdist > 4.0f;
  cv::Mat k5 = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5));
  cv::morphologyEx(sil, sil, cv::MORPH_OPEN, k5);
  cv::morphologyEx(sil, sil, cv::MORPH_CLOSE, k5);
  sil = fillHoles(keepLargeComponents(sil, 0.1));
  if (backdrop) *backdrop = ~sil & (bgdist < 3.0f);
  if (silhouette) *silhouette = sil.clone();

  int sil_top = H, sil_bottom = 0;
  for (int y = 0; y < H; ++y)
    if (cv::countNonZero(sil.row(y))) {
      sil_top = std::min(sil_top, y);
      sil_bottom = y;
    }

  // 2. Hair is textured (strands), skin and plain backgrounds are smooth: local energy of
  //    the fine detail (grey minus its blur), thresholded (Otsu) inside the silhouette.
  cv::Mat grey, blur, detail, energy;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey, CV_32F);
  cv::GaussianBlur(grey, blur, cv::Size(0, 0), 1.5);
  detail = cv::abs(grey - blur);
  cv::boxFilter(detail, energy, CV_32F, cv::Size(9, 9));
  cv::Mat loge;
  cv::log(energy + 0.25f, loge);
  cv::Mat loge8;
  double lo = 0, hi = 0;
  cv::minMaxLoc(loge, &lo, &hi, nullptr, nullptr, sil);
  loge.convertTo(loge8, CV_8U, 255.0 / std::max(1e-6, hi - lo),
                 -lo * 255.0 / std::max(1e-6, hi - lo));
  std::vector<uint8_t> inside;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (sil.at<uint8_t>(y, x)) inside.push_back(loge8.at<uint8_t>(y, x));
  double otsu = 128;
  if (inside.size() > 100) {
    cv::Mat tmp(1, int(inside.size()), CV_8U, inside.data()), dst;
    otsu = cv::threshold(tmp, dst, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  }
  // Where hair fills the silhouette (back views of long hair) Otsu splits the hair itself;
  // skin and plain clothes stay under this absolute detail level.
  // (mean absolute detail 2 grey levels: skin and clothes of the synthetic captures stay
  // under 1, even smooth long hair is at 5-10)
  const double cap = (std::log(kMaxSmoothDetail + 0.25) - lo) * 255.0 / std::max(1e-6, hi - lo);
  otsu = std::min(otsu, cap);
  cv::Mat textured = (loge8 > otsu) & sil;
  if (support) {
    // Hair is textured up to its edges; smooth regions GrabCut adds by colour (a neck in the
    // hair's shadow) are not hair.
    // (threshold 10 grey levels of the 8-bit log energy under Otsu's, 5 px dilation: tuned on
    // the synthetic bob capture)
    cv::dilate((loge8 > otsu - 10) & sil, *support,
               cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  }
  // Outline edges (skin against background) are thin lines; hair areas survive an opening.
  cv::morphologyEx(textured, textured, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(11, 11)));
  textured = removeSpecks(textured, int(0.0005 * W * H));

  // 3. Face: its core is definitely not hair; far below and beside it are shoulders/clothes.
  //    (Found on the other core while steps 1 and 2 run.)
  face_search.wait();
  if (face_found) *face_found = !face.empty();
  if (face_out) *face_out = face;

  // 4. Labels.
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      uint8_t& t = trimap.at<uint8_t>(y, x);
      if (!sil.at<uint8_t>(y, x)) {
        t = bgdist.at<float>(y, x) < 3.0f ? cv::GC_BGD : cv::GC_PR_BGD;
        continue;
      }
      t = textured.at<uint8_t>(y, x) ? cv::GC_PR_FGD : cv::GC_PR_BGD;
    }
  if (!face.empty()) {
    // Skin colours from the cheeks, nose and mouth: the face core's skin is definitely not
    // hair; a lock of hair in front of the face keeps an open label. (Skin colour elsewhere
    // is no cue: rendered and real brown hair match it too closely.)
    const ColourModel skin = faceSkinColours(lab, face);
    const cv::Rect inner = cv::Rect(cv::Point(face.x + face.width / 6, face.y + face.height / 4),
                                    cv::Point(face.br().x - face.width / 6, face.br().y)) &
                           cv::Rect(0, 0, W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        uint8_t& t = trimap.at<uint8_t>(y, x);
        if (t == cv::GC_BGD) continue;
        const float d = skin.empty() ? 1e9f : skin.distance(lab.at<cv::Vec3f>(y, x));
        // Textured pixels keep an open label: a lock beside the cheek of a turned face lies
        // inside the face box and its brown is close to skin.
        if (inner.contains(cv::Point(x, y)))
          t = d < 3.0f && !textured.at<uint8_t>(y, x) ? cv::GC_BGD : cv::GC_PR_BGD;
      }
    for (int y = std::min(H, face.br().y + face.height); y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (x < face.x - face.width || x > face.br().x + face.width) {
          uint8_t& t = trimap.at<uint8_t>(y, x);
          if (t == cv::GC_PR_FGD) t = cv::GC_PR_BGD;
        }
    markNeckAndChest(lab, face, ~sil & (bgdist < 3.0f), trimap);
  } else {
    markOffHairChroma(lab, sil_top, sil_bottom, trimap);
  }
  return trimap;
}

AutoGuess autoGuess(const cv::Mat& bgr, bool find_face) {
  AutoGuess g;
  g.trimap =
      autoTrimap(bgr, &g.face_found, &g.face, &g.support, find_face, &g.backdrop, &g.silhouette);
  return g;
}

namespace {
constexpr uint8_t kGuessSupport = 4, kGuessBackdrop = 8, kGuessSilhouette = 16;
}  // namespace

cv::Mat packGuess(const AutoGuess& g) {
  cv::Mat packed = g.trimap.clone();
  auto add = [&](const cv::Mat& m, uint8_t bit) {
    if (m.empty()) return;
    cv::add(packed, cv::Scalar::all(bit), packed, m);
  };
  add(g.support, kGuessSupport);
  add(g.backdrop, kGuessBackdrop);
  add(g.silhouette, kGuessSilhouette);
  return packed;
}

AutoGuess unpackGuess(const cv::Mat& packed, const std::string& what) {
  if (packed.empty() || packed.type() != CV_8UC1)
    throw Error(what + ": not an 8-bit single-channel guess image");
  double hi = 0;
  cv::minMaxLoc(packed, nullptr, &hi);
  if (hi >= 32) throw Error(what + ": value " + std::to_string(int(hi)) + " is not a packed guess");
  AutoGuess g;
  cv::bitwise_and(packed, cv::Scalar::all(3), g.trimap);
  auto plane = [&](uint8_t bit) {
    cv::Mat m;
    cv::bitwise_and(packed, cv::Scalar::all(bit), m);
    return cv::Mat(m != 0);
  };
  g.support = plane(kGuessSupport);
  g.backdrop = plane(kGuessBackdrop);
  g.silhouette = plane(kGuessSilhouette);
  return g;
}

void writeGuess(const AutoGuess& guess, const std::string& png_path, const std::string& face_path) {
  writeImage(png_path, packGuess(guess));
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "face" << YAML::Flow << YAML::BeginSeq;
  if (guess.face_found)
    out << guess.face.x << guess.face.y << guess.face.width << guess.face.height;
  out << YAML::EndSeq << YAML::EndMap;
  writeFileAtomic(face_path, std::string(out.c_str()) + "\n");
}

AutoGuess readGuess(const std::string& png_path, const std::string& face_path) {
  AutoGuess g = unpackGuess(readImage(png_path), png_path);
  try {
    const YAML::Node face = YAML::LoadFile(face_path)["face"];
    if (!face || !face.IsSequence() || (face.size() != 0 && face.size() != 4))
      throw Error(face_path + ": 'face' must be [x, y, width, height] or []");
    if (face.size() == 4) {
      g.face = cv::Rect(face[0].as<int>(), face[1].as<int>(), face[2].as<int>(), face[3].as<int>());
      if (g.face.empty() || (g.face & cv::Rect(0, 0, g.trimap.cols, g.trimap.rows)) != g.face)
        throw Error(face_path + ": the face box is empty or outside the " +
                    std::to_string(g.trimap.cols) + "x" + std::to_string(g.trimap.rows) + " guess");
      g.face_found = true;
    }
  } catch (const YAML::Exception& e) {
    throw Error(face_path + ": not a readable face file: " + e.what());
  }
  return g;
}

SegmentResult segmentHair(const cv::Mat& bgr, const StrokeLabels& labels,
                          const SegmentOptions& options, const AutoGuess* guess) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw Error("segment[" + options.view + "]: the photo is not an 8-bit colour image");
  SegmentResult res;
  StrandCues cues;
  cv::Mat trimap, support;
  if (options.auto_guess) {
    const AutoGuess g = guess ? *guess : autoGuess(bgr, options.find_face);
    if (g.trimap.size() != bgr.size())
      throw Error("segment[" + options.view + "]: the automatic guess is " +
                  std::to_string(g.trimap.cols) + "x" + std::to_string(g.trimap.rows) +
                  " but the photo is " + std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) +
                  " (the guess node's working_height differs?)");
    trimap = g.trimap.clone();  // strokes are painted into it below
    support = g.support;
    cues.backdrop = g.backdrop;
    cues.silhouette = g.silhouette;
    res.face_found = g.face_found;
    res.face = g.face;
  } else {
    trimap = cv::Mat(bgr.size(), CV_8U, cv::Scalar(cv::GC_PR_BGD));
  }
  const bool have_strokes = !labels.empty();
  // The colour check below samples not-hair strokes on the figure only: where the automatic
  // guess did not already call it background.
  const bool colour_check =
      have_strokes && options.auto_guess && !labels.hair.empty() && !labels.not_hair.empty();
  const cv::Mat on_figure = colour_check ? cv::Mat(trimap != cv::GC_BGD) : cv::Mat();
  if (have_strokes) {
    if (labels.hair.size() != bgr.size() && !labels.hair.empty())
      throw Error("segment[" + options.view + "]: stroke labels do not match the photo size");
    if (!labels.rect.empty()) {
      cv::Mat outside(bgr.size(), CV_8U, cv::Scalar(255));
      outside(labels.rect).setTo(0);
      trimap.setTo(cv::GC_BGD, outside);
      // Inside the rectangle the guess stays probable (GrabCut's rectangle tool); without a
      // guess everything inside starts as probable hair.
      cv::Mat inside = trimap(labels.rect);
      if (!options.auto_guess)
        inside.setTo(cv::GC_PR_FGD);
      else
        inside.setTo(cv::GC_PR_BGD, inside == cv::GC_BGD);
    }
    if (!labels.hair.empty()) trimap.setTo(cv::GC_FGD, labels.hair);
    if (!labels.not_hair.empty()) trimap.setTo(cv::GC_BGD, labels.not_hair);
  }
  res.trimap = trimap.clone();
  const int fg = cv::countNonZero(trimap == cv::GC_FGD) + cv::countNonZero(trimap == cv::GC_PR_FGD);
  const int bgc =
      cv::countNonZero(trimap == cv::GC_BGD) + cv::countNonZero(trimap == cv::GC_PR_BGD);
  if (fg == 0) {
    res.warnings.push_back("segment[" + options.view +
                           "]: no hair found to start from (no strokes and the automatic guess "
                           "found none); the mask is empty. Draw a blue stroke on the hair.");
    res.mask = cv::Mat::zeros(bgr.size(), CV_8U);
    res.silhouette = res.mask;
    return res;
  }
  if (bgc == 0) {
    throw Error("segment[" + options.view +
                "]: everything is marked as hair; draw red not-hair strokes or a rectangle");
  }
  cv::Mat work = trimap.clone();
  try {
    cv::theRNG().state = 0x5eed;
    // GrabCut only where labels are open (plus a margin of background for its colour model):
    // outside, everything is definite background anyway.
    const cv::Rect open = cv::boundingRect(work != cv::GC_BGD);
    const int m = 24;
    const cv::Rect roi = cv::Rect(open.x - m, open.y - m, open.width + 2 * m, open.height + 2 * m) &
                         cv::Rect(0, 0, bgr.cols, bgr.rows);
    cv::Mat sub = work(roi).clone();
    grabCutCoarseToFine(bgr(roi).clone(), sub, std::max(1, options.iterations));
    sub.copyTo(work(roi));
  } catch (const cv::Exception& e) {
    throw Error("segment[" + options.view + "]: GrabCut failed: " + e.what());
  }
  cv::Mat mask = (work == cv::GC_FGD) | (work == cv::GC_PR_FGD);
  if (!support.empty()) {
    // Only the user's definite hair is immune (the refinement fixes more labels than that).
    cv::Mat drop = mask & ~support & (trimap != cv::GC_FGD);
    mask &= ~drop;
  }
  cv::Mat off_colour, reached, veil;
  if (colour_check) {
    // The texture cue takes skin for hair where it is speckled or under frizz (a curly
    // profile's face), and GrabCut keeps it when it started as hair: what is far from the
    // colours of the user's hair strokes and near those of their not-hair strokes on the
    // figure (off the plain background) is not hair. (Judged everywhere but the user's
    // hair: the strands added below must pass it too.)
    const cv::Mat other = labels.not_hair & on_figure;
    off_colour = offHairColour(bgr, labels.hair, other, trimap != cv::GC_FGD);
    mask.setTo(0, off_colour);
  }
  // GrabCut's smoothness gives the hair the sparse strands and strand shadows next to it.
  mask = refineByCoverage(bgr, mask, trimap == cv::GC_FGD);
  if (options.auto_guess) {
    // GrabCut's colour models lose sparse hair over the backdrop, whose pixels mix the
    // hair's colour with the background's (the far side's locks of a real hair model).
    cues.textured = support;
    cues.guess = (trimap == cv::GC_PR_FGD) | (trimap == cv::GC_FGD);
    // Not where the user said not hair, nor where their strokes' colours say so (the skin of
    // a curly profile under frizz, beside the backdrop, unmixes as half hair).
    if (have_strokes && !labels.not_hair.empty()) cues.not_hair = labels.not_hair.clone();
    if (!off_colour.empty()) {
      cues.off_colour = cues.not_hair.empty() ? off_colour : (off_colour & ~cues.not_hair);
      cues.not_hair = cues.not_hair.empty() ? off_colour : (cues.not_hair | off_colour);
    }
    mask = addStrandsOverBackdrop(bgr, mask, cues, options.reach, &reached);
    // The reach's tips are the mask's, not the silhouette's: the steps below see the mask
    // without them, and they join the mask at the end.
    if (!reached.empty()) mask &= ~reached;
    // A veil of strands over the neck or cheek (profiles, back views), the fringe over the
    // forehead and frizz over a turned face's far cheek (front views), less than half hair,
    // and the skin's outline against the backdrop were taken for hair: what unmixes as mostly
    // skin (and backdrop) is dropped. Where a face was found, only smooth pixels of the face's
    // skin colours count as skin: the lit hair's smooth patches inside a lock beside the face
    // served as "skin" too (harolongo 000 0.79 -> 0.75).
    mask = dropSkinMixes(bgr, mask, cues, trimap == cv::GC_FGD, res.face, &veil, options.veil_share,
                         options.veil_face_share, options.veil_far, options.veil_local,
                         options.veil_smooth);
    // A dark, smooth lock (the far side's, in a face's shadow) started as probably not hair
    // and GrabCut's background model learnt its colour: what touches the mask with the
    // saturation of the hair's shadows is added back.
    if (options.dark_locks) mask = addDarkLocks(bgr, mask, cues);
  }
  // Specks far from the hair are GrabCut noise, and outlines of dark shapes apart from it
  // (straps, shadowed hollows) are not hair; hair's own holes stay.
  mask = dropIslands(mask, trimap == cv::GC_FGD, 0.02);
  res.silhouette = mask.clone();  // the mask is changed in place below
  // The mask: the silhouette without the veil under `veil_share` hair, with the reach's tips
  // (specks to dropIslands) linked to the hair that stays.
  if (!veil.empty()) mask = mask & ~veil;
  if (!reached.empty()) mask |= linkedTo(reached, mask, kStrandBridge);
  // Strands over dark clothes, where no face was found (beside a face, the shaded neck and
  // jaw pass for clothes: sintel 045 -0.032, wavy 045 -0.023 with it).
  if (options.clothes && options.auto_guess && !res.face_found)
    mask = addStrandsOverClothes(bgr, mask, cues);
  res.mask = mask;
  return res;
}

std::vector<std::string> checkMask(const cv::Mat& mask, const std::string& what) {
  std::vector<std::string> warnings;
  const double frac = double(cv::countNonZero(mask >= 128)) / std::max<size_t>(1, mask.total());
  if (frac >= 0.995)
    throw Error(what + ": the mask is all hair (" + std::to_string(int(frac * 100)) +
                " % of the image); a hair mask must leave the background out");
  if (frac == 0.0)
    warnings.push_back(what +
                       ": the mask has no hair at all; this view will not constrain the "
                       "hull (draw a blue stroke on the hair or give a mask)");
  else if (frac > 0.7)
    warnings.push_back(what + ": " + std::to_string(int(frac * 100)) +
                       " % of the image is hair; check the overlay");
  return warnings;
}

cv::Mat segmentedGrey(const cv::Mat& bgr, const cv::Mat& mask) {
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  grey.setTo(0, mask < 128);
  return grey;
}

cv::Mat overlayPicture(const cv::Mat& bgr, const cv::Mat& mask, const StrokeLabels& labels,
                       const cv::Mat& silhouette) {
  cv::Mat out = bgr.clone();
  const cv::Mat hair = mask >= 128;
  const bool two = !silhouette.empty() && silhouette.size() == mask.size();
  const cv::Mat sil = two ? cv::Mat(silhouette >= 128) : hair;
  auto tint = [](cv::Vec3b& p, const cv::Vec3b& c) {
    p = cv::Vec3b(uint8_t(0.7 * p[0] + 0.3 * c[0]), uint8_t(0.7 * p[1] + 0.3 * c[1]),
                  uint8_t(0.7 * p[2] + 0.3 * c[2]));
  };
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      cv::Vec3b& p = out.at<cv::Vec3b>(y, x);
      const bool h = hair.at<uint8_t>(y, x), s = sil.at<uint8_t>(y, x);
      if (h && s)
        tint(p, overlay_colour::kHair);
      else if (h)
        tint(p, overlay_colour::kMaskOnly);
      else if (s)
        tint(p, overlay_colour::kSilhouetteOnly);
      else
        p = cv::Vec3b(p[0] / 3, p[1] / 3, p[2] / 3);
    }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(hair.clone(), contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  cv::drawContours(out, contours, -1, cv::Scalar(0, 255, 255), 1);
  // Strokes and filled shapes as outlines, so that the photo stays visible under them.
  auto outline = [&](const cv::Mat& m, const cv::Vec3b& colour) {
    if (m.empty() || m.size() != out.size()) return;
    std::vector<std::vector<cv::Point>> c;
    cv::findContours(m.clone(), c, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    cv::drawContours(out, c, -1, cv::Scalar(colour), 2);
  };
  outline(labels.hair, palette::kHair);
  outline(labels.not_hair, palette::kNotHair);
  if (!labels.rect.empty()) cv::rectangle(out, labels.rect, cv::Scalar(palette::kRect), 1);
  return out;
}

double maskIoU(const cv::Mat& a, const cv::Mat& b) {
  const cv::Mat ma = a >= 128, mb = b >= 128;
  const int inter = cv::countNonZero(ma & mb), uni = cv::countNonZero(ma | mb);
  return uni == 0 ? 1.0 : double(inter) / uni;
}

}  // namespace hairgraph
