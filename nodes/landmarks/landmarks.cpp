// Landmark detection with dlib and the jittered-crop "video" refinement. See landmarks.h.
#include "landmarks.h"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <random>

#include "flat_predictor.h"
#include "hairgraph/dlib_models.h"
#include "hairgraph/face_detect.h"
#include "hairgraph/node.h"

namespace hairgraph {
namespace detail {

FlatShapePredictor::FlatShapePredictor(const ShapeModelParts& parts)
    : initial_shape_(parts.initial_shape), dim_(size_t(parts.initial_shape.size())) {
  const size_t n = parts.forests.size();
  if (parts.anchor_idx.size() != n || parts.deltas.size() != n)
    throw Error("shape model: " + std::to_string(n) + " cascades but " +
                std::to_string(parts.anchor_idx.size()) + " feature sets");
  cascades_.resize(n);
  for (size_t c = 0; c < n; ++c) {
    Cascade& out = cascades_[c];
    out.anchor_idx = parts.anchor_idx[c];
    out.deltas = parts.deltas[c];
    const size_t n_px = out.deltas.size();
    if (out.anchor_idx.size() != n_px)
      throw Error("shape model: cascade " + std::to_string(c) + " has " +
                  std::to_string(out.anchor_idx.size()) + " anchors for " + std::to_string(n_px) +
                  " feature pixels");
    for (unsigned long a : out.anchor_idx)
      if (2 * a + 1 >= dim_)
        throw Error("shape model: cascade " + std::to_string(c) +
                    " anchors a point past the shape");
    size_t n_splits = 0, n_leaves = 0;
    for (const auto& tree : parts.forests[c])
      n_splits += tree.splits.size(), n_leaves += tree.leaf_values.size();
    out.splits.reserve(n_splits);
    out.leaves.reserve(n_leaves * dim_);
    for (const auto& tree : parts.forests[c]) {
      // dlib walks i -> 2i+1 / 2i+2 and takes leaf i - splits: a complete tree.
      if (tree.leaf_values.size() != tree.splits.size() + 1)
        throw Error("shape model: a tree of cascade " + std::to_string(c) + " has " +
                    std::to_string(tree.splits.size()) + " splits and " +
                    std::to_string(tree.leaf_values.size()) + " leaves");
      out.split_begin.push_back(uint32_t(out.splits.size()));
      out.leaf_begin.push_back(uint32_t(out.leaves.size() / dim_));
      for (const auto& s : tree.splits) {
        if (s.idx1 >= n_px || s.idx2 >= n_px)
          throw Error("shape model: a split of cascade " + std::to_string(c) +
                      " reads a feature pixel it does not have");
        out.splits.push_back({uint32_t(s.idx1), uint32_t(s.idx2), s.thresh});
      }
      for (const auto& leaf : tree.leaf_values) {
        if (size_t(leaf.size()) != dim_)
          throw Error("shape model: a leaf of cascade " + std::to_string(c) + " has " +
                      std::to_string(leaf.size()) + " values, the shape " + std::to_string(dim_));
        out.leaves.insert(out.leaves.end(), &leaf(0), &leaf(0) + dim_);
      }
    }
    out.split_begin.push_back(uint32_t(out.splits.size()));
  }
}

dlib::full_object_detection FlatShapePredictor::operator()(const dlib::cv_image<unsigned char>& img,
                                                           const dlib::rectangle& rect) const {
  dlib::matrix<float, 0, 1> current_shape = initial_shape_;
  float* shape = &current_shape(0);
  std::vector<float> features;
  std::vector<const float*> chosen;
  const size_t lines = (dim_ * sizeof(float) + 63) / 64;
  constexpr size_t kAhead = 6;  // leaves in flight while one is added
  for (const Cascade& c : cascades_) {
    dlib::impl::extract_feature_pixel_values(img, rect, current_shape, initial_shape_, c.anchor_idx,
                                             c.deltas, features);
    const size_t trees = c.leaf_begin.size();
    chosen.resize(trees);
    // dlib's regression_tree::operator(), tree by tree (the trees are independent).
    for (size_t t = 0; t < trees; ++t) {
      const Split* s = c.splits.data() + c.split_begin[t];
      const uint32_t n = c.split_begin[t + 1] - c.split_begin[t];
      uint32_t i = 0;
      while (i < n) {
        if (features[s[i].idx1] - features[s[i].idx2] > s[i].thresh)
          i = 2 * i + 1;
        else
          i = 2 * i + 2;
      }
      chosen[t] = c.leaves.data() + (size_t(c.leaf_begin[t]) + (i - n)) * dim_;
    }
    for (size_t t = 0; t < std::min(kAhead, trees); ++t)
      for (size_t l = 0; l < lines; ++l)
        __builtin_prefetch(reinterpret_cast<const char*>(chosen[t]) + 64 * l);
    // current_shape += leaf in dlib's tree order: the same float sums.
    for (size_t t = 0; t < trees; ++t) {
      if (t + kAhead < trees)
        for (size_t l = 0; l < lines; ++l)
          __builtin_prefetch(reinterpret_cast<const char*>(chosen[t + kAhead]) + 64 * l);
      const float* leaf = chosen[t];
      for (size_t j = 0; j < dim_; ++j) shape[j] += leaf[j];
    }
  }
  const dlib::point_transform_affine tform_to_img = dlib::impl::unnormalizing_tform(rect);
  std::vector<dlib::point> parts(dim_ / 2);
  for (size_t i = 0; i < parts.size(); ++i)
    parts[i] = tform_to_img(dlib::impl::location(current_shape, (unsigned long)i));
  return dlib::full_object_detection(rect, parts);
}

/// The predictor is const-callable (thread-safe); one copy per model path per process.
const FlatShapePredictor& shapePredictor(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<FlatShapePredictor>> models;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = models.find(path);
  if (it != models.end()) return *it->second;
  std::unique_ptr<FlatShapePredictor> sp;
  try {
    // the build's fast copy, or dlib's file
    sp = std::make_unique<FlatShapePredictor>(loadShapeModelParts(path));
  } catch (const Error& e) {
    throw Error(path + ": " + e.what());
  } catch (const std::exception& e) {
    throw Error("cannot read the 68-landmark model " + path + " (" + e.what() +
                "); install Debian's libdlib-data or set the 'model' parameter");
  }
  if (sp->num_parts() != 68)
    throw Error(path + ": the shape model has " + std::to_string(sp->num_parts()) +
                " parts, 68 are needed");
  return *models.emplace(path, std::move(sp)).first->second;
}

using Points = std::vector<Eigen::Vector2d>;

/// A face box as a similarity-invariant function of the points: centre = centroid + offset
/// (in units of the points' RMS radius), size = ratio * radius. Learnt from the detection,
/// so that rectangles derived from later estimates match what the predictor was trained on.
struct BoxModel {
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  double ratio = 1.0, aspect = 1.0;

