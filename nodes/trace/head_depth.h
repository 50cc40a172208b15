/// @file head_depth.h
/// @brief The posed head's depth buffer in each view (trace's mask test) and its file form,
/// so that a rerun after one view's strokes changed does not rasterise the head again.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hairgraph/camera.h"
#include "hairgraph/mesh.h"

namespace hairgraph {

/// Port type of a head depth file (headdepth's output, trace's `head_depth` input).
constexpr const char* kHeadDepthPort = "head_depth";

/// World direction from the subject toward the camera, from the projection itself (so that
/// tilted cameras work too).
Eigen::Vector3d viewToward(const Camera& camera);

/// The head's depth buffer in an image of `size` seen by `camera` (CV_32F): at each pixel
/// centre the largest depth along viewToward (nearest the camera) of the head's triangles,
/// -inf where no triangle covers it.
cv::Mat headDepthBuffer(const Camera& camera, const TriMesh& head, cv::Size size);

/// One view's head depth buffer with the camera it was made for.
struct HeadDepthView {
  Camera camera;
  cv::Mat depth;  ///< CV_32F, camera.height x camera.width
};

/// Writes the views' buffers (binary, little-endian: each view's camera and the box of its
/// finite pixels; -inf elsewhere). Atomic.
void writeHeadDepths(const std::string& path, const std::vector<HeadDepthView>& views);
/// Reads writeHeadDepths' file; throws Error naming the file on anything malformed.
std::vector<HeadDepthView> readHeadDepths(const std::string& path);

/// True when the two cameras are the same in every field (the same projection and image).
bool sameCamera(const Camera& a, const Camera& b);

}  // namespace hairgraph
