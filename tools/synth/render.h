/// @file render.h
/// @brief Embree renderer of a head and its hair strands (world frame of camera.h):
/// Kajiya-Kay hair with highlights and self-shadowing, Lambert skin, plain or textured
/// background; writes the photo and the exact truth (hair mask, 2D orientation) at once.
#pragma once

#include <hairgraph/camera.h>
#include <hairgraph/strands.h>

#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <vector>

namespace hairgraph {

/// How a view is rendered (world units are pixels of the nominal camera).
struct RenderSettings {
  int supersample = 3;               ///< n x n samples per pixel
  bool shadows = true;               ///< hair self-shadowing (counted hair crossings)
  float exposure = 1.f;              ///< linear multiplier before the tone curve
  float noise = 0.f;                 ///< sensor noise sigma, in 8-bit grey levels
  bool textured_background = false;  ///< a mottled wall instead of a plain one
  Eigen::Vector3f background{0.46f, 0.47f, 0.50f};  ///< linear RGB of the wall
  Eigen::Vector3f skin{0.55f, 0.33f, 0.24f};        ///< linear RGB albedo of the head
  Eigen::Vector3f cloth{0.05f, 0.07f, 0.12f};       ///< linear RGB albedo of the clothing
  /// > 0: pinhole camera this far from the world origin along towardCamera (world units),
  /// focal length distance * scale pixels, so the plane through the origin keeps the scale.
  double perspective_distance = 0.0;
  uint64_t seed = 1;  ///< sample jitter and noise
};

/// Output of one view.
struct RenderResult {
  cv::Mat image;     ///< CV_8UC3, BGR
  cv::Mat mask;      ///< CV_8UC1, 255 where at least half the samples see hair first
  cv::Mat angle;     ///< CV_32F, orientation of the seen strands (orient_map.h), 0 off hair
  cv::Mat coverage;  ///< CV_32F, fraction of samples that see hair first
};

/// Where a ray of a view starts and goes (orthographic or pinhole), and how points project.
struct ViewGeometry {
  Camera camera;
  double perspective_distance = 0.0;
  Eigen::Vector2d project(const Eigen::Vector3d& p) const;
  /// Ray through pixel position (col, row) (pixel centres at +0.5).
  void ray(double col, double row, Eigen::Vector3d& origin, Eigen::Vector3d& dir) const;
  /// Orientation angle (orient_map.h convention, [0, pi)) of a world tangent at p.
  double orientation(const Eigen::Vector3d& p, const Eigen::Vector3d& tangent) const;
};

class HairRenderer {
 public:
  /// head_* in world units; strands in world units with one colour (linear RGB) per strand
  /// (empty: a brown); hair_radius in world units. `head_centre`: for highlight shifts.
  /// Triangles from `cloth_begin` on are clothing (default: none).
  HairRenderer(const std::vector<Eigen::Vector3f>& head_vertices,
               const std::vector<Eigen::Vector3i>& head_triangles, const Strands& strands,
               const std::vector<Eigen::Vector3f>& strand_colours, float hair_radius,
               const Eigen::Vector3f& head_centre, size_t cloth_begin = size_t(-1));
  ~HairRenderer();
  HairRenderer(const HairRenderer&) = delete;
  HairRenderer& operator=(const HairRenderer&) = delete;

  /// Triangles [begin, end) are eyeballs around these centres (world), looking along +Z of
  /// the template (world direction `gaze`): sclera, iris, pupil and a wet highlight.
  void setEyes(size_t begin, size_t end, const std::vector<Eigen::Vector3f>& centres,
               const Eigen::Vector3f& gaze);

  /// Skin marks (eyebrows): capsules around world segments, blended into the skin albedo.
  void setSkinMarks(const std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>>& segments,
                    float radius, const Eigen::Vector3f& colour);

  /// Renders one view; `progress(rows_done, rows)` is called now and then (any thread).
  RenderResult render(const ViewGeometry& view, const RenderSettings& settings,
                      const std::function<void(int, int)>& progress = {}) const;
  /// True if p is the first thing the camera sees along its ray (within tolerance).
  bool visible(const ViewGeometry& view, const Eigen::Vector3d& p, double tolerance) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hairgraph
