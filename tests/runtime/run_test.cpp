// Whole runs of the hairgraph CLI on toy nodes: caching, invalidation, early cutoff,
// errors, explain, kills and concurrent runs.
#include <signal.h>
#include <unistd.h>

#include <thread>

#include "hairgraph/cache.h"
#include "helpers.h"

namespace hairgraph::test {
namespace {

class RunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    makeCapture(dir / "cap");
    writeText(dir / "g.yaml", kToyGraph);
  }
  std::string args(const std::string& extra = "", const std::string& report = "report.json") {
    return "run " + dir / "g.yaml" + " --capture " + dir / "cap" + " --cache " + dir / "cache" +
           " --out " + dir / "out" + " --report " + dir / report + " " + extra;
  }
  std::map<std::string, std::string> run(const std::string& extra = "") {
    auto r = runCli(args(extra));
    EXPECT_EQ(r.code, 0) << r.output;
    return reportStatuses(dir / "report.json");
  }
  static std::set<std::string> ran(const std::map<std::string, std::string>& s) {
    std::set<std::string> out;
    for (const auto& [id, st] : s)
      if (st == "ran") out.insert(id);
    return out;
  }
  // Expected toy_sum output for the unchanged capture (factor 2, level 128).
  static std::string expectedTotal() {
    std::ostringstream o;
    const char* names[] = {"000", "090", "180", "270"};
    int total = 0;
    for (int v = 0; v < 4; ++v) {
      int n = 0;
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 16; ++x) n += std::min(255, 2 * toyPixel(v, x, y)) >= 128;
      o << names[v] << " " << n << "\n";
      total += n;
    }
    o << "total " << total << "\n";
    return o.str();
  }
  TempDir dir;
};

TEST_F(RunTest, FirstRunRunsEverythingSecondRunNothing) {
  auto first = run();
  ASSERT_EQ(first.size(), 9u);
  EXPECT_EQ(ran(first).size(), 9u);
  EXPECT_EQ(readText(dir / "out/total.txt"), expectedTotal());
  EXPECT_TRUE(fs::is_regular_file(dir / "out/masks/270.png"));
  EXPECT_TRUE(fs::is_regular_file(dir / "out/pictures/scale[090]/scaled.png"));
  fs::remove(dir / "out/total.txt");
  auto second = run();
  ASSERT_EQ(second.size(), 9u);
  for (const auto& [id, st] : second) EXPECT_EQ(st, "cached") << id;
  EXPECT_EQ(readText(dir / "out/total.txt"), expectedTotal());  // products restored from the cache
}

