// Resampling, pose inversion, root pinning, and the whole export writing every file.
#include "export.h"
#include "fbx.h"
#include "hairgraph/paths.h"
#include "test_util.h"
#include "tfx.h"
#include "usda.h"

#include <hairgraph/fs.h>
#include <hairgraph/node.h>

#include <gtest/gtest.h>

#include <map>
#include <sstream>

using namespace hairgraph;
using namespace hairgraph::test;

TEST(Resample, EqualEdgesEndpointsKeptOnTheCurve) {
  // An L: 3 cm along +X then 1 cm along -Y, sampled unevenly.
  std::vector<Eigen::Vector3f> l{{0, 0, 0}, {0.5f, 0, 0}, {3, 0, 0}, {3, -0.25f, 0}, {3, -1, 0}};
  for (int m : {2, 3, 5, 8, 16}) {
    const auto r = resamplePolyline(l.data(), l.size(), m, {0, 1, 0}, 0.1f);
    ASSERT_EQ(int(r.size()), m);
    EXPECT_EQ(r.front(), l.front());
    EXPECT_EQ(r.back(), l.back());
    // points at arc length 4k/(m-1): on the L at known places
    for (int k = 0; k < m; ++k) {
      const float s = 4.0f * float(k) / float(m - 1);
      const Eigen::Vector3f want = s <= 3 ? Eigen::Vector3f(s, 0, 0) : Eigen::Vector3f(3, 3 - s, 0);
      EXPECT_LT((r[size_t(k)] - want).norm(), 1e-5f) << "m=" << m << " k=" << k;
    }
  }
  // A straight line: edges are exactly equal.
  std::vector<Eigen::Vector3f> line{{0, 0, 0}, {0.1f, 0.2f, 0}, {1, 2, 0}, {2, 4, 0}};
  const auto r = resamplePolyline(line.data(), line.size(), 8, {0, 1, 0}, 0.1f);
  for (size_t k = 1; k < r.size(); ++k)
    EXPECT_NEAR((r[k] - r[k - 1]).norm(), std::sqrt(20.f) / 7.f, 1e-5f);
}

TEST(Resample, ZeroLengthBecomesStubAlongDirection) {
  std::vector<Eigen::Vector3f> one{{1, 2, 3}};
  const auto r = resamplePolyline(one.data(), 1, 4, {0, 0, 2}, 0.3f);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0], one[0]);
  EXPECT_LT((r[3] - Eigen::Vector3f(1, 2, 3.3f)).norm(), 1e-6f);
}

TEST(TfxCount, NextAllowed) {
  EXPECT_EQ(tfxVertexCount(2), 4);
  EXPECT_EQ(tfxVertexCount(8), 8);
  EXPECT_EQ(tfxVertexCount(9), 16);
  EXPECT_EQ(tfxVertexCount(33), 64);
}

TEST(PrepareGuides, TemplateFrameRootsPinnedEqualEdges) {
  const TriMesh growth = scalpPatch();
  const Strands truth = templateStrands(growth);
  const Pose pose = testPose();
  const Strands world = toWorld(truth, pose);
  for (int m : {4, 8, 13}) {
    const Guides g = prepareGuides(world, pose, growth, m);
    ASSERT_EQ(g.strands.count(), growth.n_vertices());
    EXPECT_EQ(g.stubs, 0u);
    EXPECT_LT(g.max_root_offset, 1e-3);
    for (size_t i = 0; i < g.strands.count(); ++i) {
      ASSERT_EQ(g.strands.size(i), size_t(m)) << "strand " << i;
      const Eigen::Vector3f* s = g.strands.strand(i);
      const auto p = growth.point(growth.vertex_handle(int(i)));
      // the root is the growth vertex exactly (float of the double position)
      EXPECT_EQ(s[0], Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2])));
      // The truth is a circular arc: equal arc-length pieces have equal chords.
      double mean_chord = 0;
      for (int k = 1; k < m; ++k) mean_chord += (s[k] - s[k - 1]).norm() / (m - 1);
      for (int k = 0; k < m; ++k) {
        EXPECT_LT(distToPolyline(s[k], truth.strand(i), truth.size(i)), 2e-4f) << i << "," << k;
        if (k) {
          EXPECT_NEAR((s[k] - s[k - 1]).norm(), mean_chord, 0.01 * mean_chord) << i << "," << k;
        }
      }
      EXPECT_LT((s[m - 1] - truth.strand(i)[truth.size(i) - 1]).norm(), 2e-4f);
    }
  }
}

