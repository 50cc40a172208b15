// toy_sum: gathers every view's mask and writes, per view, the number of set pixels.
#include <fstream>

#include "toy_image.h"

namespace hairgraph {
namespace {

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec s;
    s.doc = "Toy node for tests: counts mask pixels over all views.";
    s.inputs = {{"masks", port::kMask, "every view's mask", false, true, ""},
                {"extra", port::kFile, "any file; its size is added", true, false, ""}};
    s.outputs = {
        {"total", port::kFile, "text: one line per view, then the total", false, false, ".txt"}};
    s.params = {
        {"mode",
         ParamType::String,
         "count",
         -1e300,
         1e300,
         "count or fraction",
         {"count", "fraction"}},
        {"weights", ParamType::FloatList, "[]", 0, 100, "per-view weights (default 1)", {}}};
    return s;
  }();
  return s;
}

void run(NodeContext& ctx) {
  std::ofstream out(ctx.output("total"));
  bool fraction = ctx.params().getString("mode") == "fraction";
  auto weights = ctx.params().getFloatList("weights");
  double total = 0;
  size_t k = 0;
  for (const auto& f : ctx.inputs("masks")) {
    toy::Image m = toy::readImage(f.path);
    double n = 0;
    for (auto p : m.pixels) n += p >= 128;
    if (fraction) n /= (double)m.pixels.size();
    if (k < weights.size()) n *= weights[k];
    ++k;
    out << (f.view ? f.view->name : "?") << " " << n << "\n";
    total += n;
  }
  if (ctx.hasInput("extra")) {
    std::ifstream e(ctx.input("extra"), std::ios::binary | std::ios::ate);
    total += (double)e.tellg();
  }
  out << "total " << total << "\n";
  if (!out) throw Error("cannot write " + ctx.output("total"));
}

const NodeDescriptor kDescriptor{kAbiVersion, "toy_sum", 1, &spec, &run};

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY { return &hairgraph::kDescriptor; }
