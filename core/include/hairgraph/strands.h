/// @file strands.h
/// @brief Hair strands (polylines, root first) and their compact binary form.
///
/// Binary form ".hgs", little-endian: char[8] "HGSTRND\0", uint32 version (1),
/// uint32 numStrands, uint32 numPoints, uint32 flags (bit0: per-strand root face/uv
/// present), uint32 counts[numStrands], float32 xyz[numPoints][3]; with flags bit0 then
/// uint32 rootFace[numStrands], float32 rootUv[numStrands][2] (read and skipped; writers here
/// set flags 0). Everything is checked on read: a truncated or foreign file is an Error,
/// never a crash.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace hairgraph {

struct Strands {
  /// offsets[i] .. offsets[i+1] are the points of strand i; offsets.size() == count()+1.
  std::vector<uint32_t> offsets{0};
  std::vector<Eigen::Vector3f> points;

  size_t count() const { return offsets.size() - 1; }
  size_t size(size_t i) const { return offsets[i + 1] - offsets[i]; }
  const Eigen::Vector3f* strand(size_t i) const { return points.data() + offsets[i]; }
  void add(const std::vector<Eigen::Vector3f>& pts) {
    points.insert(points.end(), pts.begin(), pts.end());
    offsets.push_back(static_cast<uint32_t>(points.size()));
  }
};

/// Resamples a polyline to m points spaced equally along its arc length (m-1 equal edges);
/// the first and last points are kept (the export node's guides, hairgraph-eval's ceiling). A
/// polyline of zero length (or one point) becomes a straight stub of `stub_length` along `stub_dir`
/// from its first point.
std::vector<Eigen::Vector3f> resamplePolyline(const Eigen::Vector3f* pts, size_t n, int m,
                                              const Eigen::Vector3f& stub_dir, float stub_length);

/// The first vertex of a polyline (Y up) lying more than `depth` below both an earlier and a
/// later vertex: the bottom of a U that would hold water (hairgraph-eval's U-shape, trim's
/// deep-U rule); n if there is none.
size_t firstDeepDip(const Eigen::Vector3f* pts, size_t n, double depth);

Strands readStrands(const std::string& path);
void writeStrands(const std::string& path, const Strands& s);
/// PLY polylines (vertices + edges), for viewers.
void writeStrandsPly(const std::string& path, const Strands& s);
/// Reads PLY polylines (ascii or binary_little_endian; "vertex" x/y/z + "edge"
/// vertex1/vertex2 elements, edges pointing root to tip). Vertices without edges become
/// one-point strands.
Strands readStrandsPly(const std::string& path);

}  // namespace hairgraph
