// Graph parsing, expansion and every validation error (each with its file:line:column).
#include "hairgraph/graph.h"

#include "hairgraph/plugin.h"
#include "helpers.h"

namespace hairgraph::test {
namespace {

class GraphTest : public ::testing::Test {
 protected:
  void SetUp() override {
    makeCapture(dir / "cap");
    writeGrey(dir / "cap/090.strokes.png", 16, 8, [](int, int) { return 0; });
    capture = Capture::load(dir / "cap");
  }
  Plan plan(const std::string& yaml, const std::vector<std::string>& sets = {}) {
    writeText(dir / "g.yaml", yaml);
    GraphFile g = GraphFile::parse(dir / "g.yaml");
    for (const auto& s : sets) g.applySet(s);
    return buildPlan(g, plugins, capture);
  }
  // The error a graph gives; fails the test if there is none.
  GraphError error(const std::string& yaml, const std::vector<std::string>& sets = {}) {
    try {
      plan(yaml, sets);
    } catch (const GraphError& e) {
      return e;
    }
    ADD_FAILURE() << "no error for:\n" << yaml;
    return GraphError({}, "");
  }
  void expectError(const std::string& yaml, int line, int column, const std::string& text,
                   const std::vector<std::string>& sets = {}) {
    GraphError e = error(yaml, sets);
    EXPECT_EQ(e.loc().file, dir / "g.yaml") << e.what();
    EXPECT_EQ(e.loc().line, line) << e.what();
    EXPECT_EQ(e.loc().column, column) << e.what();
    EXPECT_NE(e.message().find(text), std::string::npos)
        << "message: " << e.message() << "\nwanted: " << text;
    // The printed form leads with file:line:column.
    std::string where =
        dir / "g.yaml" + ":" + std::to_string(line) + ":" + std::to_string(column) + ": error: ";
    EXPECT_EQ(std::string(e.what()).rfind(where, 0), 0u) << e.what();
  }

  TempDir dir;
  Capture capture;
  PluginRegistry plugins{{HAIRGRAPH_TOY_PLUGIN_DIR}};
};

TEST_F(GraphTest, ParsesAndExpandsPerViewAndGatheringNodes) {
  Plan p = plan(kToyGraph);
  ASSERT_EQ(p.instances.size(), 9u);
  std::vector<std::string> ids;
  for (const auto& i : p.instances) ids.push_back(i.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"scale[000]", "scale[090]", "scale[180]", "scale[270]",
                                           "threshold[000]", "threshold[090]", "threshold[180]",
                                           "threshold[270]", "sum"}));
  // Per-view to per-view: the same view.
  const Instance& t90 = p.instances[p.find("threshold[090]")];
  ASSERT_EQ(t90.inputs[0].items.size(), 1u);
  EXPECT_EQ(p.instances[t90.inputs[0].items[0].producer].id, "scale[090]");
  // Optional capture file present for 090 only.
  EXPECT_EQ(t90.inputs[1].items.size(), 1u);
  EXPECT_EQ(p.instances[p.find("threshold[000]")].inputs[1].items.size(), 0u);
  // List port gathers all views, in azimuth order, each with its view.
  const Instance& sum = p.instances[p.find("sum")];
  ASSERT_EQ(sum.inputs[0].items.size(), 4u);
  EXPECT_EQ(sum.inputs[0].items[3].view->name, "270");
  EXPECT_EQ(sum.deps.size(), 4u);
  // Capture file, defaults filled in and canonical.
  const Instance& s0 = p.instances[0];
  EXPECT_EQ(s0.inputs[0].items[0].path, capture.dir + "/000.png");
  EXPECT_EQ(s0.params.values().at("factor"), "2");
  EXPECT_EQ(s0.params.values().at("offset"), "0");
  EXPECT_EQ(s0.params.values().at("invert"), "false");
  EXPECT_EQ(sum.params.values().at("weights"), "[]");
  // Outputs: {view} expanded.
  ASSERT_EQ(p.outputs.size(), 5u);
  EXPECT_EQ(p.outputs[0].path, "total.txt");
  EXPECT_EQ(p.outputs[2].path, "masks/090.png");
}

