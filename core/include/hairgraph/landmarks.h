/// @file landmarks.h
/// @brief 68 facial landmarks of one view (iBUG / Multi-PIE order, dlib's), in pixels.
/// File form: YAML `{version: 1, view: "000", confidence: c, points: [[col, row], ...]}`.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace hairgraph {

struct Landmarks {
  std::string view;
  double confidence = 1.0;              ///< 0..1
  std::vector<Eigen::Vector2d> points;  ///< 68 pixel positions (col, row)
};

Landmarks readLandmarks(const std::string& path);
void writeLandmarks(const std::string& path, const Landmarks& lm);

}  // namespace hairgraph
