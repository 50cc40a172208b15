// trim node: cuts U-shaped strands (paper 3.3.2) and reports how many.
#include <cstdio>
#include <sstream>

#include "hairgraph/fs.h"
#include "hairgraph/node.h"
#include "hairgraph/pose.h"
#include "hairgraph/spec.h"
#include "hairgraph/strands.h"
#include "trim.h"

namespace {
using namespace hairgraph;

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec n;
    n.doc =
        "Trims strands that track down and back up (a U) at their lowest vertex, by the U-shape "
        "heuristic of section 3.3.2; then (ours) at the bottom of any dip deeper than u_depth "
        "cm below both an earlier and a later vertex (cm through the pose's scale when `pose` "
        "is given, else strand units). Strand count and order are kept; roots are kept.";
    n.inputs = {
        inputPort("strands", port::kStrands, "strands, root first, Y up"),
        optionalInput("pose", port::kPose, "head pose (template cm -> world), for u_depth in cm")};
    n.outputs = {
        outputPort("strands", port::kStrands, "the same strands, U-shapes trimmed", ".hgs"),
        outputPort("stats", port::kFile, "YAML: strands, trimmed, points_removed", ".yaml")};
    n.params = {paramSpec("mu", ParamType::Float, "0.3", 0, 1e6,
                          "trim when rising vertices after the first fall exceed mu (n - i - 1)"),
                paramSpec("u_depth", ParamType::Float, "2", 0, 1e6,
                          "ours: also cut at the bottom of a dip deeper than this (cm with a "
                          "pose), below both an earlier and a later vertex; 0 = off")};
    return n;
  }();
  return s;
}

void run(NodeContext& ctx) {
  const double mu = ctx.params().getFloat("mu");
  const double u_depth = ctx.params().getFloat("u_depth");
  // The world frame is in image pixels: the pose's scale says how many make a template cm.
  const double scale = ctx.hasInput("pose") ? readPose(ctx.input("pose")).scale : 1.0;
  const Strands in = readStrands(ctx.input("strands"));
  TrimStats st;
  const Strands out = trimStrands(in, mu, &st, u_depth * scale);
  writeStrands(ctx.output("strands"), out);
  std::ostringstream y;
  y << "version: 1\nstrands: " << st.strands << "\ntrimmed: " << st.trimmed
    << "\ndeep_u_trimmed: " << st.deep_trimmed << "\npoints_removed: " << st.points_removed
    << "\nmu: " << mu << "\nu_depth: " << u_depth << "\n";
  writeFileAtomic(ctx.output("stats"), y.str());
  char msg[160];
  std::snprintf(msg, sizeof msg,
                "trimmed %zu of %zu strands (U-shapes; %zu by the deep-U rule), %zu points removed",
                st.trimmed, st.strands, st.deep_trimmed, st.points_removed);
  ctx.progress(1.0, msg);
  if (st.trimmed > 0) ctx.warn(msg);
}
}  // namespace

HAIRGRAPH_NODE_ENTRY {
  static const NodeDescriptor d{kAbiVersion, "trim", 2, &spec, &run};
  return &d;
}