TEST(PrepareGuides, RejectsWrongStrandCount) {
  const TriMesh growth = scalpPatch();
  Strands s = templateStrands(growth);
  s.offsets.pop_back();
  s.points.resize(s.offsets.back());
  EXPECT_THROW(prepareGuides(s, Pose{}, growth, 8), Error);
}

TEST(PrepareGuides, ZeroLengthStrandIsStubAlongNormal) {
  const TriMesh growth = scalpPatch();
  Strands s;
  for (auto v : growth.vertices()) {
    const auto p = growth.point(v);
    s.add({Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2]))});
  }
  const Guides g = prepareGuides(s, Pose{}, growth, 8, 0.1f);
  EXPECT_EQ(g.stubs, growth.n_vertices());
  const auto n = growth.normal(growth.vertex_handle(3));
  const Eigen::Vector3f* st = g.strands.strand(3);
  EXPECT_NEAR((st[7] - st[0]).norm(), 0.1f, 1e-5f);
  EXPECT_GT(
      (st[7] - st[0]).normalized().dot(Eigen::Vector3f(float(n[0]), float(n[1]), float(n[2]))),
      0.999f);
}

TEST(GrowthFaces, TrianglesAndCornerUvs) {
  const TriMesh growth = scalpPatch(5, 4);
  const GrowthFaces f = growthFaces(growth);
  ASSERT_EQ(f.triangles.size(), 24u);
  ASSERT_EQ(f.corner_uvs.size(), 72u);
  // first triangle is (0, 1, 6): corners' UVs are those vertices' UVs
  EXPECT_EQ(f.triangles[0], (std::array<uint32_t, 3>{0, 1, 6}));
  EXPECT_NEAR(f.corner_uvs[1].x(), 0.25f, 1e-6f);
  EXPECT_NEAR(f.corner_uvs[2].y(), 1.0f / 3.0f, 1e-6f);
}

TEST(Obj, PolylinesRoundTrip) {
  const TriMesh growth = scalpPatch();
  const Strands s = resampleStrands(templateStrands(growth), 8);
  const std::string t = strandsObjText(s);
  std::istringstream in(t);
  std::string tag;
  std::vector<Eigen::Vector3f> v;
  Strands back;
  std::vector<Eigen::Vector3f> cur;
  size_t last = 0;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    ls >> tag;
    if (tag == "v") {
      float x, y, z;
      ls >> x >> y >> z;
      v.emplace_back(x, y, z);
    } else if (tag == "l") {
      size_t a, b;
      ls >> a >> b;
      EXPECT_EQ(b, a + 1);
      if (cur.empty() || a != last) {  // a new strand starts
        if (!cur.empty()) back.add(cur);
        cur = {v.at(a - 1)};
      }
      cur.push_back(v.at(b - 1));
      last = b;
    }
  }
  if (!cur.empty()) back.add(cur);
  ASSERT_EQ(back.count(), s.count());
  ASSERT_EQ(back.points.size(), s.points.size());
  for (size_t i = 0; i < s.points.size(); ++i)
    EXPECT_LT((back.points[i] - s.points[i]).norm(), 1e-5f);
  EXPECT_EQ(back.offsets, s.offsets);
}

