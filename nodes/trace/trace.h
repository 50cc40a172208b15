/// @file trace.h
/// @brief Guide strand tracking through a 3D orientation field (paper section 3.3.1, rules
/// 1-7) and the Iben et al. 2013 edge-vector smoothing.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "hairgraph/camera.h"
#include "hairgraph/grid.h"
#include "hairgraph/mesh.h"
#include "hairgraph/strands.h"

namespace hairgraph {

/// Parameters of the tracker; defaults are the paper's.
struct TraceParams {
  double bend_deg = 45.0;       ///< G: the root normal is bent this much toward gravity (-Y)
  int max_score = 4;            ///< score reset on certain steps; break when it reaches 0
  double step = 0.75;           ///< delta, in voxels
  double theta_max_deg = 50.0;  ///< turns sharper than this are "uncertain"
  int smooth_iterations = 5;    ///< Iben et al. smoothing passes (0 = off)
  double smooth_alpha = 1.0;    ///< Iben et al. smoothing length alpha, in voxels
  double max_length = 400.0;    ///< safeguard: strands stop after this length, in voxels
  bool head_is_outside = true;  ///< re-entering "inside_head" voxels counts as rule 1
  /// Mask test (ours): a strand stops before a point that lies more than mask_margin voxels
  /// off the hair in at least mask_views views' masks (0 = off, or no masks given).
  int mask_views = 0;
  double mask_margin = 2.0;  ///< voxels
  /// Depth test (ours): a strand stops before a point deeper than this in the hull
  /// (OrientationField::depth, voxels; 0 = off).
  double depth_max = 0.0;
  /// Depth slide (ours): up to this many steps that would go deeper than depth_max are moved
  /// out through their horizontal slice, down the depth gradient, back into the hair layer
  /// (hair lying on a body the hull cannot see) instead of ending the strand; the heading
  /// stays the field's. 0 = off (the default graph's choice, see the README).
  int slide_max_steps = 0;
  double slide_max_deg = 90;  ///< largest angle between a slid step and the field's
  /// Depth slide: a step slides only where at least this many hull voxels lie below its end
  /// in its column (OrientationField::hullBelow; 0 = everywhere).
  double slide_below = 0;
  /// Fall (ours): where the depth test would end a strand at a point clear of the head (its
  /// slice below the head's lowest voxel, no head above it in its column: not the hollow
  /// between the neck and a curtain) with at least this many hull voxels below it, the
  /// strand falls straight down instead (hair hanging over a body the hull cannot see),
  /// until it would leave the hull or the mask test ends it. 0 = off.
  double fall_below = 0;
  /// Body test (ours): a strand ends before its first point (after the root) in the body
  /// below the neck (OrientationField::markBody, markBust); needs them on the field.
  /// false = off.
  bool body_test = false;
  /// Layer start (ours): a root whose hull layer above it, measured along its normal, is
  /// thinner than this many voxels leaves the scalp lower than the bent normal: for its first
  /// layer_ahead voxels every step's elevation off the scalp (above the plane normal to n) is
  /// at most atan(thickness / layer_ahead), the step keeping its azimuth. 0 = off (the paper's
  /// d_{-1} everywhere).
  double layer_thin = 0;
  double layer_ahead = 4;  ///< look-ahead length L of the layer start, in voxels
  /// Layer retry (ours): with layer_retry > 0 the layer start applies only to a root whose
  /// paper strand (traced first, unsmoothed) is shorter than this many voxels: the start is
  /// a second try where the paper's start fails, not a new start. 0 = every thin root.
  double layer_retry = 0;
  /// Drape (ours): where the body test would end a strand, it instead slides down the body's
  /// top (the hair lies on the shoulders): up to this many steps, each `step` horizontally
  /// down the slope of the body's top surface, kept one voxel above it, the depth test not
  /// applied (the hull over a body is solid); past the body's edge the strand falls straight
  /// down as the fall does. 0 = off (the body test ends the strand).
  int drape_steps = 0;
  /// Drape: also where the depth test would end a strand at most this many voxels above the
  /// body's top (the hull over the shoulders is solid above the body too). 0 = only where
  /// the body test would.
  double drape_gap = 0;
  /// Drape: past the body's edge the strand goes on outward (the last drape step's heading)
  /// and down at 45 deg for this many voxels across before it falls straight down.
  double drape_out = 0;
  /// Hang test (ours): beside or under the head and below its jaw (no inside_head voxel at or
  /// below the point in its column, at most hang_rise voxels above the head's lowest slice)
  /// and more than hang_gap voxels above the body's top, nothing holds hair up: a strand ends
  /// before a step whose direction lies more than this many degrees from straight down.
  /// 0 = off.
  double hang_deg = 0;
  double hang_rise = 0;  ///< hang test: the zone's top above the head's lowest slice, voxels
  double hang_gap = 8;   ///< hang test: hair within this many voxels above the body lies on it
};

/// Why a strand stopped (for statistics).
enum class TraceStop { Score, MaxLength, Fallback, Masks, Depth, Fell, Body, Hang };
/// What made the first step of a strand's last run of uncertain steps uncertain (for
/// strands stopped by the score): rule 1 (outside the hull or the grid), re-entering the
/// head, rules 3/4 (a turn sharper than theta_max), or no orientation at the point.
enum class UncertainCause { None, OutsideHull, Head, SharpTurn, NoField };

struct TraceStats {
  size_t strands = 0;
  size_t points = 0;
  size_t stopped_by_score = 0;
  size_t stopped_by_length = 0;
  size_t fallback = 0;          ///< roots that got the 2-point bent-normal strand
  size_t stopped_by_masks = 0;  ///< strands that reached a point off the masks (mask test)
  size_t stopped_by_depth = 0;  ///< strands that reached a point too deep in the hull
  size_t fell = 0;              ///< strands that fell (fall_below), whatever ended them
  size_t stopped_by_fall = 0;   ///< strands that fell to the bottom of the hull
  size_t stopped_by_body = 0;   ///< strands that reached the body below the neck (body test)
  size_t draped = 0;            ///< strands that slid over the body's top (drape_steps)
  size_t stopped_by_hang = 0;   ///< strands ended by a flat step where nothing holds hair up
  size_t roots_outside_hull = 0;
  /// Strands stopped by the score, by what started their final uncertain run.
  size_t ended_outside_hull = 0, ended_in_head = 0, ended_by_turn = 0, ended_without_field = 0;
  double mean_length = 0;  ///< world units
  double max_length = 0;
};

/// A read-only view of the orientation field of a GridSet: "orientation" (Vec3f, required),
/// "hull" (float, optional: absent = everywhere inside), "inside_head" (float, optional),
/// "below_bust" (float, optional: the bust test).
/// The GridSet must outlive the field.
class OrientationField {
 public:
  /// with_depth: also compute the depth grid (depth(), the depth test).
  explicit OrientationField(const GridSet& grids, bool with_depth = false);
  const GridFrame& frame() const { return frame_; }

