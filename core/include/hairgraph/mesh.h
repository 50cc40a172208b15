/// @file mesh.h
/// @brief Triangle meshes (OpenMesh) with vertex normals and texture coordinates; OBJ/PLY
/// read and written through OpenMesh's IO (atomic writes).
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <string>

namespace hairgraph {

struct MeshTraits : public OpenMesh::DefaultTraits {
  VertexAttributes(OpenMesh::Attributes::Normal | OpenMesh::Attributes::TexCoord2D);
  FaceAttributes(OpenMesh::Attributes::Normal);
  // Double precision keeps the template head's cm coordinates exact through the pose.
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  using TexCoord2D = OpenMesh::Vec2f;
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;

/// Reads OBJ/PLY/OFF; polygons are triangulated; normals computed when absent.
/// Throws Error naming the file on failure.
TriMesh readMesh(const std::string& path);
/// Writes OBJ/PLY by extension, with vertex normals (recomputed when they are not unit
/// vectors, e.g. never set on a mesh built in code) and texture coordinates when they look
/// set (all finite, |uv| <= 1000, not all zero; OpenMesh leaves unset ones uninitialised).
void writeMesh(const std::string& path, const TriMesh& mesh);

}  // namespace hairgraph
