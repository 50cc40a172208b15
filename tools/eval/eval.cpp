// Metrics of hairgraph-eval.
#include "eval.h"
#include "hairgraph/paths.h"

#include "hairgraph/camera.h"
#include "hairgraph/hairio.h"
#include "hairgraph/image.h"
#include "hairgraph/landmarks.h"
#include "hairgraph/node.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <sstream>
#include <unordered_map>

namespace hairgraph::eval {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;

// ------------------------------------------------------------------ oriented points

OrientedPoints resample(const Strands& s, double h) {
  OrientedPoints out;
  if (!(h > 0)) throw Error("resample: spacing must be positive");
  for (size_t i = 0; i < s.count(); ++i) {
    const Eigen::Vector3f* q = s.strand(i);
    const size_t n = s.size(i);
    if (n < 2) continue;
    double next = 0;  // arc length of the next sample
    double base = 0;  // arc length at the start of segment k
    for (size_t k = 0; k + 1 < n; ++k) {
      const Eigen::Vector3d a = q[k].cast<double>(), b = q[k + 1].cast<double>();
      const double len = (b - a).norm();
      if (len <= 0) continue;
      const Eigen::Vector3f t = ((b - a) / len).cast<float>();
      // Samples with arc length in [base, base+len) belong to this segment; the strand's end
      // point belongs to the last one (tol absorbs rounding of exact multiples).
      const bool last = k + 2 == n;
      const double tol = 1e-4 * h;
      while (next < base + len - tol || (last && next <= base + len + tol)) {
        out.p.push_back((a + (b - a) * ((next - base) / len)).cast<float>());
        out.t.push_back(t);
        next += h;
      }
      base += len;
    }
  }
  return out;
}

struct PointIndex::Impl {
  double cell = 1;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();
  int nx = 0, ny = 0, nz = 0;
  std::vector<uint32_t> start;        // per cell: first sorted point; size cells+1
  std::vector<Eigen::Vector3f> p, t;  // sorted by cell
  std::vector<uint32_t> orig, where;  // sorted -> original index and back
  float d2 = 0;

  bool cellOf(const Eigen::Vector3f& q, int& x, int& y, int& z) const {
    x = int(std::floor((q.x() - lo.x()) / cell));
    y = int(std::floor((q.y() - lo.y()) / cell));
    z = int(std::floor((q.z() - lo.z()) / cell));
    return x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz;
  }
  size_t id(int x, int y, int z) const { return (size_t(z) * ny + y) * nx + x; }
  bool test(uint32_t i, const Eigen::Vector3f& q, const Eigen::Vector3f& tq, float ca) const {
    return (p[i] - q).squaredNorm() <= d2 && std::abs(t[i].dot(tq)) >= ca;
  }
};

PointIndex::PointIndex(const OrientedPoints& pts, double dist) : impl_(std::make_shared<Impl>()) {
  if (!(dist > 0)) throw Error("PointIndex: distance must be positive");
  Impl& m = *impl_;
  m.d2 = float(dist * dist);
  if (pts.size() == 0) return;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& q : pts.p) {
    lo = lo.cwiseMin(q.cast<double>());
    hi = hi.cwiseMax(q.cast<double>());
  }
  // A dense cell array over the points' box; cells no smaller than the distance (so the
  // 27 cells around a query hold every point within it) and at most ~16M of them.
  const Eigen::Vector3d ext = hi - lo + Eigen::Vector3d::Constant(1e-6);
  m.cell = std::max(dist, std::cbrt(ext.prod() / 16e6));
  m.lo = lo;
  m.nx = int(ext.x() / m.cell) + 1;
  m.ny = int(ext.y() / m.cell) + 1;
  m.nz = int(ext.z() / m.cell) + 1;
  const size_t cells = size_t(m.nx) * m.ny * m.nz;
  std::vector<uint32_t> cid(pts.size());
  m.start.assign(cells + 1, 0);
  for (size_t i = 0; i < pts.size(); ++i) {
    int x, y, z;
    m.cellOf(pts.p[i], x, y, z);
    x = std::clamp(x, 0, m.nx - 1);
    y = std::clamp(y, 0, m.ny - 1);
    z = std::clamp(z, 0, m.nz - 1);
    cid[i] = uint32_t(m.id(x, y, z));
    ++m.start[cid[i] + 1];
  }
  for (size_t c = 0; c < cells; ++c) m.start[c + 1] += m.start[c];
  std::vector<uint32_t> fill(m.start.begin(), m.start.end() - 1);
  m.p.resize(pts.size());
  m.t.resize(pts.size());
  m.orig.resize(pts.size());
  m.where.resize(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const uint32_t k = fill[cid[i]]++;
    m.p[k] = pts.p[i];
    m.t[k] = pts.t[i];
    m.orig[k] = uint32_t(i);
    m.where[i] = k;
  }
}

bool PointIndex::hasMatch(const Eigen::Vector3f& q, const Eigen::Vector3f& tq,
                          double cos_angle) const {
  int64_t hint = -1;
  return hasMatch(q, tq, cos_angle, hint);
}

bool PointIndex::hasMatch(const Eigen::Vector3f& q, const Eigen::Vector3f& tq, double cos_angle,
                          int64_t& hint) const {
  const Impl& m = *impl_;
  if (m.p.empty()) return false;
  const float ca = float(cos_angle);
  // Consecutive queries along a strand usually match consecutive points of one partner
  // strand: try the last partner's neighbours (in the original order) first.
  if (hint >= 0) {
    const int64_t o = m.orig[size_t(hint)];
    for (int64_t d : {0, 1, -1, 2, -2}) {
      const int64_t j = o + d;
      if (j < 0 || j >= int64_t(m.orig.size())) continue;
      const uint32_t k = m.where[size_t(j)];
      if (m.test(k, q, tq, ca)) {
        hint = k;
        return true;
      }
    }
  }
  int cx, cy, cz;
  m.cellOf(q, cx, cy, cz);
  auto scan = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= m.nx || y >= m.ny || z >= m.nz) return false;
    const size_t c = m.id(x, y, z);
    for (uint32_t i = m.start[c]; i < m.start[c + 1]; ++i)
      if (m.test(i, q, tq, ca)) {
        hint = i;
        return true;
      }
    return false;
  };
  if (scan(cx, cy, cz)) return true;  // own cell first
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if ((dx || dy || dz) && scan(cx + dx, cy + dy, cz + dz)) return true;
  hint = -1;
  return false;
}

double matchedFraction(const OrientedPoints& query, const OrientedPoints& ref, double dist,
                       double angle_deg) {
  if (query.size() == 0) return 0.0;
  if (ref.size() == 0) return 0.0;
  const PointIndex index(ref, dist);
  // Angles are compared as cosines; a hair below the threshold keeps exact 0-deg matches.
  const double ca = std::cos(angle_deg * kDeg) - 1e-7;
  const size_t hits = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, query.size(), 8192), size_t(0),
      [&](const tbb::blocked_range<size_t>& r, size_t acc) {
        int64_t hint = -1;
        for (size_t i = r.begin(); i < r.end(); ++i)
          acc += index.hasMatch(query.p[i], query.t[i], ca, hint);
        return acc;
      },
      std::plus<size_t>());
  return double(hits) / double(query.size());
}

std::vector<Threshold> defaultThresholds() { return {{0.2, 20}, {0.5, 30}, {1.0, 45}}; }

std::vector<PrScore> precisionRecall(const OrientedPoints& result, const OrientedPoints& recall_set,
                                     const OrientedPoints& truth,
                                     const std::vector<Threshold>& th) {
  std::vector<PrScore> out;
  for (const auto& t : th) {
    PrScore s;
    s.th = t;
    s.precision = matchedFraction(result, truth, t.dist_cm, t.angle_deg);
    s.recall = matchedFraction(truth, recall_set, t.dist_cm, t.angle_deg);
    s.f1 = s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0;
    out.push_back(s);
  }
  return out;
}

// ------------------------------------------------------------------ HairWorks interpolation

