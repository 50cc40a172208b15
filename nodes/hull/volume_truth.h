/// @file volume_truth.h
/// @brief Test helpers (header-only) shared by the hull, orient3d and diffuse quality tests:
/// a synthetic capture's truth (strands, pose, cameras) turned into voxel truth.
#pragma once

#include "hairgraph/paths.h"
#include "hull.h"

#include <hairgraph/node.h>
#include <hairgraph/pose.h>
#include <hairgraph/strands.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace hairgraph {
namespace truth {

/// The synthetic capture used for quality figures: <root>/<style>, root = $HAIRGRAPH_SAMPLES
/// or <source>/samples.
inline std::string sampleDir(const std::string& style) {
  const char* env = std::getenv("HAIRGRAPH_SAMPLES");
  return std::string(env ? env : HAIRGRAPH_SOURCE_DIR "/samples") + "/" + style;
}
inline bool haveSample(const std::string& dir) {
  return std::filesystem::exists(dir + "/truth/strands.data") &&
         std::filesystem::exists(dir + "/truth/pose.yaml");
}

/// USC-HairSalon .data: int32 count, per strand int32 n + n float xyz.
inline Strands readUscData(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open " + path);
  Strands s;
  int32_t n = 0;
  in.read(reinterpret_cast<char*>(&n), 4);
  if (!in || n < 0) throw Error("bad .data header in " + path);
  std::vector<Eigen::Vector3f> pts;
  for (int32_t i = 0; i < n; ++i) {
    int32_t m = 0;
    in.read(reinterpret_cast<char*>(&m), 4);
    if (!in || m < 0 || m > 1000000) throw Error("bad strand in " + path);
    pts.resize(size_t(m));
    in.read(reinterpret_cast<char*>(pts.data()), std::streamsize(12 * size_t(m)));
    if (!in) throw Error("truncated " + path);
    s.add(pts);
  }
  return s;
}

inline Strands toWorld(const Strands& s, const Pose& pose) {
  Strands w = s;
  for (auto& p : w.points) p = pose.apply(p.cast<double>()).cast<float>();
  return w;
}

/// Per-voxel tensor sum of unit strand tangents (samples every quarter voxel) and counts.
struct TruthField {
  std::vector<Eigen::Matrix3f> tensor;
  std::vector<int> count;
};

inline TruthField strandField(const GridFrame& f, const Strands& world) {
  TruthField t{std::vector<Eigen::Matrix3f>(f.size(), Eigen::Matrix3f::Zero()),
               std::vector<int>(f.size(), 0)};
  for (size_t s = 0; s < world.count(); ++s) {
    const Eigen::Vector3f* p = world.strand(s);
    for (size_t i = 0; i + 1 < world.size(s); ++i) {
      const Eigen::Vector3f d = p[i + 1] - p[i];
      const float len = d.norm();
      if (len <= 0) continue;
      const Eigen::Vector3f u = d / len;
      const int n = std::max(1, int(std::ceil(len / (0.25 * f.voxel))));
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3f q = p[i] + d * ((k + 0.5f) / n);
        const Eigen::Vector3d v = f.toVoxel(q.cast<double>()).array().round();
        const int a = int(v.x()), b = int(v.y()), c = int(v.z());
        if (!f.inside(a, b, c)) continue;
        const size_t idx = f.index(a, b, c);
        t.tensor[idx] += u * u.transpose();
        ++t.count[idx];
      }
    }
  }
  return t;
}

/// Sum over the (2r+1)^3 neighbourhood (for voxels near, not on, strands).
inline TruthField widen(const GridFrame& f, const TruthField& t, int r) {
  TruthField w{std::vector<Eigen::Matrix3f>(f.size(), Eigen::Matrix3f::Zero()),
               std::vector<int>(f.size(), 0)};
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const size_t idx = f.index(i, j, k);
        if (!t.count[idx]) continue;
        for (int c = -r; c <= r; ++c)
          for (int b = -r; b <= r; ++b)
            for (int a = -r; a <= r; ++a)
              if (f.inside(i + a, j + b, k + c)) {
                const size_t o = f.index(i + a, j + b, k + c);
                w.tensor[o] += t.tensor[idx];
                w.count[o] += t.count[idx];
              }
      }
  return w;
}

inline Eigen::Vector3f principal(const Eigen::Matrix3f& m) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es;
  es.computeDirect(m);
  return es.eigenvectors().col(2);
}

inline double angleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const double c = std::abs(double(a.normalized().dot(b.normalized())));
  return std::acos(std::min(1.0, c)) * 180.0 / M_PI;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[size_t(q * double(v.size() - 1))];
}

}  // namespace truth
}  // namespace hairgraph
