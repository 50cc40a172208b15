// The export plugin end to end, with a minimal NodeContext: files in (strands .hgs, pose
// .yaml, growth and head .obj), every output file out, consistent with each other and read
// back with core's readers.
#include "hairgraph/paths.h"
#include "apx.h"
#include "fbx.h"
#include "test_util.h"
#include "usda.h"

#include <hairgraph/hairio.h>
#include <hairgraph/mesh.h>
#include <hairgraph/node.h>
#include <hairgraph/pose.h>
#include <hairgraph/strands.h>

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

using namespace hairgraph;
using namespace hairgraph::test;
namespace fs = std::filesystem;

namespace {

class TestContext : public NodeContext {
 public:
  TestContext(std::map<std::string, std::vector<InputFile>> in, std::string dir, Params params,
              std::map<std::string, std::string> ext)
      : inputs_(std::move(in)),
        dir_(std::move(dir)),
        params_(std::move(params)),
        ext_(std::move(ext)) {}
  const std::string& id() const override { return id_; }
  const Params& params() const override { return params_; }
  const std::optional<View>& view() const override { return view_; }
  const std::vector<View>& views() const override { return views_; }
  const std::vector<InputFile>& inputs(const std::string& port) const override {
    static const std::vector<InputFile> none;
    auto it = inputs_.find(port);
    return it == inputs_.end() ? none : it->second;
  }
  std::string output(const std::string& port) const override {
    return dir_ + "/" + port + ext_.at(port);
  }
  std::string pictureDir() const override { return dir_ + "/pictures"; }
  void progress(double, const std::string&) const override {}
  void warn(const std::string& m) const override { warnings.push_back(m); }
  mutable std::vector<std::string> warnings;

 private:
  std::string id_ = "export";
  std::map<std::string, std::vector<InputFile>> inputs_;
  std::string dir_;
  Params params_;
  std::map<std::string, std::string> ext_;
  std::optional<View> view_;
  std::vector<View> views_;
};

const NodeDescriptor* loadPlugin() {
  const std::string path = std::string(HAIRGRAPH_PLUGIN_DIR) + "/export.so";
  void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib) return nullptr;
  auto entry = reinterpret_cast<const NodeDescriptor* (*)()>(dlsym(lib, HAIRGRAPH_ENTRY_NAME));
  return entry ? entry() : nullptr;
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
  EXPECT_EQ(
      in, (std::vector<std::string>{"strands:strands", "pose:pose", "growth:mesh", "head:mesh?"}));
  EXPECT_EQ(out, (std::vector<std::string>{"apx.apx", "fbx.fbx", "tfx.tfx", "usda.usda", "ply.ply",
                                           "obj.obj", "strands.hgs"}));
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
  writeMesh(dir.file("head.obj"), growth);

  std::map<std::string, std::string> params, ext;
  for (const auto& p : d->spec().params) params[p.name] = p.default_value;
  params["vertices"] = "16";
  for (const auto& p : d->spec().outputs) ext[p.name] = p.extension;
  TestContext ctx({{"strands", {{dir.file("in.hgs"), {}}}},
                   {"pose", {{dir.file("pose.yaml"), {}}}},
                   {"growth", {{dir.file("growth.obj"), {}}}},
                   {"head", {{dir.file("head.obj"), {}}}}},
                  dir.path.string(), Params(params), ext);
  d->run(ctx);
  EXPECT_TRUE(ctx.warnings.empty()) << ctx.warnings.front();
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
  const FbxScene sc = readFbx(ctx.output("fbx"));
  ASSERT_EQ(sc.meshes.size(), 2u);
  EXPECT_EQ(sc.meshes[1].name, "head");
  EXPECT_EQ(readUsda(ctx.output("usda")).strands.offsets, g.offsets);
  EXPECT_EQ(readHairFile(ctx.output("ply")).offsets, g.offsets);
}
