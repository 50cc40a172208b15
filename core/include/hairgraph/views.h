/// @file views.h
/// @brief Every view's hair mask with its camera, as the gathering nodes (hull, orient3d)
/// read them from a list port of masks and an optional cameras port.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hairgraph/camera.h"
#include "hairgraph/node.h"

namespace hairgraph {

/// One view's mask and the camera it was seen through.
struct ViewMask {
  View view;
  Camera camera;
  cv::Mat mask;      ///< CV_8UC1, 0 or 255 (readMask)
  std::string path;  ///< the mask file, for messages
};

/// Decodes every mask (in parallel, TBB) and pairs it with its view's camera:
/// `cameras->find(view)` when cameras are given, else `Camera::nominal` at the mask's size.
/// Keeps the input order. Throws Error starting with `who` and naming the file for a mask
/// without a view, a view missing from the cameras, or a mask whose size differs from its
/// camera's image.
std::vector<ViewMask> readViewMasks(const std::vector<InputFile>& masks, const CameraSet* cameras,
                                    const std::string& who);

/// The same for a node's ports: masks from the list port `masks_port`, cameras from the
/// optional port `cameras_port` when it is connected.
std::vector<ViewMask> readViewMasks(const NodeContext& ctx, const std::string& who,
                                    const std::string& masks_port = "masks",
                                    const std::string& cameras_port = "cameras");

}  // namespace hairgraph