// The whole node's work: every file is written and reads back to the same guides.
TEST(ExportHair, WritesEveryFormatConsistently) {
  const TriMesh growth = scalpPatch();
  const Strands truth = templateStrands(growth);
  const Pose pose = testPose();
  TempDir dir;
  ExportPaths paths{dir.file("hair.apx"),    dir.file("growth_mesh.fbx"), dir.file("hair.tfx"),
                    dir.file("hair.usda"),   dir.file("strands.ply"),     dir.file("strands.obj"),
                    dir.file("strands.hgs"), dir.file("guides.png")};
  ExportOptions opt;
  const ExportReport r = exportHair(toWorld(truth, pose), pose, growth, &growth, opt, paths);
  EXPECT_TRUE(r.warnings.empty());
  const Strands& g = r.guides.strands;
  for (const auto& p : {paths.apx, paths.fbx, paths.tfx, paths.usda, paths.ply, paths.obj,
                        paths.strands, paths.picture})
    EXPECT_TRUE(std::filesystem::exists(p)) << p;

  const ApxAsset a = readApx(paths.apx);
  EXPECT_EQ(a.guides.offsets, g.offsets);
  for (size_t i = 0; i < g.points.size(); ++i)
    EXPECT_LT((a.guides.points[i] - g.points[i]).norm(), 1e-5f);
  EXPECT_EQ(a.faces.size(), growth.n_faces());

  const FbxScene sc = readFbx(paths.fbx);
  ASSERT_EQ(sc.meshes.size(), 2u);
  EXPECT_EQ(sc.meshes[0].name, "growth_mesh");
  ASSERT_EQ(sc.meshes[0].vertices.size(), growth.n_vertices());
  for (size_t i = 0; i < growth.n_vertices(); ++i) {
    const auto p = growth.point(growth.vertex_handle(int(i)));
    EXPECT_EQ(sc.meshes[0].vertices[i], Eigen::Vector3d(p[0], p[1], p[2]));
    EXPECT_EQ(g.strand(i)[0],
              sc.meshes[0].vertices[i].cast<float>());  // guide i grows from vertex i
  }

  const std::string tb = readFile(paths.tfx);
  const TfxHeader h = tfxHeader(tb);
  EXPECT_EQ(h.num_strands, g.count());
  EXPECT_EQ(h.vertices_per_strand, 8u);

  const UsdaCurves u = readUsda(paths.usda);
  EXPECT_EQ(u.strands.offsets, g.offsets);

  const Strands hgs = readStrands(paths.strands);
  EXPECT_EQ(hgs.offsets, g.offsets);
  for (size_t i = 0; i < g.points.size(); ++i) EXPECT_EQ(hgs.points[i], g.points[i]);
}

TEST(ExportHair, TfxPolicyForOddVertexCount) {
  const TriMesh growth = scalpPatch();
  const Strands truth = templateStrands(growth);
  TempDir dir;
  ExportPaths paths;
  paths.tfx = dir.file("hair.tfx");
  paths.apx = dir.file("hair.apx");
  ExportOptions opt;
  opt.vertices = 10;
  const ExportReport r = exportHair(truth, Pose{}, growth, nullptr, opt, paths);
  EXPECT_EQ(r.tfx_vertices, 16);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(tfxHeader(readFile(paths.tfx)).vertices_per_strand, 16u);
  EXPECT_EQ(readApx(paths.apx).guides.size(0), 10u);  // the other formats keep m
  opt.tfx_policy = TfxCountPolicy::Error;
  EXPECT_THROW(exportHair(truth, Pose{}, growth, nullptr, opt, paths), Error);
}

