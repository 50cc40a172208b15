// Binary FBX: the node tree Blender writes, round trip through our reader, and Blender's own
// importer (when `blender` is on PATH) building the same vertices in the same order.
#include "fbx.h"
#include "export.h"
#include "hairgraph/paths.h"
#include "test_util.h"

#include <hairgraph/fs.h>
#include <hairgraph/node.h>

#include <gtest/gtest.h>
#include <hairgraph/mesh.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>

using namespace hairgraph;
using namespace hairgraph::test;

namespace {

// A second, bigger mesh: a sphere of 12 x 24 vertices (vertex order is easy to get wrong
// on a mesh with many faces per vertex).
FbxMesh sphereMesh() {
  FbxMesh m;
  m.name = "head";
  const int nu = 24, nv = 12;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = M_PI * (j + 0.5) / nv, ph = 2 * M_PI * i / nu;
      const Eigen::Vector3d n(std::sin(th) * std::cos(ph), std::cos(th),
                              std::sin(th) * std::sin(ph));
      m.vertices.push_back(Eigen::Vector3d(0.1, 150, -1) + 9.5 * n);
      m.normals.push_back(n);
      m.uvs.emplace_back(float(i) / nu, float(j) / (nv - 1));
    }
  for (int j = 0; j + 1 < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const uint32_t a = uint32_t(j * nu + i), b = uint32_t(j * nu + (i + 1) % nu);
      const uint32_t c = b + nu, d = a + nu;
      m.triangles.push_back({a, c, b});
      m.triangles.push_back({a, d, c});
    }
  return m;
}

std::vector<FbxMesh> testMeshes() {
  return {fbxMeshFrom(scalpPatch(), "growth_mesh"), sphereMesh()};
}

bool haveBlender() { return std::system("command -v blender >/dev/null 2>&1") == 0; }

}  // namespace

TEST(Fbx, HeaderFooterAndBlenderNodeTree) {
  const std::string b = fbxBytes(testMeshes());
  ASSERT_GT(b.size(), 200u);
  EXPECT_EQ(0, std::memcmp(b.data(), "Kaydara FBX Binary  \0\x1a\0", 23));
  uint32_t v = 0;
  std::memcpy(&v, b.data() + 23, 4);
  EXPECT_EQ(v, 7400u);
  // footer: ... version, 120 zeros, 16 magic bytes
  std::memcpy(&v, b.data() + b.size() - 140, 4);
  EXPECT_EQ(v, 7400u);
  EXPECT_EQ((b.size() - 140) % 16, 0u);  // the footer pads to 16-byte alignment

  uint32_t version = 0;
  const auto nodes = detail::parseFbxNodes(b, "ours", &version);
  std::vector<std::string> names;
  for (const auto& n : nodes) names.push_back(n.name);
  EXPECT_EQ(names, (std::vector<std::string>{"FBXHeaderExtension", "FileId", "CreationTime",
                                             "Creator", "GlobalSettings", "Documents", "References",
                                             "Definitions", "Objects", "Connections", "Takes"}));
  const auto& objects = nodes[8];
  ASSERT_EQ(objects.children.size(), 4u);
  EXPECT_EQ(objects.children[0].name, "Geometry");
  EXPECT_EQ(objects.children[0].props[1].s, std::string("growth_mesh\0\1Geometry", 21));
  EXPECT_EQ(objects.children[0].props[2].s, "Mesh");
  EXPECT_EQ(objects.children[0].child("GeometryVersion")->props[0].i, 124);
  EXPECT_EQ(objects.children[2].name, "Model");
  EXPECT_EQ(objects.children[2].props[1].s, std::string("growth_mesh\0\1Model", 18));
  // every Model hangs on the root, every Geometry on its Model
  const auto& con = nodes[9].children;
  ASSERT_EQ(con.size(), 4u);
  EXPECT_EQ(con[0].props[0].s, "OO");
  EXPECT_EQ(con[0].props[1].i, objects.children[2].props[0].i);
  EXPECT_EQ(con[0].props[2].i, 0);
  EXPECT_EQ(con[1].props[1].i, objects.children[0].props[0].i);
  EXPECT_EQ(con[1].props[2].i, objects.children[2].props[0].i);
}

