/// @file orient3d.h
/// @brief 3D orientation of the hull's outer voxels from the views' 2D orientation maps
/// (paper 3.2.3): each visible view's 2D direction lifted to a plane normal N = n x v, then
/// D = N1 x N2 (two views) or the least-squares direction of eq. 4 (three or more).
#pragma once

#include <hairgraph/camera.h>
#include <hairgraph/grid.h>
#include <hairgraph/orient_map.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hairgraph {

/// How the views' planes are weighted in eq. 4 (sum_j w_j (N_j . D)^2).
enum class Weighting {
  Confidence,  ///< w_j = c_j^2: more confident views count more (c_j = 5x5 mean confidence)
  Paper,       ///< w_j = sigma_j^2 = 1 / c_j^2, as eq. 4 is printed
  Uniform,     ///< w_j = 1
};
Weighting parseWeighting(const std::string& s);  ///< "confidence" | "paper" | "uniform"

/// One view: camera, hair mask (CV_8UC1) and 2D orientation map, all the camera's size.
struct OrientView {
  Camera camera;
  cv::Mat mask;
  OrientMap orient;
};

struct Orient3dParams {
  Weighting weighting = Weighting::Confidence;
  int box = 5;  ///< side of the box averaging the 2D confidence (paper 5)
  /// The 2D orientation is averaged (confidence-weighted doubled angles) over a box of this
  /// many voxel widths around the projected centre; 0 = a bilinear point sample.
  double footprint = 1.0;
  /// Pixels within this distance of the mask's edge are not used: there the 2D filters
  /// respond to the silhouette, not to the strands (half of orient2d's 9 x 9 kernel).
  int border = 4;
  /// Iteratively reweighted rounds (Cauchy weights on the plane residuals |N_j . D|) that
  /// down-weight views disagreeing with the others; 0 = plain least squares (eq. 4).
  int robust_rounds = 3;
  double robust_scale = 0.26;  ///< residual scale of the Cauchy weights (sin 15 deg)
  /// Ambiguous voxels (middle eigenvalue < ambiguity x largest: the planes nearly share a
  /// normal) take the direction of the ambiguous plane closest to the radial direction from
  /// the grid centre, instead of an arbitrary one.
  /// A view counts when the cosine between (voxel - centre) and its towardCamera exceeds this
  /// (the paper's test is > 0; larger values drop grazing views, which see the voxel on the
  /// silhouette).
  double min_facing = 0.0;
  bool prior = false;  // measured: no gain on bob or long (see README)
  double ambiguity = 0.05;
};

struct Orient3dResult {
  std::vector<Eigen::Vector3f> orientation;  ///< unit, zero = unknown (fewer than 2 visible views)
  std::vector<float> confidence;             ///< 0..1 (see orient3d/README.md)
  size_t outer = 0, solved = 0;              ///< outer voxels, of which oriented
  size_t by_views[9] = {};                   ///< outer voxels by number of visible views (8 = 8+)
};

/// Orientation of every voxel with outer != 0. `hull`/`outer` are the hull node's grids.
Orient3dResult computeOrientation3d(const GridFrame& frame, const std::vector<float>& outer,
                                    const std::vector<OrientView>& views,
                                    const Orient3dParams& params);

/// D from the planes' normals N_j (unit) and weights: two planes -> N1 x N2; three or more
/// -> eigenvector of the smallest eigenvalue of sum_j w_j N_j N_j^T. Returns zero when
/// degenerate (fewer than two planes or parallel planes). `quality` (optional) in [0, 1]:
/// |N1 x N2| for two planes, 1 - lambda_min / lambda_mid for more.
Eigen::Vector3d orientationFromPlanes(const std::vector<Eigen::Vector3d>& normals,
                                      const std::vector<double>& weights,
                                      double* quality = nullptr);

/// 2D orientation at a continuous pixel position (col, row), bilinear on the confidence-
/// weighted doubled-angle vector. Returns false where no confident pixel is near.
bool sampleOrientation(const OrientMap& map, double col, double row, double* theta);

/// The map with its confidence-weighted doubled-angle vectors box-averaged over `side`
/// pixels (angle from the mean vector, confidence = the mean vector's length); side <= 1
/// returns the map unchanged.
OrientMap smoothOrientMap(const OrientMap& map, int side);

}  // namespace hairgraph
