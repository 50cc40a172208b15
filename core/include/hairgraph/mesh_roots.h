/// @file mesh_roots.h
/// @brief A growth mesh's roots: vertex positions and unit vertex normals, in vertex order.
#pragma once

#include "hairgraph/mesh.h"

#include <Eigen/Core>
#include <vector>

namespace hairgraph {

/// Vertex positions and unit vertex normals of a mesh, in vertex order (the guides' order).
/// Normals are computed from the faces when the mesh carries none (or only zero ones); a
/// vertex whose normal is still zero (no faces) gets +Y, the template's up.
void meshRoots(TriMesh& mesh, std::vector<Eigen::Vector3d>& roots,
               std::vector<Eigen::Vector3d>& normals);

}  // namespace hairgraph
