// Quality and speed of the tracker on fields made from real hairstyles: the true strands'
// tangents are voxelised as tensors (like diffuse's output), trace starts from true roots, and
// the traced strands are compared with the true ones. Prints figures; asserts loose bounds.
#include <gtest/gtest.h>
#include "hairgraph/paths.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <unordered_map>

#include "trace.h"
#include "trace_picture.h"

using namespace hairgraph;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {

/// USC-HairSalon .data: int32 count, then per strand int32 n and n float32 xyz.
std::vector<std::vector<Vector3f>> readData(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::vector<Vector3f>> out;
  int32_t count = 0;
  if (!in.read(reinterpret_cast<char*>(&count), 4)) return out;
  for (int32_t s = 0; s < count; ++s) {
    int32_t n = 0;
    if (!in.read(reinterpret_cast<char*>(&n), 4) || n < 0 || n > 100000) return {};
    std::vector<Vector3f> p(static_cast<size_t>(n));
    if (n && !in.read(reinterpret_cast<char*>(p.data()), std::streamsize(12) * n)) return {};
    if (n >= 2) out.push_back(std::move(p));
  }
  return out;
}

struct Quality {
  double median_own = 0, p90_own = 0;  ///< mean distance to the strand's own true strand (voxels)
  double median_any = 0;               ///< mean distance to the nearest true hair point (voxels)
  double within1 = 0;                  ///< fraction of traced points within 1 voxel of true hair
  double length_ratio = 0;             ///< median traced length / true length
  double ms = 0;                       ///< traceStrands time
  int nx = 0, ny = 0, nz = 0;
  size_t roots = 0;
};

double segDist(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Voxelises `hair` on a grid whose longest side has `longest` voxels, traces `nroots`
/// strands from true roots (initial direction: the true first edge when `true_start`, else
/// the outward radial direction bent by the paper's 45 degrees) and compares.
Quality evaluate(const std::vector<std::vector<Vector3f>>& hair, int longest, size_t nroots,
                 bool true_start, const std::string& picture_prefix = "") {
  Eigen::Vector3d lo(1e300, 1e300, 1e300), hi = -lo;
  for (const auto& s : hair)
    for (const auto& p : s) {
      lo = lo.cwiseMin(p.cast<double>());
      hi = hi.cwiseMax(p.cast<double>());
    }
  const double voxel = (hi - lo).maxCoeff() / (longest - 3);
  GridSet g;
  g.frame.voxel = voxel;
  g.frame.origin = lo - Vector3d::Constant(1.5 * voxel);
  g.frame.nx = int(std::ceil((hi.x() - lo.x()) / voxel)) + 3;
  g.frame.ny = int(std::ceil((hi.y() - lo.y()) / voxel)) + 3;
  g.frame.nz = int(std::ceil((hi.z() - lo.z()) / voxel)) + 3;
  const GridFrame& f = g.frame;
  std::vector<Eigen::Matrix3d> t(f.size(), Eigen::Matrix3d::Zero());
  std::unordered_map<size_t, std::vector<Vector3d>> points;  // true points by voxel
  auto voxelOf = [&](const Vector3d& p, int& i, int& j, int& k) {
    const Vector3d v = f.toVoxel(p);
    i = int(std::lround(v.x())), j = int(std::lround(v.y())), k = int(std::lround(v.z()));
    return f.inside(i, j, k);
  };
  for (const auto& s : hair)
    for (size_t k = 0; k + 1 < s.size(); ++k) {
      const Vector3d a = s[k].cast<double>(), b = s[k + 1].cast<double>();
      const double len = (b - a).norm();
      if (len <= 0) continue;
      const Vector3d d = (b - a) / len;
      const int sub = std::max(1, int(std::ceil(len / (0.5 * voxel))));
      for (int q = 0; q < sub; ++q) {
        const Vector3d p = a + (b - a) * ((q + 0.5) / sub);
        int i, j, kk;
        if (!voxelOf(p, i, j, kk)) continue;
        t[f.index(i, j, kk)] += d * d.transpose();
        points[f.index(i, j, kk)].push_back(p);
      }
    }
  auto& orient = g.vectors["orientation"];
  auto& hull = g.scalars["hull"];
  orient.assign(f.size(), Vector3f::Zero());
  hull.assign(f.size(), 0.f);
  for (size_t i = 0; i < f.size(); ++i) {
    if (t[i].trace() <= 0) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(t[i]);
    orient[i] = es.eigenvectors().col(2).cast<float>();
  }
  // Hull: hair voxels dilated by one voxel (a visual hull is never tighter than the hair).
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        if (orient[f.index(i, j, k)].squaredNorm() == 0) continue;
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di)
              if (f.inside(i + di, j + dj, k + dk)) hull[f.index(i + di, j + dj, k + dk)] = 1.f;
      }

  Vector3d centre = Vector3d::Zero();
  size_t nroot_all = 0;
  for (const auto& s : hair) centre += s[0].cast<double>(), ++nroot_all;
  centre /= double(nroot_all);
  centre.y() -= 0.25 * (hi.y() - lo.y());  // inside the skull, below the roots' centroid
  std::vector<Vector3d> roots, normals;
  std::vector<size_t> which;
  const size_t stride = std::max<size_t>(1, hair.size() / nroots);
  for (size_t s = 0; s < hair.size() && roots.size() < nroots; s += stride) {
    roots.push_back(hair[s][0].cast<double>());
    normals.push_back(true_start ? (hair[s][1] - hair[s][0]).cast<double>().normalized()
                                 : (roots.back() - centre).normalized());
    which.push_back(s);
  }
  TraceParams p;
  if (true_start) p.bend_deg = 0;
  OrientationField field(g);
  TraceStats st;
  const auto t0 = std::chrono::steady_clock::now();
  const Strands traced = traceStrands(field, roots, normals, p, &st);
  if (!picture_prefix.empty()) writeStrandPictures(picture_prefix, traced, &roots);
  Quality q;
  q.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  q.nx = f.nx, q.ny = f.ny, q.nz = f.nz;
  q.roots = roots.size();

  std::vector<double> own, any, ratio;
  size_t near = 0, total = 0;
  for (size_t s = 0; s < traced.count(); ++s) {
    const auto& truth = hair[which[s]];
    double so = 0, sa = 0, len = 0, tlen = 0;
    for (size_t k = 0; k + 1 < truth.size(); ++k) tlen += (truth[k + 1] - truth[k]).norm();
    for (size_t k = 0; k < traced.size(s); ++k) {
      const Vector3d x = traced.strand(s)[k].cast<double>();
      if (k) len += (traced.strand(s)[k] - traced.strand(s)[k - 1]).norm();
      double d_own = 1e300;
      for (size_t m = 0; m + 1 < truth.size(); ++m)
        d_own = std::min(d_own, segDist(x, truth[m].cast<double>(), truth[m + 1].cast<double>()));
      double d_any = 1e300;
      int i, j, kk;
      voxelOf(x, i, j, kk);
      for (int dk = -2; dk <= 2; ++dk)
        for (int dj = -2; dj <= 2; ++dj)
          for (int di = -2; di <= 2; ++di) {
            if (!f.inside(i + di, j + dj, kk + dk)) continue;
            auto it = points.find(f.index(i + di, j + dj, kk + dk));
            if (it == points.end()) continue;
            for (const auto& y : it->second) d_any = std::min(d_any, (y - x).norm());
          }
      d_any = std::min(d_any, 3.0 * voxel);  // not found within 2 voxels: count as 3
      so += d_own;
      sa += d_any;
      near += d_any <= voxel ? 1 : 0;
      ++total;
    }
    own.push_back(so / traced.size(s) / voxel);
    any.push_back(sa / traced.size(s) / voxel);
    ratio.push_back(tlen > 0 ? len / tlen : 0);
  }
  q.median_own = median(own);
  std::sort(own.begin(), own.end());
  q.p90_own = own.empty() ? 0 : own[own.size() * 9 / 10];
  q.median_any = median(any);
  q.within1 = total ? double(near) / total : 0;
  q.length_ratio = median(ratio);
  return q;
}