TEST_F(GraphTest, PerViewInputFromANodeWithoutThatView) {
  expectError(
      R"(nodes:
  scale: { type: toy_scale, foreach: ["090", "000"], inputs: { image: capture.image } }
  t:
    type: toy_threshold
    foreach: views
    inputs: { image: scale.image }
)",
      6, 22,
      "required input 'image' of t[180] is empty: node 'scale' has no instance for view 180");
}

TEST_F(GraphTest, ForeachListRestrictsViews) {
  writeText(dir / "data/extra.bin", "12345");
  setenv("HAIRGRAPH_ASSETS", (dir / "assets").c_str(), 1);
  writeText(dir / "assets/ict/x.txt", "1");
  Plan p = plan(R"(nodes:
  scale: { type: toy_scale, foreach: ["090", "000"], inputs: { image: capture.image } }
  t: { type: toy_threshold, foreach: ["000", "090"], inputs: { image: scale.image } }
  sum: { type: toy_sum, inputs: { masks: t.mask, extra: data/extra.bin } }
  sum2: { type: toy_sum, inputs: { masks: t.mask, extra: "asset:ict/x.txt" } }
)");
  unsetenv("HAIRGRAPH_ASSETS");
  EXPECT_EQ(p.instances[0].id, "scale[000]");
  EXPECT_EQ(p.instances[1].id, "scale[090]");
  const Instance& sum = p.instances[p.find("sum")];
  EXPECT_EQ(sum.inputs[0].items.size(), 2u);
  EXPECT_EQ(sum.inputs[1].items[0].path, dir / "data/extra.bin");
  EXPECT_EQ(p.instances[p.find("sum2")].inputs[1].items[0].path, dir / "assets/ict/x.txt");
}

TEST_F(GraphTest, CaptureLevelFiles) {
  const char* g =
      "nodes:\n  t:\n    type: toy_sum\n    inputs: { masks: capture.mask, extra: capture.pose }\n";
  writeGrey(dir / "cap/090.mask.png", 16, 8, [](int, int) { return 255; });
  capture = Capture::load(dir / "cap");
  Plan p = plan(g);
  EXPECT_TRUE(p.instances[0].inputs[1].items.empty());   // optional, absent
  ASSERT_EQ(p.instances[0].inputs[0].items.size(), 1u);  // only 090 has a mask
  EXPECT_EQ(p.instances[0].inputs[0].items[0].view->name, "090");
  writeText(dir / "cap/pose.yaml", "s: 1\n");
  capture = Capture::load(dir / "cap");
  p = plan(g);
  ASSERT_EQ(p.instances[0].inputs[1].items.size(), 1u);
  EXPECT_EQ(p.instances[0].inputs[1].items[0].path, capture.dir + "/pose.yaml");
}

TEST_F(GraphTest, SetOverridesAParameter) {
  Plan p = plan(kToyGraph, {"scale.factor=3.5", "threshold.level=7", "sum.weights=[1, 2.50]"});
  EXPECT_EQ(p.instances[0].params.values().at("factor"), "3.5");
  EXPECT_EQ(p.instances[p.find("threshold[270]")].params.values().at("level"), "7");
  EXPECT_EQ(p.instances[p.find("sum")].params.values().at("weights"), "[1, 2.5]");
}

TEST_F(GraphTest, CanonicalParametersDoNotDependOnSpelling) {
  Plan a = plan(kToyGraph, {"scale.factor=2.0", "scale.invert=no"});
  Plan b = plan(kToyGraph, {"scale.factor=2", "scale.invert=false"});
  EXPECT_EQ(a.instances[0].params.values(), b.instances[0].params.values());
}

TEST_F(GraphTest, YamlSyntaxError) {
  expectError("nodes:\n  a: { type: toy_scale\n  b: 1\n", 3, 4, "");
}

