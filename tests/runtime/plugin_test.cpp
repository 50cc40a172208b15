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

namespace hairgraph::test {
namespace {

bool mapped(const std::string& path) {
  return readText("/proc/self/maps").find(path) != std::string::npos;
}

// The descriptor memo: a plan of an unchanged plugin file comes from the memo, and the
// library is loaded only when an instance runs.
TEST(PluginMemo, DescribesAnUnchangedPluginWithoutLoadingIt) {
  TempDir d;
  const std::string env = copyToyPlugins(d / "plugins");
  makeCapture(d / "cap");
  writeText(d / "g.yaml", kToyGraph);
  // Another process loads the plugins once and records them in the cache's memo.
  auto r = runCli("run " + d / "g.yaml" + " --capture " + d / "cap" + " --cache " + d / "cache" +
                      " --out " + d / "out",
                  env);
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_TRUE(fs::is_regular_file(d / "cache/plugins.json"));

  PluginRegistry loaded({HAIRGRAPH_TOY_PLUGIN_DIR});
  const Plugin* real = loaded.find("toy_scale");
  PluginRegistry r2({d / "plugins"});
  r2.useMemo(d / "cache/plugins.json");
  const Plugin* p = r2.find("toy_scale");
  ASSERT_NE(p, nullptr);
  EXPECT_FALSE(p->loaded());
  EXPECT_FALSE(mapped(d / "plugins/toy_scale.so"));
  EXPECT_EQ(p->type, "toy_scale");
  EXPECT_EQ(p->version(), 1);
  EXPECT_EQ(p->path, d / "plugins/toy_scale.so");
  EXPECT_EQ(detail::specToJson(*p->spec), detail::specToJson(*real->spec));
  ASSERT_EQ(p->spec->params.size(), 3u);
  EXPECT_EQ(p->spec->params[0].max, 10.0);
  EXPECT_EQ(p->spec->params[2].min, -1e300);
  EXPECT_NE(p->run(), nullptr);  // loads it now
  EXPECT_TRUE(p->loaded());
  EXPECT_TRUE(mapped(d / "plugins/toy_scale.so"));
}

// A run of the toy graph in another process (whose cache's memo then knows the plugins it
// could remember). In this process, dlopen would return the first library loaded from a
// path even after the file is replaced, so the tests load each path here at most once.
void runToyGraph(const TempDir& d) {
  if (!fs::exists(d / "cap")) makeCapture(d / "cap");
  writeText(d / "g.yaml", kToyGraph);
  auto r = runCli("run " + d / "g.yaml" + " --capture " + d / "cap" + " --cache " + d / "cache" +
                      " --out " + d / "out",
                  "HAIRGRAPH_PLUGIN_PATH=" + d / "plugins" + " ");
  ASSERT_EQ(r.code, 0) << r.output;
}

bool memoKnows(const TempDir& d, const std::string& file) {
  return readText(d / "cache/plugins.json").find("\"" + file + "\"") != std::string::npos;
}

TEST(PluginMemo, AFreshOrChangedPluginFileIsLoaded) {
  TempDir d;
  copyToyPlugins(d / "plugins");
  const std::string file = d / "plugins/toy_scale.so";
  fs::remove(file);
  fs::copy_file(std::string(HAIRGRAPH_TOY_PLUGIN_DIR) + "/toy_scale.so", file);
  // "Just written" however long the run takes to start on a loaded machine: an mtime in the
  // future is as fresh as one of 2 s ago.
  ageFile(file, -60);
  runToyGraph(d);
  EXPECT_FALSE(memoKnows(d, file));  // just written: not remembered yet
  EXPECT_TRUE(memoKnows(d, d / "plugins/toy_sum.so"));
  ageFile(file);
  runToyGraph(d);
  EXPECT_TRUE(memoKnows(d, file));
  // Rebuilt as version 2 (a new file, as linkers write them): the memo does not describe it.
  fs::remove(file);
  fs::copy_file(std::string(HAIRGRAPH_TOY_V2_PLUGIN_DIR) + "/toy_scale.so", file);
  ageFile(file, 5);
  PluginRegistry r({d / "plugins"});
  r.useMemo(d / "cache/plugins.json");
  const Plugin* p = r.find("toy_scale");
  EXPECT_EQ(p->version(), 2);
  EXPECT_TRUE(p->loaded());
  EXPECT_FALSE(r.find("toy_sum")->loaded());
}

TEST(PluginMemo, APluginChangedAfterThePlanIsRefusedWhenItRuns) {
  TempDir d;
  copyToyPlugins(d / "plugins");
  runToyGraph(d);
  const std::string file = d / "plugins/toy_scale.so";
  PluginRegistry r({d / "plugins"});
  r.useMemo(d / "cache/plugins.json");
  const Plugin* p = r.find("toy_scale");
  ASSERT_FALSE(p->loaded());
  // Rebuilt between the plan (version 1, from the memo) and the run: the keys would be wrong.
  fs::remove(file);
  fs::copy_file(std::string(HAIRGRAPH_TOY_V2_PLUGIN_DIR) + "/toy_scale.so", file);
  try {
    p->run();
    FAIL() << "ran a plugin that is not the one the plan was built from";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("changed since this run read its descriptor"),
              std::string::npos)
        << e.what();
  }
}

TEST(PluginMemo, SpecRoundTripsThroughJson) {
  NodeSpec s;
  s.doc = "a \"quoted\"\nline";
  s.inputs = {{"in", port::kImage, "doc", true, true, ""}};
  s.outputs = {{"out", port::kMask, "doc", false, false, ".png"}};
  s.params = {{"f", ParamType::Float, "0.1", 1e-300, 0.30000000000000004, "x", {}},
              {"s", ParamType::String, "a", -1e300, 1e300, "y", {"a", "b"}}};
  EXPECT_EQ(detail::specToJson(detail::specFromJson(detail::specToJson(s))), detail::specToJson(s));
  NodeSpec back = detail::specFromJson(detail::specToJson(s));
  EXPECT_EQ(back.params[0].max, 0.30000000000000004);
  EXPECT_EQ(back.params[1].choices, (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(back.inputs[0].list);
  EXPECT_THROW(detail::specFromJson("{}"), Error);
}

}  // namespace
}  // namespace hairgraph::test
