// Strand tracking (paper 3.3.1) and smoothing (Iben et al. 2013). See README.md for how the
// printed rules are read where they leave room.
#include "trace.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "hairgraph/node.h"
#include "head_depth.h"

namespace hairgraph {

OrientationField::OrientationField(const GridSet& grids, bool with_depth) : frame_(grids.frame) {
  auto o = grids.vectors.find("orientation");
  if (o == grids.vectors.end()) throw Error("trace: the grid has no 'orientation' grid");
  if (o->second.size() != frame_.size())
    throw Error("trace: grid 'orientation' has the wrong size");
  orientation_ = o->second.data();
  auto hull = grids.scalars.find("hull");
  if (hull != grids.scalars.end() && hull->second.size() == frame_.size())
    hull_ = hull->second.data();
  auto head = grids.scalars.find("inside_head");
  if (head != grids.scalars.end() && head->second.size() == frame_.size())
    head_ = head->second.data();
  if (head_) findHeadColumns();
  auto bust = grids.scalars.find("below_bust");
  if (bust != grids.scalars.end() && bust->second.size() == frame_.size())
    bust_ = bust->second.data();
  if (with_depth) computeDepth();
}

void OrientationField::findHeadColumns() {
  const GridFrame& f = frame_;
  head_low_.assign(size_t(f.nx) * f.nz, -1);
  head_lowest_ = f.ny;
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i)
      for (int j = 0; j < f.ny; ++j)
        if (head_[f.index(i, j, k)] > 0.5f) {
          head_low_[size_t(k) * f.nx + i] = j;
          head_lowest_ = std::min(head_lowest_, j);
          break;
        }
}

bool OrientationField::orientation(const Eigen::Vector3d& p_world, Eigen::Vector3d& d) const {
  const Eigen::Vector3d v = frame_.toVoxel(p_world);
  const int i0 = static_cast<int>(std::floor(v.x()));
  const int j0 = static_cast<int>(std::floor(v.y()));
  const int k0 = static_cast<int>(std::floor(v.z()));
  const double fx = v.x() - i0, fy = v.y() - j0, fz = v.z() - k0;
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  double wsum = 0;
  for (int c = 0; c < 8; ++c) {
    const int i = i0 + (c & 1), j = j0 + ((c >> 1) & 1), k = k0 + ((c >> 2) & 1);
    if (!frame_.inside(i, j, k)) continue;
    const Eigen::Vector3d o = orientation_[frame_.index(i, j, k)].cast<double>();
    const double n2 = o.squaredNorm();
    if (!(n2 > 1e-12)) continue;  // unknown voxel: contributes nothing
    const double w =
        ((c & 1) ? fx : 1 - fx) * (((c >> 1) & 1) ? fy : 1 - fy) * (((c >> 2) & 1) ? fz : 1 - fz);
    t.noalias() += (w / n2) * (o * o.transpose());
    wsum += w;
  }
  if (!(wsum > 1e-9)) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(t);
  Eigen::Vector3d e = es.eigenvectors().col(2);
  // Two power iterations polish the closed form where eigenvalues are close.
  for (int it = 0; it < 2; ++it) {
    const Eigen::Vector3d te = t * e;
    const double n = te.norm();
    if (n > 1e-12) e = te / n;
  }
  if (!e.allFinite() || e.squaredNorm() < 0.5) return false;
  d = e;
  return true;
}

namespace {
bool nearestVoxel(const GridFrame& f, const Eigen::Vector3d& p, size_t& idx) {
  const Eigen::Vector3d v = f.toVoxel(p);
  const int i = static_cast<int>(std::lround(v.x()));
  const int j = static_cast<int>(std::lround(v.y()));
  const int k = static_cast<int>(std::lround(v.z()));
  if (!f.inside(i, j, k)) return false;
  idx = f.index(i, j, k);
  return true;
}
}  // namespace

bool OrientationField::insideHull(const Eigen::Vector3d& p_world) const {
  size_t idx;
  if (!nearestVoxel(frame_, p_world, idx)) return false;
  return !hull_ || hull_[idx] > 0.5f;
}

bool OrientationField::insideHead(const Eigen::Vector3d& p_world) const {
  size_t idx;
  if (!head_ || !nearestVoxel(frame_, p_world, idx)) return false;
  return head_[idx] > 0.5f;
}

void MaskSet::add(const Camera& camera, const cv::Mat& mask, const TriMesh* head) {
  views_.push_back(makeView(camera, mask, head, nullptr));
}

