/// @file camera.h
/// @brief Orthographic view cameras and the frames everyone relies on.
///
/// World ("images'") frame: right-handed, Y up, the face looks along +Z, the subject's left
/// is +X. Views sit on a circle around Y: azimuth 0 is the front (camera on +Z looking
/// along -Z), 45 is front-left (camera between +Z and +X), 90 the left side, ... 315.
/// For azimuth a the camera's axes are
///   right = ( cos a, 0, -sin a)   up = (0, 1, 0)   toward camera = (sin a, 0, cos a)
/// and a world point p projects (orthographically) to pixel
///   col = cx + scale * dot(p, right),   row = cy - scale * dot(p, up)
/// with pixel centres at integer + 0.5 (OpenCV's pixel (i, j) covers [j, j+1) x [i, i+1)).
/// The nominal camera of a capture has scale 1 and (cx, cy) at the image centre, so the
/// world frame is measured in pixels of the working image height; the pose (pose.h) maps
/// the template head's centimetres into it. Synthetic captures write their true cameras.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace hairgraph {

struct Camera {
  std::string view;          ///< "045"
  double azimuth_deg = 0.0;  ///< view azimuth
  /// Tilt above the horizontal (0 for the nominal camera): the camera basis turns about
  /// right, toward = cos(e) toward0 + sin(e) Y, up = cos(e) Y - sin(e) toward0.
  double elevation_deg = 0;
  /// Roll about the viewing axis, applied after elevation (counter-clockwise seen from the
  /// camera): right = cos(r) right1 + sin(r) up1, up = -sin(r) right1 + cos(r) up1.
  double roll_deg = 0;
  double scale = 1.0;         ///< pixels per world unit
  double cx = 0.0, cy = 0.0;  ///< pixel position of the world origin
  int width = 0, height = 0;  ///< image size in pixels

  Eigen::Vector3d right() const;
  Eigen::Vector3d up() const;
  Eigen::Vector3d towardCamera() const;  ///< unit vector from the subject toward the camera
  /// Pixel (col, row) of a world point.
  Eigen::Vector2d project(const Eigen::Vector3d& p) const;
  /// 2D image direction (col, row) -> world direction in the image plane (unit).
  Eigen::Vector3d liftDirection(const Eigen::Vector2d& d_pixels) const;
  /// Nominal camera for a view of a capture: scale 1, centre of the image.
  static Camera nominal(const std::string& view, double azimuth_deg, int width, int height);
};

/// Cameras of all views; YAML file form (`version: 1`, `cameras: [...]`), each camera a map
/// `{view, azimuth_deg, elevation_deg, roll_deg, scale, cx, cy, width, height}` (view,
/// azimuth_deg, cx, cy required; elevation/roll default 0, scale 1, width/height 0).
struct CameraSet {
  std::vector<Camera> cameras;
  const Camera& find(const std::string& view) const;  ///< throws Error if absent
};
CameraSet readCameras(const std::string& path);
void writeCameras(const std::string& path, const CameraSet& cams);

}  // namespace hairgraph