  /// Principal eigenvector of the trilinearly interpolated tensor sum w D D^T at a world
  /// point (so D and -D blend as the same orientation). Returns false where no voxel of
  /// the 2x2x2 neighbourhood holds an orientation (or outside the grid).
  bool orientation(const Eigen::Vector3d& p_world, Eigen::Vector3d& d) const;
  /// Nearest voxel's hull value > 0.5 (true everywhere when there is no hull grid).
  bool insideHull(const Eigen::Vector3d& p_world) const;
  /// Nearest voxel's inside_head value > 0.5 (false when there is no such grid).
  bool insideHead(const Eigen::Vector3d& p_world) const;
  /// How deep the nearest voxel lies in the hair layer, in voxels (0 outside the hull or the
  /// grid): the smaller of its distance to the nearest voxel outside the hull or in the head
  /// within its horizontal slice, and the number of hull voxels above it up to the first
  /// such voxel in its column. Cameras on a circle see every horizontal slice of the hull as
  /// the intersection of four strips, so a slice of hair that is a ring (a curtain hanging
  /// round the neck) comes out solid; hair lies in a layer next to the slice's outline or
  /// the head, or under the hull's top. 0 everywhere when the grids have no hull. Throws
  /// Error unless built with_depth.
  double depth(const Eigen::Vector3d& p_world) const;
  const std::vector<float>& depthGrid() const { return depth_; }  ///< empty without depth
  /// Hull voxels below the nearest voxel in its column, down to the first voxel outside the
  /// hull (0 outside the grid, or without a hull). Throws Error unless built with_depth.
  double hullBelow(const Eigen::Vector3d& p_world) const;
  /// Whether the nearest voxel is clear of the head: its horizontal slice lies below every
  /// inside_head voxel and no inside_head voxel lies above it in its column (false outside
  /// the grid, or without an inside_head grid). Throws Error unless built with_depth.
  bool clearOfHead(const Eigen::Vector3d& p_world) const;
  /// Whether nothing holds hair up at p (the hang test): the grids have inside_head, p's
  /// column holds none of it at or below p (beside the head or under its overhang, not over
  /// it), p lies at most `rise` voxels above the grid's lowest inside_head slice (below the
  /// jaw) and more than `gap` voxels above the body's top in its column, or the column has
  /// no body (markBody, markBust).
  bool unsupported(const Eigen::Vector3d& p_world, double rise, double gap) const;
  /// Marks the body below the neck (the body test). The head mesh ends at the neck and its
  /// inside (diffuse's inside_head) ends a little above that cut, but the body goes on: the
  /// columns whose lowest inside_head voxel lies at most `rise` voxels above the lowest
  /// inside_head slice of the grid (the neck's, not the jaw's or the skull's overhang, which
  /// end higher), grown by `grow` voxels within the slice, are body below that voxel.
  /// Nothing is marked without an inside_head grid, when the lowest head slice is the grid's
  /// bottom, or when fewer than half of that slice's head voxels have `rise` hull voxels
  /// under them (inside_head lies in the hull: there the slice is the hull's bottom, as on
  /// short hair, not the head mesh's cut). Returns the number of body voxels.
  size_t markBody(double rise, int grow);
  /// Marks the body inside the head mesh's open bottom (the bust test): diffuse's
  /// "below_bust" voxels (the columns whose vertical line crosses the bust, closed above and
  /// open below, an odd number of times, i.e. runs down inside the body, below their lowest
  /// crossing), below the column's lowest inside_head voxel too, if any (the neck's columns
  /// cross only the skull's top: there the body starts under the head's inside, as
  /// markBody's). Adds to markBody's voxels; returns the number of body voxels. Throws Error
  /// when the grids have no below_bust grid.
  size_t markBust();
  /// Whether the nearest voxel is body (markBody, markBust; false before them, or outside
  /// the grid).
  bool inBody(const Eigen::Vector3d& p_world) const;
  /// The body's top in the nearest voxel's column: its highest body voxel's j (-1: no body
  /// in the column, or outside the grid; markBody, markBust).
  int bodyTop(const Eigen::Vector3d& p_world) const;
  /// The horizontal direction down the body's top surface at p's column (central differences
  /// of bodyTop over neighbouring columns, a column without body counting as a drop of 2
  /// voxels): false where the top is flat or p's column holds no body.
  bool bodyDownhill(const Eigen::Vector3d& p_world, Eigen::Vector3d& dir) const;