Strands interpolateGuides(const Strands& guides, const TriMesh& growth, size_t count, unsigned seed,
                          bool include_guides, int points) {
  if (guides.count() != growth.n_vertices())
    throw Error(
        "interpolation needs one guide per growth-mesh vertex: " + std::to_string(guides.count()) +
        " guides, " + std::to_string(growth.n_vertices()) + " vertices");
  if (points < 2) throw Error("interpolation needs at least 2 points per strand");
  // Evenly by normalised arc length, as the export node resamples (a guide of no length stays
  // on its root: a stub of length 0).
  std::vector<std::vector<Eigen::Vector3f>> g(guides.count());
  for (size_t i = 0; i < guides.count(); ++i) {
    g[i] = resamplePolyline(guides.strand(i), guides.size(i), points, Eigen::Vector3f::Zero(), 0.f);
    if (g[i].empty()) g[i].assign(size_t(points), Eigen::Vector3f::Zero());
  }
  Strands out;
  if (include_guides)
    for (const auto& s : g) out.add(s);
  std::vector<std::array<int, 3>> tri;
  std::vector<double> area;
  double total = 0;
  for (auto f : growth.faces()) {
    std::array<int, 3> v{};
    int k = 0;
    for (auto fv : growth.fv_range(f))
      if (k < 3) v[size_t(k++)] = fv.idx();
    if (k != 3) continue;
    const auto& a = growth.point(growth.vertex_handle(unsigned(v[0])));
    const auto& b = growth.point(growth.vertex_handle(unsigned(v[1])));
    const auto& c = growth.point(growth.vertex_handle(unsigned(v[2])));
    const double ar = 0.5 * ((b - a) % (c - a)).norm();
    tri.push_back(v);
    area.push_back(ar);
    total += ar;
  }
  if (tri.empty() || total <= 0 || count == 0) return out;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<Eigen::Vector3f> pts(static_cast<size_t>(points));
  for (size_t f = 0; f < tri.size(); ++f) {
    // Expected count area/total * count, rounded at random so the total is right on average.
    const double want = double(count) * area[f] / total;
    const size_t n = size_t(want) + (U(rng) < want - std::floor(want) ? 1 : 0);
    const auto& g0 = g[size_t(tri[f][0])];
    const auto& g1 = g[size_t(tri[f][1])];
    const auto& g2 = g[size_t(tri[f][2])];
    for (size_t s = 0; s < n; ++s) {
      const double r1 = std::sqrt(U(rng)), r2 = U(rng);
      const float b0 = float(1 - r1), b1 = float(r1 * (1 - r2)), b2 = float(r1 * r2);
      for (int k = 0; k < points; ++k)
        pts[size_t(k)] = b0 * g0[size_t(k)] + b1 * g1[size_t(k)] + b2 * g2[size_t(k)];
      out.add(pts);
    }
  }
  return out;
}

// ------------------------------------------------------------------ volumes

bool VoxelMask::contains(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d v = frame.toVoxel(p);
  const int i = int(std::lround(v.x())), j = int(std::lround(v.y())), k = int(std::lround(v.z()));
  return frame.inside(i, j, k) && on[frame.index(i, j, k)];
}

void dilate(VoxelMask& m, int voxels) {
  const GridFrame& f = m.frame;
  for (int it = 0; it < voxels; ++it) {
    std::vector<uint8_t> next = m.on;
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          if (!m.on[f.index(i, j, k)]) continue;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx)
                if (f.inside(i + dx, j + dy, k + dz)) next[f.index(i + dx, j + dy, k + dz)] = 1;
        }
    m.on.swap(next);
  }
}

namespace {

template <class Visit>
void sampleStrands(const Strands& s, double h, Visit visit) {
  for (size_t i = 0; i < s.count(); ++i) {
    const Eigen::Vector3f* q = s.strand(i);
    if (s.size(i) == 1) visit(q[0].cast<double>());
    for (size_t k = 0; k + 1 < s.size(i); ++k) {
      const Eigen::Vector3d a = q[k].cast<double>(), b = q[k + 1].cast<double>();
      const int n = std::max(1, int(std::ceil((b - a).norm() / h)));
      for (int m = 0; m <= n; ++m) visit(a + (b - a) * (double(m) / n));
    }
  }
}

void mark(VoxelMask& m, const Eigen::Vector3d& p) {
  const Eigen::Vector3d v = m.frame.toVoxel(p);
  const int i = int(std::lround(v.x())), j = int(std::lround(v.y())), k = int(std::lround(v.z()));
  if (m.frame.inside(i, j, k)) m.on[m.frame.index(i, j, k)] = 1;
}

}  // namespace

VoxelMask voxelizeStrands(const Strands& s, double voxel, int dil) {
  VoxelMask m;
  if (s.points.empty()) return m;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& p : s.points) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  const int pad = dil + 1;
  m.frame.voxel = voxel;
  m.frame.origin = lo - Eigen::Vector3d::Constant(pad * voxel);
  m.frame.nx = int(std::ceil((hi.x() - lo.x()) / voxel)) + 2 * pad + 1;
  m.frame.ny = int(std::ceil((hi.y() - lo.y()) / voxel)) + 2 * pad + 1;
  m.frame.nz = int(std::ceil((hi.z() - lo.z()) / voxel)) + 2 * pad + 1;
  m.on.assign(m.frame.size(), 0);
  sampleStrands(s, voxel / 4, [&](const Eigen::Vector3d& p) { mark(m, p); });
  dilate(m, dil);
  return m;
}

VoxelMask voxelizeStrandsInFrame(const Strands& s, const Pose& pose, const GridFrame& frame,
                                 int dil) {
  VoxelMask m;
  m.frame = frame;
  m.on.assign(frame.size(), 0);
  sampleStrands(s, frame.voxel / (4 * pose.scale),
                [&](const Eigen::Vector3d& p) { mark(m, pose.apply(p)); });
  dilate(m, dil);
  return m;
}

double fractionOutside(const Strands& s, const VoxelMask& volume, double spacing) {
  const OrientedPoints pts = resample(s, spacing);
  if (pts.size() == 0) return 0.0;
  size_t out = 0;
  for (const auto& p : pts.p) out += !volume.contains(p.cast<double>());
  return double(out) / double(pts.size());
}

namespace {

// Squared distance transform of one line (Felzenszwalb & Huttenlocher, "Distance transforms
// of sampled functions", 2012): f[q] = min_p (q - p)^2 + f[p], in place.
void edt1d(double* f, size_t n, size_t stride, std::vector<double>& g, std::vector<int>& v,
           std::vector<double>& z) {
  g.resize(n);
  v.resize(n);
  z.resize(n + 1);
  for (size_t q = 0; q < n; ++q) g[q] = f[q * stride];
  int k = 0;
  v[0] = 0;
  z[0] = -1e300;
  z[1] = 1e300;
  auto cross = [&](int q, int r) {
    return ((g[size_t(q)] + double(q) * q) - (g[size_t(r)] + double(r) * r)) / (2.0 * (q - r));
  };
  for (int q = 1; q < int(n); ++q) {
    double s = cross(q, v[size_t(k)]);
    while (s <= z[size_t(k)]) s = cross(q, v[size_t(--k)]);  // z[0] = -inf stops it
    ++k;
    v[size_t(k)] = q;
    z[size_t(k)] = s;
    z[size_t(k) + 1] = 1e300;
  }
  k = 0;
  for (int q = 0; q < int(n); ++q) {
    while (z[size_t(k) + 1] < q) ++k;
    const int r = v[size_t(k)];
    f[size_t(q) * stride] = double(q - r) * (q - r) + g[size_t(r)];
  }
}

}  // namespace

