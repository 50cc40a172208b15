// diffuse node: fills the hidden hair volume's orientation (paper 3.2.4).
#include "diffuse.h"
#include "hull.h"

#include <hairgraph/image.h>
#include <hairgraph/mesh.h>
#include <hairgraph/node.h>

#include <tbb/parallel_invoke.h>

#include <cmath>
#include <filesystem>

namespace hairgraph {
namespace {

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec n;
    n.doc =
        "Orientation in the hidden hair volume (paper 3.2.4): voxels crossed by the posed growth "
        "mesh get the mean normal of its triangles there, voxels inside the posed head (Embree "
        "ray casts) are left out (Neumann), and the tensor D D^T is diffused from the known "
        "voxels (oriented outer voxels and growth voxels, Dirichlet) through the hull by "
        "conjugate gradients on the Laplace equation; each tensor's principal eigenvector is "
        "the orientation. Writes hull, orientation, known, inside_head and below_bust (the head "
        "mesh's inside continued straight down below its open bottom, for trace's bust test).";
    n.inputs = {
        {"grid", port::kGrid, "the orient3d node's grid (hull, orientation)", false, false, ""},
        {"growth", port::kMesh, "growth mesh posed into the world frame (pose.growth)", false,
         false, ""},
        {"head", port::kMesh, "head mesh posed into the world frame (pose.head)", false, false,
         ""}};
    n.outputs = {{"grid", port::kGrid, "grids hull, orientation, known, inside_head, below_bust",
                  false, false, ".vdb"}};
    n.params = {
        {"tolerance",
         ParamType::Float,
         "1e-4",
         1e-12,
         0.1,
         "conjugate-gradient relative residual",
         {}},
        {"eigenvector",
         ParamType::String,
         "largest",
         -1e300,
         1e300,
         "eigenvector of D D^T taken as orientation: largest (correct) or smallest (as the paper "
         "prints)",
         {"largest", "smallest"}},
        {"max_escapes",
         ParamType::Int,
         "4",
         0,
         25,
         "inside-head test: at most this many of 26 rays may miss the head",
         {}},
        {"growth_bend_deg",
         ParamType::Float,
         "45",
         0,
         90,
         "growth voxels: the scalp normal turned this far toward gravity along the scalp (0 = "
         "the normal, the paper; 90 = along the scalp; 45 = trace's bend_deg, the direction it "
         "starts strands in)",
         {}},
        {"flatten",
         ParamType::Float,
         "1",
         0,
         1,
         "observed voxels: fraction of the direction's component along the hull's outward "
         "normal removed where it lies within flatten_deg of the surface (ours, node version 4; 0 "
         "= off, the paper)",
         {}},
        {"flatten_deg",
         ParamType::Float,
         "60",
         0,
         90,
         "observed voxels: flattened only where the direction is within this angle of the "
         "hull's surface",
         {}},
        {"flatten_near",
         ParamType::Int,
         "0",
         0,
         64,
         "observed voxels: flattened only within this many voxels of the head (0 = everywhere)",
         {}},
        {"flatten_down_deg",
         ParamType::Float,
         "90",
         0,
         90,
         "observed voxels: not flattened where the hull's outward normal points more than this "
         "angle below the horizontal (the hair's bottom surface; 90 = flattened there too)",
         {}},
        {"flatten_leaving",
         ParamType::Bool,
         "true",
         0,
         0,
         "observed voxels: flattened only where the direction, pointing down (root to tip), "
         "leaves the hull; false = where it enters too",
         {}},
        {"flatten_coherent_deg",
         ParamType::Float,
         "25",
         0,
         90,
         "observed voxels: flattened only where the direction is within this angle (mean |cos|) "
         "of the observed voxels within 2 voxels (curly hair's are not; 90 = everywhere)",
         {}},
    };
    return n;
  }();
  return s;
}

void run(NodeContext& ctx) {
  DiffuseParams p;
  p.tolerance = ctx.params().getFloat("tolerance");
  p.largest = ctx.params().getString("eigenvector") == "largest";
  p.max_escapes = int(ctx.params().getInt("max_escapes"));
  p.growth_bend_deg = ctx.params().getFloat("growth_bend_deg");
  p.flatten = ctx.params().getFloat("flatten");
  p.flatten_deg = ctx.params().getFloat("flatten_deg");
  p.flatten_near = int(ctx.params().getInt("flatten_near"));
  p.flatten_down_deg = ctx.params().getFloat("flatten_down_deg");
  p.flatten_leaving = ctx.params().getBool("flatten_leaving");
  p.flatten_coherent_deg = ctx.params().getFloat("flatten_coherent_deg");
  GridSet grid;
  TriMesh growth, head;
  // Three files, on both cores (a re-segmenting rerun has nothing else to run meanwhile).
  tbb::parallel_invoke([&] { grid = readGrids(ctx.input("grid")); },
                       [&] { growth = readMesh(ctx.input("growth")); },
                       [&] { head = readMesh(ctx.input("head")); });
  const auto& hull = grid.scalar("hull");
  const auto& orient = grid.vector("orientation");
  if (growth.n_faces() == 0)
    throw Error("diffuse: growth mesh " + ctx.input("growth") + " has no faces");
  ctx.progress(0.1, "diffusing");
  DiffuseResult r = diffuseOrientation(grid.frame, hull, orient, growth, head, p);
  size_t growth_in = 0;
  for (auto g : r.growth) growth_in += g;
  if (growth_in == 0)
    ctx.warn(
        "diffuse: the growth mesh crosses no voxel of the grid (is it posed into the world "
        "frame?)");
  if (r.stats.relative_residual > p.tolerance)
    ctx.warn("diffuse: conjugate gradients stopped at residual " +
             std::to_string(r.stats.relative_residual));

  GridSet out;
  out.frame = grid.frame;
  out.scalars["hull"] = hull;
  out.vectors["orientation"] = r.orientation;
  out.scalars["known"] = std::vector<float>(r.known.begin(), r.known.end());
  out.scalars["inside_head"] = std::vector<float>(r.inside_head.begin(), r.inside_head.end());
  out.scalars["below_bust"] = std::vector<float>(r.below_bust.begin(), r.below_bust.end());
  const std::string dir = ctx.pictureDir();
  std::filesystem::create_directories(dir);
  // The picture on the other core while the grid file is written (OpenVDB's writer is serial).
  tbb::parallel_invoke([&] { writeGrids(ctx.output("grid"), out); },
                       [&] {
                         writePicture(dir + "/diffuse_slices.png",
                                      slicePicture(grid.frame, [&](size_t i) {
                                        const auto& o = r.orientation[i];
                                        if (r.inside_head[i] && !r.known[i])
                                          return cv::Vec3b(90, 90, 140);
                                        if (o.squaredNorm() > 0)
                                          return cv::Vec3b(uint8_t(255 * std::abs(o.z())),
                                                           uint8_t(255 * std::abs(o.y())),
                                                           uint8_t(255 * std::abs(o.x())));
                                        return cv::Vec3b(0, 0, 0);
                                      }));
                       });
  ctx.progress(1.0);
}

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY {
  static const hairgraph::NodeDescriptor d{hairgraph::kAbiVersion, "diffuse", 5, &hairgraph::spec,
                                           &hairgraph::run};
  return &d;
}