 private:
  void computeDepth();  // exact 2D Euclidean distance transform per slice + column runs
  // The nearest voxel's column (k * nx + i) and, when j is given, its slice; false off the grid.
  bool nearestColumn(const Eigen::Vector3d& p_world, size_t& col, int* j = nullptr) const;
  void findHeadColumns();  // head_low_, head_lowest_
  GridFrame frame_;
  std::vector<float> depth_;
  std::vector<float> below_;
  std::vector<int> head_low_;  // each column's (k * nx + i) lowest inside_head voxel; -1: none
  int head_lowest_ = 0;        // the grid's lowest slice holding an inside_head voxel (ny: none)
  std::vector<unsigned char> body_;  // inBody per voxel (markBody)
  std::vector<int> body_top_;        // each column's highest body voxel (-1: none)
  void findBodyTop();
  const Eigen::Vector3f* orientation_ = nullptr;
  const float* hull_ = nullptr;
  const float* head_ = nullptr;
  const float* bust_ = nullptr;  // below_bust
};

/// Every view's hair mask as a distance to the nearest hair pixel, to tell how many views
/// see a world point off the hair. Orthographic projection never lengthens distances, so a
/// point d pixels off one view's hair is at least d / scale world units from the hair seen
/// by that view: a conservative test, stricter than the hull's vote where it applies.
class MaskSet {
 public:
  /// `mask` CV_8UC1, hair > 0, of the size of the camera's image. With `head` (a mesh in
  /// the world frame) the view keeps the head's depth buffer: the masks are of visible
  /// hair, so a view says nothing about points behind the head's near surface (more than
  /// the margin), seen through the head or neck.
  void add(const Camera& camera, const cv::Mat& mask, const TriMesh* head = nullptr);
  /// add() for every (camera, mask) pair, the views built in parallel, kept in this order.
  void addAll(const std::vector<std::pair<Camera, cv::Mat>>& views, const TriMesh* head = nullptr);
  /// addAll() with each view's head depth buffer made already (head_depth.h; an empty Mat:
  /// none), `head_depths[i]` for `views[i]`: the same views as rasterising the head here.
  void addAll(const std::vector<std::pair<Camera, cv::Mat>>& views,
              const std::vector<cv::Mat>& head_depths);
  size_t size() const { return views_.size(); }
  bool empty() const { return views_.empty(); }
  /// Number of views in which p projects more than `margin` (world units) from the nearest
  /// hair pixel; a projection off the image counts as off the hair.
  int viewsOff(const Eigen::Vector3d& p, double margin) const;

