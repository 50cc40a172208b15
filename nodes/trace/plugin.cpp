// trace node: growth-mesh roots + orientation grid -> one guide strand per vertex.
#include <tbb/parallel_invoke.h>
#include <tbb/task_group.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "hairgraph/grid.h"
#include "hairgraph/mesh.h"
#include "hairgraph/mesh_roots.h"
#include "hairgraph/node.h"
#include "hairgraph/pose.h"
#include "hairgraph/spec.h"
#include "hairgraph/strands.h"
#include "hairgraph/views.h"
#include "head_depth.h"
#include "trace.h"
#include "trace_picture.h"

namespace {
using namespace hairgraph;

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec n;
    n.doc =
        "Tracks one guide strand from every growth-mesh vertex (in vertex order) through the 3D "
        "orientation field by the paper's rules 1-7 (section 3.3.1), then smooths it (Iben et al. "
        "2013). Output in the world frame.";
    n.inputs = {
        inputPort("grid", port::kGrid, "orientation field: 'orientation' (Vec3f), 'hull'"),
        inputPort("growth", port::kMesh, "posed growth mesh (world frame), vertex normals"),
        optionalListInput("masks", port::kMask,
                          "hair mask of every view, for the mask test (mask_views)"),
        optionalInput("cameras", port::kCameras, "view cameras (default: nominal cameras)"),
        optionalInput("head", port::kMesh,
                      "posed head (world frame): for the mask test, views that see a point "
                      "through the head say nothing about it"),
        optionalInput("head_depth", kHeadDepthPort,
                      "the posed head's depth buffer in every view (the headdepth node): "
                      "replaces rasterising `head` here, the same buffers"),
        optionalInput("pose", port::kPose, "head pose (template cm -> world), for depth_max_cm")};
    n.outputs = {outputPort("strands", port::kStrands,
                            "one strand per growth-mesh vertex, root first, world frame", ".hgs")};
    n.params = {
        paramSpec("bend_deg", ParamType::Float, "45", 0, 90,
                  "G: root normal bent toward gravity (deg)"),
        paramSpec("max_score", ParamType::Int, "4", 1, 1000,
                  "score reset by certain steps; 0 stops"),
        paramSpec("step", ParamType::Float, "0.75", 0.05, 10, "delta: step length in voxels"),
        paramSpec("theta_max", ParamType::Float, "50", 0, 180, "sharper turns are uncertain (deg)"),
        paramSpec("smooth", ParamType::Int, "5", 0, 100, "Iben et al. smoothing iterations"),
        paramSpec("smooth_alpha", ParamType::Float, "1", 0.01, 100,
                  "smoothing length alpha (voxels)"),
        paramSpec("max_length", ParamType::Float, "400", 1, 1e6,
                  "safeguard: longest strand (voxels)"),
        boolParam("head_is_outside", "true",
                  "re-entering 'inside_head' voxels counts as leaving the hull"),
        paramSpec("mask_views", ParamType::Int, "2", 0, 64,
                  "mask test: a strand stops before a point more than mask_margin off the hair "
                  "in this many views' masks (0 = off)"),
        paramSpec("mask_margin", ParamType::Float, "2", 0, 1000,
                  "mask test: how far off a view's hair a point may lie (voxels)"),
        paramSpec("depth_max", ParamType::Float, "10", 0, 1000,
                  "depth test: a strand stops before a point deeper in the hull's hair layer "
                  "(voxels; 0 = off)"),
        paramSpec("depth_max_cm", ParamType::Float, "0", 0, 1000,
                  "depth test in template cm (needs `pose`): replaces depth_max, so that the "
                  "layer is as thick on every subject whatever the grid's voxel (0 = use "
                  "depth_max)"),
        paramSpec("slide_steps", ParamType::Int, "0", 0, 100000,
                  "depth slide: up to this many steps going too deep are pushed back into the "
                  "hair layer instead of ending the strand (0 = off)"),
        paramSpec("slide_max_deg", ParamType::Float, "90", 0, 180,
                  "depth slide: largest turn of a slid step (degrees)"),
        paramSpec("slide_below", ParamType::Float, "0", 0, 1000,
                  "depth slide: a step slides only where at least this many hull voxels lie "
                  "below it (voxels; 0 = everywhere)"),
        paramSpec("fall_below", ParamType::Float, "0", 0, 1000,
                  "fall: where the depth test would end a strand clear of the head (below its "
                  "lowest slice, not under it) with at least this many hull voxels below, the "
                  "strand falls straight down to the hull's bottom instead (voxels; 0 = off)"),
        paramSpec("drape_steps", ParamType::Int, "0", 0, 10000,
                  "drape (needs the body test): up to this many steps that would enter the body "
                  "slide down its top instead, one voxel above it, and past its edge the strand "
                  "falls straight down (0 = off: the body test ends the strand)"),
        paramSpec("drape_gap", ParamType::Float, "0", 0, 1000,
                  "drape: also where the depth test would end a strand at most this many voxels "
                  "above the body's top (0 = only where the body test would)"),
        paramSpec("drape_out", ParamType::Float, "0", 0, 1000,
                  "drape: past the body's edge the strand goes on outward and down at 45 deg for "
                  "this many voxels across before it falls straight down (0 = straight down)"),
        paramSpec("hang_deg", ParamType::Float, "0", 0, 90,
                  "hang test (needs `pose`): beside or under the head below the jaw (no head voxel "
                  "at or below the point in its column, at most hang_rise_cm above the head's "
                  "lowest slice) and more than "
                  "hang_gap voxels above the body, a strand ends before a step more than this "
                  "many degrees from straight down (0 = off)"),
        paramSpec("hang_rise_cm", ParamType::Float, "4.5", 0, 1000,
                  "hang test: the zone's top above the head's lowest slice, in template cm"),
        paramSpec("hang_gap", ParamType::Float, "8", 0, 1000,
                  "hang test: hair at most this many voxels above the body's top lies on it"),
        paramSpec("body_cm", ParamType::Float, "0", 0, 1000,
                  "body test (needs `pose`): a strand ends before a point below the neck, in the "
                  "columns whose lowest head voxel lies at most this many cm above the head's "
                  "lowest slice (0 = off)"),
        paramSpec("body_grow", ParamType::Int, "0", 0, 100,
                  "body test: the neck's columns grown by this many voxels within the slice"),
        boolParam("body_bust", "false",
                  "body test: also the head mesh's inside continued straight down below its "
                  "open bottom (diffuse's below_bust grid: columns crossing the mesh an odd "
                  "number of times, below their lowest crossing), below the lowest head voxel"),
        paramSpec("layer_cm", ParamType::Float, "0", 0, 1000,
                  "layer start (needs `pose`): a root whose hull layer above it (along its normal) "
                  "is thinner than this many template cm keeps its first layer_ahead_cm at most "
                  "atan(thickness / layer_ahead_cm) off the scalp (0 = off, the paper's rule)"),
        paramSpec("layer_ahead_cm", ParamType::Float, "6", 0.01, 1000,
                  "layer start: look-ahead length, in template cm"),
        paramSpec("layer_retry_cm", ParamType::Float, "0", 0, 1000,
                  "layer start: only for roots whose paper strand is shorter than this many "
                  "template cm (0 = every root with a thin layer)"),
    };
    return n;
  }();
  return s;
}