void MaskSet::addAll(const std::vector<std::pair<Camera, cv::Mat>>& views, const TriMesh* head) {
  // Each view rasterises the whole head (52 k triangles): independent work.
  std::vector<View> made(views.size());
  tbb::parallel_for(size_t(0), views.size(), [&](size_t i) {
    made[i] = makeView(views[i].first, views[i].second, head, nullptr);
  });
  for (View& v : made) views_.push_back(std::move(v));
}

void MaskSet::addAll(const std::vector<std::pair<Camera, cv::Mat>>& views,
                     const std::vector<cv::Mat>& head_depths) {
  if (head_depths.size() != views.size())
    throw Error("trace: " + std::to_string(head_depths.size()) + " head depth buffers for " +
                std::to_string(views.size()) + " masks");
  std::vector<View> made(views.size());
  tbb::parallel_for(size_t(0), views.size(), [&](size_t i) {
    made[i] = makeView(views[i].first, views[i].second, nullptr, &head_depths[i]);
  });
  for (View& v : made) views_.push_back(std::move(v));
}

MaskSet::View MaskSet::makeView(const Camera& camera, const cv::Mat& mask, const TriMesh* head,
                                const cv::Mat* head_depth) {
  if (mask.empty() || mask.type() != CV_8UC1)
    throw Error("trace: a mask must be 8-bit, one channel");
  View v;
  v.camera = camera;
  // distanceTransform measures each non-zero pixel's distance to the nearest zero: feed it
  // the not-hair pixels so that the result is the distance to the hair.
  const cv::Mat not_hair = mask == 0;
  if (cv::countNonZero(not_hair) == int(mask.total()))
    v.dist = cv::Mat(mask.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  else
    cv::distanceTransform(not_hair, v.dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  if (head_depth && !head_depth->empty()) {
    if (head_depth->size() != mask.size() || head_depth->type() != CV_32F)
      throw Error("trace: view " + camera.view +
                  ": the head depth buffer is not of the mask's size");
    v.toward = viewToward(camera);
    v.head_depth = *head_depth;
  } else if (head && head->n_faces() > 0) {
    // Depth buffer of the head (head_depth.h): the largest depth (nearest the camera) at
    // each pixel centre.
    v.toward = viewToward(camera);
    v.head_depth = headDepthBuffer(camera, *head, mask.size());
  }
  return v;
}

int MaskSet::viewsOff(const Eigen::Vector3d& p, double margin) const {
  int off = 0;
  for (const View& v : views_) {
    const Eigen::Vector2d px = v.camera.project(p);
    const int col = static_cast<int>(std::floor(px.x()));
    const int row = static_cast<int>(std::floor(px.y()));
    if (col < 0 || row < 0 || col >= v.dist.cols || row >= v.dist.rows) {
      ++off;
      continue;
    }
    // Behind the head's near surface the view cannot see the point: no evidence.
    if (!v.head_depth.empty() && p.dot(v.toward) < v.head_depth.at<float>(row, col) - margin)
      continue;
    if (v.dist.at<float>(row, col) > margin * v.camera.scale) ++off;
  }
  return off;
}

namespace {
// Felzenszwalb & Huttenlocher's exact 1D squared distance transform: d[q] = min_r (q - r)^2 +
// f[r] over n samples (f 0 on sources, large elsewhere); v, z are scratch of n and n + 1.
void edt1d(const double* f, double* d, int n, std::vector<int>& v, std::vector<double>& z) {
  const double inf = std::numeric_limits<double>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -inf;
  z[1] = inf;
  for (int q = 1; q < n; ++q) {
    double s;
    for (;;) {
      const int r = v[k];
      s = ((f[q] + double(q) * q) - (f[r] + double(r) * r)) / (2.0 * (q - r));
      if (s > z[k]) break;
      --k;  // z[0] = -inf ends this at k = 0
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = double(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}
}  // namespace

void OrientationField::computeDepth() {
  const GridFrame& f = frame_;
  depth_.assign(f.size(), 0.0f);
  if (!hull_) return;  // no hull, no layer to measure: depth 0 everywhere (test off)
  // Sources: not in the hull, or in the head. A large finite value stands for "far" so
  // that the parabola arithmetic stays finite.
  const double far = 1e12;
  auto source = [&](size_t idx) { return !(hull_[idx] > 0.5f) || (head_ && head_[idx] > 0.5f); };
  const int n = std::max(f.nx, f.nz);
  // Each horizontal slice on its own (both cores: trace is on a re-segmenting rerun's chain).
  tbb::parallel_for(tbb::blocked_range<int>(0, f.ny), [&](const tbb::blocked_range<int>& r) {
    std::vector<double> a(n), b(n), col(size_t(f.nx) * f.nz);
    std::vector<int> v(n);
    std::vector<double> z(n + 1);
    for (int j = r.begin(); j < r.end(); ++j) {
      // Along x for every z row, then along z for every x column: the squared distance.
      for (int k = 0; k < f.nz; ++k) {
        for (int i = 0; i < f.nx; ++i) a[i] = source(f.index(i, j, k)) ? 0.0 : far;
        edt1d(a.data(), b.data(), f.nx, v, z);
        for (int i = 0; i < f.nx; ++i) col[size_t(k) * f.nx + i] = b[i];
      }
      for (int i = 0; i < f.nx; ++i) {
        for (int k = 0; k < f.nz; ++k) a[k] = col[size_t(k) * f.nx + i];
        edt1d(a.data(), b.data(), f.nz, v, z);
        for (int k = 0; k < f.nz; ++k)
          depth_[f.index(i, j, k)] = float(std::sqrt(std::min(b[k], far)));
      }
    }
  });
  // Outside the grid counts as a source, so the slice border is at most its distance.
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const float border = float(1 + std::min({i, k, f.nx - 1 - i, f.nz - 1 - k}));
        float& d = depth_[f.index(i, j, k)];
        d = std::min(d, border);
      }
  // The column: hull voxels above, up to the first source (or the grid's top).
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i) {
      int run = 0;
      for (int j = f.ny - 1; j >= 0; --j) {
        const size_t idx = f.index(i, j, k);
        run = source(idx) ? 0 : run + 1;
        depth_[idx] = std::min(depth_[idx], float(run));
      }
    }
  // Hull voxels below each voxel in its column, down to the first one outside the hull (the
  // head does not end the run: hair lies on it).
  below_.assign(f.size(), 0.0f);
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i) {
      int run = 0;  // hull voxels strictly below j
      for (int j = 0; j < f.ny; ++j) {
        const size_t idx = f.index(i, j, k);
        below_[idx] = float(run);
        run = hull_[idx] > 0.5f ? run + 1 : 0;
      }
    }
}

double OrientationField::hullBelow(const Eigen::Vector3d& p_world) const {
  if (depth_.empty()) throw Error("trace: hullBelow needs OrientationField(grids, true)");
  size_t idx;
  if (!nearestVoxel(frame_, p_world, idx)) return 0.0;
  return below_.empty() ? 0.0 : below_[idx];
}

bool OrientationField::clearOfHead(const Eigen::Vector3d& p_world) const {
  if (depth_.empty()) throw Error("trace: clearOfHead needs OrientationField(grids, true)");
  size_t col;
  int j;
  if (!hull_ || !head_ || !nearestColumn(p_world, col, &j)) return false;
  // Below the head's lowest slice every head voxel of a column lies above: clear only where
  // the column holds no head at all.
  return j < head_lowest_ && head_low_[col] < 0;
}

bool OrientationField::nearestColumn(const Eigen::Vector3d& p_world, size_t& col, int* j) const {
  size_t idx;
  if (!nearestVoxel(frame_, p_world, idx)) return false;
  const Eigen::Vector3i c = frame_.coords(idx);
  col = size_t(c.z()) * frame_.nx + c.x();
  if (j) *j = c.y();
  return true;
}

bool OrientationField::unsupported(const Eigen::Vector3d& p_world, double rise, double gap) const {
  size_t col;
  if (!head_ || head_lowest_ >= frame_.ny || !nearestColumn(p_world, col)) return false;
  // Heights continuous in p (not the nearest voxel's), so that a shift of the grid moves the
  // zone's edges by no more than it moves the hair.
  const double j = frame_.toVoxel(p_world).y();
  if (j > head_lowest_ + rise) return false;
  // Over the head, the head holds the hair; under its overhang (the jaw, the chin) it does not.
  if (head_low_[col] >= 0 && head_low_[col] <= j) return false;
  const int top = body_top_.empty() ? -1 : body_top_[col];
  return top < 0 || j - top > gap;
}

size_t OrientationField::markBody(double rise, int grow) {
  const GridFrame& f = frame_;
  body_.assign(f.size(), 0);
  if (!head_) return 0;
  const std::vector<int>& low = head_low_;
  const int lowest = head_lowest_;
  if (lowest <= 0 || lowest >= f.ny) return 0;  // no head, or its cut below the grid
  // The cut is the head mesh's only where the hull goes on below it: inside_head is marked
  // in the hull only, so on short hair the head's lowest slice is the hull's bottom. At
  // least half the head voxels of that slice need `rise` hull voxels under them.
  size_t cut = 0, deep = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i) {
      if (low[size_t(k) * f.nx + i] != lowest) continue;
      ++cut;
      int run = 0;
      for (int j = lowest - 1; j >= 0 && hull_ && hull_[f.index(i, j, k)] > 0.5f; --j) ++run;
      deep += !hull_ || run >= rise;
    }
  if (2 * deep < cut) return 0;
  // The neck's columns: the body's top is their lowest head voxel.
  std::vector<int> top(low.size(), -1);
  for (size_t c = 0; c < low.size(); ++c)
    if (low[c] >= 0 && low[c] <= lowest + rise) top[c] = low[c];
  // Grown within the slice: a new column takes the lowest top of the neck columns near it.
  std::vector<int> grown = top;
  const int g = std::max(0, grow);
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i) {
      const size_t c = size_t(k) * f.nx + i;
      if (top[c] < 0) continue;
      for (int dk = -g; dk <= g; ++dk)
        for (int di = -g; di <= g; ++di) {
          const int ii = i + di, kk = k + dk;
          if (di * di + dk * dk > g * g || ii < 0 || kk < 0 || ii >= f.nx || kk >= f.nz) continue;
          const size_t n = size_t(kk) * f.nx + ii;
          if (top[n] >= 0) continue;  // a neck column keeps its own top
          grown[n] = grown[n] < 0 ? top[c] : std::min(grown[n], top[c]);
        }
    }
  size_t count = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i) {
      const int t = grown[size_t(k) * f.nx + i];
      for (int j = 0; j < t; ++j) {
        body_[f.index(i, j, k)] = 1;
        ++count;
      }
    }
  findBodyTop();
  return count;
}

