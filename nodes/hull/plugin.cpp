// hull node: visual hull of the hair from every view's mask (paper 3.2.2).
#include "hull.h"

#include <hairgraph/camera.h>
#include <hairgraph/image.h>
#include <hairgraph/node.h>
#include <hairgraph/spec.h>
#include <hairgraph/views.h>

#include <filesystem>

#include <tbb/parallel_invoke.h>

namespace hairgraph {
namespace {

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec n;
    n.doc =
        "Visual hull (paper 3.2.2): a voxel of a grid over the hair's bounding box is in when its "
        "centre projects onto hair in more than min_views views (count > min_views; pixels outside "
        "a view's image are not hair), followed by erode erosions and dilate dilations (OpenVDB, "
        "face neighbours). Writes grids 'hull' and 'outer' (filled with an empty 6-neighbour).";
    n.inputs = {
        {"masks", port::kMask, "hair mask of every view", false, true, ""},
        {"cameras", port::kCameras, "view cameras (default: nominal cameras)", true, false, ""}};
    n.outputs = {{"grid", port::kGrid, "grids hull, outer", false, false, ".vdb"}};
    n.params = {
        paramSpec("resolution", ParamType::Int, "90", 8, 512,
                  "cells along the longest axis of the hair's box (paper 90 x 67 x 67)"),
        paramSpec("min_views", ParamType::Int, "3", 0, 64,
                  "a voxel is in when it is hair in more than this many views (paper: more than "
                  "three)"),
        paramSpec("erode", ParamType::Int, "2", 0, 16, "erosion iterations (paper 2)"),
        paramSpec("dilate", ParamType::Int, "2", 0, 16,
                  "dilation iterations after the erosions (paper 2)"),
        paramSpec("padding", ParamType::Int, "2", 0, 16,
                  "empty voxels kept around the hull in the final grid"),
        boolParam("fill_holes", "false",
                  "fill each mask's holes (not-hair regions enclosed by hair) before voting"),
        paramSpec("snap", ParamType::Int, "0", 0, 1024,
                  "snap the grid to a fixed lattice: the voxel rounded to one of this many "
                  "sizes per octave, voxel centres at whole multiples of it, so that a mask "
                  "edit does not move every voxel (0 = off: the grid centred on the hair's box)"),
    };
    return n;
  }();
  return s;
}

void run(NodeContext& ctx) {
  const Params& prm = ctx.params();
  HullParams p;
  p.resolution = int(prm.getInt("resolution"));
  p.min_views = int(prm.getInt("min_views"));
  p.erode = int(prm.getInt("erode"));
  p.dilate = int(prm.getInt("dilate"));
  p.padding = int(prm.getInt("padding"));
  p.fill_holes = prm.getBool("fill_holes");
  p.snap = int(prm.getInt("snap"));

  std::vector<MaskView> views;
  for (auto& v : readViewMasks(ctx, "hull"))
    views.push_back({std::move(v.camera), std::move(v.mask)});
  ctx.progress(0.1, "voting");
  HullResult h = computeHull(views, p);
  for (const auto& w : h.warnings) ctx.warn(w);
  if (p.fill_holes) {
    std::string msg = "mask holes filled (pixels per view):";
    for (size_t i = 0; i < views.size() && i < h.filled_pixels.size(); ++i)
      msg += " " + views[i].camera.view + " " + std::to_string(h.filled_pixels[i]);
    ctx.progress(0.5, msg);
  }
  const std::string dir = ctx.pictureDir();
  std::filesystem::create_directories(dir);
  // The two pictures (two PNG encodes) on the other core while the grid file is written
  // (OpenVDB's writer is serial; hull is on a re-segmenting rerun's serial chain).
  tbb::parallel_invoke(
      [&] { writeGrids(ctx.output("grid"), toGridSet(h)); },
      [&] {
        writePicture(dir + "/hull_slices.png", slicePicture(h.frame, [&](size_t i) {
                       return h.outer[i]  ? cv::Vec3b(80, 220, 255)
                              : h.hull[i] ? cv::Vec3b(60, 120, 160)
                                          : cv::Vec3b(0, 0, 0);
                     }));
        writePicture(dir + "/hull_projections.png", projectionPicture(h.frame, h.hull));
      });
  ctx.progress(1.0);
}

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY {
  static const hairgraph::NodeDescriptor d{hairgraph::kAbiVersion, "hull", 2, &hairgraph::spec,
                                           &hairgraph::run};
  return &d;
}
