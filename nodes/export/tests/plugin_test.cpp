// The export plugin end to end, with a minimal NodeContext: files in (strands .hgs,
// pose .yaml, growth and head .obj), every output file out, consistent with each other and
// read back with core's readers.
#include "apx.h"
#include "hairgraph/paths.h"
#include "test_util.h"
#include "usda.h"

#include <hairgraph/hairio.h>
#include <hairgraph/mesh.h>
#include <hairgraph/node.h>
#include <hairgraph/node_test_context.h>
#include <hairgraph/pose.h>
#include <hairgraph/strands.h>

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

using namespace hairgraph;
using namespace hairgraph::test;
namespace fs = std::filesystem;

namespace {

const NodeDescriptor* loadPlugin(const std::string& name = "export") {
  return loadNodeDescriptor(std::string(HAIRGRAPH_PLUGIN_DIR) + "/" + name + ".so");
}

}  // namespace

TEST(ExportPlugin, SpecFollowsTheContract) {
  const NodeDescriptor* d = loadPlugin();
  ASSERT_NE(d, nullptr) << dlerror();
  EXPECT_EQ(d->abi_version, kAbiVersion);
  EXPECT_STREQ(d->type_name, "export");
  const NodeSpec& s = d->spec();
  std::vector<std::string> in, out;
  for (const auto& p : s.inputs) in.push_back(p.name + ":" + p.type + (p.optional ? "?" : ""));
  for (const auto& p : s.outputs) out.push_back(p.name + p.extension);
  EXPECT_EQ(in, (std::vector<std::string>{"strands:strands", "pose:pose", "growth:mesh"}));
  EXPECT_EQ(out, (std::vector<std::string>{"apx.apx", "tfx.tfx", "usda.usda", "ply.ply", "obj.obj",
                                           "strands.hgs"}));
  bool has_vertices = false;
  for (const auto& p : s.params) {
    EXPECT_FALSE(p.doc.empty()) << p.name;
    if (p.name == "vertices") {
      has_vertices = true;
      EXPECT_EQ(p.default_value, "8");
    }
  }
  EXPECT_TRUE(has_vertices);
}

TEST(ExportPlugin, RunsOnFiles) {
  const NodeDescriptor* d = loadPlugin();
  ASSERT_NE(d, nullptr) << dlerror();
  TempDir dir;
  const TriMesh growth = scalpPatch();
  const Strands truth = templateStrands(growth);
  const Pose pose = testPose();
  writeStrands(dir.file("in.hgs"), toWorld(truth, pose));
  writePose(dir.file("pose.yaml"), pose);
  writeMesh(dir.file("growth.obj"), growth);

  TestNodeContext ctx(d->spec(), dir.path, "export");
  ctx.setParam("vertices", "16");
  ctx.setInput("strands", dir.file("in.hgs"));
  ctx.setInput("pose", dir.file("pose.yaml"));
  ctx.setInput("growth", dir.file("growth.obj"));
  d->run(ctx);
  EXPECT_TRUE(ctx.warnings().empty()) << ctx.warnings().front();
  EXPECT_TRUE(fs::exists(dir.file("pictures/guides.png")));

  const Strands g = readStrands(ctx.output("strands"));
  const TriMesh gm = readMesh(dir.file("growth.obj"));  // what the node read
  ASSERT_EQ(g.count(), gm.n_vertices());
  for (size_t i = 0; i < g.count(); ++i) {
    ASSERT_EQ(g.size(i), 16u);
    const auto p = gm.point(gm.vertex_handle(int(i)));
    EXPECT_EQ(g.strand(i)[0],
              Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2])));  // root on vertex i
    for (size_t k = 0; k < 16; ++k)
      EXPECT_LT(distToPolyline(g.strand(i)[k], truth.strand(i), truth.size(i)), 1e-3f);
  }
  const ApxAsset a = readApx(ctx.output("apx"));
  EXPECT_EQ(a.guides.offsets, g.offsets);
  const TfxHair t = readTfx(ctx.output("tfx"));
  EXPECT_EQ(t.vertices_per_strand, 16);
  EXPECT_EQ(t.strands.offsets, g.offsets);
  for (size_t i = 0; i < g.points.size(); ++i) EXPECT_EQ(t.strands.points[i], g.points[i]);
  EXPECT_EQ(readUsda(ctx.output("usda")).strands.offsets, g.offsets);
  EXPECT_EQ(readHairFile(ctx.output("ply")).offsets, g.offsets);
}