size_t OrientationField::markBust() {
  const GridFrame& f = frame_;
  if (!bust_) throw Error("trace: the grid has no 'below_bust' grid (diffuse version 5 writes it)");
  if (body_.size() != f.size()) body_.assign(f.size(), 0);
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i) {
      const int low = head_low_.empty() ? -1 : head_low_[size_t(k) * f.nx + i];
      for (int j = 0; j < f.ny && (low < 0 || j < low); ++j) {
        const size_t idx = f.index(i, j, k);
        if (bust_[idx] > 0.5f) body_[idx] = 1;
      }
    }
  size_t total = 0;
  for (unsigned char b : body_) total += b;
  findBodyTop();
  return total;
}

void OrientationField::findBodyTop() {
  const GridFrame& f = frame_;
  body_top_.assign(size_t(f.nx) * f.nz, -1);
  if (body_.size() != f.size()) return;
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i)
      for (int j = f.ny - 1; j >= 0; --j)
        if (body_[f.index(i, j, k)]) {
          body_top_[size_t(k) * f.nx + i] = j;
          break;
        }
}

int OrientationField::bodyTop(const Eigen::Vector3d& p_world) const {
  size_t col;
  if (body_top_.empty() || !nearestColumn(p_world, col)) return -1;
  return body_top_[col];
}

