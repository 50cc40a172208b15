#include "orient3d.h"

#include "hull.h"

#include <hairgraph/node.h>

#include <tbb/parallel_for.h>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <optional>

namespace hairgraph {

Weighting parseWeighting(const std::string& s) {
  if (s == "confidence") return Weighting::Confidence;
  if (s == "paper") return Weighting::Paper;
  if (s == "uniform") return Weighting::Uniform;
  throw Error("orient3d: weighting must be confidence, paper or uniform, not '" + s + "'");
}

namespace detail {

Eigen::Vector3d solvePlanes(const Eigen::Vector3d* n, const double* w, int count, double* quality,
                            const Eigen::Vector3d* prior, double ambiguity) {
  if (quality) *quality = 0;
  if (count < 2) return Eigen::Vector3d::Zero();
  if (count == 2) {
    Eigen::Vector3d d = n[0].cross(n[1]);
    const double s = d.norm();
    if (s < 1e-3) return Eigen::Vector3d::Zero();
    if (quality) *quality = s;
    return d / s;
  }
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (int j = 0; j < count; ++j) m += w[j] * n[j] * n[j].transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(m);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending
  if (!(ev[2] > 0)) return Eigen::Vector3d::Zero();
  if (prior && ev[1] < ambiguity * ev[2]) {
    // All planes nearly share one normal (e.g. horizontal hair seen by cameras on a circle
    // around Y): any direction in the span of the two smallest eigenvectors fits; take the
    // one closest to the prior.
    const Eigen::Vector3d a = es.eigenvectors().col(0), b = es.eigenvectors().col(1);
    const Eigen::Vector3d d = prior->dot(a) * a + prior->dot(b) * b;
    if (d.norm() > 1e-6) {
      if (quality) *quality = 0.5 * ev[1] / std::max(ambiguity * ev[2], 1e-300);
      return d.normalized();
    }
  }
  if (!(ev[1] > 1e-12 * std::max(1.0, ev[2]))) return Eigen::Vector3d::Zero();  // planes coincide
  if (quality) *quality = std::clamp(1.0 - ev[0] / ev[1], 0.0, 1.0);
  return es.eigenvectors().col(0).normalized();
}

}  // namespace detail

Eigen::Vector3d orientationFromPlanes(const std::vector<Eigen::Vector3d>& normals,
                                      const std::vector<double>& weights, double* quality) {
  if (weights.size() != normals.size()) throw Error("orientationFromPlanes: sizes differ");
  return detail::solvePlanes(normals.data(), weights.data(), int(normals.size()), quality, nullptr,
                             0);
}

bool sampleOrientation(const OrientMap& map, double col, double row, double* theta) {
  const double x = col - 0.5, y = row - 0.5;  // pixel centres at integer + 0.5
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  double c = 0, s = 0, wsum = 0;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int xi = x0 + dx, yi = y0 + dy;
      if (xi < 0 || yi < 0 || xi >= map.angle.cols || yi >= map.angle.rows) continue;
      const double conf = map.confidence.at<float>(yi, xi);
      if (!(conf > 0)) continue;
      const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * conf;
      const double a = 2.0 * map.angle.at<float>(yi, xi);
      c += w * std::cos(a);
      s += w * std::sin(a);
      wsum += w;
    }
  if (!(wsum > 0) || (c == 0 && s == 0)) return false;
  double t = 0.5 * std::atan2(s, c);
  if (t < 0) t += M_PI;
  *theta = t;
  return true;
}

OrientMap smoothOrientMap(const OrientMap& map, int side) {
  if (side <= 1) return map;
  cv::Mat c(map.angle.size(), CV_32F), s(map.angle.size(), CV_32F);
  for (int r = 0; r < c.rows; ++r)
    for (int x = 0; x < c.cols; ++x) {
      const float w = map.confidence.at<float>(r, x) > 0 ? map.confidence.at<float>(r, x) : 0.f;
      const float a = 2.f * map.angle.at<float>(r, x);
      c.at<float>(r, x) = w * std::cos(a);
      s.at<float>(r, x) = w * std::sin(a);
    }
  cv::blur(c, c, cv::Size(side, side), cv::Point(-1, -1), cv::BORDER_CONSTANT);
  cv::blur(s, s, cv::Size(side, side), cv::Point(-1, -1), cv::BORDER_CONSTANT);
  OrientMap out{cv::Mat(c.size(), CV_32F), cv::Mat(c.size(), CV_32F)};
  for (int r = 0; r < c.rows; ++r)
    for (int x = 0; x < c.cols; ++x) {
      const float cc = c.at<float>(r, x), ss = s.at<float>(r, x);
      float t = 0.5f * std::atan2(ss, cc);
      if (t < 0) t += float(M_PI);
      if (t >= float(M_PI)) t -= float(M_PI);
      out.angle.at<float>(r, x) = t;
      out.confidence.at<float>(r, x) = std::sqrt(cc * cc + ss * ss);
    }
  return out;
}

