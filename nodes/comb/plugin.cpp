// comb node: the naive baseline of issue 7 — straight strands combed down from the roots.
#include <cstdio>
#include <sstream>

#include "comb.h"
#include "hairgraph/fs.h"
#include "hairgraph/grid.h"
#include "hairgraph/mesh.h"
#include "hairgraph/mesh_roots.h"
#include "hairgraph/node.h"
#include "hairgraph/pose.h"
#include "hairgraph/spec.h"
#include "hairgraph/strands.h"

namespace {
using namespace hairgraph;

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec n;
    n.doc =
        "The naive baseline: one straight strand per growth-mesh vertex, in vertex order: a "
        "short step along the root normal, then straight down (-Y). With the hull connected a "
        "strand hangs until it leaves the hull (capped by length_cm); without it, length_cm. "
        "Lengths are template cm, turned into world units by the pose scale (or `scale`).";
    n.inputs = {inputPort("growth", port::kMesh, "posed growth mesh (world frame), vertex normals"),
                optionalInput("grid", port::kGrid, "hull grid ('hull' > 0.5 inside), world frame"),
                optionalInput("pose", port::kPose, "pose, for its scale (world units per cm)")};
    n.outputs = {
        outputPort("strands", port::kStrands, "one straight strand per growth vertex, world",
                   ".hgs"),
        outputPort("stats", port::kFile, "YAML: strands, points, left_hull, scale", ".yaml")};
    n.params = {paramSpec("lift_cm", ParamType::Float, "0.5", 0, 100,
                          "step along the root normal before falling (cm)"),
                paramSpec("length_cm", ParamType::Float, "40", 0, 1000,
                          "fall below the lift point (cm); cap with a hull"),
                paramSpec("step_cm", ParamType::Float, "0.5", 1e-3, 100,
                          "spacing of the points along the fall (cm)"),
                paramSpec("scale", ParamType::Float, "0", 0, 1e6,
                          "world units per cm; 0 = the pose's scale (1 without a pose)")};
    return n;
  }();
  return s;
}

void run(NodeContext& ctx) {
  double scale = ctx.params().getFloat("scale");
  if (scale <= 0) scale = ctx.hasInput("pose") ? readPose(ctx.input("pose")).scale : 1.0;
  CombParams p;
  p.lift = ctx.params().getFloat("lift_cm") * scale;
  p.length = ctx.params().getFloat("length_cm") * scale;
  p.step = ctx.params().getFloat("step_cm") * scale;

  TriMesh mesh = readMesh(ctx.input("growth"));
  std::vector<Eigen::Vector3d> roots, normals;
  meshRoots(mesh, roots, normals);
  GridSet hull;
  const bool have_hull = ctx.hasInput("grid");
  if (have_hull) hull = readGrids(ctx.input("grid"));
  CombStats st;
  const Strands out = combStrands(roots, normals, p, have_hull ? &hull : nullptr, &st);
  writeStrands(ctx.output("strands"), out);
  std::ostringstream y;
  y << "version: 1\nstrands: " << st.strands << "\npoints: " << st.points
    << "\nleft_hull: " << st.left_hull << "\nscale: " << scale << "\n";
  writeFileAtomic(ctx.output("stats"), y.str());
  char msg[160];
  std::snprintf(msg, sizeof msg, "%zu straight strands, %zu points, %zu stopped at the hull",
                st.strands, st.points, st.left_hull);
  ctx.progress(1.0, msg);
}
}  // namespace

HAIRGRAPH_NODE_ENTRY {
  static const NodeDescriptor d{kAbiVersion, "comb", 1, &spec, &run};
  return &d;
}