bool OrientationField::bodyDownhill(const Eigen::Vector3d& p_world, Eigen::Vector3d& dir) const {
  const GridFrame& f = frame_;
  if (body_top_.empty()) return false;
  const Eigen::Vector3d v = f.toVoxel(p_world);
  const int i = int(std::lround(v.x())), k = int(std::lround(v.z()));
  if (i < 0 || k < 0 || i >= f.nx || k >= f.nz) return false;
  const int h = body_top_[size_t(k) * f.nx + i];
  if (h < 0) return false;
  // A neighbour without body (or off the grid) is the body's edge: a drop.
  auto top = [&](int a, int b) {
    if (a < 0 || b < 0 || a >= f.nx || b >= f.nz) return double(h - 2);
    const int t = body_top_[size_t(b) * f.nx + a];
    return t < 0 ? double(h - 2) : double(t);
  };
  // Sobel-like: central differences averaged over the neighbouring rows, less voxel noise.
  double gx = 0, gz = 0;
  for (int o = -1; o <= 1; ++o) {
    const double w = o == 0 ? 2 : 1;
    gx += w * (top(i + 1, k + o) - top(i - 1, k + o));
    gz += w * (top(i + o, k + 1) - top(i + o, k - 1));
  }
  const Eigen::Vector3d g(-gx, 0, -gz);
  if (g.squaredNorm() < 1e-6) return false;
  dir = g.normalized();
  return true;
}

bool OrientationField::inBody(const Eigen::Vector3d& p_world) const {
  size_t idx;
  if (body_.empty() || !nearestVoxel(frame_, p_world, idx)) return false;
  return body_[idx] != 0;
}

