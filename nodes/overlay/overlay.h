/// @file overlay.h
/// @brief Strands drawn over a view's photo through that view's camera: the picture that
/// tells a person at a glance whether the reconstruction follows the hair.
#pragma once

#include <opencv2/core.hpp>

#include "hairgraph/camera.h"
#include "hairgraph/strands.h"

namespace hairgraph {

struct OverlayStyle {
  int thickness = 1;  ///< line width in pixels
  double dim = 0.6;   ///< the photo is darkened to this fraction so strands stand out
  bool roots = true;  ///< mark each strand's root with a dot
};

/// Draws every strand (world frame) projected by `cam` over a copy of `photo` (8-bit BGR or
/// grey), one hue per strand (by index, so neighbouring guides differ), anti-aliased.
cv::Mat drawStrandsOver(const cv::Mat& photo, const Strands& strands, const Camera& cam,
                        const OverlayStyle& style = {});

}  // namespace hairgraph