VolumeDistance::VolumeDistance(const VoxelMask& volume, double reach) : reach_(reach) {
  const GridFrame& f = volume.frame;
  const int pad = std::max(0, int(std::ceil(reach / f.voxel)));
  frame_ = f;
  frame_.origin = f.origin - Eigen::Vector3d::Constant(pad * f.voxel);
  frame_.nx = f.nx + 2 * pad;
  frame_.ny = f.ny + 2 * pad;
  frame_.nz = f.nz + 2 * pad;
  constexpr double kFar = 1e12;  // "no voxel": finite, so the parabola algebra stays exact
  std::vector<double> d(frame_.size(), kFar);
  bool any = false;
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i)
        if (volume.on[f.index(i, j, k)]) {
          d[frame_.index(i + pad, j + pad, k + pad)] = 0;
          any = true;
        }
  const size_t nx = size_t(frame_.nx), ny = size_t(frame_.ny), nz = size_t(frame_.nz);
  if (any) {
    std::vector<double> g, z;
    std::vector<int> v;
    for (size_t k = 0; k < nz; ++k)
      for (size_t j = 0; j < ny; ++j) edt1d(&d[(k * ny + j) * nx], nx, 1, g, v, z);
    for (size_t k = 0; k < nz; ++k)
      for (size_t i = 0; i < nx; ++i) edt1d(&d[k * ny * nx + i], ny, nx, g, v, z);
    for (size_t j = 0; j < ny; ++j)
      for (size_t i = 0; i < nx; ++i) edt1d(&d[j * nx + i], nz, nx * ny, g, v, z);
  }
  dist_.resize(d.size());
  for (size_t i = 0; i < d.size(); ++i) dist_[i] = float(std::sqrt(d[i]) * f.voxel);
}

double VolumeDistance::operator()(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d v = frame_.toVoxel(p);
  const int i = int(std::lround(v.x())), j = int(std::lround(v.y())), k = int(std::lround(v.z()));
  if (!frame_.inside(i, j, k)) return reach_;  // beyond the padded frame: at least reach
  return dist_[frame_.index(i, j, k)];
}

std::vector<double> strandExcursions(const Strands& s, const VolumeDistance& dist, double spacing) {
  std::vector<double> out(s.count(), 0.0);
  for (size_t i = 0; i < s.count(); ++i) {
    Strands one;
    one.add(std::vector<Eigen::Vector3f>(s.strand(i), s.strand(i) + s.size(i)));
    const OrientedPoints pts = resample(one, spacing);
    // The root is the growth mesh's, not the strand's doing: a point at arc length s from a
    // root d0 off the volume is at least d0 - s off it (the distance is 1-Lipschitz), so
    // only what lies beyond that counts. Samples are at arc lengths 0, spacing, 2 spacing...
    const double d0 = s.size(i) ? dist(s.strand(i)[0].cast<double>()) : 0.0;
    double worst = 0.0;
    for (size_t m = 0; m < pts.p.size(); ++m)
      worst =
          std::max(worst, dist(pts.p[m].cast<double>()) - std::max(0.0, d0 - double(m) * spacing));
    out[i] = worst;
  }
  return out;
}

bool isUShape(const Eigen::Vector3f* p, size_t n, double depth) {
  return firstDeepDip(p, n, depth) < n;
}

VolumeScore volumeScore(const std::vector<float>& hull, const VoxelMask& truth) {
  if (hull.size() != truth.on.size()) throw Error("volume score: grids of different sizes");
  VolumeScore v;
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < hull.size(); ++i) {
    const bool h = hull[i] > 0.5f, t = truth.on[i] != 0;
    v.hull_voxels += h;
    v.truth_voxels += t;
    inter += h && t;
    uni += h || t;
  }
  v.iou = uni ? double(inter) / double(uni) : 1.0;
  v.coverage = v.truth_voxels ? double(inter) / double(v.truth_voxels) : 1.0;
  return v;
}

// ------------------------------------------------------------------ distances

DistanceStats stats(std::vector<double> v) {
  DistanceStats s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto q = [&](double f) {
    return v[std::min(v.size() - 1, size_t(f * double(v.size() - 1) + 0.5))];
  };
  s.median = q(0.5);
  s.p90 = q(0.9);
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  return s;
}

namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d closestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double den = 1.0 / (va + vb + vc);
  return a + ab * (vb * den) + ac * (vc * den);
}

}  // namespace