TEST_F(GraphTest, UnknownNodeType) {
  expectError("nodes:\n  a:\n    type: toy_scal\n", 3, 11, "unknown node type 'toy_scal'");
  GraphError e = error("nodes:\n  a:\n    type: toy_scal\n");
  EXPECT_NE(e.message().find("did you mean 'toy_scale'"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("toy_sum"), std::string::npos) << e.message();  // lists the known ones
}

TEST_F(GraphTest, UnknownParameterListsTheExistingOnesAndSuggests) {
  expectError(R"(nodes:
  s:
    type: toy_scale
    foreach: views
    inputs: { image: capture.image }
    params:
      factr: 2
)",
              7, 7,
              "node 's' (type toy_scale) has no parameter 'factr' (parameters: factor, offset, "
              "invert); did you mean 'factor'?");
}

TEST_F(GraphTest, WrongParameterType) {
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: views\n    inputs: { image: capture.image "
      "}\n"
      "    params: { factor: big }\n",
      6, 23, "parameter 'factor' of node 's' must be a number, not 'big'");
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: views\n    inputs: { image: capture.image "
      "}\n"
      "    params: { offset: 1.5 }\n",
      6, 23, "must be an integer, not '1.5'");
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: views\n    inputs: { image: capture.image "
      "}\n"
      "    params: { invert: maybe }\n",
      6, 23, "must be a boolean");
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: views\n    inputs: { image: capture.image "
      "}\n"
      "    params: { factor: [1, 2] }\n",
      6, 23, "must be a number, not a list");
}

TEST_F(GraphTest, ParameterOutOfRange) {
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: views\n    inputs: { image: capture.image "
      "}\n"
      "    params: { factor: 20 }\n",
      6, 23, "parameter 'factor' of node 's' must be in [0, 10], not 20");
  expectError(
      "nodes:\n  t:\n    type: toy_sum\n    inputs: { masks: capture.mask }\n"
      "    params: { weights: [1, -3] }\n",
      5, 24, "element 1 must be in [0, 100], not -3");
}

TEST_F(GraphTest, StringParameterNotAChoice) {
  expectError(
      "nodes:\n  t:\n    type: toy_sum\n    inputs: { masks: capture.mask }\n    params: { mode: "
      "cout }\n",
      5, 21, "must be one of count, fraction, not 'cout'; did you mean 'count'?");
}

TEST_F(GraphTest, UnknownInputPort) {
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: views\n    inputs:\n      imgae: "
      "capture.image\n",
      6, 7,
      "node 's' (type toy_scale) has no input 'imgae' (inputs: image); did you mean 'image'?");
}

TEST_F(GraphTest, UnknownOutputPort) {
  expectError(
      R"(nodes:
  s: { type: toy_scale, foreach: views, inputs: { image: capture.image } }
  t:
    type: toy_threshold
    foreach: views
    inputs: { image: s.imag }
)",
      6, 22,
      "node 's' (type toy_scale) has no output 'imag' (outputs: image); did you mean 'image'?");
}

TEST_F(GraphTest, UnknownSourceNode) {
  expectError(
      "nodes:\n  t:\n    type: toy_threshold\n    foreach: views\n    inputs: { image: scael.image "
      "}\n",
      5, 22, "'scael.image' names no node 'scael'");
}

TEST_F(GraphTest, PortTypeMismatch) {
  expectError(R"(nodes:
  s: { type: toy_scale, foreach: views, inputs: { image: capture.image } }
  sum:
    type: toy_sum
    inputs:
      masks: s.image
)",
              6, 14,
              "port type mismatch: input 'masks' of node 'sum' takes mask, but s.image is image");
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: views\n    inputs: { image: capture.mask "
      "}\n",
      5, 22, "takes image, but capture.mask is mask");
}

TEST_F(GraphTest, Cycle) {
  expectError(R"(nodes:
  a:
    type: toy_scale
    foreach: views
    inputs: { image: b.image }
  b:
    type: toy_scale
    foreach: views
    inputs: { image: a.image }
)",
              2, 3, "cycle: a -> b -> a");
}

