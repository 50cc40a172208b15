// export node: template-frame guide strands for HairWorks (.apx; its .fbx is the fbx node's),
// TressFX (.tfx), USD (.usda), PLY/OBJ polylines and hairgraph-eval (.hgs).
#include "export.h"

#include <hairgraph/mesh.h>
#include <hairgraph/node.h>
#include <hairgraph/pose.h>
#include <hairgraph/spec.h>
#include <hairgraph/strands.h>

#include <filesystem>

namespace hairgraph {
namespace {

const NodeSpec& exportSpec() {
  static const NodeSpec spec = [] {
    NodeSpec s;
    s.doc =
        "Moves the traced strands (world frame) into the template head's frame with the inverse "
        "pose, pins each root on its growth-mesh vertex, resamples every strand to `vertices` "
        "points (equal arc length) and writes HairWorks .apx, TressFX .tfx, USD .usda "
        "BasisCurves, PLY/OBJ polylines and the .hgs guides. The .apx's growth mesh (and head) "
        "as .fbx is the fbx node's.";
    s.inputs = {
        {"strands", port::kStrands,
         "strands in the world frame, one per growth-mesh vertex, in vertex order", false, false,
         ""},
        {"pose", port::kPose, "head pose (template -> world); its inverse is applied", false, false,
         ""},
        {"growth", port::kMesh, "the template growth mesh (template frame, cm, with UVs)", false,
         false, ""},
    };
    s.outputs = {
        {"apx", port::kFile, "NVIDIA HairWorks asset (FurViewer, HairWorks runtimes)", false, false,
         ".apx"},
        {"tfx", port::kFile, "AMD TressFX 4 guide strands", false, false, ".tfx"},
        {"usda", port::kFile, "USD BasisCurves (linear, widths), cm, Y up", false, false, ".usda"},
        {"ply", port::kFile, "PLY polylines (vertices + edges)", false, false, ".ply"},
        {"obj", port::kFile, "OBJ polylines (l elements)", false, false, ".obj"},
        {"strands", port::kStrands,
         "the exported guides, template frame (what hairgraph-eval reads)", false, false, ".hgs"},
    };
    s.params = {
        paramSpec("vertices", ParamType::Int, "8", 2, 64,
                  "points per exported strand, m (m-1 equal edges; paper: 8)"),
        choiceParam(
            "tfx_vertices", "next", {"next", "error"},
            "if vertices is not 4/8/16/32/64: 'next' resamples the .tfx to the next TressFX "
            "count (warning), 'error' fails"),
        paramSpec("width", ParamType::Float, "1", 0.001, 100,
                  "HairWorks hair width (mm); USD widths are width/10 cm at the root"),
        paramSpec("width_tip_scale", ParamType::Float, "0.1", 0, 1, "tip width / root width"),
        paramSpec("density", ParamType::Float, "1", 0, 100, "HairWorks render-hair density"),
        paramSpec("stiffness", ParamType::Float, "0.5", 0, 1,
                  "HairWorks stiffness (bending back to the guide shape)"),
        paramSpec("root_stiffness", ParamType::Float, "0.5", 0, 1,
                  "HairWorks extra stiffness at the root"),
        paramSpec("damping", ParamType::Float, "0", 0, 1, "HairWorks simulation damping"),
    };
    return s;
  }();
  return spec;
}

void runExport(NodeContext& ctx) {
  const Params& p = ctx.params();
  ctx.progress(0.0, "reading");
  const Strands strands = readStrands(ctx.input("strands"));
  const Pose pose = readPose(ctx.input("pose"));
  const TriMesh growth = readMesh(ctx.input("growth"));

  ExportOptions opt;
  opt.vertices = int(p.getInt("vertices"));
  opt.tfx_policy =
      p.getString("tfx_vertices") == "error" ? TfxCountPolicy::Error : TfxCountPolicy::Next;
  opt.material.width = float(p.getFloat("width"));
  opt.material.width_tip_scale = float(p.getFloat("width_tip_scale"));
  opt.material.density = float(p.getFloat("density"));
  opt.material.stiffness = float(p.getFloat("stiffness"));
  opt.material.root_stiffness = float(p.getFloat("root_stiffness"));
  opt.material.damping = float(p.getFloat("damping"));

  ExportPaths paths;
  paths.apx = ctx.output("apx");
  paths.tfx = ctx.output("tfx");
  paths.usda = ctx.output("usda");
  paths.ply = ctx.output("ply");
  paths.obj = ctx.output("obj");
  paths.strands = ctx.output("strands");
  std::filesystem::create_directories(ctx.pictureDir());
  paths.picture = (std::filesystem::path(ctx.pictureDir()) / "guides.png").string();

  ctx.progress(0.2, "writing");
  const ExportReport r = exportHair(strands, pose, growth, nullptr, opt, paths);
  for (const auto& w : r.warnings) ctx.warn(w);
  if (r.guides.max_root_offset > 1.0)
    ctx.warn("a strand's root was " + std::to_string(r.guides.max_root_offset) +
             " cm from its growth-mesh vertex (pinned onto it)");
  ctx.progress(1.0, std::to_string(r.guides.strands.count()) + " guides x " +
                        std::to_string(opt.vertices) + " vertices");
}

const NodeDescriptor kDescriptor{kAbiVersion, "export", 2, &exportSpec, &runExport};

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY { return &hairgraph::kDescriptor; }
