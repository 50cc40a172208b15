// The trace node end to end through its files: grid + growth mesh in, one strand per vertex
// out, pictures written.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "hairgraph/grid.h"
#include "hairgraph/mesh.h"
#include "hairgraph/node.h"
#include "hairgraph/node_test_context.h"
#include "hairgraph/pose.h"
#include "hairgraph/strands.h"
#include "head_depth.h"

#include <opencv2/imgcodecs.hpp>

extern "C" const hairgraph::NodeDescriptor* hairgraph_node_descriptor();

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {
// Writes grid.vdb (straight down inside a 30-voxel box, 1 voxel = 2 world units, the hull
// everywhere) and growth.obj (a 4 x 4 patch facing +Z near the top, vertex 15 outside the
// grid) into dir; returns the mesh.
TriMesh writeDownwardBox(const fs::path& dir) {
  // Field: straight down inside a box (world units: 1 voxel = 2).
  GridSet g;
  g.frame.nx = g.frame.ny = g.frame.nz = 30;
  g.frame.voxel = 2.0;
  g.frame.origin = Eigen::Vector3d(-30, -30, -30);
  g.vectors["orientation"].assign(g.frame.size(), Eigen::Vector3f(0, -1, 0));
  g.scalars["hull"].assign(g.frame.size(), 1.f);
  writeGrids((dir / "grid.vdb").string(), g);

  // Growth mesh: a 4 x 4 patch facing +Z near the top; one vertex outside the grid.
  TriMesh m;
  std::vector<TriMesh::VertexHandle> vh;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i)
      vh.push_back(m.add_vertex(TriMesh::Point(-6 + 4 * i, 10 + 4 * j, 0)));
  m.set_point(vh[15], TriMesh::Point(500, 500, 500));
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const int a = j * 4 + i;
      m.add_face(vh[a], vh[a + 1], vh[a + 5]);
      m.add_face(vh[a], vh[a + 5], vh[a + 4]);
    }
  for (auto v : m.vertices()) m.set_normal(v, TriMesh::Normal(0, 0, 1));
  writeMesh((dir / "growth.obj").string(), m);

  return m;
}
}  // namespace

TEST(TracePlugin, OneStrandPerGrowthVertexThroughFiles) {
  const NodeDescriptor* d = hairgraph_node_descriptor();
  ASSERT_EQ(d->abi_version, kAbiVersion);
  ASSERT_STREQ(d->type_name, "trace");
  const fs::path dir = fs::path(testing::TempDir()) / "trace_plugin";
  fs::remove_all(dir);
  TestNodeContext ctx(d->spec(), dir, "trace");

  const TriMesh m = writeDownwardBox(dir);
  ctx.setInput("grid", (dir / "grid.vdb").string());
  ctx.setInput("growth", (dir / "growth.obj").string());
  // The hull fills the whole grid: a solid 30-voxel slab is deeper than any hair layer, so
  // the default depth test (depth_max 10) would end the strands 10 voxels in.
  ctx.setParam("depth_max", "0");
  d->run(ctx);

  const Strands s = readStrands(ctx.output("strands"));
  ASSERT_EQ(s.count(), 16u);
  for (size_t i = 0; i < 16; ++i) {
    const auto& p = m.point(TriMesh::VertexHandle(int(i)));
    EXPECT_NEAR((s.strand(i)[0] - Eigen::Vector3f(p[0], p[1], p[2])).norm(), 0, 1e-4);
    EXPECT_GE(s.size(i), 2u);
  }
  EXPECT_EQ(s.size(15), 2u);  // outside the grid: the fallback
  EXPECT_GT(s.size(0), 20u);  // runs down to the bottom of the box
  EXPECT_LT(s.strand(0)[s.size(0) - 1].y(), -28.f);
  EXPECT_EQ(ctx.warnings().size(), 1u);  // the fallback is reported
  EXPECT_TRUE(fs::exists(dir / "pictures" / "strands_front.png"));
  EXPECT_TRUE(fs::exists(dir / "pictures" / "strands_side.png"));
  std::printf("%s\n", ctx.lastMessage().c_str());

  // With the default depth test: the grid's border is the only non-hull, so a voxel's depth
  // is its run of hull voxels below the grid's top (y = 28) or its distance to the side. Root
  // row 0 (y = 10) is 10 voxels (of 2) below the top: the first step would be deeper, so
  // those 4 roots get the 2-point fallback; the 11 others in the grid run down to depth 10
  // (y = 10) and end there, by depth.
  ctx.setParam("depth_max", "10");
  d->run(ctx);
  const Strands t = readStrands(ctx.output("strands"));
  ASSERT_EQ(t.count(), 16u);
  EXPECT_EQ(t.size(0), 2u);
  EXPECT_NEAR(t.strand(12)[t.size(12) - 1].y(), 10.f, 0.01f);
  EXPECT_NE(ctx.lastMessage().find(" 11 by depth"), std::string::npos) << ctx.lastMessage();
}

