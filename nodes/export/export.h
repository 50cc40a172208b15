/// @file export.h
/// @brief Export of guide strands: pose inversion, arc-length resampling with the root pinned
/// on its growth-mesh vertex, growth-mesh triangles/UVs, and the OBJ polyline writer.
#pragma once

#include <hairgraph/mesh.h>
#include <hairgraph/pose.h>
#include <hairgraph/strands.h>

#include "apx.h"

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hairgraph {

/// TressFX accepts only these vertex counts per strand.
constexpr std::array<int, 5> kTfxVertexCounts{4, 8, 16, 32, 64};

/// The smallest TressFX vertex count >= m (64 when m > 64).
int tfxVertexCount(int m);

/// Resamples every strand to m points (root kept; resamplePolyline, hairgraph/strands.h).
Strands resampleStrands(const Strands& s, int m);

/// The growth mesh's triangles (vertex indices) and the UV of every face corner.
struct GrowthFaces {
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<Eigen::Vector2f> corner_uvs;  ///< 3 per triangle, in corner order
  std::vector<Eigen::Vector2f> vertex_uvs;  ///< one per vertex (strand root UV)
};
GrowthFaces growthFaces(const TriMesh& growth);

/// Guides ready for export: template frame (cm), exactly m points each, one per growth vertex.
struct Guides {
  Strands strands;
  int vertices = 0;      ///< m
  size_t stubs = 0;      ///< strands that had no length and became a short stub along the normal
  size_t truncated = 0;  ///< strands cut before a non-finite point
  double max_root_offset =
      0.0;  ///< largest distance (cm) between a strand's own root and its vertex
};

/// Moves world-frame strands into the template frame (inverse pose), pins each root on its
/// growth-mesh vertex (strand i belongs to vertex i) and resamples to m points.
/// Throws Error when the strand count is not the growth-mesh vertex count or m < 2.
Guides prepareGuides(const Strands& world, const Pose& pose, const TriMesh& growth, int m,
                     float stub_length = 0.1f);

/// OBJ polylines: one `v` per point and one two-vertex `l` element per edge (1-based), so
/// that Blender 3.4, which truncates longer `l` lines, imports every segment.
std::string strandsObjText(const Strands& s);
void writeStrandsObj(const std::string& path, const Strands& s);

/// How the .tfx is written when m is not a TressFX count.
enum class TfxCountPolicy {
  Next,   ///< resample the .tfx strands to tfxVertexCount(m) points and warn
  Error,  ///< refuse (throw Error)
};

struct ExportOptions {
  int vertices = 8;  ///< m: points per exported strand
  TfxCountPolicy tfx_policy = TfxCountPolicy::Next;
  ApxMaterial material;      ///< width (mm) etc.; USD widths are derived from it (cm)
  bool include_head = true;  ///< put the head mesh (when given) into the .fbx
};

/// Output files; an empty path skips that output.
struct ExportPaths {
  std::string apx, fbx, tfx, usda, ply, obj, strands, picture;
};

struct ExportReport {
  Guides guides;
  int tfx_vertices = 0;
  std::vector<std::string> warnings;
};

/// The whole export: prepareGuides, then every writer whose path is set.
ExportReport exportHair(const Strands& world, const Pose& pose, const TriMesh& growth,
                        const TriMesh* head, const ExportOptions& opt, const ExportPaths& paths);

/// The .fbx of exportHair: the growth mesh, and the head when given and opt.include_head. It
/// needs no strands, so a caller may write it beside the rest (paths.fbx empty there).
void writeExportFbx(const std::string& path, const TriMesh& growth, const TriMesh* head,
                    const ExportOptions& opt);

/// A picture for people: front (XY) and side (ZY) orthographic views of the guides (roots
/// marked) over the growth mesh's vertices, template frame.
cv::Mat guidesPicture(const Strands& guides, const TriMesh& growth, int view_size = 480);

}  // namespace hairgraph