/// Each mask view's head depth buffer from headdepth's file, made for the same camera.
std::vector<cv::Mat> headDepthsFor(const std::string& path,
                                   const std::vector<std::pair<Camera, cv::Mat>>& views) {
  const std::vector<HeadDepthView> made = readHeadDepths(path);
  std::vector<cv::Mat> out;
  for (const auto& [camera, mask] : views) {
    auto it = std::find_if(made.begin(), made.end(),
                           [&](const HeadDepthView& h) { return h.camera.view == camera.view; });
    if (it == made.end())
      throw Error("trace: head depth file " + path + " has no view " + camera.view +
                  " (headdepth and trace must see the same views)");
    if (!sameCamera(it->camera, camera))
      throw Error(
          "trace: head depth file " + path + " was made for another camera of view " + camera.view +
          " (" + std::to_string(it->camera.width) + "x" + std::to_string(it->camera.height) +
          ", scale " + std::to_string(it->camera.scale) + ") than the mask's (" +
          std::to_string(camera.width) + "x" + std::to_string(camera.height) + ", scale " +
          std::to_string(camera.scale) + "): connect the same cameras to headdepth and trace");
    out.push_back(it->depth);
  }
  return out;
}

void run(NodeContext& ctx) {
  const Params& p = ctx.params();
  TraceParams tp;
  tp.bend_deg = p.getFloat("bend_deg");
  tp.max_score = static_cast<int>(p.getInt("max_score"));
  tp.step = p.getFloat("step");
  tp.theta_max_deg = p.getFloat("theta_max");
  tp.smooth_iterations = static_cast<int>(p.getInt("smooth"));
  tp.smooth_alpha = p.getFloat("smooth_alpha");
  tp.max_length = p.getFloat("max_length");
  tp.head_is_outside = p.getBool("head_is_outside");
  tp.mask_views = static_cast<int>(p.getInt("mask_views"));
  tp.mask_margin = p.getFloat("mask_margin");
  tp.depth_max = p.getFloat("depth_max");
  tp.slide_max_steps = static_cast<int>(p.getInt("slide_steps"));
  tp.slide_max_deg = p.getFloat("slide_max_deg");
  tp.slide_below = p.getFloat("slide_below");
  tp.fall_below = p.getFloat("fall_below");
  tp.drape_steps = static_cast<int>(p.getInt("drape_steps"));
  tp.drape_gap = p.getFloat("drape_gap");
  tp.drape_out = p.getFloat("drape_out");
  tp.hang_deg = p.getFloat("hang_deg");
  tp.hang_gap = p.getFloat("hang_gap");

  if (tp.bend_deg > tp.theta_max_deg)
    ctx.warn(
        "bend_deg > theta_max: where the field at a root is the growth-mesh normal (as "
        "diffuse seeds it) the first step is uncertain and many roots get 2-point strands");
  // The grid file is read on one core while the other reads the meshes and masks and
  // rasterises the head into each view (a re-segmenting rerun has nothing else to run).
  GridSet grids;
  TriMesh mesh;
  MaskSet masks;
  const bool bust = p.getBool("body_bust");
  tbb::parallel_invoke([&] { grids = readGrids(ctx.input("grid")); },
                       [&] {
                         mesh = readMesh(ctx.input("growth"));
                         if (mesh.n_vertices() == 0)
                           throw Error(ctx.input("growth") + ": growth mesh has no vertices");
                         if (tp.mask_views > 0 && ctx.hasInput("masks")) {
                           std::vector<std::pair<Camera, cv::Mat>> views;
                           for (const ViewMask& v : readViewMasks(ctx, "trace"))
                             views.emplace_back(v.camera, v.mask);
                           if (ctx.hasInput("head_depth")) {
                             masks.addAll(views, headDepthsFor(ctx.input("head_depth"), views));
                           } else {
                             TriMesh head;
                             if (ctx.hasInput("head")) head = readMesh(ctx.input("head"));
                             const bool with_head = head.n_faces() > 0;
                             masks.addAll(views, with_head ? &head : nullptr);
                           }
                         }
                       });
  std::vector<Eigen::Vector3d> roots, normals;
  meshRoots(mesh, roots, normals);
  ctx.progress(0.1, "tracing " + std::to_string(roots.size()) + " strands");

  // The rules measured in template cm go through the pose's scale (read once).
  double pose_scale = 0;
  auto poseScale = [&](const char* param) {
    if (!ctx.hasInput("pose"))
      throw Error(std::string("trace: ") + param +
                  " needs the `pose` input (template cm -> world)");
    if (!(pose_scale > 0)) pose_scale = readPose(ctx.input("pose")).scale;
    return pose_scale;
  };
  const double depth_cm = p.getFloat("depth_max_cm");
  if (depth_cm > 0) {
    // The world frame is in image pixels (the pose's scale of them make a template cm); the
    // grid spans the hair's box, so its voxel is larger on long hair than on short.
    const double scale = poseScale("depth_max_cm");
    tp.depth_max = depth_cm * scale / grids.frame.voxel;
    char m[160];
    std::snprintf(m, sizeof m, "depth test: %.2f cm = %.2f voxels of %.3f cm", depth_cm,
                  tp.depth_max, grids.frame.voxel / scale);
    ctx.progress(0.1, m);
  }
  const double layer_cm = p.getFloat("layer_cm");
  if (layer_cm > 0) {
    const double scale = poseScale("layer_cm");
    tp.layer_thin = layer_cm * scale / grids.frame.voxel;
    tp.layer_ahead = p.getFloat("layer_ahead_cm") * scale / grids.frame.voxel;
    tp.layer_retry = p.getFloat("layer_retry_cm") * scale / grids.frame.voxel;
    char m[160];
    std::snprintf(m, sizeof m,
                  "layer start: layers under %.2f cm = %.2f voxels, look-ahead %.2f voxels",
                  layer_cm, tp.layer_thin, tp.layer_ahead);
    ctx.progress(0.1, m);
  }
  if (tp.hang_deg > 0) {
    tp.hang_rise = p.getFloat("hang_rise_cm") * poseScale("hang_deg") / grids.frame.voxel;
    char m[160];
    std::snprintf(m, sizeof m, "hang test: %.1f deg, the zone %.2f voxels above the head's cut",
                  tp.hang_deg, tp.hang_rise);
    ctx.progress(0.1, m);
  }
  OrientationField field(grids, tp.depth_max > 0);
  const double body_cm = p.getFloat("body_cm");
  if (body_cm > 0) {
    const double rise = body_cm * poseScale("body_cm") / grids.frame.voxel;
    const size_t marked = field.markBody(rise, static_cast<int>(p.getInt("body_grow")));
    tp.body_test = true;
    char m[160];
    std::snprintf(m, sizeof m, "body test: %.2f cm = %.2f voxels, %zu body voxels", body_cm, rise,
                  marked);
    ctx.progress(0.1, m);
  }
  if (bust) {
    if (!grids.scalars.count("below_bust"))
      throw Error(ctx.input("grid") +
                  ": trace: body_bust needs the grid's 'below_bust' (diffuse version 5 or later "
                  "writes it)");
    const size_t marked = field.markBust();
    tp.body_test = true;
    ctx.progress(0.1, "body test: the bust's open bottom, " + std::to_string(marked) +
                          " body voxels in all");
  }
  // Parameters that only qualify another rule: alone they would silently do nothing.
  if (tp.drape_steps > 0 && !tp.body_test)
    throw Error(
        "trace: drape_steps needs the body test (body_cm or body_bust): the drape "
        "slides down the body's top");
  if ((tp.drape_gap > 0 || tp.drape_out > 0) && tp.drape_steps <= 0)
    throw Error("trace: drape_gap and drape_out qualify the drape: set drape_steps too");
  if (p.getFloat("layer_retry_cm") > 0 && !(layer_cm > 0))
    throw Error("trace: layer_retry_cm needs layer_cm (the layer start it retries with)");
  TraceStats st;
  const auto t0 = std::chrono::steady_clock::now();
  const Strands strands = traceStrands(field, roots, normals, tp, &st, &masks);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // The strands file beside the two pictures (two PNG encodes; trace ends a re-segmenting
  // rerun's serial chain but for trim, export and the overlays).
  tbb::task_group pictures;
  pictures.run([&] { writeStrandPictures(ctx.pictureDir() + "/strands", strands, &roots); });
  writeStrands(ctx.output("strands"), strands);

  char msg[512];
  std::snprintf(
      msg, sizeof msg,
      "%zu strands, %zu points, mean length %.1f voxels, %zu stopped by score (%zu left "
      "the hull, %zu re-entered the head, %zu turned sharply, %zu lost the field), %zu by "
      "the masks (%zu views), %zu by depth, %zu by the body, %zu by the hang test, %zu draped, "
      "%zu fell (%zu to the hull's bottom), %zu by max_length, %zu fallback, %zu roots outside "
      "the hull, %.1f ms",
      st.strands, st.points, st.mean_length / field.frame().voxel, st.stopped_by_score,
      st.ended_outside_hull, st.ended_in_head, st.ended_by_turn, st.ended_without_field,
      st.stopped_by_masks, masks.size(), st.stopped_by_depth, st.stopped_by_body,
      st.stopped_by_hang, st.draped, st.fell, st.stopped_by_fall, st.stopped_by_length, st.fallback,
      st.roots_outside_hull, ms);
  ctx.progress(0.9, msg);
  if (st.fallback > 0)
    ctx.warn(std::to_string(st.fallback) + " of " + std::to_string(st.strands) +
             " roots had no certain step (2-point strands along the bent normal)");
  if (st.stopped_by_length > 0)
    ctx.warn(std::to_string(st.stopped_by_length) + " strands hit max_length");
  pictures.wait();
  ctx.progress(1.0, msg);
}
}  // namespace

HAIRGRAPH_NODE_ENTRY {
  static const NodeDescriptor d{kAbiVersion, "trace", 12, &spec, &run};
  return &d;
}
