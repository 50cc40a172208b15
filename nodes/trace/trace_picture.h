/// @file trace_picture.h
/// @brief Pictures of strands for people: orthographic front and side views (PNG).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "hairgraph/strands.h"

namespace hairgraph {

/// Writes prefix + "_front.png" (looking along -Z) and prefix + "_side.png" (from +X, the
/// subject's left), strands coloured by index and drawn far to near, roots as dots.
void writeStrandPictures(const std::string& prefix, const Strands& strands,
                         const std::vector<Eigen::Vector3d>* roots = nullptr, int height = 800);

}  // namespace hairgraph