TEST(Fbx, RoundTripCompressedAndRaw) {
  const auto meshes = testMeshes();
  for (bool compress : {true, false}) {
    const FbxScene sc = parseFbx(fbxBytes(meshes, compress), "ours");
    EXPECT_EQ(sc.version, 7400u);
    EXPECT_EQ(sc.up_axis, 1);
    EXPECT_EQ(sc.front_axis, 2);
    EXPECT_EQ(sc.coord_axis, 0);
    EXPECT_EQ(sc.unit_scale, 1.0);
    ASSERT_EQ(sc.meshes.size(), meshes.size());
    for (size_t k = 0; k < meshes.size(); ++k) {
      EXPECT_EQ(sc.meshes[k].name, meshes[k].name);
      EXPECT_EQ(sc.meshes[k].vertices, meshes[k].vertices);
      EXPECT_EQ(sc.meshes[k].triangles, meshes[k].triangles);
      ASSERT_EQ(sc.meshes[k].uvs.size(), meshes[k].uvs.size());
      for (size_t i = 0; i < meshes[k].uvs.size(); ++i)
        EXPECT_EQ(sc.meshes[k].uvs[i], meshes[k].uvs[i]);
    }
  }
  EXPECT_LT(fbxBytes(meshes, true).size(), fbxBytes(meshes, false).size());
}

TEST(Fbx, ReaderRejectsDamage) {
  std::string b = fbxBytes(testMeshes());
  EXPECT_THROW(parseFbx(b.substr(0, b.size() / 2), "half"), Error);
  EXPECT_THROW(parseFbx("Kaydara FBX ASCII", "ascii"), Error);
  std::string c = b;
  c[27] = char(0xff);  // first node's end offset
  c[28] = char(0xff);
  EXPECT_THROW(parseFbx(c, "bad offset"), Error);
}

// Blender's FBX importer (the real reader) must build the same vertices in the same order.
// Blender converts on import: with UnitScaleFactor 1 (cm) and Y up, the object gets the world
// matrix scale 0.01 (cm -> m) and the axis change (x, y, z) -> (x, -z, y); the mesh's own
// (object-space) vertices are the file's, untouched. Both are checked.
namespace {

void checkBlenderImport(const std::vector<FbxMesh>& meshes) {
  TempDir dir;
  const std::string fbx = dir.file("t.fbx"), json = dir.file("t.json");
  writeFbx(fbx, meshes);
  const std::string cmd = "blender -b --factory-startup --python '" +
                          std::string(HAIRGRAPH_EXPORT_DIR) + "/tests/blender_import.py' -- '" +
                          fbx + "' '" + json + "' > '" + dir.file("log") + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << readFile(dir.file("log"));
  const auto j = nlohmann::json::parse(readFile(json));
  const auto& ms = j.at("meshes");
  ASSERT_EQ(ms.size(), meshes.size()) << readFile(dir.file("log"));
  // Blender's list is sorted by name; so is ours in these tests
  for (size_t k = 0; k < meshes.size(); ++k) {
    const FbxMesh& m = meshes[k];
    const auto& bm = ms[k];
    EXPECT_EQ(bm.at("name").get<std::string>(), m.name);
    const auto& v = bm.at("vertices");
    const auto& w = bm.at("world");
    ASSERT_EQ(v.size(), m.vertices.size()) << m.name;
    size_t bad = 0;
    for (size_t i = 0; i < m.vertices.size(); ++i) {
      const Eigen::Vector3d p = m.vertices[i];
      const Eigen::Vector3d blender(0.01 * p.x(), -0.01 * p.z(), 0.01 * p.y());
      for (int c = 0; c < 3; ++c) {
        // Blender stores float32: 1e-4 cm on coordinates up to ~200 cm
        bad += std::abs(v[i][size_t(c)].get<double>() - p[c]) > 1e-4;
        bad += std::abs(w[i][size_t(c)].get<double>() - blender[c]) > 1e-6;
      }
    }
    EXPECT_EQ(bad, 0u) << m.name << ": coordinates that differ";
    const auto& polys = bm.at("polygons");
    ASSERT_EQ(polys.size(), m.triangles.size());
    size_t bad_f = 0;
    for (size_t f = 0; f < m.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c)
        bad_f += polys[f][size_t(c)].get<uint32_t>() != m.triangles[f][size_t(c)];
    EXPECT_EQ(bad_f, 0u) << m.name << ": polygon corners that differ";
    if (!m.uvs.empty()) {
      const auto& uvs = bm.at("uvs");
      ASSERT_EQ(uvs.size(), m.uvs.size());
      size_t bad_uv = 0;
      for (size_t i = 0; i < m.uvs.size(); ++i)
        bad_uv += std::abs(uvs[i][0].get<double>() - m.uvs[i].x()) > 1e-6 ||
                  std::abs(uvs[i][1].get<double>() - m.uvs[i].y()) > 1e-6;
      EXPECT_EQ(bad_uv, 0u) << m.name << ": UVs that differ";
    }
  }
}

}  // namespace