double OrientationField::depth(const Eigen::Vector3d& p_world) const {
  if (depth_.empty()) throw Error("trace: the depth test needs OrientationField(grids, true)");
  size_t idx;
  if (!nearestVoxel(frame_, p_world, idx)) return 0.0;
  return depth_[idx];
}

Eigen::Vector3d bentNormal(const Eigen::Vector3d& n_in, double bend_deg) {
  const double len = n_in.norm();
  if (!(len > 1e-12)) return Eigen::Vector3d(0, -1, 0);
  const Eigen::Vector3d n = n_in / len;
  Eigen::Vector3d axis = n.cross(Eigen::Vector3d(0, -1, 0));
  const double s = axis.norm();
  if (s < 1e-9) return n;  // normal along Y: no bending direction
  axis /= s;
  // Rodrigues; a positive angle about n x g turns n toward g.
  const double a = bend_deg * M_PI / 180.0;
  return (n * std::cos(a) + axis.cross(n) * std::sin(a) + axis * axis.dot(n) * (1 - std::cos(a)))
      .normalized();
}

double layerAbove(const OrientationField& field, const Eigen::Vector3d& p, const Eigen::Vector3d& u,
                  double limit) {
  const double voxel = field.frame().voxel;
  for (double s = 0; s < limit; s += 0.25)
    if (!field.insideHull(p + s * voxel * u)) return s;
  return limit;
}

namespace {
double polylineLength(const std::vector<Eigen::Vector3f>& s) {
  double l = 0;
  for (size_t k = 1; k < s.size(); ++k) l += (s[k] - s[k - 1]).norm();
  return l;
}

/// d with its elevation off the plane normal to the unit n at most the angle whose sine is
/// sin_max, its azimuth kept (that of `fallback` where d is along n).
Eigen::Vector3d capElevation(const Eigen::Vector3d& d, const Eigen::Vector3d& n, double sin_max,
                             const Eigen::Vector3d& fallback) {
  const double up = d.dot(n);
  if (up <= sin_max) return d;
  Eigen::Vector3d t = d - up * n;
  if (t.squaredNorm() < 1e-12) t = fallback - fallback.dot(n) * n;
  if (t.squaredNorm() < 1e-12) return d;
  return (std::sqrt(1 - sin_max * sin_max) * t.normalized() + sin_max * n).normalized();
}
}  // namespace

