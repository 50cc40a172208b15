// The plugin end to end with a minimal NodeContext: the bad inputs of issue 4 (strokes of the
// wrong size, a mask that is all hair, a view without hair) give errors or warnings that name
// the view and the file, never a crash or a silently wrong mask.
#include "hairgraph/paths.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "hairgraph/image.h"
#include "hairgraph/node.h"
#include "hairgraph/node_test_context.h"

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {

const NodeDescriptor* loadPlugin() {
  return loadNodeDescriptor(std::string(HAIRGRAPH_PLUGIN_DIR) + "/segment.so");
}

const View kView045{"045", 45.0};

struct SegmentPlugin : ::testing::Test {
  void SetUp() override {
    plugin = loadPlugin();
    ASSERT_NE(plugin, nullptr) << dlerror();
    dir = fs::temp_directory_path() / ("segment_plugin_test_" + std::to_string(::getpid()));
    fs::create_directories(dir / "pictures");
    // A plain wall with a dark textured blob (hair) over a lighter ellipse (head).
    cv::Mat photo(240, 180, CV_8UC3, cv::Scalar(190, 185, 180));
    cv::ellipse(photo, cv::Point(90, 130), cv::Size(50, 70), 0, 0, 360, cv::Scalar(140, 170, 220),
                cv::FILLED);
    cv::RNG rng(3);
    for (int i = 0; i < 300; ++i) {
      const int x = rng.uniform(45, 135);
      const int d = rng.uniform(-20, 20);
      cv::line(photo, cv::Point(x, 50), cv::Point(x + rng.uniform(-8, 8), 110),
               cv::Scalar(40 + d, 55 + d, 80 + d), 1);
    }
    photo_path = (dir / "045.png").string();
    writeImage(photo_path, photo);
  }
  void TearDown() override { fs::remove_all(dir); }

  /// Runs the node; returns the error message ("" when it ran).
  std::string run(TestNodeContext& ctx) {
    try {
      plugin->run(ctx);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  /// segment[045] on the photo, with `in` (port -> file) at the other inputs.
  TestNodeContext context(const std::map<std::string, std::string>& in) {
    TestNodeContext ctx(plugin->spec(), dir, "segment[045]", kView045);
    ctx.setInput("image", photo_path);
    for (const auto& [port, path] : in) ctx.setInput(port, path);
    ctx.setParam("working_height", "240");  // the photo's own size
    return ctx;
  }

  const NodeDescriptor* plugin = nullptr;
  fs::path dir;
  std::string photo_path;
};

}  // namespace

TEST_F(SegmentPlugin, StrokesOfTheWrongSizeNameTheViewAndFile) {
  const std::string strokes = (dir / "045.strokes.png").string();
  cv::Mat s = cv::Mat::zeros(100, 100, CV_8UC3);
  cv::line(s, {20, 20}, {80, 20}, cv::Scalar(255, 0, 0), 4);
  writeImage(strokes, s);
  TestNodeContext ctx = context({{"strokes", strokes}});
  const std::string err = run(ctx);
  EXPECT_NE(err.find("segment[045]"), std::string::npos) << err;
  EXPECT_NE(err.find(strokes), std::string::npos) << err;
  EXPECT_NE(err.find("100x100"), std::string::npos) << err;
  EXPECT_NE(err.find("180x240"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "mask.png"));
}

TEST_F(SegmentPlugin, MaskThatIsAllHairIsAnError) {
  const std::string mask = (dir / "045.mask.png").string();
  writeImage(mask, cv::Mat(240, 180, CV_8U, cv::Scalar(255)));
  TestNodeContext ctx = context({{"mask", mask}});
  const std::string err = run(ctx);
  EXPECT_NE(err.find("segment[045]"), std::string::npos) << err;
  EXPECT_NE(err.find(mask), std::string::npos) << err;
  EXPECT_NE(err.find("all hair"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "mask.png"));
}

TEST_F(SegmentPlugin, MaskWithoutHairIsAWarning) {
  const std::string mask = (dir / "045.mask.png").string();
  writeImage(mask, cv::Mat::zeros(240, 180, CV_8U));
  TestNodeContext ctx = context({{"mask", mask}});
  EXPECT_EQ(run(ctx), "");
  ASSERT_EQ(ctx.warnings().size(), 1u);
  EXPECT_NE(ctx.warnings()[0].find("segment[045]"), std::string::npos) << ctx.warnings()[0];
  EXPECT_NE(ctx.warnings()[0].find("no hair"), std::string::npos) << ctx.warnings()[0];
  EXPECT_EQ(cv::countNonZero(readMask((dir / "mask.png").string())), 0);
}

TEST_F(SegmentPlugin, PhotoWithoutHairIsAWarning) {
  // A plain wall: neither the automatic guess nor GrabCut finds hair.
  writeImage(photo_path, cv::Mat(240, 180, CV_8UC3, cv::Scalar(190, 185, 180)));
  TestNodeContext ctx = context({});
  EXPECT_EQ(run(ctx), "");
  ASSERT_FALSE(ctx.warnings().empty());
  for (const std::string& w : ctx.warnings())
    EXPECT_NE(w.find("segment[045]"), std::string::npos) << w;
  EXPECT_EQ(cv::countNonZero(readMask((dir / "mask.png").string())), 0);
}

TEST_F(SegmentPlugin, StrokesMarkingEverythingAsHairAreAnError) {
  const std::string strokes = (dir / "045.strokes.png").string();
  writeImage(strokes, cv::Mat(240, 180, CV_8UC3, cv::Scalar(255, 0, 0)));  // all blue
  TestNodeContext ctx(plugin->spec(), dir, "segment[045]", kView045);
  ctx.setInput("image", photo_path);
  ctx.setInput("strokes", strokes);
  ctx.setParam("auto_guess", "false");
  const std::string err = run(ctx);
  EXPECT_NE(err.find("segment[045]"), std::string::npos) << err;
  EXPECT_NE(err.find("everything is marked as hair"), std::string::npos) << err;
}

TEST_F(SegmentPlugin, GoodStrokesGiveAMask) {
  const std::string strokes = (dir / "045.strokes.png").string();
  cv::Mat s = cv::Mat::zeros(240, 180, CV_8UC3);
  cv::line(s, {60, 70}, {120, 70}, cv::Scalar(255, 0, 0), 4);
  cv::line(s, {10, 10}, {10, 200}, cv::Scalar(0, 0, 255), 4);
  writeImage(strokes, s);
  TestNodeContext ctx = context({{"strokes", strokes}});
  EXPECT_EQ(run(ctx), "");
  const cv::Mat m = readMask((dir / "mask.png").string());
  EXPECT_EQ(m.size(), cv::Size(180, 240));
  EXPECT_EQ(m.at<uint8_t>(70, 90), 255);
  EXPECT_EQ(m.at<uint8_t>(20, 10), 0);
  // The node's defaults (no reach, the silhouette's veil rule): the silhouette is the mask,
  // and the grey photo is black off it.
  const cv::Mat sil = readMask((dir / "silhouette.png").string());
  EXPECT_EQ(cv::countNonZero(sil != m), 0);
  const cv::Mat grey = readImage((dir / "grey.png").string());
  ASSERT_EQ(grey.size(), m.size());
  cv::Mat g1;
  if (grey.channels() == 1)
    g1 = grey;
  else
    cv::cvtColor(grey, g1, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(g1 & ~sil), 0);
}

// A ready mask is the silhouette too: nothing of GrabCut's steps runs.
TEST_F(SegmentPlugin, ReadyMaskIsItsOwnSilhouette) {
  const std::string mask = (dir / "045.mask.png").string();
  cv::Mat m = cv::Mat::zeros(240, 180, CV_8U);
  cv::ellipse(m, cv::Point(90, 80), cv::Size(50, 40), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  writeImage(mask, m);
  TestNodeContext ctx = context({{"mask", mask}});
  ctx.setParam("reach", "true");
  ctx.setParam("veil_share", "0.5");
  EXPECT_EQ(run(ctx), "");
  EXPECT_EQ(cv::countNonZero(readMask((dir / "mask.png").string()) != m), 0);
  EXPECT_EQ(cv::countNonZero(readMask((dir / "silhouette.png").string()) != m), 0);
}

// The guess node's files given to segment: the same mask as segment's own guess; a guess
// without its face file is an error naming the view.
TEST_F(SegmentPlugin, GuessNodeGivesTheSameMask) {
  const NodeDescriptor* guess = loadNodeDescriptor(std::string(HAIRGRAPH_PLUGIN_DIR) + "/guess.so");
  ASSERT_NE(guess, nullptr) << dlerror();
  const fs::path gdir = dir / "guess";
  TestNodeContext gctx(guess->spec(), gdir, "guess[045]", kView045);
  gctx.setInput("image", photo_path);
  gctx.setParam("working_height", "240");
  EXPECT_EQ(
      [&] {
        try {
          guess->run(gctx);
        } catch (const Error& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      "");
  const std::string strokes = (dir / "045.strokes.png").string();
  cv::Mat s = cv::Mat::zeros(240, 180, CV_8UC3);
  cv::line(s, {60, 70}, {120, 70}, cv::Scalar(255, 0, 0), 4);
  writeImage(strokes, s);
  TestNodeContext own = context({{"strokes", strokes}});
  EXPECT_EQ(run(own), "");
  const cv::Mat own_mask = readMask((dir / "mask.png").string());
  TestNodeContext given = context({{"strokes", strokes},
                                   {"guess", (gdir / "guess.png").string()},
                                   {"face", (gdir / "face.yaml").string()}});
  EXPECT_EQ(run(given), "");
  const cv::Mat given_mask = readMask((dir / "mask.png").string());
  ASSERT_EQ(given_mask.size(), own_mask.size());
  EXPECT_EQ(cv::countNonZero(given_mask != own_mask), 0);
  EXPECT_EQ(given_mask.at<uint8_t>(70, 90), 255);  // the stroked hair
  TestNodeContext half = context({{"guess", (gdir / "guess.png").string()}});
  const std::string err = run(half);
  EXPECT_NE(err.find("segment[045]"), std::string::npos) << err;
  EXPECT_NE(err.find("face"), std::string::npos) << err;
}