// Blender's FBX importer (the real reader) must build the same vertices in the same order.
// Blender converts on import: with UnitScaleFactor 1 (cm) and Y up, the object gets the world
// matrix scale 0.01 (cm -> m) and the axis change (x, y, z) -> (x, -z, y); the mesh's own
// (object-space) vertices are the file's, untouched. Both are checked.
TEST(Fbx, BlenderImportsSameVerticesInOrder) {
  if (!haveBlender())
    GTEST_SKIP() << "blender not on PATH (CI installs it: apt-get install blender)";
  checkBlenderImport(testMeshes());
}

// The real assets: the ICT head (26,719 vertices) and the growth mesh cut from it.
TEST(Fbx, BlenderImportsIctHeadAndGrowthMesh) {
  if (!haveBlender())
    GTEST_SKIP() << "blender not on PATH (CI installs it: apt-get install blender)";
  const std::string dir = std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/";
  if (!std::filesystem::exists(dir + "growth_mesh.obj")) GTEST_SKIP() << "no growth mesh asset";
  const std::vector<FbxMesh> meshes{fbxMeshFrom(readMesh(dir + "growth_mesh.obj"), "growth_mesh"),
                                    fbxMeshFrom(readMesh(dir + "head.obj"), "head")};
  EXPECT_GT(meshes[1].vertices.size(), 26000u);
  checkBlenderImport(meshes);
}

// Blender imports the strand polylines (OBJ `l` and PLY edges) with the same vertices in the
// same order and one edge per consecutive pair of a strand.
TEST(Fbx, BlenderImportsStrandPolylinesObjAndPly) {
  if (!haveBlender())
    GTEST_SKIP() << "blender not on PATH (CI installs it: apt-get install blender)";
  const TriMesh growth = scalpPatch();
  const Strands s = prepareGuides(templateStrands(growth), Pose{}, growth, 8).strands;
  std::vector<std::array<uint32_t, 2>> edges;
  for (size_t i = 0; i < s.count(); ++i)
    for (uint32_t k = s.offsets[i] + 1; k < s.offsets[i + 1]; ++k) edges.push_back({k - 1, k});
  TempDir dir;
  writeStrandsObj(dir.file("s.obj"), s);
  writeStrandsPly(dir.file("s.ply"), s);
  for (const char* f : {"s.obj", "s.ply"}) {
    const std::string json = dir.file(std::string(f) + ".json");
    const std::string cmd = "blender -b --factory-startup --python '" +
                            std::string(HAIRGRAPH_EXPORT_DIR) + "/tests/blender_import.py' -- '" +
                            dir.file(f) + "' '" + json + "' > '" + dir.file("log") + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << readFile(dir.file("log"));
    const auto j = nlohmann::json::parse(readFile(json));
    ASSERT_EQ(j.at("meshes").size(), 1u) << f;
    const auto& m = j.at("meshes")[0];
    const auto& v = m.at("vertices");
    ASSERT_EQ(v.size(), s.points.size()) << f;
    size_t bad = 0;
    for (size_t i = 0; i < s.points.size(); ++i)
      for (int c = 0; c < 3; ++c)
        bad += std::abs(v[i][size_t(c)].get<double>() - s.points[i][c]) > 1e-5;
    EXPECT_EQ(bad, 0u) << f;
    std::vector<std::array<uint32_t, 2>> got;
    for (const auto& e : m.at("edges")) {
      auto a = e[0].get<uint32_t>(), b = e[1].get<uint32_t>();
      got.push_back({std::min(a, b), std::max(a, b)});
    }
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, edges) << f;
  }
}