MeshDistance::MeshDistance(const TriMesh& mesh) {
  lo_ = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d hi = -lo_;
  double edge = 0;
  for (auto f : mesh.faces()) {
    Eigen::Vector3d v[3];
    int k = 0;
    for (auto fv : mesh.fv_range(f)) {
      if (k == 3) break;
      const auto& p = mesh.point(fv);
      v[k++] = Eigen::Vector3d(p[0], p[1], p[2]);
    }
    if (k < 3) continue;
    tris_.push_back({v[0], v[1], v[2]});
    for (const auto& x : v) {
      lo_ = lo_.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    edge += (v[1] - v[0]).norm();
  }
  if (tris_.empty()) return;
  // Uniform grid over the triangles' boxes: rings of cells around a query are searched
  // outward until the best distance is below the distance to the next ring.
  cell_ = std::max(2 * edge / double(tris_.size()), 1e-3 * (hi - lo_).norm() + 1e-9);
  dims_ = (((hi - lo_) / cell_).array().floor().cast<int>() + 1).matrix();
  for (size_t t = 0; t < tris_.size(); ++t) {
    const Eigen::Vector3d a = tris_[t].a.cwiseMin(tris_[t].b).cwiseMin(tris_[t].c);
    const Eigen::Vector3d b = tris_[t].a.cwiseMax(tris_[t].b).cwiseMax(tris_[t].c);
    const Eigen::Vector3i c0 = cellOf(a).cwiseMax(0).cwiseMin(dims_ - Eigen::Vector3i::Ones());
    const Eigen::Vector3i c1 = cellOf(b).cwiseMax(0).cwiseMin(dims_ - Eigen::Vector3i::Ones());
    for (int z = c0.z(); z <= c1.z(); ++z)
      for (int y = c0.y(); y <= c1.y(); ++y)
        for (int x = c0.x(); x <= c1.x(); ++x) grid_[key(x, y, z)].push_back(uint32_t(t));
  }
}

Eigen::Vector3i MeshDistance::cellOf(const Eigen::Vector3d& p) const {
  return ((p - lo_) / cell_).array().floor().cast<int>().matrix();
}

int64_t MeshDistance::key(int x, int y, int z) const {
  return (int64_t(z) * dims_.y() + y) * dims_.x() + x;
}

Eigen::Vector3d MeshDistance::closest(const Eigen::Vector3d& p) const {
  if (tris_.empty()) throw Error("mesh distance: the mesh has no triangle");
  Eigen::Vector3d q, n;
  closest(p, 1e300, q, n);
  return q;
}

bool MeshDistance::closest(const Eigen::Vector3d& p, double max_dist, Eigen::Vector3d& best_q,
                           Eigen::Vector3d& normal) const {
  if (tris_.empty()) return false;
  const Eigen::Vector3i c = cellOf(p);
  int max_ring = dims_.maxCoeff() + 1;
  if (max_dist < 1e300) max_ring = std::min(max_ring, int(std::ceil(max_dist / cell_)) + 1);
  double best = 1e300;
  size_t best_t = 0;
  best_q = p;
  // Distance from p to the outside of the grid box, to start the rings where cells are.
  for (int r = 0; r <= max_ring + std::max(0, (c - dims_).maxCoeff()) + std::max(0, -c.minCoeff());
       ++r) {
    for (int z = c.z() - r; z <= c.z() + r; ++z)
      for (int y = c.y() - r; y <= c.y() + r; ++y)
        for (int x = c.x() - r; x <= c.x() + r; ++x) {
          if (std::max({std::abs(x - c.x()), std::abs(y - c.y()), std::abs(z - c.z())}) != r)
            continue;
          if (x < 0 || y < 0 || z < 0 || x >= dims_.x() || y >= dims_.y() || z >= dims_.z())
            continue;
          auto it = grid_.find(key(x, y, z));
          if (it == grid_.end()) continue;
          for (uint32_t t : it->second) {
            const Eigen::Vector3d q = closestOnTriangle(p, tris_[t].a, tris_[t].b, tris_[t].c);
            const double d = (p - q).norm();
            if (d < best) {
              best = d;
              best_q = q;
              best_t = t;
            }
          }
        }
    // Cells beyond ring r are at least r*cell away (p lies inside its own cell).
    if (best <= r * cell_) break;
  }
  if (!(best <= max_dist)) return false;
  const Tri& t = tris_[best_t];
  normal = (t.b - t.a).cross(t.c - t.a);
  const double len = normal.norm();
  normal = len > 0 ? Eigen::Vector3d(normal / len) : Eigen::Vector3d(p - best_q).normalized();
  return true;
}

DistanceStats rootDistance(const Strands& s, const TriMesh& mesh) {
  const MeshDistance md(mesh);
  if (md.empty() || s.count() == 0) return stats({});
  std::vector<double> d(s.count(), -1.0);
  tbb::parallel_for(size_t(0), s.count(), [&](size_t i) {
    if (s.size(i) == 0) return;
    const Eigen::Vector3d p = s.strand(i)[0].cast<double>();
    d[i] = (p - md.closest(p)).norm();
  });
  std::vector<double> v;
  for (double x : d)
    if (x >= 0) v.push_back(x);
  return stats(v);
}

Pose compose(const Pose& a, const Pose& b) {
  Pose c;
  c.scale = a.scale * b.scale;
  c.rotation = a.rotation * b.rotation;
  c.translation = a.scale * (a.rotation * b.translation) + a.translation;
  return c;
}

Pose inverse(const Pose& p) {
  Pose q;
  q.scale = 1.0 / p.scale;
  q.rotation = p.rotation.transpose();
  q.translation = -(q.rotation * p.translation) / p.scale;
  return q;
}

HeadFit fitTemplateHead(const TriMesh& template_head, const TriMesh& true_head,
                        const Pose& true_pose, const Pose& start, double keep, int max_rounds) {
  if (!(keep > 0 && keep <= 1)) throw Error("head fit: keep must be in (0, 1]");
  const MeshDistance md(true_head);
  if (md.empty()) throw Error("head fit: the true head has no triangle");
  // Every k-th vertex, at most about 6000: the fit needs the shape, not every vertex.
  const size_t k = std::max<size_t>(1, (template_head.n_vertices() + 5999) / 6000);
  std::vector<Eigen::Vector3d> x;
  for (auto v : template_head.vertices()) {
    if (size_t(v.idx()) % k) continue;
    const auto& q = template_head.point(v);
    x.emplace_back(q[0], q[1], q[2]);
  }
  if (x.size() < 4) throw Error("head fit: the template head has fewer than 4 vertices");
  // m maps the template frame into the truth frame (cm on both sides).
  Pose m = compose(inverse(true_pose), start);
  constexpr double kReach = 5.0;  // cm: farther template vertices have no partner
  HeadFit fit;
  std::vector<Eigen::Vector3d> y(x.size()), q(x.size()), nq(x.size());
  std::vector<double> d(x.size());
  std::vector<size_t> order;
  auto pair = [&]() {
    tbb::parallel_for(size_t(0), x.size(), [&](size_t i) {
      y[i] = m.apply(x[i]);
      d[i] = md.closest(y[i], kReach, q[i], nq[i]) ? (y[i] - q[i]).norm() : 1e300;
    });
    order.clear();
    for (size_t i = 0; i < x.size(); ++i)
      if (d[i] < 1e300) order.push_back(i);
    const size_t n = std::min(order.size(), size_t(keep * double(x.size())));
    if (n < 7) throw Error("head fit: fewer than 7 template vertices near the true head");
    std::nth_element(order.begin(), order.begin() + long(n - 1), order.end(),
                     [&](size_t a, size_t b) { return d[a] < d[b]; });
    order.resize(n);
    std::vector<double> kept;
    for (size_t i : order) kept.push_back(d[i]);
    return stats(kept);
  };
  fit.before = fit.after = pair();
  while (fit.rounds < max_rounds) {
    // Point to plane: y' = c + (1 + sigma) (I + [w]x) (y - c) + tau, linearised in
    // (w, sigma, tau) about the kept vertices' centroid c.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (size_t i : order) c += y[i];
    c /= double(order.size());
    Eigen::Matrix<double, 7, 7> A = Eigen::Matrix<double, 7, 7>::Zero();
    Eigen::Matrix<double, 7, 1> b = Eigen::Matrix<double, 7, 1>::Zero();
    for (size_t i : order) {
      const Eigen::Vector3d r = y[i] - c, n = nq[i];
      Eigen::Matrix<double, 7, 1> J;
      J << r.cross(n), n.dot(r), n;
      A += J * J.transpose();
      b -= J * n.dot(y[i] - q[i]);
    }
    const Eigen::Matrix<double, 7, 1> u = A.ldlt().solve(b);
    const Eigen::Vector3d w = u.head<3>();
    Pose step;
    step.scale = 1 + u(3);
    step.rotation = w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w / w.norm()).toRotationMatrix()
                                 : Eigen::Matrix3d::Identity();
    step.translation = c + u.tail<3>() - step.scale * (step.rotation * c);
    m = compose(step, m);
    ++fit.rounds;
    fit.after = pair();
    if (u.norm() < 1e-9) break;
  }
  fit.vertices = order.size();
  fit.pose = compose(true_pose, m);
  return fit;
}

CeilingGuides ceilingGuides(const Strands& truth, const std::vector<Eigen::Vector3f>& vertices,
                            int m) {
  if (m < 2) throw Error("ceiling guides need at least 2 vertices (got " + std::to_string(m) + ")");
  std::vector<size_t> rooted;  // true strands with a root
  for (size_t i = 0; i < truth.count(); ++i)
    if (truth.size(i) > 0) rooted.push_back(i);
  if (rooted.empty()) throw Error("ceiling guides: the truth has no strand");
  CeilingGuides c;
  c.chosen.resize(vertices.size());
  std::vector<double> offset(vertices.size());
  // Brute force: a few hundred vertices against tens of thousands of roots.
  tbb::parallel_for(size_t(0), vertices.size(), [&](size_t v) {
    double best = 1e300;
    for (size_t i : rooted) {
      const double d = (truth.strand(i)[0] - vertices[v]).squaredNorm();
      if (d < best) {
        best = d;
        c.chosen[v] = i;
      }
    }
    offset[v] = std::sqrt(best);
  });
  std::vector<Eigen::Vector3f> pts;
  for (size_t v = 0; v < vertices.size(); ++v) {
    const size_t i = c.chosen[v];
    pts.assign(truth.strand(i), truth.strand(i) + truth.size(i));
    pts.front() = vertices[v];  // the root is the growth vertex, as the export node pins it
    // A one-point strand becomes a stub of no length: it adds nothing but stays one guide.
    c.guides.add(resamplePolyline(pts.data(), pts.size(), m, Eigen::Vector3f::Zero(), 0.f));
  }
  c.root_offset = stats(offset);
  return c;
}

// ------------------------------------------------------------------ images, pose

double maskIoU(const cv::Mat& truth, const cv::Mat& result) {
  cv::Mat r = result;
  if (r.size() != truth.size()) cv::resize(result, r, truth.size(), 0, 0, cv::INTER_NEAREST);
  size_t inter = 0, uni = 0;
  for (int y = 0; y < truth.rows; ++y) {
    const uchar* a = truth.ptr<uchar>(y);
    const uchar* b = r.ptr<uchar>(y);
    for (int x = 0; x < truth.cols; ++x) {
      inter += a[x] && b[x];
      uni += a[x] || b[x];
    }
  }
  return uni ? double(inter) / double(uni) : 1.0;
}

PoseError poseError(const Pose& t, const Pose& r) {
  PoseError e;
  const Eigen::Matrix3d d = r.rotation * t.rotation.transpose();
  e.rotation_deg = std::acos(std::clamp((d.trace() - 1) / 2, -1.0, 1.0)) / kDeg;
  e.translation_cm = (r.translation - t.translation).norm() / t.scale;
  e.scale_percent = 100.0 * (r.scale - t.scale) / t.scale;
  return e;
}

AngleStats angleStats(std::vector<double> deg, size_t eligible) {
  AngleStats a;
  a.count = deg.size();
  a.coverage = eligible ? double(deg.size()) / double(eligible) : 0.0;
  if (deg.empty()) return a;
  const DistanceStats s = stats(std::move(deg));
  a.median_deg = s.median;
  a.p90_deg = s.p90;
  a.mean_deg = s.mean;
  return a;
}

