/// @file grid.h
/// @brief Dense voxel grids over the hair's bounding box, stored as OpenVDB files.
///
/// Nodes compute on dense arrays (the grid is small: about 90 x 67 x 67) and store them in
/// OpenVDB files whose grids share one linear transform (voxel size, origin of voxel 0's
/// centre, world frame of camera.h). Grid names used by the pipeline: "hull" (float, 1 =
/// inside the visual hull), "outer" (float, 1 = filled voxel next to an empty one),
/// "orientation" (Vec3f, unit orientation; zero = unknown), "confidence" (float).
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace hairgraph {

struct GridFrame {
  int nx = 0, ny = 0, nz = 0;
  double voxel = 1.0;                                ///< voxel edge (world units)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< world position of voxel (0,0,0)'s centre

  size_t size() const { return size_t(nx) * ny * nz; }
  size_t index(int i, int j, int k) const { return (size_t(k) * ny + j) * nx + i; }
  /// The (i, j, k) of a linear index: the inverse of index().
  Eigen::Vector3i coords(size_t v) const {
    return {int(v % size_t(nx)), int((v / size_t(nx)) % size_t(ny)), int(v / (size_t(nx) * ny))};
  }
  bool inside(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz;
  }
  Eigen::Vector3d center(int i, int j, int k) const {
    return origin + voxel * Eigen::Vector3d(i, j, k);
  }
  /// Continuous voxel coordinates of a world point (voxel centres at integers).
  Eigen::Vector3d toVoxel(const Eigen::Vector3d& p) const { return (p - origin) / voxel; }
};

/// A set of dense grids sharing one frame.
struct GridSet {
  GridFrame frame;
  std::map<std::string, std::vector<float>> scalars;            ///< size() floats each
  std::map<std::string, std::vector<Eigen::Vector3f>> vectors;  ///< size() vectors each

  const std::vector<float>& scalar(const std::string& name) const;  ///< throws Error
  const std::vector<Eigen::Vector3f>& vector(const std::string& name) const;
};

/// Reads every float and Vec3f grid of a .vdb file into dense arrays (all must share one
/// transform). Throws Error naming the file for missing/foreign/damaged files.
GridSet readGrids(const std::string& path);
/// Writes every grid of the set to one .vdb (zeros are background), atomically.
void writeGrids(const std::string& path, const GridSet& grids);

}  // namespace hairgraph