void report(const char* name, const Quality& q) {
  std::printf(
      "%s: grid %dx%dx%d, %zu roots, trace %.1f ms; mean distance to own true strand: median "
      "%.2f, p90 %.2f voxels; to nearest true hair: median %.2f voxels, %.0f %% of points "
      "within 1 voxel; length ratio (median) %.2f\n",
      name, q.nx, q.ny, q.nz, q.roots, q.ms, q.median_own, q.p90_own, q.median_any, 100 * q.within1,
      q.length_ratio);
}

void runOn(const std::string& path, const char* name) {
  const auto hair = readData(path);
  if (hair.empty()) GTEST_SKIP() << path << " not available";
  const std::string pictures = testing::TempDir() + "trace_" + name;
  const Quality a = evaluate(hair, 90, 200, true, pictures);
  std::printf("pictures: %s_front.png, %s_side.png\n", pictures.c_str(), pictures.c_str());
  report((std::string(name) + ", true root direction").c_str(), a);
  EXPECT_LT(a.median_any, 1.0);
  EXPECT_GT(a.within1, 0.6);
  EXPECT_GT(a.length_ratio, 0.3);
}

}  // namespace

TEST(TraceQuality, HarolongoField) {
  runOn(std::string(HAIRGRAPH_SHARED_DIR) + "/assets/hair/harolongo/harolongo.data", "harolongo");
}

