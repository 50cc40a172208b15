/// @file pose.h
/// @brief Head pose from 2D landmarks in a few views (paper 3.1.3): orthographic least
/// squares for the 3D landmarks (each view with its own 2D offset and scale), then
/// shape matching with scale (Umeyama, paper eq. 1) of the template head's landmark
/// vertices onto them.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "hairgraph/camera.h"
#include "hairgraph/mesh.h"
#include "hairgraph/pose.h"

namespace hairgraph {

/// One view's 2D landmarks with its azimuth and image size.
struct ViewLandmarks {
  std::string view;
  double azimuth_deg = 0.0;
  int width = 0, height = 0;            ///< image size: the nominal camera's centre
  std::vector<Eigen::Vector2d> points;  ///< 68 (col, row)
  double weight = 1.0;                  ///< e.g. the detector's confidence
};

struct PoseOptions {
  bool use_jaw = true;  ///< use the jaw contour points 0-16 (silhouette points on side views)
  bool robust = true;   ///< Huber-reweighted least squares against bad points
  double max_residual = 0.15;    ///< error above this RMS residual, as a fraction of the face size
  double max_rotation_deg = 50;  ///< error if the head is turned more than this from upright-front
  /// A view whose refined scale is off the views' median by more than this factor holds a
  /// wrong face (e.g. a false detection half the face's size) and is left out; 0 = never.
  double max_view_scale = 1.3;
  int max_iterations = 2000;
};

/// Result of the orthographic least squares.
struct LandmarkTriangulation {
  std::vector<Eigen::Vector3d> points;  ///< 3D landmarks, world frame (pixels of the gauge view)
  std::vector<Camera> cameras;          ///< refined per-view cameras (scale, cx, cy)
  std::vector<bool> used;               ///< which landmark indices took part
  double rms = 0.0;                     ///< reprojection RMS, pixels
  int iterations = 0;
};

/// Least-squares 3D landmarks. Gauge: the view nearest azimuth 0 keeps the nominal camera
/// (scale 1, image centre); the remaining depth shift is chosen so that the other views'
/// centres stay as near their image centres as possible. Throws Error for fewer than two
/// views with distinct directions or mismatched point counts.
LandmarkTriangulation triangulateLandmarks(const std::vector<ViewLandmarks>& views,
                                           const PoseOptions& options);

/// Similarity (s, R, t) minimising sum |s R x_i + t - y_i|^2 over the used points (Umeyama).
Pose fitSimilarity(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& y,
                   const std::vector<bool>& used);

struct PoseEstimate {
  Pose pose;                            ///< template -> world; residual = RMS 3D landmark misfit
  LandmarkTriangulation triangulation;  ///< of the views kept
  std::vector<std::string> dropped;     ///< views left out (PoseOptions::max_view_scale)
  double relative_residual = 0.0;       ///< residual / face size (RMS landmark radius, world)
  double turn_deg = 0.0;                ///< rotation angle of R
};

/// The whole estimate; throws Error (naming the views) for a bad fit instead of returning a
/// wrong pose.
PoseEstimate estimatePose(const std::vector<ViewLandmarks>& views,
                          const std::vector<Eigen::Vector3d>& template_landmarks,
                          const PoseOptions& options);

/// 68 0-based vertex indices from a text file (whitespace separated, '#' comments).
std::vector<int> readLandmarkIndices(const std::string& path);
/// Template landmarks from a file of either 68 vertex indices of `mesh` (one or more per line)
/// or 68 rows "x y z" (template frame, cm: e.g. landmarks calibrated on renders of the
/// template, see templateFromImages). '#' starts a comment. Throws Error naming the file.
std::vector<Eigen::Vector3d> readTemplateLandmarks(const std::string& path, const TriMesh& mesh);
/// The paper's template landmarks (3.1.3, Figure 4): the 3D landmarks found from renders of
/// the template head by the same detection + least squares, mapped into the template frame
/// with the renders' true pose. Removes the bias between the detector's landmark definitions
/// and the landmark vertices.
std::vector<Eigen::Vector3d> templateFromImages(const std::vector<ViewLandmarks>& views,
                                                const Pose& true_pose, const PoseOptions& options);
/// Writes 68 rows "x y z" (readTemplateLandmarks' second form), atomically.
void writeTemplateLandmarks(const std::string& path, const std::vector<Eigen::Vector3d>& pts,
                            const std::string& comment);
/// Positions of the indexed vertices; throws Error naming `what` for an index out of range.
std::vector<Eigen::Vector3d> landmarkVertices(const TriMesh& mesh, const std::vector<int>& indices,
                                              const std::string& what);
/// The mesh moved by the pose (positions by s R p + t, normals by R).
TriMesh transformMesh(const TriMesh& mesh, const Pose& pose);
/// Angle of the rotation between two rotation matrices, degrees.
double rotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);
/// Orthographic projection of a world point with a camera of azimuth only (camera.h form).
Eigen::Vector2d projectOrtho(const Camera& cam, const Eigen::Vector3d& p);

}  // namespace hairgraph
