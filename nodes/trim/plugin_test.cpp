// The trim node end to end through its files: strands in, strands + stats out.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include <fstream>
#include <sstream>

#include "hairgraph/node.h"
#include "hairgraph/node_test_context.h"
#include "hairgraph/pose.h"
#include "hairgraph/strands.h"

extern "C" const hairgraph::NodeDescriptor* hairgraph_node_descriptor();

using namespace hairgraph;
namespace fs = std::filesystem;

TEST(TrimPlugin, TrimsUShapesThroughFiles) {
  const NodeDescriptor* d = hairgraph_node_descriptor();
  ASSERT_EQ(d->abi_version, kAbiVersion);
  ASSERT_STREQ(d->type_name, "trim");
  const fs::path dir = fs::path(testing::TempDir()) / "trim_plugin";
  fs::remove_all(dir);
  TestNodeContext ctx(d->spec(), dir, "trim");
  Strands in;
  std::vector<Eigen::Vector3f> u, straight;
  for (int k = 0; k <= 10; ++k) u.emplace_back(0.f, 10.f - k, 0.f);
  for (int k = 1; k <= 10; ++k) u.emplace_back(1.f, float(k), 0.f);
  for (int k = 0; k < 12; ++k) straight.emplace_back(2.f, 10.f - k, 0.f);
  in.add(u);
  in.add(straight);
  in.add(u);
  writeStrands((dir / "in.hgs").string(), in);
  ctx.setInput("strands", (dir / "in.hgs").string());
  d->run(ctx);
  const Strands out = readStrands(ctx.output("strands"));
  ASSERT_EQ(out.count(), 3u);
  EXPECT_EQ(out.size(0), 11u);
  EXPECT_EQ(out.size(1), 12u);
  EXPECT_EQ(out.size(2), 11u);
  std::ifstream y(ctx.output("stats"));
  std::stringstream ss;
  ss << y.rdbuf();
  EXPECT_NE(ss.str().find("trimmed: 2"), std::string::npos) << ss.str();
  EXPECT_EQ(ctx.warnings().size(), 1u);
}

// u_depth is in template cm: the pose's scale (world units per cm) converts it. A dip of 5 world
// units is 0.5 cm at scale 10, under the 2 cm default: kept; without a pose 5 units > 2: cut.
// A pose file that is not one is an error naming it, and nothing is written.
TEST(TrimPlugin, DeepUDepthFollowsThePoseScaleAndABadPoseIsAnError) {
  const NodeDescriptor* d = hairgraph_node_descriptor();
  const fs::path dir = fs::path(testing::TempDir()) / "trim_plugin_pose";
  fs::remove_all(dir);
  fs::create_directories(dir);
  Strands in;
  std::vector<Eigen::Vector3f> dip;
  for (int k = 0; k <= 100; ++k) dip.emplace_back(0.03f * k, 10.f - 0.15f * k, 0.f);  // down 15
  for (int k = 1; k <= 40; ++k)  // back up 5 in small climbs with small falls (the count keeps it)
    dip.emplace_back(3.f + 0.1f * k, -5.f + 0.125f * k + (k % 4 == 0 ? -0.2f : 0.f), 0.f);
  in.add(dip);
  writeStrands((dir / "in.hgs").string(), in);
  Pose pose;
  pose.scale = 10;
  writePose((dir / "pose.yaml").string(), pose);
  {
    TestNodeContext ctx(d->spec(), dir / "with", "trim");
    ctx.setInput("strands", (dir / "in.hgs").string());
    ctx.setInput("pose", (dir / "pose.yaml").string());
    d->run(ctx);
    EXPECT_EQ(readStrands(ctx.output("strands")).size(0), dip.size());
  }
  {
    TestNodeContext ctx(d->spec(), dir / "without", "trim");
    ctx.setInput("strands", (dir / "in.hgs").string());
    d->run(ctx);
    EXPECT_EQ(readStrands(ctx.output("strands")).size(0), 101u);  // cut at the bottom
  }
  std::ofstream(dir / "bad.yaml") << "this: is not a pose\n";
  TestNodeContext ctx(d->spec(), dir / "bad", "trim");
  ctx.setInput("strands", (dir / "in.hgs").string());
  ctx.setInput("pose", (dir / "bad.yaml").string());
  try {
    d->run(ctx);
    ADD_FAILURE() << "a bad pose file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(ctx.output("strands")));
}