  static void stats(const Points& p, Eigen::Vector2d* c, double* r) {
    *c = Eigen::Vector2d::Zero();
    for (const auto& q : p) *c += q;
    *c /= double(p.size());
    double s = 0;
    for (const auto& q : p) s += (q - *c).squaredNorm();
    *r = std::sqrt(s / p.size());
  }
  static BoxModel learn(const Points& p, const dlib::rectangle& box) {
    BoxModel m;
    Eigen::Vector2d c;
    double r;
    stats(p, &c, &r);
    const Eigen::Vector2d bc((box.left() + box.right() + 1) * 0.5,
                             (box.top() + box.bottom() + 1) * 0.5);
    m.offset = (bc - c) / r;
    m.ratio = (box.width()) / r;
    m.aspect = double(box.height()) / box.width();
    return m;
  }
  dlib::rectangle box(const Points& p) const {
    Eigen::Vector2d c;
    double r;
    stats(p, &c, &r);
    const Eigen::Vector2d bc = c + offset * r;
    const double w = ratio * r, h = aspect * w;
    return dlib::rectangle(long(std::lround(bc.x() - 0.5 * w)), long(std::lround(bc.y() - 0.5 * h)),
                           long(std::lround(bc.x() + 0.5 * w)) - 1,
                           long(std::lround(bc.y() + 0.5 * h)) - 1);
  }
};

Points toPoints(const dlib::full_object_detection& d, double inv_scale,
                const Eigen::Vector2d& shift) {
  Points p(d.num_parts());
  for (unsigned i = 0; i < d.num_parts(); ++i)
    p[i] = (Eigen::Vector2d(d.part(i).x() + 0.5, d.part(i).y() + 0.5) - shift) * inv_scale;
  return p;
}

double median(std::vector<double>& v) {
  const size_t n = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + n, v.end());
  double m = v[n];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + n));
  return m;
}

}  // namespace detail

