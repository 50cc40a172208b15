/// @file comb.h
/// @brief The naive baseline: straight strands combed down from the growth-mesh roots.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "hairgraph/grid.h"
#include "hairgraph/strands.h"

namespace hairgraph {

struct CombParams {
  double lift = 0.5;   ///< step along the root normal before falling (world units)
  double length = 25;  ///< length of the straight fall below the lift point (world units)
  double step = 0.5;   ///< spacing of the points along the fall (world units)
};

struct CombStats {
  size_t strands = 0;
  size_t points = 0;
  size_t left_hull = 0;  ///< strands that stopped on leaving the hull (before `length`)
};

/// One strand per root, in root order: root, root + lift * normal, then straight down (-Y)
/// every `step` for `length`. With a hull (grid "hull", > 0.5 inside) the fall stops at the
/// last point still inside the hull (nearest voxel; outside the grid is outside), so strands
/// hang until they leave the hull; `length` still caps them. Every strand has >= 2 points.
Strands combStrands(const std::vector<Eigen::Vector3d>& roots,
                    const std::vector<Eigen::Vector3d>& normals, const CombParams& p,
                    const GridSet* hull = nullptr, CombStats* stats = nullptr);

}  // namespace hairgraph