// A file written by Blender 3.4.1's own exporter (tests/data/blender_quad_make.py): our
// reader reads it (zlib arrays, Blender's NULL-record rules), and our files have the same
// top-level nodes, GlobalSettings properties and object layout in the same order.
TEST(Fbx, SameTreeAsBlendersOwnFile) {
  const std::string path = std::string(HAIRGRAPH_EXPORT_DIR) + "/tests/data/blender_quad.fbx";
  const FbxScene b = readFbx(path);
  EXPECT_EQ(b.version, 7400u);
  ASSERT_EQ(b.meshes.size(), 1u);
  EXPECT_EQ(b.meshes[0].name, "growth");
  EXPECT_EQ(b.meshes[0].vertices,
            (std::vector<Eigen::Vector3d>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.5}}));
  EXPECT_EQ(b.meshes[0].triangles, (std::vector<std::array<uint32_t, 3>>{{0, 1, 2}, {0, 2, 3}}));
  EXPECT_EQ(b.up_axis, 1);
  EXPECT_EQ(b.unit_scale, 1.0);

  const auto theirs = detail::parseFbxNodes(readFile(path), path);
  const auto ours = detail::parseFbxNodes(fbxBytes({fbxMeshFrom(scalpPatch(), "growth")}), "ours");
  auto names = [](const std::vector<detail::FbxNode>& v) {
    std::vector<std::string> n;
    for (const auto& x : v) n.push_back(x.name);
    return n;
  };
  EXPECT_EQ(names(ours), names(theirs));
  auto find = [](const std::vector<detail::FbxNode>& v, const std::string& n) {
    for (const auto& x : v)
      if (x.name == n) return &x;
    return static_cast<const detail::FbxNode*>(nullptr);
  };
  // GlobalSettings: the same properties, same order, same types
  auto props = [&](const std::vector<detail::FbxNode>& v) {
    std::vector<std::string> p;
    for (const auto& x : find(v, "GlobalSettings")->child("Properties70")->children)
      p.push_back(x.props[0].s + "/" + x.props[1].s);
    return p;
  };
  EXPECT_EQ(props(ours), props(theirs));
  // Geometry and Model: our children are Blender's minus its optional Edges
  auto kids = [&](const std::vector<detail::FbxNode>& v, const std::string& type) {
    std::vector<std::string> k;
    for (const auto& o : find(v, "Objects")->children)
      if (o.name == type)
        for (const auto& c : o.children)
          if (c.name != "Edges") k.push_back(c.name);
    return k;
  };
  EXPECT_EQ(kids(ours, "Geometry"), kids(theirs, "Geometry"));
  EXPECT_EQ(kids(ours, "Model"), kids(theirs, "Model"));
  // the FileId / CreationTime pair the SDK checks against the footer
  EXPECT_EQ(find(ours, "FileId")->props[0].s, find(theirs, "FileId")->props[0].s);
  EXPECT_EQ(find(ours, "CreationTime")->props[0].s, find(theirs, "CreationTime")->props[0].s);
}