using namespace detail;

void preloadShapeModel(const std::string& path) { shapePredictor(path); }

std::optional<LandmarkResult> detectLandmarks(const cv::Mat& image, const LandmarkOptions& opt) {
  const FlatShapePredictor& sp = shapePredictor(opt.model);
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else
    grey = image;
  if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U, grey.depth() == CV_32F ? 255.0 : 1.0);
  if (!grey.isContinuous()) grey = grey.clone();

  // Detection: as is, then on a 2x image for small faces.
  dlib::rectangle det;
  double det_scale = 1.0, best_score = -1e30;
  for (double f : {1.0, 2.0}) {
    cv::Mat g = grey;
    if (f != 1.0) cv::resize(grey, g, cv::Size(), f, f, cv::INTER_LINEAR);
    // segment searched the same photo already in a cold run (detectFaces remembers).
    const std::vector<dlib::rect_detection> faces = detectFaces(g);
    // The most confident face: false positives on clothes can be larger than the face.
    for (const auto& r : faces)
      if (r.detection_confidence > best_score)
        det = r.rect, det_scale = f, best_score = r.detection_confidence;
    if (!det.is_empty() || grey.rows > 1500) break;
  }
  if (det.is_empty()) return std::nullopt;
  dlib::cv_image<unsigned char> full(grey);
  const dlib::rectangle det_full(long(det.left() / det_scale), long(det.top() / det_scale),
                                 long((det.right() + 1) / det_scale) - 1,
                                 long((det.bottom() + 1) / det_scale) - 1);

  LandmarkResult res;
  res.face = cv::Rect2d(det_full.left(), det_full.top(), det_full.width(), det_full.height());
  Points shot = toPoints(sp(full, det_full), 1.0, Eigen::Vector2d::Zero());
  res.single_shot.points = shot;
  res.single_shot.confidence = 0.5;
  const BoxModel boxes = BoxModel::learn(shot, det_full);
  const double face_size = std::max<double>(det_full.width(), det_full.height());

  if (opt.jitter_crops <= 0) {
    res.landmarks = res.single_shot;
    return res;
  }

  // The "video": each frame is the photo zoomed and translated (a crop around the face at a
  // random scale and offset); the predictor starts from a box derived from the last frame's
  // points, as OpenFace's tracker does from frame to frame.
  std::mt19937 rng(opt.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int S = int(std::ceil(opt.face_pixels * opt.max_zoom * 2.2));
  std::vector<Points> frames;
  frames.reserve(opt.jitter_crops);
  Points prev = shot;
  cv::Mat crop(S, S, CV_8U);
  for (int k = 0; k < opt.jitter_crops; ++k) {
    const double zoom = opt.min_zoom * std::pow(opt.max_zoom / opt.min_zoom, uni(rng));
    const Eigen::Vector2d shift((2 * uni(rng) - 1) * opt.max_shift * opt.face_pixels,
                                (2 * uni(rng) - 1) * opt.max_shift * opt.face_pixels);
    Eigen::Vector2d c;
    double r;
    BoxModel::stats(prev, &c, &r);
    const double a = zoom * opt.face_pixels / face_size;
    // crop pixel = a * photo pixel + b (photo's face centre near the crop centre, shifted)
    const Eigen::Vector2d b = Eigen::Vector2d(0.5 * S, 0.5 * S) + shift - a * c;
    cv::Mat M =
        (cv::Mat_<double>(2, 3) << a, 0, b.x() - 0.5 + 0.5 * a, 0, a, b.y() - 0.5 + 0.5 * a);
    cv::warpAffine(grey, crop, M, crop.size(), a < 1 ? cv::INTER_AREA : cv::INTER_LINEAR,
                   cv::BORDER_REPLICATE);
    Points prev_crop(prev.size());
    for (size_t i = 0; i < prev.size(); ++i) prev_crop[i] = a * prev[i] + b;
    dlib::cv_image<unsigned char> img(crop);
    Points p = toPoints(sp(img, boxes.box(prev_crop)), 1.0 / a, b);
    frames.push_back(p);
    prev = p;
  }
  // Robust average: per-coordinate median over the frames.
  const size_t n = shot.size();
  Points med(n);
  std::vector<double> xs(frames.size()), ys(frames.size()), spreads(n);
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = 0; k < frames.size(); ++k) xs[k] = frames[k][i].x(), ys[k] = frames[k][i].y();
    med[i] = Eigen::Vector2d(median(xs), median(ys));
    std::vector<double> d(frames.size());
    for (size_t k = 0; k < frames.size(); ++k) d[k] = (frames[k][i] - med[i]).norm();
    spreads[i] = median(d);
  }
  res.spread = median(spreads) / face_size;
  res.landmarks.points = med;
  // Confidence: landmarks that stay put under jitter are trustworthy (1 % of the face -> 0.6).
  res.landmarks.confidence = std::exp(-res.spread / 0.02);
  return res;
}

