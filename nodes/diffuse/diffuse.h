/// @file diffuse.h
/// @brief Orientation filling in the hidden hair volume (paper 3.2.4): growth-mesh voxels get
/// the mean normal of the triangles crossing them, voxels inside the head come from Embree
/// ray casts, and the tensor D D^T is diffused from the known voxels (Dirichlet) through the
/// rest of the hull by solving Laplace's equation with conjugate gradients.
#pragma once

#include <hairgraph/grid.h>
#include <hairgraph/mesh.h>

#include <array>
#include <cstdint>
#include <vector>

namespace hairgraph {

/// Voxel roles in the Laplace solve.
enum VoxelLabel : uint8_t {
  kExcluded = 0,  ///< not in the domain (outside the hull, or inside the head): no flux (Neumann)
  kUnknown = 1,   ///< solved for
  kKnown = 2,     ///< Dirichlet value
};

/// Symmetric 3x3 tensor as (xx, xy, xz, yy, yz, zz).
using Tensor6 = std::array<float, 6>;
Tensor6 outerProduct(const Eigen::Vector3f& d);
/// Unit eigenvector of the largest (or smallest) eigenvalue; zero for a zero tensor.
Eigen::Vector3f tensorOrientation(const Tensor6& t, bool largest = true);

struct LaplaceStats {
  int iterations = 0;
  double relative_residual = 0;  ///< worst over the six components
  size_t unknowns = 0;
};

/// Solves the graph Laplace equation (6-neighbours inside the domain) for every channel of
/// `values` at kUnknown voxels; kKnown voxels keep their values. Matrix-free conjugate
/// gradients with a Jacobi preconditioner, the six channels in lockstep, started from a
/// coarse-grid solution (a cascade of half-resolution solves). TBB-parallel.
LaplaceStats solveLaplace(const GridFrame& frame, const std::vector<uint8_t>& label,
                          std::vector<Tensor6>& values, double tolerance = 1e-4,
                          int max_iterations = 5000, bool cascade = true);

/// Voxels crossed by the mesh's triangles (dense sampling at a third of a voxel) and the mean
/// unit normal of the triangles crossing each; zero where none.
std::vector<Eigen::Vector3f> meshVoxelNormals(const GridFrame& frame, const TriMesh& mesh);

/// 1 where a voxel centre lies inside the (possibly open) mesh: rays in 26 directions
/// (Embree occlusion queries); inside when at most `max_escapes` rays miss the mesh.
/// Only voxels with `where[i] != 0` are tested (all if `where` is empty).
std::vector<uint8_t> insideMesh(const GridFrame& frame, const TriMesh& mesh,
                                const std::vector<uint8_t>& where = {}, int max_escapes = 4);

/// 1 in the voxels of every column whose vertical line (nudged off the voxel centre by a
/// fraction of a voxel, never through a vertex or along an edge) crosses the mesh an odd
/// number of times, below its lowest crossing. A bust closed above and open below is
/// crossed an odd number of times exactly by the lines that leave through its open bottom,
/// i.e. run down inside the body: this is that body, taken to go on straight down (trace's
/// bust test). Depends on the head alone, so it is made here, where the head is read anyway.
std::vector<uint8_t> belowOpenBottom(const GridFrame& frame, const TriMesh& mesh);

struct DiffuseParams {
  double tolerance = 1e-4;  ///< CG relative residual
  int max_iterations = 5000;
  bool largest = true;  ///< eigenvector of the largest eigenvalue (false: the paper's "smallest")
  int max_escapes = 4;  ///< inside-head test, of 26 rays
  bool cascade = true;  ///< coarse-grid initial guess
  /// Growth voxels: the scalp normal turned this far toward gravity's direction along the
  /// scalp (0 = the normal, the paper; 90 = along the scalp, downhill). The node's default is
  /// 45; the struct keeps the paper's 0.
  double growth_bend_deg = 0;
  /// Observed voxels (ours; 0 = off, the paper): this fraction of the direction's component
  /// along the hull's outward normal is removed where the direction lies within
  /// `flatten_deg` of the hull's surface, so that the field runs along the hair's outside
  /// instead of out of it; only within `flatten_near` voxels of the head (0 = everywhere).
  double flatten = 0;
  double flatten_deg = 45;
  int flatten_near = 0;
  /// `flatten` spares the hull's downward-facing surface: where the outward normal points
  /// more than this angle below the horizontal (the curtain's bottom, where hair hangs out of
  /// the hull and ends); 90 = spares none.
  double flatten_down_deg = 90;
  /// `flatten` only where the direction, pointing down (as trace walks strands from the
  /// roots), leaves the hull (d . n > 0); false: on both sides (session 8's rule).
  bool flatten_leaving = false;
  /// `flatten` only where the observed direction is coherent: the mean |cos| to the observed
  /// voxels' directions within 2 voxels (box) at least cos(this) (curly hair's observations are
  /// not); 90 = off.
  double flatten_coherent_deg = 90;
};

/// The hull's outward normal at voxel (i, j, k): the mean offset of the voxels outside
/// `in_hull` (or outside the grid) within 2 voxels; zero when there are none.
Eigen::Vector3f hullNormal(const GridFrame& frame, const std::vector<uint8_t>& in_hull, int i,
                           int j, int k);

/// A growth voxel's direction: the unit normal n turned by `bend_deg` toward (0,-1,0)'s
/// component along the surface; n itself where that component vanishes (crown, chin).
Eigen::Vector3f bendTowardGravity(const Eigen::Vector3f& n, double bend_deg);

struct DiffuseResult {
  std::vector<Eigen::Vector3f> orientation;  ///< unit in the domain, zero elsewhere
  std::vector<uint8_t> known, inside_head, growth;
  std::vector<uint8_t> below_bust;  ///< belowOpenBottom of the head
  LaplaceStats stats;
  double seconds_inside = 0, seconds_growth = 0, seconds_solve = 0, seconds_eigen = 0;
};

/// The node's algorithm. `hull` and `orientation` are the orient3d node's grids (orientation
/// zero = unknown); meshes are in the world frame.
DiffuseResult diffuseOrientation(const GridFrame& frame, const std::vector<float>& hull,
                                 const std::vector<Eigen::Vector3f>& orientation,
                                 const TriMesh& growth, const TriMesh& head,
                                 const DiffuseParams& params);

}  // namespace hairgraph