TEST_F(GraphTest, MissingRequiredInput) {
  expectError("nodes:\n  s:\n    type: toy_scale\n    foreach: views\n", 2, 3,
              "node 's' (type toy_scale): required input 'image' (image) is not connected");
}

TEST_F(GraphTest, ForeachOverAViewTheCaptureLacks) {
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: [\"000\", \"045\"]\n    inputs: { image: "
      "capture.image }\n",
      4, 22, "node 's' runs on view '045', which capture");
}

TEST_F(GraphTest, PerViewOutputIntoAPlainInputOfAGatheringNode) {
  expectError(R"(nodes:
  s: { type: toy_scale, foreach: views, inputs: { image: capture.image } }
  t:
    type: toy_threshold
    inputs: { image: s.image }
)",
              5, 22, "s.image is per view (one file per view): connect it to a list input");
}

TEST_F(GraphTest, RequiredCaptureFileAbsentForAView) {
  // toy_threshold's strokes port is optional, so absence is fine there; a required port
  // fed by an absent optional capture file is an error naming the file.
  expectError(
      "nodes:\n  s:\n    type: toy_scale\n    foreach: views\n    inputs: { image: "
      "capture.landmarks }\n",
      5, 22, "takes image, but capture.landmarks is landmarks");
  expectError(
      "nodes:\n  t:\n    type: toy_sum\n    inputs: { masks: capture.mask, extra: capture.pose }\n",
      4, 22,
      "required input 'masks' of t is empty: capture " + capture.dir + " has no NNN.mask.png");
}

TEST_F(GraphTest, UnknownKeysAreErrors) {
  expectError("nodes:\n  s:\n    type: toy_scale\n    param: { factor: 2 }\n", 4, 5,
              "unknown key 'param' in node 's' (known: type, foreach, inputs, params, doc); did "
              "you mean 'params'?");
  expectError("nodse:\n  s: { type: toy_scale }\n", 1, 1, "unknown key 'nodse' in the graph");
}

TEST_F(GraphTest, OutputsNeedViewForPerViewNodes) {
  expectError(
      "nodes:\n  s: { type: toy_scale, foreach: views, inputs: { image: capture.image } "
      "}\noutputs:\n  x.png: s.image\n",
      4, 3, "node 's' is per view: the output path needs '{view}'");
  expectError(
      "nodes:\n  s: { type: toy_scale, foreach: views, inputs: { image: capture.image } "
      "}\noutputs:\n  x.png: s.img\n",
      4, 10, "has no output 'img'");
}

TEST_F(GraphTest, SetErrors) {
  GraphError e = error(kToyGraph, {"scale.fctor=3"});
  EXPECT_EQ(e.loc().file, "--set scale.fctor=3");
  EXPECT_NE(e.message().find("has no parameter 'fctor'"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("did you mean 'factor'"), std::string::npos) << e.message();
  e = error(kToyGraph, {"scal.factor=3"});
  EXPECT_NE(e.message().find("no node 'scal'"), std::string::npos) << e.message();
  e = error(kToyGraph, {"scale.factor=11"});
  EXPECT_NE(e.message().find("must be in [0, 10], not 11"), std::string::npos) << e.message();
  e = error(kToyGraph, {"scale"});
  EXPECT_NE(e.message().find("expected --set node.param=value"), std::string::npos) << e.message();
}

TEST_F(GraphTest, MissingGraphFileIsAnError) {
  EXPECT_THROW(GraphFile::parse(dir / "nope.yaml"), GraphError);
}

TEST(ClosestName, SuggestsOnlyCloseNames) {
  EXPECT_EQ(detail::closest("orient2", {"orient2d", "orient3d", "hull"}), "orient2d");
  EXPECT_EQ(detail::closest("zzzzzz", {"orient2d", "hull"}), "");
}

}  // namespace
}  // namespace hairgraph::test