double landmarkRms(const Landmarks& a, const Landmarks& b) {
  if (a.points.size() != b.points.size() || a.points.empty())
    throw Error("landmark sets differ in size (" + std::to_string(a.points.size()) + " vs " +
                std::to_string(b.points.size()) + ")");
  double s = 0;
  for (size_t i = 0; i < a.points.size(); ++i) s += (a.points[i] - b.points[i]).squaredNorm();
  return std::sqrt(s / a.points.size());
}

cv::Mat drawLandmarks(const cv::Mat& image, const Landmarks& lm) {
  cv::Mat out;
  if (image.channels() == 1)
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  else
    out = image.clone();
  // Contours of the 68-point scheme: jaw, brows, nose, eyes (closed), lips (closed).
  const int ranges[][3] = {{0, 16, 0},  {17, 21, 0}, {22, 26, 0}, {27, 30, 0}, {30, 35, 1},
                           {36, 41, 1}, {42, 47, 1}, {48, 59, 1}, {60, 67, 1}};
  const double t = std::max(1.0, out.rows / 400.0);
  auto pt = [&](int i) {
    return cv::Point(cvRound(lm.points[i].x() * 16), cvRound(lm.points[i].y() * 16));
  };
  if (lm.points.size() == 68) {
    for (const auto& r : ranges) {
      for (int i = r[0]; i < r[1]; ++i)
        cv::line(out, pt(i), pt(i + 1), cv::Scalar(0, 255, 0), int(t), cv::LINE_AA, 4);
      if (r[2])
        cv::line(out, pt(r[1]), pt(r[0] == 30 ? 33 : r[0]), cv::Scalar(0, 255, 0), int(t),
                 cv::LINE_AA, 4);
    }
  }
  for (size_t i = 0; i < lm.points.size(); ++i)
    cv::circle(out, pt(int(i)), int(2 * t * 16), cv::Scalar(0, 0, 255), cv::FILLED, cv::LINE_AA, 4);
  return out;
}

std::string noFaceMessage(const std::string& view, const std::string& image_path) {
  return "landmarks[" + view + "]: no face found in " + image_path +
         " (dlib's HOG frontal face detector). Give the landmarks by hand: put " + view +
         ".landmarks.yaml in the capture folder (it overrides detection), in the form "
         "{version: 1, view: \"" +
         view +
         "\", confidence: 1, points: [[col, row], ... 68 points]} - pixels of the photo at "
         "working height, dlib's 68-point (iBUG) order - or leave this view out of the "
         "landmarks node's views.";
}

}  // namespace hairgraph