namespace {
TraceStop traceOnce(const OrientationField& field, const Eigen::Vector3d& p0,
                    const Eigen::Vector3d& n, const TraceParams& params,
                    std::vector<Eigen::Vector3f>& out, UncertainCause* cause, const MaskSet* masks,
                    bool* fell, bool* draped_out) {
  const double voxel = field.frame().voxel;
  const double delta = params.step * voxel;
  const double cos_max = std::cos(params.theta_max_deg * M_PI / 180.0);
  const size_t max_steps =
      std::max<size_t>(1, static_cast<size_t>(std::ceil(params.max_length / params.step)));
  const int max_score = std::max(1, params.max_score);
  const bool mask_test = masks && !masks->empty() && params.mask_views > 0;
  const double margin = params.mask_margin * voxel;
  const bool depth_test = params.depth_max > 0;
  const double cos_slide = std::cos(params.slide_max_deg * M_PI / 180.0);
  const bool hang_test = params.hang_deg > 0;
  const double cos_hang = std::cos(params.hang_deg * M_PI / 180.0);

  const Eigen::Vector3d bent = bentNormal(n, params.bend_deg);
  out.clear();
  out.reserve(std::min<size_t>(max_steps + 1, 512));
  out.push_back(p0.cast<float>());

  Eigen::Vector3d p = p0;
  Eigen::Vector3d d_prev = bent;  // d_{-1}; later: the direction of the last step taken
  // Layer start (ours): where the hull's layer above the root is thin, d_{-1} and every step
  // of the first layer_ahead voxels keep at most atan(thickness / layer_ahead) off the scalp,
  // so that the strand does not climb out of the layer before the field can carry it.
  double cap_sin = 1, cap_len = 0, walked = 0;
  const Eigen::Vector3d nu = n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : bent;
  if (params.layer_thin > 0 && params.layer_ahead > 0) {
    const double t = layerAbove(field, p0, nu, params.layer_thin);
    if (t > 0 && t < params.layer_thin) {
      cap_sin = std::sin(std::atan(t / params.layer_ahead));
      cap_len = params.layer_ahead * voxel;
      d_prev = capElevation(bent, nu, cap_sin, bent);
    }
  }
  int score = max_score;
  bool any_certain = false;
  bool left_head = !field.insideHead(p0);
  TraceStop why = TraceStop::MaxLength;
  int slides = 0;  // steps pushed back into the hair layer (depth slide)
  int drapes = 0;  // steps slid down the body's top (drape)
  bool draped = false;
  Eigen::Vector3d drape_dir(0, 0, 0);            // the last drape step's heading
  double off_edge = 0;                           // voxels gone outward past the body's edge
  UncertainCause streak = UncertainCause::None;  // what began the current uncertain run
  const Eigen::Vector3d down(0, -1, 0);
  bool falling = false;  // the fall: straight down, the field no longer read
  // The drape: hair lying on the shoulders slides down the body's top instead of ending
  // there, one step horizontally down its slope, lowered to one voxel above it (where the
  // slope drops away), and falls past its edge. A displacement, not a new heading (the field still
  // points into the body, so the next step drapes again). 1: draped, 2: ended by the masks,
  // 0: no drape here (no slope, budget spent, or it would leave the hull).
  auto drape = [&](const Eigen::Vector3d& next) {
    Eigen::Vector3d g;
    if (drapes >= params.drape_steps || !(field.bodyDownhill(p, g) || field.bodyDownhill(next, g)))
      return 0;
    Eigen::Vector3d q = p + delta * g;
    const int top = field.bodyTop(q);
    if (top >= 0) {
      const double above = field.frame().origin.y() + voxel * (top + 1);
      q.y() = std::min(q.y(), above);
    }
    if (field.inBody(q) || !field.insideHull(q) || field.insideHead(q)) return 0;
    if (mask_test && masks->viewsOff(q, margin) >= params.mask_views) return 2;
    ++drapes;
    draped = true;
    drape_dir = g;
    if (top < 0) falling = true;  // past the body's edge: the hair hangs
    p = q;
    out.push_back(p.cast<float>());
    return 1;
  };
  for (size_t i = 0; i < max_steps; ++i) {
    if (falling) {
      // Past the body's edge a draped strand first goes on outward at 45 deg (drape_out).
      const bool out45 = draped && off_edge < params.drape_out;
      const Eigen::Vector3d fall_dir =
          out45 ? Eigen::Vector3d((drape_dir + down).normalized()) : down;
      if (out45) off_edge += params.step / std::sqrt(2.0);
      const Eigen::Vector3d next = p + delta * fall_dir;
      if (!field.insideHull(next) || field.insideHead(next)) {
        why = TraceStop::Fell;
        break;
      }
      if (mask_test && masks->viewsOff(next, margin) >= params.mask_views) {
        why = TraceStop::Masks;
        break;
      }
      p = next;
      out.push_back(p.cast<float>());
      continue;
    }
    // Rule 1 (and the optional head test): outside => uncertain, whatever rule 4 says.
    UncertainCause now = UncertainCause::None;
    if (!field.insideHull(p)) now = UncertainCause::OutsideHull;
    if (params.head_is_outside) {
      const bool in_head = field.insideHead(p);
      if (!in_head)
        left_head = true;
      else if (left_head && now == UncertainCause::None)
        now = UncertainCause::Head;
    }
    Eigen::Vector3d dp;
    bool certain = false;
    if (field.orientation(p, dp)) {
      double c = dp.dot(d_prev);
      if (c < 0) {  // rule 2
        dp = -dp;
        c = -c;
      }
      certain = c >= cos_max;  // rules 3 and 4: arccos(c) <= theta_max
      if (!certain && now == UncertainCause::None) now = UncertainCause::SharpTurn;
    } else if (now == UncertainCause::None) {
      now = UncertainCause::NoField;
    }
    if (now != UncertainCause::None) certain = false;
    // Rules 5 and 6.
    Eigen::Vector3d dir;
    if (certain) {
      score = max_score;
      dir = dp;
      any_certain = true;
      streak = UncertainCause::None;
    } else {
      dir = d_prev;
      if (streak == UncertainCause::None) streak = now;
    }
    if (walked < cap_len) dir = capElevation(dir, nu, cap_sin, d_prev);
    Eigen::Vector3d next = p + delta * dir;
    if (depth_test && slides < params.slide_max_steps && field.depth(next) > params.depth_max) {
      // Slide: move the step's end down the depth gradient until it is back in the layer.
      Eigen::Vector3d q = next;
      for (int it = 0; it < 8 && field.depth(q) > params.depth_max; ++it) {
        // The gradient within the slice only: hair slides over the body, not back up.
        const Eigen::Vector3d ex(voxel, 0, 0), ez(0, 0, voxel);
        const Eigen::Vector3d g(field.depth(q + ex) - field.depth(q - ex), 0,
                                field.depth(q + ez) - field.depth(q - ez));
        if (g.squaredNorm() < 1e-12) break;
        q -= g.normalized() * std::max(0.5, field.depth(q) - params.depth_max) * voxel;
      }
      const Eigen::Vector3d slid = q - p;
      if (field.depth(q) <= params.depth_max && slid.norm() > 1e-9 &&
          slid.normalized().dot(dir) >= cos_slide && field.hullBelow(q) >= params.slide_below) {
        // A displacement, not a new heading: the strand keeps following the field.
        ++slides;
        next = p + delta * slid.normalized();
        if (field.depth(next) > params.depth_max) next = q;
      }
    }
    // Hang test: beside the neck, below the jaw and clear of the shoulders nothing holds hair
    // up, so it hangs; a near-horizontal heading there runs through the hull's solid block
    // (the field's heading, not a slide's displacement).
    if (hang_test && -dir.normalized().y() < cos_hang &&
        field.unsupported(next, params.hang_rise, params.hang_gap)) {
      why = TraceStop::Hang;
      break;
    }
    // Body test: the body below the neck, which the head mesh does not reach, is not hair.
    if (params.body_test && field.inBody(next)) {
      const int r = drape(next);
      if (r == 1) continue;
      why = r == 2 ? TraceStop::Masks : TraceStop::Body;
      break;
    }
    // Mask test: a point seen off the hair by enough views is not hair, whatever the hull.
    if (mask_test && masks->viewsOff(next, margin) >= params.mask_views) {
      why = TraceStop::Masks;
      break;
    }
    // Depth test: hair is a layer; a point deep inside a solid slice of the hull is not hair.
    if (depth_test && field.depth(next) > params.depth_max) {
      // Just above the body the hull is solid too (hair over the shoulders): drape there.
      if (params.drape_gap > 0) {
        const int top = field.bodyTop(next);
        const double j = field.frame().toVoxel(next).y();
        if (top >= 0 && j - top <= params.drape_gap) {
          const int r = drape(next);
          if (r == 1) continue;
          if (r == 2) {
            why = TraceStop::Masks;
            break;
          }
        }
      }
      // The fall: clear of the head, with the hull going on far below, the hair hangs over a
      // body the hull cannot see; it falls straight down from p instead of ending here.
      const Eigen::Vector3d drop = p + delta * down;
      if (!(params.fall_below > 0 && field.clearOfHead(next) &&
            field.hullBelow(p) >= params.fall_below && field.insideHull(drop))) {
        why = TraceStop::Depth;
        break;
      }
      falling = true;
      if (mask_test && masks->viewsOff(drop, margin) >= params.mask_views) {
        why = TraceStop::Masks;
        break;
      }
      p = drop;
      out.push_back(p.cast<float>());
      continue;
    }
    walked += (next - p).norm();
    p = next;
    out.push_back(p.cast<float>());
    d_prev = dir;
    // Rule 7.
    if (--score <= 0) {
      why = TraceStop::Score;
      break;
    }
  }
  if (fell) *fell = falling;
  if (draped_out) *draped_out = draped;
  if (cause) *cause = why == TraceStop::Score ? streak : UncertainCause::None;
  if (!any_certain || out.size() < 2) {
    // No valid step: a short guide along the bent normal, so that the vertex has a strand.
    out.resize(1);
    out.push_back((p0 + delta * bent).cast<float>());
    return TraceStop::Fallback;
  }
  return why;
}
}  // namespace