AngleStats orient2dError(const OrientMap& truth, const cv::Mat& mask, const OrientMap& result) {
  const int W = truth.angle.cols, H = truth.angle.rows;
  const int rw = result.angle.cols, rh = result.angle.rows;
  cv::Mat m = mask;
  if (m.size() != truth.angle.size())
    cv::resize(mask, m, truth.angle.size(), 0, 0, cv::INTER_NEAREST);
  std::vector<double> err;
  size_t eligible = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      if (!m.at<uchar>(y, x) || truth.confidence.at<float>(y, x) <= 0) continue;
      ++eligible;
      const int rx = std::min(rw - 1, int((x + 0.5) * rw / W));
      const int ry = std::min(rh - 1, int((y + 0.5) * rh / H));
      if (result.confidence.at<float>(ry, rx) <= 0) continue;
      double d = std::fmod(
          std::abs(double(truth.angle.at<float>(y, x)) - result.angle.at<float>(ry, rx)), M_PI);
      d = std::min(d, M_PI - d);
      err.push_back(d / kDeg);
    }
  return angleStats(std::move(err), eligible);
}

std::vector<Eigen::Vector3f> trueOrientation(const Strands& s, const Pose& pose,
                                             const GridFrame& f) {
  std::vector<Eigen::Matrix3d> T(f.size(), Eigen::Matrix3d::Zero());
  const double h = f.voxel / (4 * pose.scale);
  for (size_t i = 0; i < s.count(); ++i) {
    const Eigen::Vector3f* q = s.strand(i);
    for (size_t k = 0; k + 1 < s.size(i); ++k) {
      const Eigen::Vector3d a = q[k].cast<double>(), b = q[k + 1].cast<double>();
      const double len = (b - a).norm();
      if (len <= 0) continue;
      const Eigen::Vector3d t = pose.applyDirection((b - a) / len);
      const int n = std::max(1, int(std::ceil(len / h)));
      for (int m = 0; m < n; ++m) {
        const Eigen::Vector3d v = f.toVoxel(pose.apply(a + (b - a) * ((m + 0.5) / n)));
        const int x = int(std::lround(v.x())), y = int(std::lround(v.y())),
                  z = int(std::lround(v.z()));
        if (f.inside(x, y, z)) T[f.index(x, y, z)] += t * t.transpose();
      }
    }
  }
  std::vector<Eigen::Vector3f> out(f.size(), Eigen::Vector3f::Zero());
  tbb::parallel_for(size_t(0), f.size(), [&](size_t i) {
    if (T[i].trace() <= 0) return;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(T[i]);
    out[i] = es.eigenvectors().col(2).cast<float>();
  });
  return out;
}

AngleStats orient3dError(const std::vector<Eigen::Vector3f>& truth,
                         const std::vector<Eigen::Vector3f>& result,
                         const std::vector<uint8_t>& select) {
  if (truth.size() != result.size() || truth.size() != select.size())
    throw Error("orientation error: grids of different sizes");
  std::vector<double> err;
  size_t eligible = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!select[i] || truth[i].squaredNorm() == 0) continue;
    ++eligible;
    const float n = result[i].norm();
    if (n == 0) continue;
    const double c = std::min(1.0, std::abs(double(truth[i].normalized().dot(result[i] / n))));
    err.push_back(std::acos(c) / kDeg);
  }
  return angleStats(std::move(err), eligible);
}

// ------------------------------------------------------------------ the whole evaluation

namespace {

bool exists(const std::string& p) { return fs::exists(p); }

// `volume` holds the strands the true hair volume is made of (what was rendered); the true
// orientation stays the truth file's strands.
GridReport gridReport(const GridSet& g, const Strands& truth, const Strands& volume,
                      const Pose& pose, bool orientation, std::vector<std::string>& notes,
                      const std::string& name) {
  GridReport r;
  const VoxelMask tv = voxelizeStrandsInFrame(volume, pose, g.frame, 1);
  if (g.scalars.count("hull")) {
    r.volume = volumeScore(g.scalar("hull"), tv);
    if (g.scalars.count("inside_head")) {
      std::vector<float> hair = g.scalar("hull");
      const auto& head = g.scalar("inside_head");
      for (size_t i = 0; i < hair.size(); ++i)
        if (head[i] > 0.5f) hair[i] = 0.f;
      r.hair = volumeScore(hair, tv);
    }
  }
  if (orientation) {
    if (!g.vectors.count("orientation")) {
      notes.push_back(name + ": no 'orientation' grid");
      return r;
    }
    const auto tru = trueOrientation(truth, pose, g.frame);
    const auto& res = g.vector("orientation");
    std::vector<uint8_t> outer(g.frame.size(), 0), inside(g.frame.size(), 0);
    const bool has_outer = g.scalars.count("outer") != 0;
    const bool has_hull = g.scalars.count("hull") != 0;
    for (size_t i = 0; i < g.frame.size(); ++i) {
      const bool o = has_outer && g.scalar("outer")[i] > 0.5f;
      const bool h = has_hull ? g.scalar("hull")[i] > 0.5f : true;
      outer[i] = o;
      inside[i] = h && !o;
    }
    if (has_outer) r.outer = orient3dError(tru, res, outer);
    r.inside = orient3dError(tru, res, inside);
  }
  return r;
}

}  // namespace

