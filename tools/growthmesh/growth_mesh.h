/// @file growth_mesh.h
/// @brief The growth mesh (the roots of the guide strands): the scalp of the template head,
/// evenly resampled to a number of roots, Delaunay-triangulated and relaxed on the head.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "hairgraph/mesh.h"

namespace hairgraph {

/// How the scalp is cut out of the ICT head and remeshed (template frame, cm).
struct GrowthMeshParams {
  int roots = 200;          ///< target vertex count (the paper used 123-209)
  int first_vertex = 9409;  ///< ICT "head and neck" vertex range (inclusive): the scalp is in it
  int last_vertex = 11247;
  /// The scalp is the part of that range above the plane y = cut_y0 + cut_slope * z:
  /// high in front (above the ears and brow), low at the back (down to the nape).
  double cut_y0 = 4.0;
  double cut_slope = 1.06;
  int relax_iterations = 12;  ///< Laplacian relaxation + re-triangulation rounds
};

/// Facts about a growth mesh, for the tool's report and the tests.
struct GrowthMeshStats {
  size_t vertices = 0, faces = 0, boundary_vertices = 0;
  double min_angle_deg = 0;     ///< smallest triangle angle
  double frac_below_25deg = 0;  ///< fraction of triangles with an angle below 25 degrees
  double mean_edge = 0, min_edge = 0, max_edge = 0;  ///< cm
};

/// Cuts the scalp out of the template head and remeshes it. The result has outward unit
/// vertex normals (interpolated from the head at each root) and stereographic UVs.
/// Throws Error if the head is not the ICT topology or the cut leaves nothing.
TriMesh makeGrowthMesh(const TriMesh& head, const GrowthMeshParams& params);

/// Shape and size statistics of a triangle mesh.
GrowthMeshStats growthMeshStats(const TriMesh& mesh);

/// Closest points on a triangle mesh (brute force: the meshes here have a few thousand faces).
class SurfaceProjector {
 public:
  explicit SurfaceProjector(const TriMesh& surface);
  /// Closest point on the surface; `normal` gets the interpolated vertex normal there.
  Eigen::Vector3d closest(const Eigen::Vector3d& p, Eigen::Vector3d* normal = nullptr) const;
  /// Closest point on the surface's boundary edges (p itself if there are none).
  Eigen::Vector3d closestOnBoundary(const Eigen::Vector3d& p) const;

 private:
  std::vector<Eigen::Vector3d> a_, b_, c_;     // triangle corners
  std::vector<Eigen::Vector3d> na_, nb_, nc_;  // their vertex normals
  std::vector<Eigen::Vector3d> e0_, e1_;       // boundary edges
};

}  // namespace hairgraph
