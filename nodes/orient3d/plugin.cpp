// orient3d node: 3D orientation of the hull's outer voxels from the 2D orientation maps
// (paper 3.2.3).
#include "hull.h"
#include "orient3d.h"

#include <hairgraph/camera.h>
#include <hairgraph/image.h>
#include <hairgraph/node.h>
#include <hairgraph/views.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <cmath>
#include <filesystem>
#include <map>

namespace hairgraph {
namespace {

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec n;
    n.doc =
        "3D orientation of the outer hull voxels (paper 3.2.3): in every view where a voxel is "
        "visible (inside the mask, on the side of the grid centre facing the camera) the 2D "
        "orientation is lifted to the plane N = n x v; two views give D = N1 x N2, three or "
        "more the least-squares D of eq. 4 (Eigen). Writes hull, outer, orientation, confidence.";
    n.inputs = {
        {"orient", port::kOrientMap, "2D orientation map of every view", false, true, ""},
        {"masks", port::kMask, "hair mask of every view", false, true, ""},
        {"grid", port::kGrid, "the hull node's grid (hull, outer)", false, false, ""},
        {"cameras", port::kCameras, "view cameras (default: nominal cameras)", true, false, ""}};
    n.outputs = {
        {"grid", port::kGrid, "grids hull, outer, orientation, confidence", false, false, ".vdb"}};
    n.params = {
        {"weighting",
         ParamType::String,
         "confidence",
         -1e300,
         1e300,
         "eq. 4 view weights: confidence (c^2, measured better), paper (1/c^2 as printed), uniform",
         {"confidence", "paper", "uniform"}},
        {"box",
         ParamType::Int,
         "5",
         1,
         31,
         "box side for the mean 2D confidence of eq. 4 (paper 5)",
         {}},
        {"border",
         ParamType::Int,
         "4",
         0,
         64,
         "pixels near the mask edge not used (2D filters answer the silhouette there)",
         {}},
        {"robust_rounds",
         ParamType::Int,
         "3",
         0,
         20,
         "reweighting rounds (Cauchy) against views that disagree; 0 = plain eq. 4",
         {}},
        {"footprint",
         ParamType::Float,
         "1",
         0,
         8,
         "2D orientation averaged over this many voxel widths around the projection (0 = point "
         "sample)",
         {}},
    };
    return n;
  }();
  return s;
}

void run(NodeContext& ctx) {
  Orient3dParams p;
  p.weighting = parseWeighting(ctx.params().getString("weighting"));
  p.box = int(ctx.params().getInt("box"));
  p.footprint = ctx.params().getFloat("footprint");
  p.border = int(ctx.params().getInt("border"));
  p.robust_rounds = int(ctx.params().getInt("robust_rounds"));
  // The masks then the maps are read beside the grid.
  std::map<std::string, ViewMask> mask_of;
  std::vector<const InputFile*> maps;
  std::vector<OrientView> views;
  auto readViews = [&] {
    for (auto& m : readViewMasks(ctx, "orient3d")) {
      const std::string name = m.view.name;
      mask_of.emplace(name, std::move(m));
    }
    for (const auto& in : ctx.inputs("orient")) {
      if (!in.view) throw Error("orient3d: orientation map " + in.path + " has no view");
      if (!mask_of.count(in.view->name)) {
        ctx.warn("orient3d: view " + in.view->name +
                 " has an orientation map but no mask; skipped");
        continue;
      }
      maps.push_back(&in);
    }
    views.resize(maps.size());
    tbb::parallel_for(size_t(0), maps.size(), [&](size_t i) {
      const InputFile& in = *maps[i];
      const ViewMask& m = mask_of.at(in.view->name);
      OrientView& v = views[i];
      v.mask = m.mask;
      v.camera = m.camera;
      v.orient = readOrientMap(in.path);
      if (v.orient.angle.size() != v.mask.size())
        throw Error("orient3d: orientation map " + in.path + " and mask " + m.path +
                    " differ in size");
    });
  };
  GridSet grid;
  tbb::parallel_invoke([&] { grid = readGrids(ctx.input("grid")); }, readViews);
  const std::vector<float>& outer = grid.scalar("outer");
  if (views.size() < 2) throw Error("orient3d: need at least two views with orientation maps");
  ctx.progress(0.2, "lifting");
  Orient3dResult r = computeOrientation3d(grid.frame, outer, views, p);
  if (r.solved == 0) throw Error("orient3d: no outer voxel is visible in two views");
  if (r.solved < r.outer / 2)
    ctx.warn("orient3d: only " + std::to_string(r.solved) + " of " + std::to_string(r.outer) +
             " outer voxels got an orientation");

  GridSet out;
  out.frame = grid.frame;
  out.scalars["hull"] = grid.scalar("hull");
  out.scalars["outer"] = outer;
  out.scalars["confidence"] = r.confidence;
  out.vectors["orientation"] = r.orientation;
  const std::string dir = ctx.pictureDir();
  std::filesystem::create_directories(dir);
  const auto& hull = out.scalars["hull"];
  // The picture on the other core while the grid file is written (OpenVDB's writer is
  // serial; orient3d is on a re-segmenting rerun's serial chain).
  tbb::parallel_invoke([&] { writeGrids(ctx.output("grid"), out); },
                       [&] {
                         // Outer voxels are rarely on the mid slices: show, per column, the
                         // first oriented voxel seen from each side through a slab picture;
                         // simplest honest picture: mid slices.
                         writePicture(
                             dir + "/orient3d_slices.png", slicePicture(grid.frame, [&](size_t i) {
                               const auto& o = r.orientation[i];
                               if (o.squaredNorm() > 0)
                                 return cv::Vec3b(uint8_t(255 * std::abs(o.z())),
                                                  uint8_t(255 * std::abs(o.y())),
                                                  uint8_t(255 * std::abs(o.x())));
                               return hull[i] > 0.5f ? cv::Vec3b(50, 50, 50) : cv::Vec3b(0, 0, 0);
                             }));
                       });
  ctx.progress(1.0);
}

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY {
  static const hairgraph::NodeDescriptor d{hairgraph::kAbiVersion, "orient3d", 3, &hairgraph::spec,
                                           &hairgraph::run};
  return &d;
}