Report evaluate(const Options& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& what) {
    if (!opt.verbose) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "[%7.2f s] %s\n", s, what.c_str());
  };
  Report rep;
  rep.truth_dir = opt.truth_dir;
  rep.result_dir = opt.result_dir;
  const std::string T = opt.truth_dir;
  const std::string R =
      exists(opt.result_dir + "/stages") ? opt.result_dir + "/stages" : opt.result_dir;
  if (!fs::is_directory(T)) throw Error(T + ": truth folder not found");
  if (!fs::is_directory(R)) throw Error(R + ": result folder not found");

  // Views: every truth mask.
  std::vector<std::string> views;
  for (const auto& e : fs::directory_iterator(T)) {
    const std::string n = e.path().filename().string();
    const std::string suf = ".mask.png";
    if (n.size() > suf.size() && n.compare(n.size() - suf.size(), suf.size(), suf) == 0)
      views.push_back(n.substr(0, n.size() - suf.size()));
  }
  std::sort(views.begin(), views.end());
  for (const auto& v : views) {
    ViewReport vr;
    vr.view = v;
    const cv::Mat tmask = readMask(T + "/" + v + ".mask.png");
    const std::string rm = R + "/masks/" + v + ".png";
    if (exists(rm)) vr.mask_iou = maskIoU(tmask, readMask(rm));
    const std::string to = T + "/" + v + ".orient.exr", ro = R + "/orient/" + v + ".exr";
    if (exists(to) && exists(ro))
      vr.orient2d = orient2dError(readOrientMap(to), tmask, readOrientMap(ro));
    const std::string tl = T + "/" + v + ".landmarks.yaml", rl = R + "/landmarks/" + v + ".yaml";
    if (exists(tl) && exists(rl)) {
      const Landmarks a = readLandmarks(tl), b = readLandmarks(rl);
      std::vector<double> d;
      for (size_t i = 0; i < a.points.size(); ++i) d.push_back((a.points[i] - b.points[i]).norm());
      vr.landmarks_px = stats(d);
    }
    rep.views.push_back(vr);
  }
  if (views.empty()) rep.notes.push_back("no truth masks (NNN.mask.png) in " + T);
  say("views");

  std::optional<Pose> true_pose;
  if (exists(T + "/pose.yaml"))
    true_pose = readPose(T + "/pose.yaml");
  else
    rep.notes.push_back("no truth pose.yaml: grid metrics skipped");
  if (true_pose && exists(R + "/pose.yaml"))
    rep.pose = poseError(*true_pose, readPose(R + "/pose.yaml"));
  // A real model's true pose is its own head's, whose origin and shape are not the
  // template's: the run's pose is compared with the template fitted onto that head instead.
  if (opt.truth_frame && true_pose && exists(R + "/pose.yaml") && exists(T + "/head.obj")) {
    const std::string th = opt.template_head.empty()
                               ? std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/head.obj"
                               : opt.template_head;
    if (!exists(th)) throw Error("eval: no template head " + th);
    const Pose ours = readPose(R + "/pose.yaml");
    Report::PoseFit pf;
    pf.fit = fitTemplateHead(readMesh(th), readMesh(T + "/head.obj"), *true_pose, ours);
    pf.error = poseError(pf.fit.pose, ours);
    rep.pose_fit = pf;
    if (!opt.fit_pose_out.empty()) writePose(opt.fit_pose_out, pf.fit.pose);
    say("head fit");
  } else if (!opt.fit_pose_out.empty()) {
    throw Error(
        "eval: fitting the template head needs --truth-frame, truth/head.obj, "
        "truth/pose.yaml and the result's pose.yaml");
  }

  std::optional<Strands> truth;
  if (exists(T + "/strands.data"))
    truth = readUscData(T + "/strands.data");
  else
    rep.notes.push_back("no truth strands.data: strand and grid metrics skipped");
  // The true hair volume is the hair the photos show: a real model is rendered densified
  // (hairgraph-synth's truth/rendered.data), so its file's strands alone leave gaps that
  // the photos, and so the hull, fill.
  std::optional<Strands> rendered;
  if (truth && exists(T + "/rendered.data")) rendered = readUscData(T + "/rendered.data");
  const Strands* volume_strands = rendered ? &*rendered : truth ? &*truth : nullptr;
  const std::string volume_from = rendered ? "rendered.data" : "strands.data";

  // Truth substituted for the orientation stages, to rerun trace (or diffuse) on it.
  auto substitute = [&](const std::string& stage, const std::string& out, bool outer_only) {
    if (!truth || !true_pose || !exists(R + "/" + stage))
      throw Error(
          "eval: a true field needs truth/strands.data, truth/pose.yaml and the "
          "result's " +
          stage);
    GridSet g = readGrids(R + "/" + stage);
    const auto tru = trueOrientation(*truth, *true_pose, g.frame);
    auto it = g.vectors.find("orientation");
    if (it == g.vectors.end()) throw Error("eval: " + R + "/" + stage + " has no orientation grid");
    const std::vector<float>* outer = outer_only ? &g.scalar("outer") : nullptr;
    size_t replaced = 0;
    for (size_t i = 0; i < it->second.size(); ++i)
      if (tru[i].squaredNorm() > 0 && (!outer || (*outer)[i] > 0.5f)) {
        it->second[i] = tru[i];
        ++replaced;
      }
    writeGrids(out, g);
    say("true field on " + stage + ": " + std::to_string(replaced) + " voxels");
  };
  if (!opt.true_field_out.empty()) substitute("diffuse.vdb", opt.true_field_out, false);
  if (!opt.true_outer_out.empty()) substitute("orient3d.vdb", opt.true_outer_out, true);

  if (truth && true_pose) {
    struct G {
      const char* file;
      std::optional<GridReport>* out;
      bool orientation;
    };
    for (const G& g : {G{"hull.vdb", &rep.hull, false}, G{"orient3d.vdb", &rep.orient3d, true},
                       G{"diffuse.vdb", &rep.diffuse, true}}) {
      const std::string p = R + "/" + g.file;
      if (!exists(p)) continue;
      *g.out = gridReport(readGrids(p), *truth, *volume_strands, *true_pose, g.orientation,
                          rep.notes, g.file);
      (*g.out)->volume_from = volume_from;
      say(g.file);
    }
  }

  if (truth && exists(R + "/strands.hgs")) {
    StrandReport sr;
    const Strands guides_template = readStrands(R + "/strands.hgs");
    // Template frame, or the truth's frame through the world (Options::truth_frame).
    std::function<Strands(const Strands&)> toScored = [](const Strands& s) { return s; };
    if (opt.truth_frame) {
      if (!true_pose || !exists(R + "/pose.yaml"))
        throw Error(
            "eval: scoring in the truth frame needs truth/pose.yaml and the result's pose.yaml");
      const Pose ours = readPose(R + "/pose.yaml"), truth_pose = *true_pose;
      toScored = [ours, truth_pose](const Strands& s) {
        Strands m = s;
        for (auto& p : m.points)
          p = truth_pose.applyInverse(ours.apply(p.cast<double>())).cast<float>();
        return m;
      };
      sr.frame = "truth";
    }
    const Strands guides = toScored(guides_template);
    sr.guides = guides.count();
    // A real model's file holds the artist's strands, which its renderer densifies; the
    // photos show the densified ones (truth/rendered.data), and so does the truth scored.
    const Strands& scored_truth = rendered && !opt.file_truth ? *rendered : *truth;
    sr.truth_from = rendered && !opt.file_truth ? "rendered.data" : "strands.data";
    sr.truth_strands = scored_truth.count();
    std::string growth_path = opt.growth_mesh;
    if (growth_path.empty()) {
      growth_path = R + "/growth.obj";
      if (!exists(growth_path))
        growth_path = std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/growth_mesh.obj";
    }
    const OrientedPoints tp = resample(scored_truth, opt.spacing_cm);
    const OrientedPoints gp = resample(guides, opt.spacing_cm);
    OrientedPoints ip = gp;
    std::optional<TriMesh> growth;
    if (exists(growth_path)) {
      growth = readMesh(growth_path);
      if (growth->n_vertices() == guides.count()) {
        const size_t n = std::max(scored_truth.count(), 4 * size_t(growth->n_faces()));
        const Strands interp =
            toScored(interpolateGuides(guides_template, *growth, n, opt.seed, true));
        sr.interpolated = interp.count() - guides.count();
        ip = resample(interp, opt.spacing_cm);
      } else {
        rep.notes.push_back(growth_path + ": " + std::to_string(growth->n_vertices()) +
                            " vertices for " + std::to_string(guides.count()) +
                            " guides; recall uses the guides only");
      }
    } else {
      rep.notes.push_back("no growth mesh: recall uses the guides only");
    }
    say("resampled " + std::to_string(tp.size()) + " true, " + std::to_string(gp.size()) +
        " guide, " + std::to_string(ip.size()) + " interpolated points");
    sr.scores = precisionRecall(gp, ip, tp, opt.thresholds);
    say("precision / recall");
    Strands ceiling_guides;  // in the scored frame, for their excursions below
    if (opt.ceiling_vertices > 0) {
      if (growth) {
        // The growth mesh's vertices in the scored frame; the guides are built there, and
        // interpolated there too (a blend commutes with the similarity that maps frames).
        Strands verts;
        for (auto v : growth->vertices()) {
          const auto& q = growth->point(v);
          verts.add({Eigen::Vector3f(float(q[0]), float(q[1]), float(q[2]))});
        }
        verts = toScored(verts);
        const CeilingGuides cg = ceilingGuides(scored_truth, verts.points, opt.ceiling_vertices);
        ceiling_guides = cg.guides;
        StrandReport::Ceiling c;
        c.vertices = opt.ceiling_vertices;
        c.root_offset = cg.root_offset;
        std::vector<size_t> chosen = cg.chosen;
        std::sort(chosen.begin(), chosen.end());
        c.distinct = size_t(std::unique(chosen.begin(), chosen.end()) - chosen.begin());
        const size_t n = std::max(scored_truth.count(), 4 * size_t(growth->n_faces()));
        // Resampled for the blend to at least the guides' own vertices (32 as for ours).
        const Strands interp = interpolateGuides(cg.guides, *growth, n, opt.seed, true,
                                                 std::max(32, opt.ceiling_vertices));
        c.scores = precisionRecall(resample(cg.guides, opt.spacing_cm),
                                   resample(interp, opt.spacing_cm), tp, opt.thresholds);
        sr.ceiling = c;
        say("ceiling precision / recall");
      } else {
        rep.notes.push_back("no growth mesh: no ceiling guides");
      }
    }
    sr.volume_from = volume_from;
    sr.volume_strands = volume_strands->count();
    const VoxelMask vol = voxelizeStrands(*volume_strands, opt.volume_voxel_cm, 1);
    sr.outside_fraction = fractionOutside(guides, vol, opt.spacing_cm);
    say("outside fraction");
    {
      const VolumeDistance dist(vol, 10.0);
      sr.excursion_limit_cm = opt.excursion_limit_cm;
      const std::vector<double> ex = strandExcursions(guides, dist, opt.spacing_cm);
      sr.excursion = stats(ex);
      for (size_t i = 0; i < ex.size(); ++i)
        if (ex[i] > opt.excursion_limit_cm) sr.beyond.push_back(i);
      sr.guides_beyond = sr.beyond.size();
      for (size_t i = 0; i < guides.count(); ++i)
        sr.roots_beyond +=
            guides.size(i) && dist(guides.strand(i)[0].cast<double>()) > opt.excursion_limit_cm;
      if (sr.ceiling) {
        const std::vector<double> cx = strandExcursions(ceiling_guides, dist, opt.spacing_cm);
        sr.ceiling->excursion = stats(cx);
        for (size_t i = 0; i < cx.size(); ++i)
          if (cx[i] > opt.excursion_limit_cm) sr.ceiling->beyond.push_back(i);
      }
    }
    sr.u_depth_cm = opt.u_depth_cm;
    sr.vertices_min = guides.count() ? guides.size(0) : 0;
    for (size_t i = 0; i < guides.count(); ++i) {
      if (isUShape(guides.strand(i), guides.size(i), opt.u_depth_cm)) sr.u_guides.push_back(i);
      sr.vertices_min = std::min(sr.vertices_min, guides.size(i));
      sr.vertices_max = std::max(sr.vertices_max, guides.size(i));
    }
    sr.u_shapes = sr.u_guides.size();
    if (growth && growth->n_vertices() == guides.count()) {
      sr.root_offset_max_cm = 0;
      for (size_t i = 0; i < guides.count(); ++i) {
        const auto& q = growth->point(growth->vertex_handle(unsigned(i)));
        const Eigen::Vector3d v(q[0], q[1], q[2]);
        const double off = guides_template.size(i)
                               ? (guides_template.strand(i)[0].cast<double>() - v).norm()
                               : 1e30;
        sr.root_offset_max_cm = std::max(sr.root_offset_max_cm, off);
      }
    }
    say("excursions and shapes");
    if (exists(T + "/head.obj"))
      sr.root_distance = rootDistance(guides, readMesh(T + "/head.obj"));
    else
      rep.notes.push_back("no truth head.obj: root distance skipped");
    rep.strands = sr;
    say("root distance");
  } else if (truth) {
    rep.notes.push_back("no strands.hgs in the result");
  }
  return rep;
}

