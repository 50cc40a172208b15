/// @file trim.h
/// @brief The U-shape trimming heuristic of paper section 3.3.2.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "hairgraph/strands.h"

namespace hairgraph {

struct TrimStats {
  size_t strands = 0;
  size_t trimmed = 0;       ///< strands cut (by either rule)
  size_t deep_trimmed = 0;  ///< of those, cut by the deep-U rule only
  size_t points_removed = 0;
};

/// Number of leading points of a strand (root first, Y up) to keep: n if it is not a U, else
/// j + 1 where j is the paper's trimming vertex. Always >= min(n, 2).
///
/// With 1-based points p_1..p_n as in the paper: i = smallest index with y_i - y_{i-1} < 0;
/// c = #{k > i : y_k - y_{k-1} > 0}; if c > mu (n - i - 1) the strand is cut at j, the
/// smallest index > i with y_{j+1} - y_j > 0 (p_j, the bottom of the U, is kept).
size_t uShapeKeep(const Eigen::Vector3f* pts, size_t n, double mu);

/// Number of leading points to keep so that no vertex lies more than `depth` below both an
/// earlier and a later vertex (a U deep enough to hold water, the eval's U-shape; ours, not the
/// paper's): n if there is none, else up to the lowest point of the first such dip. Curly
/// strands rise in small steps, so the paper's count of rising vertices can miss a deep U.
/// depth <= 0 turns the rule off. Always >= min(n, 2).
size_t deepUKeep(const Eigen::Vector3f* pts, size_t n, double depth);

/// Applies uShapeKeep and then deepUKeep (when deep_u > 0) to every strand (the strand count
/// and order never change).
Strands trimStrands(const Strands& in, double mu, TrimStats* stats = nullptr, double deep_u = 0);

}  // namespace hairgraph
