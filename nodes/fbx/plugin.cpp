// fbx node: the growth mesh (+ the template head) as binary FBX 7.4, the mesh HairWorks'
// .apx guides grow from. It needs no strands: a rerun after new strokes leaves it cached
// (the head's OBJ parse and the .fbx were most of export's time there).
#include "export.h"

#include <hairgraph/mesh.h>
#include <hairgraph/node.h>
#include <hairgraph/spec.h>

#include <tbb/parallel_invoke.h>

namespace hairgraph {
namespace {

const NodeSpec& fbxSpec() {
  static const NodeSpec s{
      "Writes the template growth mesh (and the template head, when connected) as binary FBX "
      "7.4, cm, Y up: the scene the HairWorks .apx guides of export belong to (FurViewer, "
      "Blender, Maya, engines).",
      {
          inputPort("growth", port::kMesh,
                    "the template growth mesh (template frame, cm, with UVs)"),
          optionalInput("head", port::kMesh, "template head mesh, written beside the growth mesh"),
      },
      {
          outputPort("fbx", port::kFile, "binary FBX 7.4: growth mesh (+ head), cm, Y up", ".fbx"),
      },
      {
          boolParam("include_head", "true", "write the head mesh (when connected) into the .fbx"),
      }};
  return s;
}

void runFbx(NodeContext& ctx) {
  ExportOptions opt;
  opt.include_head = ctx.params().getBool("include_head");
  const bool has_head = ctx.hasInput("head") && opt.include_head;
  TriMesh growth, head;
  tbb::parallel_invoke([&] { growth = readMesh(ctx.input("growth")); },
                       [&] {
                         if (has_head) head = readMesh(ctx.input("head"));
                       });
  if (growth.n_faces() == 0)
    throw Error("fbx: growth mesh " + ctx.input("growth") + " has no faces");
  writeExportFbx(ctx.output("fbx"), growth, has_head ? &head : nullptr, opt);
  ctx.progress(1.0);
}

const NodeDescriptor kDescriptor{kAbiVersion, "fbx", 1, &fbxSpec, &runFbx};

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY { return &hairgraph::kDescriptor; }
