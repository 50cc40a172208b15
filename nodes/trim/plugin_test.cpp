// The trim node end to end through its files: strands in, strands + stats out.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include <fstream>
#include <sstream>

#include "hairgraph/node.h"
#include "hairgraph/node_test_context.h"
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