TEST(TraceQuality, SyntheticBobTruth) {
  // HAIRGRAPH_SAMPLES_DIR overrides where the samples are (default: the source tree's).
  const char* dir = std::getenv("HAIRGRAPH_SAMPLES_DIR");
  runOn(std::string(dir ? dir : HAIRGRAPH_SOURCE_DIR "/samples") + "/bob/truth/strands.data",
        "bob");
}

TEST(TraceQuality, Timing200RootsOn90x67x67) {
  // Hair-like field: gravity projected onto spheres about the head centre (strands flow down
  // over the head), inside a shell of 12 voxels over a sphere of 22 voxels and below it.
  GridSet g;
  g.frame.nx = 67, g.frame.ny = 90, g.frame.nz = 67;
  g.frame.voxel = 1.0;
  const Vector3d c(33, 60, 33);
  const double r = 22;
  auto& o = g.vectors["orientation"];
  auto& hull = g.scalars["hull"];
  o.assign(g.frame.size(), Vector3f::Zero());
  hull.assign(g.frame.size(), 0.f);
  for (int k = 0; k < g.frame.nz; ++k)
    for (int j = 0; j < g.frame.ny; ++j)
      for (int i = 0; i < g.frame.nx; ++i) {
        const Vector3d p(i, j, k), d = p - c;
        const double dist = d.norm();
        Vector3d n = d / std::max(dist, 1e-9);
        Vector3d t = Vector3d(0, -1, 0) - n * n.dot(Vector3d(0, -1, 0));
        if (p.y() < c.y()) t = Vector3d(0, -1, 0);  // below the equator: straight down
        const bool shell = dist < r + 12 && (dist > r || p.y() < c.y());
        if (!shell || t.norm() < 1e-6) continue;
        o[g.frame.index(i, j, k)] = t.normalized().cast<float>();
        hull[g.frame.index(i, j, k)] = 1.f;
      }
  std::vector<Vector3d> roots, normals;
  for (int a = 0; roots.size() < 200; ++a) {  // a Fibonacci cap above 30 degrees latitude
    const double y = 1.0 - (a + 0.5) / 300.0;
    const double phi = a * M_PI * (3.0 - std::sqrt(5.0));
    const Vector3d n(std::cos(phi) * std::sqrt(1 - y * y), y, std::sin(phi) * std::sqrt(1 - y * y));
    roots.push_back(c + (r + 0.5) * n);
    normals.push_back(n);
  }
  OrientationField field(g);
  TraceStats st;
  traceStrands(field, roots, normals, TraceParams(), &st);  // warm up TBB
  double best = 1e300;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    traceStrands(field, roots, normals, TraceParams(), &st);
    best = std::min(
        best,
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf(
      "timing: %zu roots on %dx%dx%d, %zu points (mean length %.0f voxels, %zu by score, "
      "%zu fallback): best of 5 %.2f ms\n",
      st.strands, g.frame.nx, g.frame.ny, g.frame.nz, st.points, st.mean_length,
      st.stopped_by_score, st.fallback, best);
  EXPECT_EQ(st.strands, 200u);
  EXPECT_EQ(st.fallback, 0u);
  EXPECT_GT(st.mean_length, 30.0);
}
