// Plugin loading: the search path, the descriptor, and refusal of another ABI.
#include "hairgraph/plugin.h"
#include "hairgraph/paths.h"

#include "helpers.h"

namespace hairgraph::test {
namespace {

TEST(Plugin, LoadsAToyNodeAndItsSpec) {
  PluginRegistry r({HAIRGRAPH_TOY_PLUGIN_DIR});
  const Plugin* p = r.find("toy_scale");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->type, "toy_scale");
  EXPECT_EQ(p->version(), 1);
  EXPECT_EQ(p->path, std::string(HAIRGRAPH_TOY_PLUGIN_DIR) + "/toy_scale.so");
  ASSERT_EQ(p->spec->inputs.size(), 1u);
  EXPECT_EQ(p->spec->outputs[0].extension, ".png");
  EXPECT_EQ(r.find("toy_scale"), p);  // loaded once
  EXPECT_EQ(r.find("no_such_node"), nullptr);
  auto names = r.available();
  EXPECT_NE(std::find(names.begin(), names.end(), "toy_sum"), names.end());
}

TEST(Plugin, WrongAbiIsRefusedNamingTheFileAndBothVersions) {
  std::string file = std::string(HAIRGRAPH_BAD_PLUGIN_DIR) + "/toy_badabi.so";
  try {
    PluginRegistry::loadFile(file);
    FAIL() << "loaded a plugin of another ABI";
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find(file), std::string::npos) << m;
    EXPECT_NE(m.find("ABI version " + std::to_string(kAbiVersion + 1)), std::string::npos) << m;
    EXPECT_NE(m.find("this hairgraph uses ABI version " + std::to_string(kAbiVersion)),
              std::string::npos)
        << m;
  }
  PluginRegistry r({HAIRGRAPH_BAD_PLUGIN_DIR});
  EXPECT_THROW(r.find("toy_badabi"), Error);
}

TEST(Plugin, NotAPluginIsAnErrorNotACrash) {
  TempDir d;
  writeText(d / "junk.so", "not an ELF file");
  EXPECT_THROW(PluginRegistry::loadFile(d / "junk.so"), Error);
}

TEST(Plugin, SearchPathTakesTheEnvironmentAfterTheBuildFolder) {
  setenv("HAIRGRAPH_PLUGIN_PATH", "/a:/b", 1);
  auto path = defaultPluginPath();
  unsetenv("HAIRGRAPH_PLUGIN_PATH");
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(path[0], HAIRGRAPH_PLUGIN_DIR);
  EXPECT_EQ(path[1], "/a");
  EXPECT_EQ(path[2], "/b");
}

TEST(Plugin, CliRefusesTheWrongAbiInAGraph) {
  TempDir d;
  makeCapture(d / "cap");
  writeText(d / "g.yaml", "nodes:\n  x: { type: toy_badabi }\n");
  auto r = runCli("run " + d / "g.yaml" + " --capture " + d / "cap" + " --cache " + d / "cache",
                  std::string("HAIRGRAPH_PLUGIN_PATH=") + HAIRGRAPH_BAD_PLUGIN_DIR + " ");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("toy_badabi.so was built for plugin ABI version"), std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace hairgraph::test