 private:
  struct View {
    Camera camera;
    cv::Mat dist;        ///< CV_32F: pixels to the nearest hair pixel (0 on hair)
    cv::Mat head_depth;  ///< CV_32F: the head's nearest depth along `toward` (-inf: none)
    Eigen::Vector3d toward = Eigen::Vector3d::UnitZ();  ///< world direction to the camera
  };
  static View makeView(const Camera& camera, const cv::Mat& mask, const TriMesh* head,
                       const cv::Mat* head_depth);
  std::vector<View> views_;
};

/// The vertex normal n rotated by bend_deg about n x (0,-1,0), i.e. toward gravity.
/// A normal parallel to Y has no bending axis and is returned unchanged.
Eigen::Vector3d bentNormal(const Eigen::Vector3d& n, double bend_deg);

/// Hull layer above p along the unit direction u, in voxels: the distance to the first point
/// outside the hull, sampled every quarter voxel up to `limit` voxels (`limit` when the hull
/// goes on that far; 0 when p itself is outside).
double layerAbove(const OrientationField& field, const Eigen::Vector3d& p, const Eigen::Vector3d& u,
                  double limit);

/// Tracks one strand from root p0 with root normal n by rules 1-7; `out` receives the raw
/// (unsmoothed) polyline, root first, always at least 2 points. Returns why it stopped;
/// `cause` (optional) receives what began the final run of uncertain steps. With `masks`
/// and params.mask_views > 0, the strand ends before its first point (after the root) that
/// lies more than mask_margin voxels off the hair in mask_views or more views. `fell`
/// (optional) receives whether the strand fell (params.fall_below). With params.layer_retry
/// > 0 the layer start is a retry: the paper's strand is traced first and kept unless it is
/// shorter than layer_retry voxels (raw polyline). `draped` (optional) receives whether
/// the strand slid over the body's top (params.drape_steps).
TraceStop traceStrand(const OrientationField& field, const Eigen::Vector3d& p0,
                      const Eigen::Vector3d& n, const TraceParams& params,
                      std::vector<Eigen::Vector3f>& out, UncertainCause* cause = nullptr,
                      const MaskSet* masks = nullptr, bool* fell = nullptr, bool* draped = nullptr);

/// Iben et al. 2013 second-order filter on edge vectors, run forward and backward (zero
/// phase) `iterations` times, positions rebuilt from the fixed root. alpha and the mean edge
/// length set the filter gain beta = 1 - exp(-l / alpha).
void smoothStrand(std::vector<Eigen::Vector3f>& pts, int iterations, double alpha);

/// One strand per root, in root order (TBB over roots), smoothed. normals need not be unit.
Strands traceStrands(const OrientationField& field, const std::vector<Eigen::Vector3d>& roots,
                     const std::vector<Eigen::Vector3d>& normals, const TraceParams& params,
                     TraceStats* stats = nullptr, const MaskSet* masks = nullptr);

}  // namespace hairgraph