TEST(TracePlugin, DepthInCentimetresThroughThePoseScale) {
  const NodeDescriptor* d = hairgraph_node_descriptor();
  const fs::path dir = fs::path(testing::TempDir()) / "trace_plugin_cm";
  fs::remove_all(dir);
  TestNodeContext ctx(d->spec(), dir, "trace");
  writeDownwardBox(dir);
  ctx.setInput("grid", (dir / "grid.vdb").string());
  ctx.setInput("growth", (dir / "growth.obj").string());
  // Without a pose, centimetres have no meaning: a clear error, not a silent voxel limit.
  ctx.setParam("depth_max_cm", "5");
  EXPECT_THROW(d->run(ctx), Error);

  // 4 world units make a template cm and a voxel is 2: 5 cm is 10 voxels, whatever
  // depth_max says. The strands end where depth_max 10 ends them (root row 3 at y = 10).
  Pose pose;
  pose.scale = 4.0;
  writePose((dir / "pose.yaml").string(), pose);
  ctx.setInput("pose", (dir / "pose.yaml").string());
  ctx.setParam("depth_max", "3");
  d->run(ctx);
  const Strands cm5 = readStrands(ctx.output("strands"));
  ctx.setParam("depth_max_cm", "0");
  ctx.setParam("depth_max", "10");
  d->run(ctx);
  const Strands vox10 = readStrands(ctx.output("strands"));
  ASSERT_EQ(cm5.count(), 16u);
  ASSERT_EQ(cm5.points.size(), vox10.points.size());
  for (size_t i = 0; i < cm5.points.size(); ++i)
    EXPECT_NEAR((cm5.points[i] - vox10.points[i]).norm(), 0, 1e-5);
  EXPECT_NEAR(cm5.strand(12)[cm5.size(12) - 1].y(), 10.f, 0.01f);

  // 6 cm = 12 voxels: 2 voxels (4 world units) deeper, to within a step (1.5).
  ctx.setParam("depth_max_cm", "6");
  d->run(ctx);
  const Strands cm6 = readStrands(ctx.output("strands"));
  EXPECT_LE(cm6.strand(12)[cm6.size(12) - 1].y(), 6.01f);
  EXPECT_GT(cm6.strand(12)[cm6.size(12) - 1].y(), 6.f - 1.5f);
  EXPECT_NE(ctx.lastMessage().find("by depth"), std::string::npos);
}

TEST(TracePlugin, BadBodyAndHeadDepthInputsAreClearErrors) {
  const NodeDescriptor* d = hairgraph_node_descriptor();
  const fs::path dir = fs::path(testing::TempDir()) / "trace_plugin_bad";
  fs::remove_all(dir);
  TestNodeContext ctx(d->spec(), dir, "trace");
  writeDownwardBox(dir);
  ctx.setInput("grid", (dir / "grid.vdb").string());
  ctx.setInput("growth", (dir / "growth.obj").string());
  ctx.setParam("depth_max", "0");
  auto expectError = [&](const std::vector<std::string>& words) {
    try {
      d->run(ctx);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      for (const auto& w : words)
        EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(ctx.output("strands")));  // nothing written on an error
  };
  // Each alone is an error naming the parameter and what it lacks, not a guess: the body test
  // and the layer start are measured in template cm (without a pose there is no scale), the
  // bust test reads diffuse's below_bust, and parameters that only qualify another rule would
  // otherwise silently do nothing.
  const struct {
    const char *param, *value, *off;
    std::vector<std::string> words;
  } alone[] = {
      {"body_cm", "3.5", "0", {"body_cm", "pose"}},
      {"body_bust", "true", "false", {"body_bust", "below_bust"}},
      {"layer_cm", "1.8", "0", {"layer_cm", "pose"}},
      {"layer_retry_cm", "6", "0", {"layer_retry_cm", "layer_cm"}},
      {"drape_steps", "40", "0", {"drape_steps", "body"}},
      {"drape_gap", "8", "0", {"drape_gap", "drape_steps"}},
      {"hang_deg", "70", "0", {"hang_deg", "pose"}},
  };
  for (const auto& a : alone) {
    ctx.setParam(a.param, a.value);
    expectError(a.words);
    ctx.setParam(a.param, a.off);
  }

  // A head depth file that lacks a mask's view, or was made for another camera of it.
  const cv::Mat mask(32, 32, CV_8U, cv::Scalar(255));
  ASSERT_TRUE(cv::imwrite((dir / "000.png").string(), mask));
  ctx.addInput("masks", (dir / "000.png").string(), View{"000", 0});
  const TriMesh head = writeDownwardBox(dir);  // any mesh: only the buffers' cameras matter
  std::vector<HeadDepthView> other(1);
  other[0].camera = Camera::nominal("045", 45, 32, 32);
  other[0].depth = headDepthBuffer(other[0].camera, head, {32, 32});
  const std::string wrong_view = (dir / "045only.hgd").string();
  writeHeadDepths(wrong_view, other);
  ctx.setInput("head_depth", wrong_view);
  expectError({wrong_view, "000"});
  other[0].camera = Camera::nominal("000", 0, 64, 64);
  other[0].depth = headDepthBuffer(other[0].camera, head, {64, 64});
  const std::string wrong_camera = (dir / "bigger.hgd").string();
  writeHeadDepths(wrong_camera, other);
  ctx.setInput("head_depth", wrong_camera);
  expectError({wrong_camera, "000", "camera"});
  // The same view and camera: it runs.
  other[0].camera = Camera::nominal("000", 0, 32, 32);
  other[0].depth = headDepthBuffer(other[0].camera, head, {32, 32});
  writeHeadDepths(wrong_camera, other);
  d->run(ctx);
  EXPECT_EQ(readStrands(ctx.output("strands")).count(), 16u);
}
