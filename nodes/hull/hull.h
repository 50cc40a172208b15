/// @file hull.h
/// @brief Visual hull of the hair from the views' masks (paper 3.2.2) on a dense voxel grid,
/// plus small dense-grid helpers (morphology through OpenVDB, outer voxels, pictures).
#pragma once

#include <hairgraph/camera.h>
#include <hairgraph/grid.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hairgraph {

namespace detail {
/// col/row of a world point as an affine map (orthographic cameras are affine), so that
/// per-voxel loops need no trigonometry.
struct AffineProjection {
  Eigen::Matrix<double, 2, 3> a;
  Eigen::Vector2d b;
  explicit AffineProjection(const Camera& c) {
    b = c.project(Eigen::Vector3d::Zero());
    for (int d = 0; d < 3; ++d) a.col(d) = c.project(Eigen::Vector3d::Unit(d)) - b;
  }
  Eigen::Vector2d operator()(const Eigen::Vector3d& p) const { return a * p + b; }
};
}  // namespace detail

/// One view: its camera and its hair mask (CV_8UC1, >= 128 = hair), same size as the camera.
struct MaskView {
  Camera camera;
  cv::Mat mask;
};

struct HullParams {
  int resolution = 90;  ///< cells along the longest axis of the hair's bounding box
  int min_views =
      3;  ///< a voxel is in when it is hair in MORE than min_views views (count > min_views)
  int erode = 2;    ///< erosion iterations (6-neighbour), then
  int dilate = 2;   ///< dilation iterations
  int padding = 2;  ///< empty voxels kept around the filled ones in the final grid
  /// Fill each mask's holes (not-hair regions that do not reach the image border) before
  /// voting: a visual hull is built from silhouettes, and a hole in a hair silhouette is a
  /// segmentation miss (shadowed hair) more often than a gap one can see through.
  bool fill_holes = false;
  /// Snap the final grid to a fixed lattice (ours): the voxel rounded to one of `snap`
  /// sizes per octave and voxel centres at whole multiples of it in the world frame, so that
  /// a mask edit that leaves the hair's box about the same leaves every voxel where it was
  /// (the box only gains or loses border slices). 0 = off: `resolution` cells over the box,
  /// centred on it (every mask edit shifts and rescales every voxel).
  int snap = 0;
};

/// The mask with its holes filled: not-hair pixels not 4-connected to the image border
/// become hair (255). `filled` (optional) receives how many pixels changed.
cv::Mat fillMaskHoles(const cv::Mat& mask, size_t* filled = nullptr);

struct HullResult {
  GridFrame frame;
  std::vector<uint8_t> hull;   ///< 1 = filled
  std::vector<uint8_t> outer;  ///< 1 = filled with an empty 6-neighbour (or on the grid border)
  std::vector<std::string> warnings;
  int effective_min_views = 3;  ///< threshold actually used (lowered when too few views have hair)
  std::vector<size_t> filled_pixels;  ///< per view, hole pixels filled (with fill_holes)
};

/// Full node algorithm: box estimate from the masks, first hull, tightened box, final hull.
/// Throws Error when no view has hair or when the hull comes out empty.
HullResult computeHull(const std::vector<MaskView>& views, const HullParams& params);

/// Cubic voxels over a box: `resolution` cells along its longest axis, grid centred on the box.
GridFrame frameForBox(const Eigen::AlignedBox3d& box, int resolution);
/// frameForBox's voxel rounded to the nearest of `rungs` sizes per octave (2^(m / rungs)
/// world units) and the centres at whole multiples of it, covering the box; rungs <= 0:
/// frameForBox.
GridFrame snappedFrameForBox(const Eigen::AlignedBox3d& box, int resolution, int rungs);
/// Votes: for each voxel, in how many views its centre projects onto a hair pixel (pixels
/// outside a view's image are not hair). TBB over z slices.
std::vector<uint8_t> countHairViews(const GridFrame& frame, const std::vector<MaskView>& views);
/// `rounds` erosions then `rounds2` dilations (face neighbours) with OpenVDB morphology.
void erodeDilate(const GridFrame& frame, std::vector<uint8_t>& filled, int erode, int dilate);
/// Filled voxels with an empty 6-neighbour; outside the grid counts as empty.
std::vector<uint8_t> outerVoxels(const GridFrame& frame, const std::vector<uint8_t>& filled);
/// GridSet with "hull" and "outer" float grids.
GridSet toGridSet(const HullResult& hull);

/// Pictures for people: three mid slices (front x-y, side z-y, top x-z) side by side, Y up;
/// colour(i) gives voxel i's colour (BGR). Each voxel drawn as `zoom` x `zoom` pixels.
cv::Mat slicePicture(const GridFrame& frame, const std::function<cv::Vec3b(size_t)>& colour,
                     int zoom = 4);
/// Three max projections (along z, x, y) of a 0/1 volume: brightness = fraction filled.
cv::Mat projectionPicture(const GridFrame& frame, const std::vector<uint8_t>& filled, int zoom = 4);

/// Intersection over union of two 0/1 volumes of the same size.
double volumeIoU(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b);

}  // namespace hairgraph
