/// @file eval.h
/// @brief Metrics comparing a run's outputs with a synthetic capture's truth (hairgraph-eval).
///
/// Frames: strands, growth mesh and head in the template frame (cm); hull and orientation
/// grids in the world frame, compared through the true pose. Thresholds are in cm and
/// degrees; tangent angles are undirected (a strand and its reverse agree).
#pragma once

#include "hairgraph/grid.h"
#include "hairgraph/mesh.h"
#include "hairgraph/orient_map.h"
#include "hairgraph/pose.h"
#include "hairgraph/strands.h"

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace hairgraph::eval {

/// Points along strands with unit tangents.
struct OrientedPoints {
  std::vector<Eigen::Vector3f> p;
  std::vector<Eigen::Vector3f> t;
  size_t size() const { return p.size(); }
};

/// Points every `spacing` along each strand (arc length 0, h, 2h, ... up to its length),
/// tangent = direction of the segment holding the point. Strands shorter than 2 points or
/// of zero length give nothing.
OrientedPoints resample(const Strands& s, double spacing);

/// Exact fixed-radius oriented match query over a uniform grid of cells >= the distance
/// (the 27 cells around a query hold every candidate).
class PointIndex {
 public:
  PointIndex(const OrientedPoints& pts, double dist);
  /// Is there a point within `dist` whose undirected tangent angle to t is <= angle?
  bool hasMatch(const Eigen::Vector3f& p, const Eigen::Vector3f& t, double cos_angle) const;
  /// The same, trying the neighbours (in the indexed set's order) of the point that matched
  /// the previous query first; `hint` carries that point between calls (-1: none).
  bool hasMatch(const Eigen::Vector3f& p, const Eigen::Vector3f& t, double cos_angle,
                int64_t& hint) const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

/// Fraction of `query` points with a match in `ref` (0 when query is empty).
double matchedFraction(const OrientedPoints& query, const OrientedPoints& ref, double dist,
                       double angle_deg);

struct Threshold {
  double dist_cm, angle_deg;
};
/// (2 mm, 20 deg), (5 mm, 30 deg), (10 mm, 45 deg).
std::vector<Threshold> defaultThresholds();

struct PrScore {
  Threshold th;
  double precision = 0, recall = 0, f1 = 0;
};
/// precision = matched fraction of `result` against `truth`; recall = matched fraction of
/// `truth` against `recall_set`.
std::vector<PrScore> precisionRecall(const OrientedPoints& result, const OrientedPoints& recall_set,
                                     const OrientedPoints& truth, const std::vector<Threshold>& th);

/// Strands interpolated over the growth mesh's triangles like HairWorks: each guide is
/// resampled to `points` vertices by normalised arc length, and a strand at barycentric
/// (b0,b1,b2) is the blend of its triangle's three guides. About `count` strands at uniform
/// random positions (per triangle in proportion to its area; deterministic for a seed). With
/// include_guides the guides themselves (the triangle corners) come first.
/// Throws Error unless there is exactly one guide per growth-mesh vertex.
Strands interpolateGuides(const Strands& guides, const TriMesh& growth, size_t count,
                          unsigned seed = 1, bool include_guides = true, int points = 32);

/// A boolean voxel set on a dense frame.
struct VoxelMask {
  GridFrame frame;
  std::vector<uint8_t> on;
  bool contains(const Eigen::Vector3d& p) const;
};
/// Voxels touched by the strands (sampled at voxel/4), in a frame padded by dilate+1 voxels
/// around them, then dilated by `dilate` voxels (26-neighbourhood).
VoxelMask voxelizeStrands(const Strands& s, double voxel, int dilate);
/// The same in a given frame (e.g. a hull grid's), strands mapped by `pose` first.
VoxelMask voxelizeStrandsInFrame(const Strands& s, const Pose& pose, const GridFrame& frame,
                                 int dilate);
void dilate(VoxelMask& m, int voxels);

/// Fraction of the strands' length (sampled every `spacing`) outside the volume.
double fractionOutside(const Strands& s, const VoxelMask& volume, double spacing = 0.1);

/// Euclidean distance from points to a voxel set: the exact distance transform of `volume`
/// (voxel centre to the nearest filled voxel centre) on its frame padded by `reach` (world
/// units); 0 inside, and points beyond the padded frame get at least `reach`.
class VolumeDistance {
 public:
  VolumeDistance(const VoxelMask& volume, double reach);
  double operator()(const Eigen::Vector3d& p) const;

 private:
  GridFrame frame_;
  std::vector<float> dist_;  ///< world units, per voxel of frame_
  double reach_ = 0;
};

/// Per strand, how far it leaves the volume beyond what its root forces: the largest
/// distance of its points (sampled every `spacing`) to the volume, less what a point at
/// that arc length from the root must keep (the root's distance d0 less the arc length,
/// when positive: the distance is 1-Lipschitz), in world units (0 when it stays inside).
/// A root off the volume (a growth mesh on another head than the hair's) is not the
/// strand's doing; a strand from a root inside the volume is measured by its points alone.
std::vector<double> strandExcursions(const Strands& s, const VolumeDistance& dist,
                                     double spacing = 0.1);

/// A U-shape: the strand falls by more than `depth` from an earlier point to its lowest
/// point and rises again by more than `depth` after it (Y up). Strands that only fall, only
/// rise, or whose tip lifts by less than `depth` (an S-tip, a curl) are not U-shapes.
bool isUShape(const Eigen::Vector3f* p, size_t n, double depth);

struct DistanceStats {
  size_t count = 0;
  double median = 0, p90 = 0, max = 0, mean = 0;
};
DistanceStats stats(std::vector<double> v);
/// Distance from each strand's root to the nearest point of the mesh's triangles.
DistanceStats rootDistance(const Strands& s, const TriMesh& mesh);

/// Closest points on a triangle mesh: uniform grid over the triangles' boxes, rings of cells
/// searched outward from the query until no nearer triangle can remain (exact).
class MeshDistance {
 public:
  explicit MeshDistance(const TriMesh& mesh);
  bool empty() const { return tris_.empty(); }
  /// The nearest point of any triangle to p; an Error when the mesh has none.
  Eigen::Vector3d closest(const Eigen::Vector3d& p) const;
  /// The same within `max_dist` only (false when no triangle is that near), with the unit
  /// normal of the triangle it lies on.
  bool closest(const Eigen::Vector3d& p, double max_dist, Eigen::Vector3d& q,
               Eigen::Vector3d& normal) const;

 private:
  struct Tri {
    Eigen::Vector3d a, b, c;
  };
  Eigen::Vector3i cellOf(const Eigen::Vector3d& p) const;
  int64_t key(int x, int y, int z) const;
  std::vector<Tri> tris_;
  Eigen::Vector3d lo_ = Eigen::Vector3d::Zero();
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  double cell_ = 1;
  std::unordered_map<int64_t, std::vector<uint32_t>> grid_;
};

/// a after b: p -> a.apply(b.apply(p)).
Pose compose(const Pose& a, const Pose& b);
/// The similarity that undoes p: inverse(p).apply(p.apply(x)) = x.
Pose inverse(const Pose& p);

/// The template head fitted to another head (real models grow on their own head, whose frame
/// and shape are not the template's, so the true pose of the capture is not a pose of the
/// template): trimmed similarity ICP of the template head's vertices onto the true head's
/// triangles, in the truth frame, from `start` (a template -> world pose, e.g. the run's).
/// Each round pairs every template vertex with its nearest point on the true head (within
/// 5 cm), keeps the `keep` nearest pairs (the template's neck and shoulders, eyes and mouth
/// have no partner on the other head) and takes a point-to-plane step in scale, rotation and
/// translation (linearised, exact similarity applied). `pose` is the fitted template -> world
/// pose: the true pose of the template.
struct HeadFit {
  Pose pose;
  DistanceStats before, after;  ///< cm, kept template vertices to the true head, start / fit
  size_t vertices = 0;          ///< template vertices kept in the last round
  int rounds = 0;
};
HeadFit fitTemplateHead(const TriMesh& template_head, const TriMesh& true_head,
                        const Pose& true_pose, const Pose& start, double keep = 0.7,
                        int max_rounds = 60);

/// The truth in the guide format ("ceiling" guides): for every growth-mesh vertex (`vertices`,
/// in the frame the truth is scored in), the true strand whose root is nearest, its root pinned
/// on the vertex and resampled to m points (m - 1 equal edges) as the export node does. What
/// perfect guides would score, where the strands' shape survives m vertices (tight curls do
/// not: there other guides can score more).
struct CeilingGuides {
  Strands guides;              ///< one per vertex, m points each
  std::vector<size_t> chosen;  ///< per vertex, the index of its true strand
  DistanceStats root_offset;   ///< cm, vertex to its true strand's root
};
/// Throws Error when there is no true strand with a point or m < 2.
CeilingGuides ceilingGuides(const Strands& truth, const std::vector<Eigen::Vector3f>& vertices,
                            int m);

/// Intersection over union of two 0/255 masks (result resized to the truth's size by
/// nearest neighbour when they differ). 1 when both are empty.
double maskIoU(const cv::Mat& truth, const cv::Mat& result);

struct PoseError {
  double rotation_deg = 0, translation_cm = 0, scale_percent = 0;
};
/// Translation error: how far the template origin lands from its true place, in cm.
PoseError poseError(const Pose& truth, const Pose& result);

struct AngleStats {
  size_t count = 0;     ///< compared pixels / voxels
  double coverage = 0;  ///< compared / eligible
  double median_deg = 0, p90_deg = 0, mean_deg = 0;
};
AngleStats angleStats(std::vector<double> deg, size_t eligible);
/// 2D orientation error on pixels inside the true mask where the result is confident
/// (confidence > 0); the result map is sampled at the truth's pixel centres.
AngleStats orient2dError(const OrientMap& truth, const cv::Mat& truth_mask,
                         const OrientMap& result);

struct VolumeScore {
  double iou = 0;       ///< |H ^ T| / |H v T|
  double coverage = 0;  ///< |H ^ T| / |T|: how much of the true hair the hull keeps
  size_t hull_voxels = 0, truth_voxels = 0;
};
VolumeScore volumeScore(const std::vector<float>& hull, const VoxelMask& truth);

/// True orientation per voxel of a frame: principal direction of the strands' tangent
/// structure tensor (strands mapped by pose); zero where no strand passes.
std::vector<Eigen::Vector3f> trueOrientation(const Strands& s, const Pose& pose,
                                             const GridFrame& frame);
/// Undirected angle between two orientation fields where both are non-zero and select != 0.
AngleStats orient3dError(const std::vector<Eigen::Vector3f>& truth,
                         const std::vector<Eigen::Vector3f>& result,
                         const std::vector<uint8_t>& select);

// ------------------------------------------------------------------ the whole evaluation

struct StrandReport {
  size_t guides = 0, truth_strands = 0, interpolated = 0;
  /// The strands precision, recall and the ceiling are scored against: truth/rendered.data
  /// when the capture has it (the strands the photos show) unless Options::file_truth, else
  /// truth/strands.data.
  std::string truth_from = "strands.data";
  std::string frame = "template";  ///< where strands were compared: "template" or "truth"
  std::vector<PrScore> scores;
  double outside_fraction = 0;  ///< of guide length, outside the true hair volume
  /// What the true hair volume (outside_fraction, excursions) is voxelised from:
  /// truth/rendered.data (the strands the photos show: a real model's densified strands)
  /// when the capture has it, else truth/strands.data; and how many strands that holds.
  std::string volume_from = "strands.data";
  size_t volume_strands = 0;
  DistanceStats root_distance;  ///< cm, guide roots to the true head
  /// Per guide, its largest distance to the true hair volume (cm; 0 when it stays in).
  DistanceStats excursion;
  size_t guides_beyond = 0;      ///< guides whose excursion exceeds excursion_limit_cm
  std::vector<size_t> beyond;    ///< their indices
  size_t roots_beyond = 0;       ///< guides whose root itself lies that far off the volume
  std::vector<size_t> u_guides;  ///< indices of the U-shaped guides
  double excursion_limit_cm = 2;
  size_t u_shapes = 0;  ///< guides that fall and rise again by more than u_depth_cm
  double u_depth_cm = 2;
  size_t vertices_min = 0, vertices_max = 0;  ///< vertices per guide
  /// Largest distance of guide i's root from growth-mesh vertex i (cm); negative when the
  /// growth mesh does not have one vertex per guide.
  double root_offset_max_cm = -1;
  /// Options::ceiling_vertices > 0: the ceiling guides (ceilingGuides) scored the same way.
  struct Ceiling {
    int vertices = 0;             ///< m
    std::vector<PrScore> scores;  ///< at the same thresholds as `scores`
    DistanceStats root_offset;    ///< cm, growth-mesh vertex to its true strand's root
    size_t distinct = 0;          ///< distinct true strands chosen
    /// Their excursions from the same true hair volume as ours (the truth in the guide
    /// format should not count as out), and the ones beyond excursion_limit_cm.
    DistanceStats excursion;
    std::vector<size_t> beyond;
  };
  std::optional<Ceiling> ceiling;
};
struct ViewReport {
  std::string view;
  std::optional<double> mask_iou;
  std::optional<AngleStats> orient2d;
  std::optional<DistanceStats> landmarks_px;
};
struct GridReport {
  std::optional<VolumeScore> volume;  ///< hull grid vs true hair volume
  /// hull minus the voxels inside the posed head (grids with 'inside_head', i.e. diffuse's):
  /// the volume the strands may actually occupy, vs true hair volume
  std::optional<VolumeScore> hair;
  std::optional<AngleStats> outer, inside;
  /// what the true hair volume of `volume` and `hair` was made of: "rendered.data" (a real
  /// model's densified strands, what the photos show) or "strands.data"
  std::string volume_from = "strands.data";
};
struct Report {
  std::string truth_dir, result_dir;
  std::vector<ViewReport> views;
  std::optional<PoseError> pose;
  /// Options::truth_frame with the true head: the run's pose against the template fitted to
  /// the true head (fitTemplateHead from the run's pose), and that fit.
  struct PoseFit {
    PoseError error;
    HeadFit fit;
  };
  std::optional<PoseFit> pose_fit;
  std::optional<GridReport> hull, orient3d, diffuse;
  std::optional<StrandReport> strands;
  std::vector<std::string> notes;  ///< what was missing or skipped
};

struct Options {
  std::string truth_dir, result_dir;
  std::string growth_mesh;  ///< empty: result stages/growth.obj, else the template asset
  /// Score strands in the truth's own frame: guides go template -> world by the result's
  /// pose, then world -> truth frame by the true pose. For hair grown on a head other than
  /// the template (real models), whose frame is not the template's; the default compares
  /// in the template frame, where the exported hair lives.
  bool truth_frame = false;
  /// Score precision / recall / the ceiling against truth/strands.data even when the capture
  /// has truth/rendered.data (a real model's file strands, before the densifying that the
  /// photos show); the true hair volume stays the rendered one.
  bool file_truth = false;
  /// With truth_frame: the template head fitted to truth/head.obj (empty: the ICT asset).
  std::string template_head;
  /// Non-empty: write the fitted template pose there (a pose.yaml the pose node's `manual`
  /// input takes: the true pose of the template, to rerun a capture with it).
  std::string fit_pose_out;
  /// Non-empty: write the result's diffuse grid there with "orientation" replaced by the
  /// true strands' direction (trueOrientation, through the true pose) in every voxel they
  /// pass, ours elsewhere: trace's input with the truth substituted for orient2d..diffuse.
  std::string true_field_out;
  /// Non-empty: the same on the result's orient3d grid, on its outer voxels only (diffuse's
  /// input with the truth substituted for orient2d..orient3d).
  std::string true_outer_out;
  std::vector<Threshold> thresholds = defaultThresholds();
  double spacing_cm = 0.1;
  double volume_voxel_cm = 0.5;
  double excursion_limit_cm = 2;  ///< guides leaving the true volume by more are counted
  double u_depth_cm = 2;          ///< fall and rise of a U-shape
  unsigned seed = 1;
  /// > 0: also score the ceiling guides of this many vertices (ceilingGuides: the truth in the
  /// guide format); needs the growth mesh.
  int ceiling_vertices = 0;
  bool verbose = false;  ///< stage timings on stderr
};
/// Evaluates every stage whose output exists in the result (`--out` folder or its stages/).
Report evaluate(const Options& opt);
std::string toJson(const Report& r);
std::string toTable(const Report& r);

}  // namespace hairgraph::eval
