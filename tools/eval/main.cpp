// hairgraph-eval: compares a run's outputs with a synthetic capture's truth.
#include "eval.h"

#include "hairgraph/fs.h"
#include "hairgraph/node.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

namespace {
void usage() {
  std::fprintf(
      stderr,
      "usage: hairgraph-eval --truth DIR --result DIR [--json FILE] [--growth FILE.obj]\n"
      "                      [--excursion CM] [--u-depth CM] [--truth-frame] [-v]\n"
      "                      [--ceiling [M]] [--template-head FILE.obj] [--fit-pose FILE]\n"
      "                      [--true-field FILE.vdb] [--true-outer FILE.vdb] [--file-truth]\n"
      "  DIR of --truth: a capture's truth/ folder (or the capture, holding truth/)\n"
      "  DIR of --result: a run's --out folder (or its stages/ folder)\n"
      "  --excursion: guides leaving the true hair volume by more are counted (2 cm)\n"
      "  --u-depth: fall and rise of a U-shaped guide (2 cm)\n"
      "  --truth-frame: compare strands in the truth's frame, through both poses (hair\n"
      "                 grown on a head other than the template: real models); the\n"
      "                 pose is then also compared with the template head fitted\n"
      "                 onto truth/head.obj (--template-head: the ICT head)\n"
      "  --fit-pose FILE: write that fitted pose (the template's true pose) as a\n"
      "                 pose.yaml for the pose node's manual input\n"
      "  --ceiling [M]: also score the ceiling guides, for each growth-mesh vertex the\n"
      "                 true strand rooted nearest, resampled to M vertices (8)\n"
      "  --file-truth: score strands against truth/strands.data even when the capture\n"
      "                 has truth/rendered.data (the densified strands the photos show)\n");
}
}  // namespace

int main(int argc, char** argv) {
  using namespace hairgraph;
  eval::Options opt;
  std::string json;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    auto number = [&]() {
      const std::string v = value();
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(x > 0)) {
        std::fprintf(stderr, "hairgraph-eval: %s needs a positive number of cm, not '%s'\n",
                     a.c_str(), v.c_str());
        std::exit(2);
      }
      return x;
    };
    if (a == "--truth")
      opt.truth_dir = value();
    else if (a == "--result")
      opt.result_dir = value();
    else if (a == "--json")
      json = value();
    else if (a == "--growth")
      opt.growth_mesh = value();
    else if (a == "--truth-frame")
      opt.truth_frame = true;
    else if (a == "--file-truth")
      opt.file_truth = true;
    else if (a == "--template-head")
      opt.template_head = value();
    else if (a == "--fit-pose")
      opt.fit_pose_out = value();
    else if (a == "--true-field")
      opt.true_field_out = value();
    else if (a == "--true-outer")
      opt.true_outer_out = value();
    else if (a == "--ceiling") {
      opt.ceiling_vertices = 8;
      // The count is optional: taken when the next argument is a whole number.
      if (i + 1 < argc && argv[i + 1][0] >= '0' && argv[i + 1][0] <= '9') {
        const std::string v = argv[++i];
        char* end = nullptr;
        const long m = std::strtol(v.c_str(), &end, 10);
        if (*end || m < 2 || m > 1024) {
          std::fprintf(stderr, "hairgraph-eval: --ceiling needs a vertex count 2..1024, not '%s'\n",
                       v.c_str());
          return 2;
        }
        opt.ceiling_vertices = int(m);
      }
    } else if (a == "--excursion")
      opt.excursion_limit_cm = number();
    else if (a == "--u-depth")
      opt.u_depth_cm = number();
    else if (a == "-v" || a == "--verbose")
      opt.verbose = true;
    else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      std::fprintf(stderr, "hairgraph-eval: unknown argument '%s'\n", a.c_str());
      usage();
      return 2;
    }
  }
  if (opt.truth_dir.empty() || opt.result_dir.empty()) {
    usage();
    return 2;
  }
  if (std::filesystem::is_directory(opt.truth_dir + "/truth")) opt.truth_dir += "/truth";
  try {
    const eval::Report r = eval::evaluate(opt);
    std::cout << eval::toTable(r);
    if (!json.empty()) writeFileAtomic(json, eval::toJson(r));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hairgraph-eval: %s\n", e.what());
    return 1;
  }
  return 0;
}