// ------------------------------------------------------------------ output

namespace {

std::string num(double x) {
  if (!std::isfinite(x)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

std::string quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
      continue;
    }
    o += c;
  }
  return o + "\"";
}

std::string list(const std::vector<size_t>& v) {
  std::string o = "[";
  for (size_t i = 0; i < v.size(); ++i) o += (i ? ", " : "") + std::to_string(v[i]);
  return o + "]";
}
std::string json(const AngleStats& a) {
  return "{\"count\": " + std::to_string(a.count) + ", \"coverage\": " + num(a.coverage) +
         ", \"median_deg\": " + num(a.median_deg) + ", \"p90_deg\": " + num(a.p90_deg) +
         ", \"mean_deg\": " + num(a.mean_deg) + "}";
}
std::string json(const DistanceStats& d) {
  return "{\"count\": " + std::to_string(d.count) + ", \"median\": " + num(d.median) +
         ", \"p90\": " + num(d.p90) + ", \"max\": " + num(d.max) + ", \"mean\": " + num(d.mean) +
         "}";
}
std::string json(const std::vector<PrScore>& scores) {
  std::string o = "[";
  for (size_t i = 0; i < scores.size(); ++i) {
    const auto& p = scores[i];
    o += std::string(i ? ", " : "") + "{\"dist_cm\": " + num(p.th.dist_cm) +
         ", \"angle_deg\": " + num(p.th.angle_deg) + ", \"precision\": " + num(p.precision) +
         ", \"recall\": " + num(p.recall) + ", \"f1\": " + num(p.f1) + "}";
  }
  return o + "]";
}
std::string json(const GridReport& g) {
  std::vector<std::string> f;
  if (g.volume)
    f.push_back("\"volume\": {\"iou\": " + num(g.volume->iou) +
                ", \"coverage\": " + num(g.volume->coverage) +
                ", \"hull_voxels\": " + std::to_string(g.volume->hull_voxels) +
                ", \"truth_voxels\": " + std::to_string(g.volume->truth_voxels) + "}");
  if (g.hair)
    f.push_back("\"hair_volume\": {\"iou\": " + num(g.hair->iou) +
                ", \"coverage\": " + num(g.hair->coverage) +
                ", \"hull_voxels\": " + std::to_string(g.hair->hull_voxels) +
                ", \"truth_voxels\": " + std::to_string(g.hair->truth_voxels) + "}");
  if (g.outer) f.push_back("\"orientation_outer\": " + json(*g.outer));
  if (g.inside) f.push_back("\"orientation_inside\": " + json(*g.inside));
  if (g.volume) f.push_back("\"volume_from\": " + quote(g.volume_from));
  std::string o = "{";
  for (size_t i = 0; i < f.size(); ++i) o += (i ? ", " : "") + f[i];
  return o + "}";
}

}  // namespace

std::string toJson(const Report& r) {
  std::ostringstream o;
  o << "{\n  \"truth\": " << quote(r.truth_dir) << ",\n  \"result\": " << quote(r.result_dir)
    << ",\n";
  o << "  \"views\": [";
  for (size_t i = 0; i < r.views.size(); ++i) {
    const auto& v = r.views[i];
    o << (i ? "," : "") << "\n    {\"view\": " << quote(v.view);
    if (v.mask_iou) o << ", \"mask_iou\": " << num(*v.mask_iou);
    if (v.orient2d) o << ", \"orient2d\": " << json(*v.orient2d);
    if (v.landmarks_px) o << ", \"landmarks_px\": " << json(*v.landmarks_px);
    o << "}";
  }
  o << "\n  ]";
  if (r.pose)
    o << ",\n  \"pose\": {\"rotation_deg\": " << num(r.pose->rotation_deg)
      << ", \"translation_cm\": " << num(r.pose->translation_cm)
      << ", \"scale_percent\": " << num(r.pose->scale_percent) << "}";
  if (r.pose_fit) {
    const auto& f = *r.pose_fit;
    o << ",\n  \"pose_fit\": {\"rotation_deg\": " << num(f.error.rotation_deg)
      << ", \"translation_cm\": " << num(f.error.translation_cm)
      << ", \"scale_percent\": " << num(f.error.scale_percent)
      << ", \"head_distance_cm\": " << json(f.fit.before)
      << ", \"fitted_head_distance_cm\": " << json(f.fit.after)
      << ", \"vertices\": " << f.fit.vertices << ", \"rounds\": " << f.fit.rounds << "}";
  }
  if (r.hull) o << ",\n  \"hull\": " << json(*r.hull);
  if (r.orient3d) o << ",\n  \"orient3d\": " << json(*r.orient3d);
  if (r.diffuse) o << ",\n  \"diffuse\": " << json(*r.diffuse);
  if (r.strands) {
    const auto& s = *r.strands;
    o << ",\n  \"strands\": {\"frame\": \"" << s.frame << "\", \"guides\": " << s.guides
      << ", \"truth_strands\": " << s.truth_strands << ", \"truth_from\": " << quote(s.truth_from)
      << ", \"interpolated\": " << s.interpolated << ", \"scores\": " << json(s.scores)
      << ", \"outside_fraction\": " << num(s.outside_fraction)
      << ", \"root_distance_cm\": " << json(s.root_distance) << ", \"volume_from\": \""
      << s.volume_from << "\", \"volume_strands\": " << s.volume_strands
      << ", \"excursion_cm\": " << json(s.excursion)
      << ", \"excursion_limit_cm\": " << num(s.excursion_limit_cm)
      << ", \"guides_beyond_limit\": " << s.guides_beyond
      << ", \"roots_beyond_limit\": " << s.roots_beyond << ", \"beyond_limit\": " << list(s.beyond)
      << ", \"u_depth_cm\": " << num(s.u_depth_cm) << ", \"u_shapes\": " << s.u_shapes
      << ", \"u_shaped\": " << list(s.u_guides) << ", \"vertices_min\": " << s.vertices_min
      << ", \"vertices_max\": " << s.vertices_max << ", \"root_offset_max_cm\": "
      << (s.root_offset_max_cm < 0 ? std::string("null") : num(s.root_offset_max_cm));
    if (s.ceiling) {
      o << ",\n    \"ceiling\": {\"vertices\": " << s.ceiling->vertices
        << ", \"distinct_strands\": " << s.ceiling->distinct
        << ", \"root_offset_cm\": " << json(s.ceiling->root_offset)
        << ", \"scores\": " << json(s.ceiling->scores)
        << ", \"excursion_cm\": " << json(s.ceiling->excursion)
        << ", \"guides_beyond_limit\": " << s.ceiling->beyond.size()
        << ", \"beyond_limit\": " << list(s.ceiling->beyond) << "}";
    }
    o << "}";
  }
  o << ",\n  \"notes\": [";
  for (size_t i = 0; i < r.notes.size(); ++i) o << (i ? ", " : "") << quote(r.notes[i]);
  o << "]\n}\n";
  return o.str();
}