TraceStop traceStrand(const OrientationField& field, const Eigen::Vector3d& p0,
                      const Eigen::Vector3d& n, const TraceParams& params,
                      std::vector<Eigen::Vector3f>& out, UncertainCause* cause,
                      const MaskSet* masks, bool* fell, bool* draped) {
  if (!(params.layer_thin > 0 && params.layer_retry > 0))
    return traceOnce(field, p0, n, params, out, cause, masks, fell, draped);
  // Layer retry: the paper's start first; the layer start only where that strand is a stub
  // (it climbed out of a thin layer at once), so strands the paper's start carries keep
  // their paper shape, and their length.
  TraceParams paper = params;
  paper.layer_thin = 0;
  const TraceStop why = traceOnce(field, p0, n, paper, out, cause, masks, fell, draped);
  if (polylineLength(out) >= params.layer_retry * field.frame().voxel) return why;
  // A root whose layer is not thin would get the paper's start again: no second trace.
  if (n.norm() > 1e-12) {
    const double t = layerAbove(field, p0, n.normalized(), params.layer_thin);
    if (!(t > 0 && t < params.layer_thin)) return why;
  }
  return traceOnce(field, p0, n, params, out, cause, masks, fell, draped);
}

void smoothStrand(std::vector<Eigen::Vector3f>& pts, int iterations, double alpha) {
  const size_t n = pts.size();
  if (n < 3 || iterations <= 0 || !(alpha > 0)) return;
  thread_local std::vector<Eigen::Vector3d> e;
  e.resize(n - 1);
  double l = 0;
  for (size_t k = 0; k + 1 < n; ++k) {
    e[k] = (pts[k + 1] - pts[k]).cast<double>();
    l += e[k].norm();
  }
  l /= double(n - 1);
  const double beta = std::min(1.0, 1.0 - std::exp(-l / alpha));
  const double a = 1.0 - beta;
  const size_t m = n - 1;
  // d_k = 2(1-b) d_{k-1} - (1-b)^2 d_{k-2} + b^2 e_k, started in its steady state for e_0.
  auto pass = [&](bool backward) {
    const size_t first = backward ? m - 1 : 0;
    Eigen::Vector3d d1 = e[first], d2 = e[first];
    for (size_t s = 0; s < m; ++s) {
      const size_t k = backward ? m - 1 - s : s;
      const Eigen::Vector3d d = 2 * a * d1 - a * a * d2 + beta * beta * e[k];
      d2 = d1;
      d1 = d;
      e[k] = d;
    }
  };
  for (int it = 0; it < iterations; ++it) {
    pass(false);
    pass(true);  // the backward pass cancels the forward pass's lag (zero phase)
  }
  Eigen::Vector3d p = pts[0].cast<double>();  // the root stays where it is
  for (size_t k = 0; k < m; ++k) {
    p += e[k];
    pts[k + 1] = p.cast<float>();
  }
}