// The real growth mesh asset: its OBJ UVs (vt indices differ from v indices there) must reach
// the .apx's faceUVs, corner by corner, and every guide root must be its vertex.
TEST(ExportHair, RealGrowthMeshUvsReachTheApx) {
  const std::string obj = std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/growth_mesh.obj";
  if (!std::filesystem::exists(obj)) GTEST_SKIP() << "no growth mesh asset";
  // the OBJ's own vertex -> UV mapping
  std::vector<Eigen::Vector2f> vt;
  std::map<int, int> uv_of;
  {
    std::istringstream in(readFile(obj));
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string tag;
      ls >> tag;
      if (tag == "vt") {
        float u, v;
        ls >> u >> v;
        vt.emplace_back(u, v);
      } else if (tag == "f") {
        std::string c;
        while (ls >> c) {
          const int v = std::stoi(c) - 1;
          const int t = std::stoi(c.substr(c.find('/') + 1)) - 1;
          uv_of[v] = t;
        }
      }
    }
  }
  const TriMesh growth = readMesh(obj);
  ASSERT_EQ(uv_of.size(), growth.n_vertices());
  Strands world;  // straight 10 cm strands along the normals, identity pose
  for (auto v : growth.vertices()) {
    const auto p = growth.point(v);
    const auto n = growth.normal(v);
    std::vector<Eigen::Vector3f> s;
    for (int k = 0; k < 5; ++k)
      s.emplace_back(float(p[0] + 2.5 * k * n[0]), float(p[1] + 2.5 * k * n[1]),
                     float(p[2] + 2.5 * k * n[2]));
    world.add(s);
  }
  TempDir dir;
  ExportPaths paths;
  paths.apx = dir.file("hair.apx");
  const ExportReport r = exportHair(world, Pose{}, growth, nullptr, ExportOptions{}, paths);
  const ApxAsset a = readApx(paths.apx);
  ASSERT_EQ(a.guides.count(), growth.n_vertices());
  ASSERT_EQ(a.faces.size(), growth.n_faces());
  for (size_t f = 0; f < a.faces.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = a.faces[f][size_t(c)];
      EXPECT_LT((a.face_uvs[3 * f + size_t(c)] - vt[size_t(uv_of[int(v)])]).norm(), 1e-6f)
          << f << "," << c;
    }
  for (size_t i = 0; i < a.guides.count(); ++i) {
    const auto p = growth.point(growth.vertex_handle(int(i)));
    EXPECT_LT((a.guides.strand(i)[0].cast<double>() - Eigen::Vector3d(p[0], p[1], p[2])).norm(),
              1e-5);
    EXPECT_NEAR((a.guides.strand(i)[7] - a.guides.strand(i)[0]).norm(), 10.0f, 1e-4f);
  }
  EXPECT_EQ(r.guides.stubs, 0u);
}

TEST(PrepareGuides, NonFinitePointsCutTheStrandAndBadPoseIsAnError) {
  const TriMesh growth = scalpPatch();
  Strands s = templateStrands(growth);
  s.points[s.offsets[2] + 5] = Eigen::Vector3f(std::nanf(""), 0, 0);
  const Guides g = prepareGuides(s, Pose{}, growth, 8);
  EXPECT_EQ(g.truncated, 1u);
  for (const auto& p : g.strands.points) EXPECT_TRUE(p.allFinite());
  // strand 2 now ends at its 5th point
  EXPECT_LT((g.strands.strand(2)[7] - s.points[s.offsets[2] + 4]).norm(), 1e-5f);
  Pose bad;
  bad.scale = 0;
  EXPECT_THROW(prepareGuides(s, bad, growth, 8), Error);
  bad.scale = 1;
  bad.translation.x() = std::nan("");
  EXPECT_THROW(prepareGuides(s, bad, growth, 8), Error);
}

TEST(ExportHair, WarnsWhenTheGrowthMeshHasNoUvs) {
  TriMesh growth = scalpPatch();
  for (auto v : growth.vertices()) growth.set_texcoord2D(v, TriMesh::TexCoord2D(0, 0));
  ExportPaths none;
  const ExportReport r =
      exportHair(templateStrands(growth), Pose{}, growth, nullptr, ExportOptions{}, none);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("no UVs"), std::string::npos);
}