std::string toTable(const Report& r) {
  std::ostringstream o;
  char b[256];
  o << "truth  " << r.truth_dir << "\nresult " << r.result_dir << "\n\n";
  if (!r.views.empty()) {
    o << "view   mask IoU   orient2d median / p90 deg (coverage)   landmarks mean / max px\n";
    for (const auto& v : r.views) {
      std::snprintf(b, sizeof b, "%-6s %8s", v.view.c_str(),
                    v.mask_iou ? num(*v.mask_iou).c_str() : "-");
      o << b;
      if (v.orient2d)
        std::snprintf(b, sizeof b, "   %8.2f / %6.2f (%5.1f%%)          ", v.orient2d->median_deg,
                      v.orient2d->p90_deg, 100 * v.orient2d->coverage);
      else
        std::snprintf(b, sizeof b, "   %-36s", "-");
      o << b;
      if (v.landmarks_px)
        std::snprintf(b, sizeof b, "   %6.2f / %6.2f", v.landmarks_px->mean, v.landmarks_px->max);
      else
        std::snprintf(b, sizeof b, "   -");
      o << b << "\n";
    }
    o << "\n";
  }
  if (r.pose) {
    std::snprintf(b, sizeof b, "pose: rotation %.2f deg, translation %.3f cm, scale %+.2f %%\n",
                  r.pose->rotation_deg, r.pose->translation_cm, r.pose->scale_percent);
    o << b;
  }
  if (r.pose_fit) {
    const auto& f = *r.pose_fit;
    std::snprintf(b, sizeof b,
                  "pose vs the template fitted to the true head: rotation %.2f deg, translation "
                  "%.3f cm, scale %+.2f %%\n  (the line above compares frames of two heads; fit: "
                  "%zu template vertices %.3f cm median from the true head at our pose, %.3f cm "
                  "fitted, %d rounds)\n",
                  f.error.rotation_deg, f.error.translation_cm, f.error.scale_percent,
                  f.fit.vertices, f.fit.before.median, f.fit.after.median, f.fit.rounds);
    o << b;
  }
  auto grid = [&](const char* name, const std::optional<GridReport>& g) {
    if (!g) return;
    o << name << ":";
    if (g->volume) {
      std::snprintf(b, sizeof b,
                    " IoU vs true hair volume %.3f (keeps %.1f%% of it; %zu / %zu voxels; "
                    "from %s)",
                    g->volume->iou, 100 * g->volume->coverage, g->volume->hull_voxels,
                    g->volume->truth_voxels, g->volume_from.c_str());
      o << b;
    }
    if (g->hair) {
      std::snprintf(b, sizeof b, " | without the head %.3f (keeps %.1f%%; %zu voxels)",
                    g->hair->iou, 100 * g->hair->coverage, g->hair->hull_voxels);
      o << b;
    }
    if (g->outer) {
      std::snprintf(b, sizeof b, " | outer orientation median %.1f p90 %.1f deg (%zu voxels)",
                    g->outer->median_deg, g->outer->p90_deg, g->outer->count);
      o << b;
    }
    if (g->inside) {
      std::snprintf(b, sizeof b, " | inside median %.1f p90 %.1f deg (%zu voxels)",
                    g->inside->median_deg, g->inside->p90_deg, g->inside->count);
      o << b;
    }
    o << "\n";
  };
  grid("hull", r.hull);
  grid("orient3d", r.orient3d);
  grid("diffuse", r.diffuse);
  if (r.strands) {
    const auto& s = *r.strands;
    std::snprintf(b, sizeof b,
                  "\nstrands (%s frame): %zu guides (+%zu interpolated) vs %zu true strands (%s)\n",
                  s.frame.c_str(), s.guides, s.interpolated, s.truth_strands, s.truth_from.c_str());
    o << b << "  threshold        precision  recall   F1";
    if (s.ceiling) {
      std::snprintf(b, sizeof b, "    | ceiling (m = %d) precision  recall   F1",
                    s.ceiling->vertices);
      o << b;
    }
    o << "\n";
    for (size_t i = 0; i < s.scores.size(); ++i) {
      const auto& p = s.scores[i];
      std::snprintf(b, sizeof b, "  %4.0f mm %3.0f deg   %7.3f  %7.3f  %7.3f", p.th.dist_cm * 10,
                    p.th.angle_deg, p.precision, p.recall, p.f1);
      o << b;
      if (s.ceiling && i < s.ceiling->scores.size()) {
        const auto& c = s.ceiling->scores[i];
        std::snprintf(b, sizeof b, "    |                   %7.3f  %7.3f  %7.3f", c.precision,
                      c.recall, c.f1);
        o << b;
      }
      o << "\n";
    }
    if (s.ceiling) {
      std::snprintf(b, sizeof b,
                    "  ceiling: for each growth-mesh vertex the true strand rooted nearest (%zu "
                    "distinct; root %.3f cm median, %.3f cm max from its vertex), pinned on it, "
                    "%d vertices\n",
                    s.ceiling->distinct, s.ceiling->root_offset.median, s.ceiling->root_offset.max,
                    s.ceiling->vertices);
      o << b;
    }
    std::snprintf(b, sizeof b,
                  "  guide length outside true hair volume: %.1f %%\n"
                  "  root distance to scalp: median %.3f, p90 %.3f, max %.3f cm\n",
                  100 * s.outside_fraction, s.root_distance.median, s.root_distance.p90,
                  s.root_distance.max);
    o << b;
    std::snprintf(b, sizeof b,
                  "  true hair volume: voxelised %s (%zu strands)\n"
                  "  guides leaving the true hair volume: %zu by more than %.0f cm (farthest "
                  "%.2f cm, median %.2f cm; beyond what their root forces), %zu roots that far "
                  "off it\n",
                  s.volume_from.c_str(), s.volume_strands, s.guides_beyond, s.excursion_limit_cm,
                  s.excursion.max, s.excursion.median, s.roots_beyond);
    o << b;
    if (s.ceiling) {
      std::snprintf(b, sizeof b,
                    "  ceiling guides leaving it: %zu by more than %.0f cm (farthest %.2f cm, "
                    "median %.2f cm)\n",
                    s.ceiling->beyond.size(), s.excursion_limit_cm, s.ceiling->excursion.max,
                    s.ceiling->excursion.median);
      o << b;
    }
    std::snprintf(b, sizeof b,
                  "  U-shaped guides (fall and rise by > %.0f cm): %zu\n"
                  "  vertices per guide: %zu..%zu",
                  s.u_depth_cm, s.u_shapes, s.vertices_min, s.vertices_max);
    o << b;
    if (s.root_offset_max_cm >= 0) {
      std::snprintf(b, sizeof b, "; roots on their growth-mesh vertex within %.4f cm",
                    s.root_offset_max_cm);
      o << b;
    }
    o << "\n";
  }
  for (const auto& n : r.notes) o << "note: " << n << "\n";
  return o.str();
}

}  // namespace hairgraph::eval