Strands traceStrands(const OrientationField& field, const std::vector<Eigen::Vector3d>& roots,
                     const std::vector<Eigen::Vector3d>& normals, const TraceParams& params,
                     TraceStats* stats, const MaskSet* masks) {
  if (roots.size() != normals.size()) throw Error("trace: roots and normals differ in count");
  const size_t n = roots.size();
  std::vector<std::vector<Eigen::Vector3f>> lines(n);
  std::vector<TraceStop> why(n);
  std::vector<UncertainCause> cause(n, UncertainCause::None);
  std::vector<unsigned char> fell(n, 0), draped(n, 0);
  const double alpha = params.smooth_alpha * field.frame().voxel;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      bool f = false, dr = false;
      why[i] =
          traceStrand(field, roots[i], normals[i], params, lines[i], &cause[i], masks, &f, &dr);
      fell[i] = f;
      draped[i] = dr;
      smoothStrand(lines[i], params.smooth_iterations, alpha);
    }
  });
  Strands s;
  size_t total = 0;
  for (const auto& l : lines) total += l.size();
  s.points.reserve(total);
  s.offsets.reserve(n + 1);
  for (const auto& l : lines) s.add(l);
  if (stats) {
    *stats = TraceStats{};
    stats->strands = n;
    stats->points = total;
    double sum = 0;
    for (size_t i = 0; i < n; ++i) {
      if (why[i] == TraceStop::Score) ++stats->stopped_by_score;
      if (why[i] == TraceStop::MaxLength) ++stats->stopped_by_length;
      if (why[i] == TraceStop::Fallback) ++stats->fallback;
      if (why[i] == TraceStop::Masks) ++stats->stopped_by_masks;
      if (why[i] == TraceStop::Depth) ++stats->stopped_by_depth;
      if (why[i] == TraceStop::Fell) ++stats->stopped_by_fall;
      if (why[i] == TraceStop::Body) ++stats->stopped_by_body;
      if (why[i] == TraceStop::Hang) ++stats->stopped_by_hang;
      stats->fell += fell[i];
      stats->draped += draped[i];
      if (why[i] == TraceStop::Score) {
        stats->ended_outside_hull += cause[i] == UncertainCause::OutsideHull;
        stats->ended_in_head += cause[i] == UncertainCause::Head;
        stats->ended_by_turn += cause[i] == UncertainCause::SharpTurn;
        stats->ended_without_field += cause[i] == UncertainCause::NoField;
      }
      if (!field.insideHull(roots[i])) ++stats->roots_outside_hull;
      const double len = polylineLength(lines[i]);
      sum += len;
      stats->max_length = std::max(stats->max_length, len);
    }
    stats->mean_length = n ? sum / n : 0;
  }
  return s;
}

}  // namespace hairgraph