namespace {

struct ViewData {
  detail::AffineProjection proj;
  Eigen::Vector3d toward, right, up;  // unit; right/up: world directions of +col / -row
  cv::Mat mean_conf;                  // box-averaged confidence
  OrientMap smooth;                   // orientation averaged over a voxel's footprint
  double conf_scale;  // 99th percentile of mean_conf on hair, for the output confidence
};

constexpr int kMaxViews = 64;

}  // namespace

Orient3dResult computeOrientation3d(const GridFrame& f, const std::vector<float>& outer,
                                    const std::vector<OrientView>& views, const Orient3dParams& p) {
  if (outer.size() != f.size()) throw Error("orient3d: outer grid has the wrong size");
  if (views.size() > size_t(kMaxViews)) throw Error("orient3d: more than 64 views");
  for (const auto& v : views) {
    const cv::Size sz(v.camera.width, v.camera.height);
    if (v.mask.size() != sz || v.orient.angle.size() != sz || v.orient.confidence.size() != sz ||
        v.mask.type() != CV_8UC1 || v.orient.angle.type() != CV_32F ||
        v.orient.confidence.type() != CV_32F)
      throw Error("orient3d: view " + v.camera.view +
                  ": mask / orientation map do not match the camera's image size or type");
  }
  // Each view's smoothed map and confidence scale (~0.08 G instructions a view), one view per
  // task: alone on the chain of a re-segmenting rerun, this was one core's serial loop.
  std::vector<std::optional<ViewData>> prepared(views.size());
  tbb::parallel_for(size_t(0), views.size(), [&](size_t vi) {
    const OrientView& v = views[vi];
    // Image axes lifted into the world (col -> right, -row -> up), as the camera defines them.
    ViewData d{detail::AffineProjection(v.camera),
               v.camera.towardCamera().normalized(),
               v.camera.liftDirection(Eigen::Vector2d(1, 0)),
               -v.camera.liftDirection(Eigen::Vector2d(0, 1)),
               cv::Mat(),
               OrientMap{},
               1.0};
    const int side = int(std::lround(p.footprint * f.voxel * v.camera.scale));
    OrientMap usable = v.orient;
    if (p.border > 0) {
      cv::Mat inner;
      cv::erode(v.mask >= 128, inner,
                cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                          cv::Size(2 * p.border + 1, 2 * p.border + 1)),
                cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
      usable.confidence = v.orient.confidence.clone();
      usable.confidence.setTo(0, inner == 0);
    }
    d.smooth = smoothOrientMap(usable, side | 1);
    const int b = std::max(1, p.box);
    cv::blur(v.orient.confidence, d.mean_conf, cv::Size(b, b), cv::Point(-1, -1),
             cv::BORDER_REPLICATE);
    std::vector<float> vals;
    for (int r = 0; r < v.mask.rows; r += 2)
      for (int c = 0; c < v.mask.cols; c += 2)
        if (v.mask.at<uint8_t>(r, c) >= 128) vals.push_back(d.mean_conf.at<float>(r, c));
    if (!vals.empty()) {
      auto it = vals.begin() + long(0.99 * double(vals.size() - 1));
      std::nth_element(vals.begin(), it, vals.end());
      d.conf_scale = std::max(1e-12, double(*it));
    }
    prepared[vi] = std::move(d);
  });
  std::vector<ViewData> vd;
  vd.reserve(prepared.size());
  for (auto& d : prepared) vd.push_back(std::move(*d));

  Orient3dResult res;
  res.orientation.assign(f.size(), Eigen::Vector3f::Zero());
  res.confidence.assign(f.size(), 0.f);
  const Eigen::Vector3d centre =
      f.center(0, 0, 0) + 0.5 * f.voxel * Eigen::Vector3d(f.nx - 1, f.ny - 1, f.nz - 1);
  std::vector<std::array<size_t, 10>> counts(size_t(f.nz));  // per slice: 0..8 views, solved

  tbb::parallel_for(0, f.nz, [&](int k) {
    std::array<Eigen::Vector3d, kMaxViews> normals;
    std::array<double, kMaxViews> weights, confs;
    auto& cnt = counts[size_t(k)];
    cnt.fill(0);
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const size_t idx = f.index(i, j, k);
        if (!(outer[idx] > 0.5f)) continue;
        const Eigen::Vector3d pos = f.center(i, j, k);
        const double radial = (pos - centre).norm();
        int n = 0;
        for (size_t vi = 0; vi < views.size(); ++vi) {
          const ViewData& d = vd[vi];
          // The paper's test: the ray from the grid centre toward the voxel leaves through
          // this view's image plane, i.e. the voxel is on the side facing the camera.
          if (!((pos - centre).dot(d.toward) > p.min_facing * radial)) continue;
          const Eigen::Vector2d px = d.proj(pos);
          const int c = int(std::floor(px.x())), r = int(std::floor(px.y()));
          const cv::Mat& m = views[vi].mask;
          if (c < 0 || r < 0 || c >= m.cols || r >= m.rows || m.at<uint8_t>(r, c) < 128) continue;
          double theta;
          if (!sampleOrientation(d.smooth, px.x(), px.y(), &theta)) continue;
          // Pixel direction (cos, -sin) in (col, row) = cos*right + sin*up in the world.
          const Eigen::Vector3d v = std::cos(theta) * d.right + std::sin(theta) * d.up;
          normals[size_t(n)] = d.toward.cross(v).normalized();
          const double cm = std::max(double(d.mean_conf.at<float>(r, c)), 1e-6 * d.conf_scale);
          confs[size_t(n)] = std::min(1.0, cm / d.conf_scale);
          weights[size_t(n)] = p.weighting == Weighting::Confidence ? cm * cm
                               : p.weighting == Weighting::Paper    ? 1.0 / (cm * cm)
                                                                    : 1.0;
          ++n;
        }
        ++cnt[size_t(std::min(n, 8))];
        double q = 0;
        // Prior for ambiguous voxels: hair leads away from the middle of the volume.
        const Eigen::Vector3d prior = (pos - centre).normalized();
        const Eigen::Vector3d* pr = p.prior ? &prior : nullptr;
        Eigen::Vector3d dir =
            detail::solvePlanes(normals.data(), weights.data(), n, &q, pr, p.ambiguity);
        if (n >= 4 && dir.squaredNorm() > 0 && p.robust_rounds > 0) {
          // Wrong 2D samples (e.g. filters answering a silhouette) pull the least-squares D
          // away; reweight by how well each plane holds the current D.
          std::array<double, kMaxViews> rw;
          for (int round = 0; round < p.robust_rounds; ++round) {
            for (int t = 0; t < n; ++t) {
              const double r = normals[size_t(t)].dot(dir) / p.robust_scale;
              rw[size_t(t)] = weights[size_t(t)] / (1.0 + r * r);
            }
            const Eigen::Vector3d next =
                detail::solvePlanes(normals.data(), rw.data(), n, &q, pr, p.ambiguity);
            if (next.squaredNorm() == 0) break;
            dir = next;
          }
        }
        if (dir.squaredNorm() == 0) continue;
        if (dir.y() > 0) dir = -dir;  // D ~ -D: store the downward-pointing one
        double mc = 0;
        for (int t = 0; t < n; ++t) mc += confs[size_t(t)];
        res.orientation[idx] = dir.cast<float>();
        res.confidence[idx] = float(q * mc / n);
        ++cnt[9];
      }
  });
  for (const auto& c : counts) {
    for (int t = 0; t < 9; ++t) {
      res.by_views[t] += c[size_t(t)];
      res.outer += c[size_t(t)];
    }
    res.solved += c[9];
  }
  return res;
}

}  // namespace hairgraph
