// The fbx plugin through its real .so: the growth mesh and the head as read, in that order,
// and a damaged mesh on either input an error naming its file with no .fbx written.
#include "fbx.h"
#include "hairgraph/paths.h"

#include <hairgraph/mesh.h>
#include <hairgraph/node.h>
#include <hairgraph/node_test_context.h>

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {

const NodeDescriptor* loadPlugin(const std::string& name) {
  return loadNodeDescriptor(std::string(HAIRGRAPH_PLUGIN_DIR) + "/" + name + ".so");
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("hairgraph_fbx_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& n) const { return (path / n).string(); }
};

// A small curved strip (a scalp-like cap's band): 3 x 4 vertices, two triangles per cell.
TriMesh scalpPatch() {
  TriMesh m;
  std::vector<TriMesh::VertexHandle> v;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i)
      v.push_back(m.add_vertex(TriMesh::Point(float(i), 150.f + float(j), 0.2f * float(i * i))));
  for (int j = 0; j + 1 < 3; ++j)
    for (int i = 0; i + 1 < 4; ++i) {
      const int a = j * 4 + i;
      m.add_face(v[a], v[a + 1], v[a + 5]);
      m.add_face(v[a], v[a + 5], v[a + 4]);
    }
  return m;
}

}  // namespace

TEST(FbxPlugin, SpecFollowsTheContract) {
  const NodeDescriptor* d = loadPlugin("fbx");
  ASSERT_NE(d, nullptr) << dlerror();
  EXPECT_EQ(d->abi_version, kAbiVersion);
  EXPECT_STREQ(d->type_name, "fbx");
  const NodeSpec& s = d->spec();
  std::vector<std::string> in, out;
  for (const auto& p : s.inputs) in.push_back(p.name + ":" + p.type + (p.optional ? "?" : ""));
  for (const auto& p : s.outputs) out.push_back(p.name + p.extension);
  EXPECT_EQ(in, (std::vector<std::string>{"growth:mesh", "head:mesh?"}));
  EXPECT_EQ(out, (std::vector<std::string>{"fbx.fbx"}));
}

// The growth mesh and the head, each as read (vertex order, triangles), in that order; without
// the head (or with include_head false) the growth mesh alone.
TEST(FbxPlugin, WritesTheGrowthMeshAndTheHead) {
  const NodeDescriptor* d = loadPlugin("fbx");
  ASSERT_NE(d, nullptr) << dlerror();
  TempDir dir;
  const TriMesh growth = scalpPatch();
  writeMesh(dir.file("growth.obj"), growth);
  TriMesh head = scalpPatch();
  for (auto v : head.vertices()) head.set_point(v, head.point(v) * 2.0f);
  writeMesh(dir.file("head.obj"), head);
  const TriMesh g = readMesh(dir.file("growth.obj")), h = readMesh(dir.file("head.obj"));
  auto expectMesh = [](const FbxMesh& m, const TriMesh& t, const std::string& name) {
    EXPECT_EQ(m.name, name);
    ASSERT_EQ(m.vertices.size(), t.n_vertices());
    ASSERT_EQ(m.triangles.size(), t.n_faces());
    for (size_t i = 0; i < m.vertices.size(); ++i) {
      const auto p = t.point(t.vertex_handle(int(i)));
      EXPECT_NEAR((m.vertices[i] - Eigen::Vector3d(p[0], p[1], p[2])).norm(), 0.0, 1e-6) << i;
    }
  };
  for (const char* include : {"true", "false"}) {
    SCOPED_TRACE(include);
    TestNodeContext ctx(d->spec(), dir.path / include, "fbx");
    ctx.setParam("include_head", include);
    ctx.setInput("growth", dir.file("growth.obj"));
    ctx.setInput("head", dir.file("head.obj"));
    d->run(ctx);
    const FbxScene sc = readFbx(ctx.output("fbx"));
    ASSERT_EQ(sc.meshes.size(), std::string(include) == "true" ? 2u : 1u);
    expectMesh(sc.meshes[0], g, "growth_mesh");
    if (sc.meshes.size() == 2) expectMesh(sc.meshes[1], h, "head");
  }
  TestNodeContext alone(d->spec(), dir.path / "alone", "fbx");
  alone.setInput("growth", dir.file("growth.obj"));
  d->run(alone);
  EXPECT_EQ(readFbx(alone.output("fbx")).meshes.size(), 1u);
}

// A damaged mesh on either input is an error naming its file, and no .fbx is written.
TEST(FbxPlugin, ADamagedMeshIsAnErrorNamingItAndWritesNothing) {
  const NodeDescriptor* d = loadPlugin("fbx");
  ASSERT_NE(d, nullptr) << dlerror();
  TempDir dir;
  writeMesh(dir.file("growth.obj"), scalpPatch());
  // A cut-off body, and a header cut off before end_header (which once hung the reader).
  for (const char* bytes : {"ply\nformat binary_little_endian 1.0\nelement vertex 1000\n"
                            "property float x\nend_header\n\x01\x02",
                            "ply\nformat ascii 1.0\nelement vertex 3\nend_he"})
    for (const char* port : {"growth", "head"}) {
      SCOPED_TRACE(std::string(port) + " " + bytes);
      fs::remove(dir.file("broken.ply"));
      std::ofstream(dir.file("broken.ply")) << bytes;
      TestNodeContext ctx(d->spec(), dir.path / port, "fbx");
      ctx.setInput("growth", dir.file(std::string(port) == "growth" ? "broken.ply" : "growth.obj"));
      if (std::string(port) == "head") ctx.setInput("head", dir.file("broken.ply"));
      try {
        d->run(ctx);
        ADD_FAILURE() << "a damaged mesh was accepted";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("broken.ply"), std::string::npos) << e.what();
      }
      EXPECT_FALSE(fs::exists(ctx.output("fbx")));
    }
}