// Everything cached: the run needs neither a plugin nor the image libraries (the plugins'
// descriptors and the photos' sizes come from the cache's memos), so it loads none.
TEST_F(RunTest, ANoOpRunLoadsNoPlugin) {
  const std::string env = copyToyPlugins(dir / "plugins");
  for (const auto& f : fs::directory_iterator(dir / "cap")) ageFile(f.path().string());
  ASSERT_EQ(runCli(args(), env).code, 0);
  auto r = runCli(args(), "LD_DEBUG=files " + env);
  ASSERT_EQ(r.code, 0) << r.output;
  for (const auto& [id, st] : reportStatuses(dir / "report.json")) EXPECT_EQ(st, "cached") << id;
  EXPECT_EQ(r.output.find("toy_scale.so"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("libhairgraph_core.so"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("libOpenImageIO"), std::string::npos) << r.output;
  EXPECT_EQ(readText(dir / "out/total.txt"), expectedTotal());
}

// A plugin rebuilt with another node version reruns its instances, and only as far as the
// bytes change (toy_scale 2 writes the same images: its dependents stay cached).
TEST_F(RunTest, ARebuiltPluginRerunsItsNode) {
  const std::string env = copyToyPlugins(dir / "plugins");
  ASSERT_EQ(runCli(args(), env).code, 0);
  ASSERT_EQ(runCli(args(), env).code, 0);
  EXPECT_TRUE(ran(reportStatuses(dir / "report.json")).empty());
  const std::string file = dir / "plugins/toy_scale.so";
  fs::remove(file);
  fs::copy_file(std::string(HAIRGRAPH_TOY_V2_PLUGIN_DIR) + "/toy_scale.so", file);
  ageFile(file, 5);
  auto r = runCli(args(), env);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(ran(reportStatuses(dir / "report.json")),
            (std::set<std::string>{"scale[000]", "scale[090]", "scale[180]", "scale[270]"}));
  auto e = runCli(
      "explain " + dir / "g.yaml" + " --capture " + dir / "cap" + " --cache " + dir / "cache", env);
  EXPECT_NE(e.output.find("0 of 9 instances would run"), std::string::npos) << e.output;
}

// --out is brought up to date file by file: what already has the right bytes is left alone
// (same inode, same mtime), what differs is replaced, stale pictures are removed.
TEST_F(RunTest, ProductsAreRewrittenOnlyWhenTheyDiffer) {
  run();
  const std::string kept = dir / "out/pictures/scale[000]/scaled.png";
  const std::string edited = dir / "out/pictures/scale[090]/scaled.png";
  const std::string original = readText(edited);
  ageFile(kept);
  ageFile(dir / "out/total.txt");
  const auto kept_time = fs::last_write_time(kept);
  const auto total_time = fs::last_write_time(dir / "out/total.txt");
  std::string damaged = original;
  damaged[damaged.size() / 2] ^= 1;
  writeText(edited, damaged);
  writeText(dir / "out/pictures/scale[090]/old.png", "a picture of an older run");
  auto s = run();
  EXPECT_TRUE(ran(s).empty());
  EXPECT_EQ(readText(edited), original);
  EXPECT_FALSE(fs::exists(dir / "out/pictures/scale[090]/old.png"));
  EXPECT_EQ(fs::last_write_time(kept), kept_time);
  EXPECT_EQ(fs::last_write_time(dir / "out/total.txt"), total_time);
  EXPECT_EQ(readText(dir / "out/total.txt"), expectedTotal());
  // Now remembered by the stat memo (quiet for more than 2 s): damaged again with the same
  // size, it is still seen.
  ageFile(edited);
  run();
  writeText(edited, damaged);
  run();
  EXPECT_EQ(readText(edited), original);
}

TEST_F(RunTest, ReportHasTheDocumentedFields) {
  run();
  auto j = nlohmann::json::parse(readText(dir / "report.json"));
  EXPECT_TRUE(j.at("total_seconds").is_number());
  ASSERT_EQ(j.at("nodes").size(), 9u);
  const double total = j.at("total_seconds").get<double>();
  double sum_start = -1;
  for (const auto& n : j.at("nodes")) {
    EXPECT_EQ(n.size(), 7u) << n.dump();
    EXPECT_TRUE(n.at("seconds").is_number());
    // Started within the run, and ended within it.
    const double start = n.at("start_seconds").get<double>();
    EXPECT_GE(start, 0.0);
    EXPECT_LE(start + n.at("seconds").get<double>(), total);
    if (n.at("id") == "sum") sum_start = start;
    EXPECT_EQ(n.at("key").get<std::string>().size(), 32u);
    std::string id = n.at("id");
    if (id == "sum") {
      EXPECT_TRUE(n.at("view").is_null());
      EXPECT_EQ(n.at("type"), "toy_sum");
    } else {
      EXPECT_EQ(n.at("view"), id.substr(id.find('[') + 1, 3));
    }
  }
  // sum gathers the per-view instances: it starts after every one of them has ended.
  for (const auto& n : j.at("nodes")) {
    if (n.at("id") == "sum") continue;
    EXPECT_LE(n.at("start_seconds").get<double>() + n.at("seconds").get<double>(), sum_start)
        << n.dump();
  }
}

TEST_F(RunTest, ChangingOneViewRerunsOnlyThatChainAndTheGatheringNode) {
  run();
  writeGrey(dir / "cap/090.png", 16, 8, [](int x, int) { return 255 - x * 16; });
  auto s = run();
  EXPECT_EQ(ran(s), (std::set<std::string>{"scale[090]", "threshold[090]", "sum"}));
  EXPECT_EQ(s.size(), 9u);
}

TEST_F(RunTest, EarlyCutoffStopsWhereTheBytesRepeat) {
  run();
  // One pixel one level brighter: the scaled image changes, its mask does not.
  writeGrey(dir / "cap/090.png", 16, 8,
            [](int x, int y) { return toyPixel(1, x, y) + (x == 0 && y == 0); });
  auto s = run();
  EXPECT_EQ(ran(s), (std::set<std::string>{"scale[090]", "threshold[090]"}));
  EXPECT_EQ(s.at("sum"), "cached");
}

TEST_F(RunTest, SetAndForce) {
  run();
  auto s = run("--set scale.factor=2.0");  // the same value spelt differently: same key
  EXPECT_TRUE(ran(s).empty());
  s = run("--set threshold.level=100");
  EXPECT_EQ(ran(s).size(), 5u);  // four thresholds and the sum
  s = run("--set threshold.level=100 --force sum --force scale[000]");
  EXPECT_EQ(ran(s), (std::set<std::string>{"sum", "scale[000]"}));
  auto r = runCli(args("--force nope"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--force nope: no such node"), std::string::npos) << r.output;
}

TEST_F(RunTest, OnlyRunsTheNamedInstanceAndWhatItNeeds) {
  auto s = run("--only threshold[090]");
  EXPECT_EQ(ran(s), (std::set<std::string>{"scale[090]", "threshold[090]"}));
  EXPECT_EQ(s.size(), 2u);  // instances left out are not in the report
  EXPECT_TRUE(fs::is_regular_file(dir / "out/masks/090.png"));
  EXPECT_FALSE(fs::exists(dir / "out/masks/000.png"));
  EXPECT_FALSE(fs::exists(dir / "out/total.txt"));
  s = run();
  EXPECT_EQ(s.at("threshold[090]"), "cached");
  EXPECT_EQ(ran(s).size(), 7u);
  auto r = runCli(args("--only nope"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--only nope: no such node"), std::string::npos) << r.output;
}

TEST_F(RunTest, ValidationErrorsStopBeforeAnythingRuns) {
  writeText(dir / "g.yaml",
            toyGraphWith("  bad:\n    type: toy_sum\n    inputs: { masks: scale.image }\n"));
  auto r = runCli(args());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find(dir / "g.yaml" + ":18:22: error: port type mismatch"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir / "cache/entries")) << "nothing may run";
}

TEST_F(RunTest, NodeErrorExitsNonZeroAndKeepsTheCache) {
  writeText(dir / "in.txt", "x");
  writeText(
      dir / "g.yaml",
      toyGraphWith(
          "  slow:\n    type: toy_slow\n    inputs: { in: in.txt }\n    params: { fail: true }\n"));
  auto r = runCli(args("--jobs 1"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("error: slow (toy_slow): toy_slow failed on purpose"), std::string::npos)
      << r.output;
  auto s = reportStatuses(dir / "report.json");
  EXPECT_EQ(s.at("slow"), "failed");
  Cache c(dir / "cache");
  EXPECT_TRUE(c.verify().empty());
  EXPECT_TRUE(fs::is_empty(dir / "cache/tmp"));
  // What did run is reused once the node is fixed.
  r = runCli(args("--set slow.fail=false"));
  EXPECT_EQ(r.code, 0) << r.output;
  s = reportStatuses(dir / "report.json");
  EXPECT_EQ(s.at("slow"), "ran");
  EXPECT_EQ(s.size(), 10u);
  for (const auto& [id, st] : s)
    EXPECT_TRUE(id == "slow" || st == "cached") << id << " was not cached by the failed run";
}

TEST_F(RunTest, ExplainSaysWhatDiffers) {
  auto e = runCli("explain " + dir / "g.yaml" + " --capture " + dir / "cap" + " --cache " +
                  dir / "cache");
  EXPECT_EQ(e.code, 0) << e.output;
  EXPECT_NE(e.output.find("scale[000]: would run: no cache entry"), std::string::npos) << e.output;
  EXPECT_NE(e.output.find("sum: would run unless upstream reproduces its bytes"), std::string::npos)
      << e.output;
  run();
  e = runCli("explain " + dir / "g.yaml" + " --capture " + dir / "cap" + " --cache " +
             dir / "cache");
  EXPECT_NE(e.output.find("0 of 9 instances would run"), std::string::npos) << e.output;
  EXPECT_NE(e.output.find("sum: cached"), std::string::npos) << e.output;
  writeGrey(dir / "cap/180.png", 16, 8, [](int x, int) { return x; });
  e = runCli("explain " + dir / "g.yaml" + " --capture " + dir / "cap" + " --cache " +
             dir / "cache" + " --set scale.factor=3");
  EXPECT_NE(e.output.find("scale[000]: would run: parameter factor: 2 -> 3"), std::string::npos)
      << e.output;
  std::string cap = fs::canonical(dir / "cap").string();
  EXPECT_NE(
      e.output.find("scale[180]: would run: parameter factor: 2 -> 3; input image: content of " +
                    cap + "/180.png changed"),
      std::string::npos)
      << e.output;
}

TEST_F(RunTest, KeysDoNotDependOnWhereTheCaptureOrCacheLives) {
  run();
  auto keys = [](const std::string& report) {
    std::map<std::string, std::string> k;
    for (const auto& n : nlohmann::json::parse(readText(report)).at("nodes"))
      k[n.at("id")] = n.at("key");
    return k;
  };
  auto a = keys(dir / "report.json");
  fs::create_directories(dir / "elsewhere");
  fs::copy(dir / "cap", dir / "elsewhere/capture2");
  fs::copy(dir / "g.yaml", dir / "elsewhere/graph.yaml");
  auto r = runCli("run " + dir / "elsewhere/graph.yaml" + " --capture " +
                  dir / "elsewhere/capture2" + " --cache " + dir / "cache2" + " --out " +
                  dir / "out2" + " --report " + dir / "report2.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(keys(dir / "report2.json"), a);
}

TEST_F(RunTest, CacheCommands) {
  run();
  auto r = runCli("cache du --cache " + dir / "cache");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("in 9 entries"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("toy_scale"), std::string::npos) << r.output;
  run("--set threshold.level=100");
  r = runCli("cache gc --cache " + dir / "cache");
  EXPECT_EQ(r.code, 0) << r.output;
  r = runCli("cache du --cache " + dir / "cache");
  EXPECT_NE(r.output.find("in 9 entries"), std::string::npos)
      << "gc keeps the latest run's entries\n"
      << r.output;
  EXPECT_TRUE(ran(run("--set threshold.level=100")).empty());
  r = runCli("cache clear --cache " + dir / "cache");
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(ran(run()).size(), 9u);
  r = runCli("cache verify --cache " + dir / "cache");
  EXPECT_EQ(r.code, 0) << r.output;
}

TEST_F(RunTest, NodesListsTypesAndPrintsOne) {
  auto r = runCli("nodes");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("toy_scale"), std::string::npos) << r.output;
  r = runCli("nodes toy_scale");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("factor"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("multiplier"), std::string::npos) << r.output;
  r = runCli("nodes nope");
  EXPECT_EQ(r.code, 2);
}

// fork + exec the CLI in the background, output into `log`.
pid_t spawnCli(const std::string& args, const std::string& log) {
  pid_t pid = fork();
  if (pid == 0) {
    setenv("HAIRGRAPH_PLUGIN_PATH", HAIRGRAPH_TOY_PLUGIN_DIR, 1);
    std::string cmd =
        std::string("exec ") + HAIRGRAPH_CLI + " " + args + " >" + log + " 2>&1 </dev/null";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), (char*)nullptr);
    _exit(127);
  }
  return pid;
}

int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

const char* kSlowGraph = R"(nodes:
  scale: { type: toy_scale, foreach: views, inputs: { image: capture.image } }
  slow:
    type: toy_slow
    inputs: { in: in.txt }
    params: { bytes: 2000000, chunks: 200, delay_ms: 10 }
  sum: { type: toy_sum, inputs: { masks: t.mask, extra: slow.out } }
  t: { type: toy_threshold, foreach: views, inputs: { image: scale.image } }
outputs:
  slow.bin: slow.out
)";

TEST_F(RunTest, SigkillInTheMiddleOfAWriteLeavesAUsableCache) {
  writeText(dir / "in.txt", "input");
  writeText(dir / "g.yaml", kSlowGraph);
  pid_t pid = spawnCli(args(), dir / "log1.txt");
  // Wait until the slow node has written part of its output into its temporary entry.
  bool writing = false;
  while (!writing) {
    std::error_code ec;
    for (fs::directory_iterator it(dir / "cache/tmp", ec), end; !ec && it != end;
         it.increment(ec)) {
      fs::path f = it->path() / "outputs/out.bin";
      if (fs::exists(f, ec) && fs::file_size(f, ec) > 100000) writing = true;
    }
    if (writing) break;
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, WNOHANG), 0) << "the run ended before the kill:\n"
                                                 << readText(dir / "log1.txt");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  EXPECT_EQ(waitExit(pid), 128 + SIGKILL);
  Cache c(dir / "cache");
  EXPECT_TRUE(c.verify().empty()) << "no half entry after a kill";
  EXPECT_FALSE(fs::is_empty(dir / "cache/tmp"));  // the dead run's temporary entry
  auto r = runCli(args());
  ASSERT_EQ(r.code, 0) << r.output;
  auto s = reportStatuses(dir / "report.json");
  EXPECT_EQ(s.at("slow"), "ran");
  EXPECT_EQ(fs::file_size(dir / "out/slow.bin"), 2000000u + 5u);
  EXPECT_TRUE(c.verify().empty());
  EXPECT_TRUE(fs::is_empty(dir / "cache/tmp")) << "the next run removes what the dead one left";
  EXPECT_TRUE(ran(run()).empty());
}

TEST_F(RunTest, TwoConcurrentRunsShareOneCacheSafely) {
  writeText(dir / "in.txt", "input");
  writeText(dir / "g.yaml", kSlowGraph);
  auto argsFor = [&](int k) {
    return "run " + dir / "g.yaml" + " --capture " + dir / "cap" + " --cache " + dir / "cache" +
           " --out " + dir / ("out" + std::to_string(k)) + " --report " +
           dir / ("r" + std::to_string(k) + ".json");
  };
  pid_t a = spawnCli(argsFor(1), dir / "log1.txt");
  pid_t b = spawnCli(argsFor(2), dir / "log2.txt");
  ASSERT_EQ(waitExit(a), 0) << readText(dir / "log1.txt");
  ASSERT_EQ(waitExit(b), 0) << readText(dir / "log2.txt");
  auto s1 = reportStatuses(dir / "r1.json"), s2 = reportStatuses(dir / "r2.json");
  ASSERT_EQ(s1.size(), 10u);
  ASSERT_EQ(s2.size(), 10u);
  for (const auto& [id, st] : s1) {
    // Each instance ran in exactly one of the two runs; the other reused its entry.
    EXPECT_EQ((st == "ran") + (s2.at(id) == "ran"), 1) << id << ": " << st << " / " << s2.at(id);
  }
  EXPECT_EQ(readText(dir / "out1/slow.bin"), readText(dir / "out2/slow.bin"));
  Cache c(dir / "cache");
  EXPECT_TRUE(c.verify().empty());
  EXPECT_EQ(c.usage().entries, 10u);
}

}  // namespace
}  // namespace hairgraph::test
