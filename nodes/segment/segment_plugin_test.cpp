// The plugin end to end with a minimal NodeContext: the bad inputs of issue 4 (strokes of the
// wrong size, a mask that is all hair, a view without hair) give errors or warnings that name
// the view and the file, never a crash or a silently wrong mask.
#include "hairgraph/paths.h"

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "hairgraph/image.h"
#include "hairgraph/node.h"

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {

class TestContext : public NodeContext {
 public:
  TestContext(std::map<std::string, std::vector<InputFile>> in, std::string out_dir, Params params)
      : inputs_(std::move(in)), dir_(std::move(out_dir)), params_(std::move(params)) {
    view_ = View{"045", 45.0};
    views_ = {*view_};
  }
  const std::string& id() const override { return id_; }
  const Params& params() const override { return params_; }
  const std::optional<View>& view() const override { return view_; }
  const std::vector<View>& views() const override { return views_; }
  const std::vector<InputFile>& inputs(const std::string& port) const override {
    static const std::vector<InputFile> none;
    auto it = inputs_.find(port);
    return it == inputs_.end() ? none : it->second;
  }
  std::string output(const std::string& port) const override { return dir_ + "/" + port + ".png"; }
  std::string pictureDir() const override { return dir_ + "/pictures"; }
  void progress(double, const std::string&) const override {}
  void warn(const std::string& message) const override { warnings.push_back(message); }

  mutable std::vector<std::string> warnings;

 private:
  std::string id_ = "segment[045]";
  std::map<std::string, std::vector<InputFile>> inputs_;
  std::string dir_;
  Params params_;
  std::optional<View> view_;
  std::vector<View> views_;
};

const NodeDescriptor* loadPlugin() {
  const std::string path = std::string(HAIRGRAPH_PLUGIN_DIR) + "/segment.so";
  void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib) return nullptr;
  auto entry = reinterpret_cast<const NodeDescriptor* (*)()>(dlsym(lib, HAIRGRAPH_ENTRY_NAME));
  return entry ? entry() : nullptr;
}

Params defaults(const NodeSpec& spec) {
  std::map<std::string, std::string> v;
  for (const ParamSpec& p : spec.params) v[p.name] = p.default_value;
  return Params(v);
}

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
  std::string run(TestContext& ctx) {
    try {
      plugin->run(ctx);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  TestContext context(std::map<std::string, std::vector<InputFile>> in) {
    in["image"] = {{photo_path, std::nullopt}};
    std::map<std::string, std::string> v = defaults(plugin->spec()).values();
    v["working_height"] = "240";  // the photo's own size
    return TestContext(std::move(in), dir.string(), Params(v));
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
  TestContext ctx = context({{"strokes", {{strokes, std::nullopt}}}});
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
  TestContext ctx = context({{"mask", {{mask, std::nullopt}}}});
  const std::string err = run(ctx);
  EXPECT_NE(err.find("segment[045]"), std::string::npos) << err;
  EXPECT_NE(err.find(mask), std::string::npos) << err;
  EXPECT_NE(err.find("all hair"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "mask.png"));
}

TEST_F(SegmentPlugin, MaskWithoutHairIsAWarning) {
  const std::string mask = (dir / "045.mask.png").string();
  writeImage(mask, cv::Mat::zeros(240, 180, CV_8U));
  TestContext ctx = context({{"mask", {{mask, std::nullopt}}}});
  EXPECT_EQ(run(ctx), "");
  ASSERT_EQ(ctx.warnings.size(), 1u);
  EXPECT_NE(ctx.warnings[0].find("segment[045]"), std::string::npos) << ctx.warnings[0];
  EXPECT_NE(ctx.warnings[0].find("no hair"), std::string::npos) << ctx.warnings[0];
  EXPECT_EQ(cv::countNonZero(readMask((dir / "mask.png").string())), 0);
}

TEST_F(SegmentPlugin, PhotoWithoutHairIsAWarning) {
  // A plain wall: neither the automatic guess nor GrabCut finds hair.
  writeImage(photo_path, cv::Mat(240, 180, CV_8UC3, cv::Scalar(190, 185, 180)));
  TestContext ctx = context({});
  EXPECT_EQ(run(ctx), "");
  ASSERT_FALSE(ctx.warnings.empty());
  for (const std::string& w : ctx.warnings)
    EXPECT_NE(w.find("segment[045]"), std::string::npos) << w;
  EXPECT_EQ(cv::countNonZero(readMask((dir / "mask.png").string())), 0);
}

TEST_F(SegmentPlugin, StrokesMarkingEverythingAsHairAreAnError) {
  const std::string strokes = (dir / "045.strokes.png").string();
  writeImage(strokes, cv::Mat(240, 180, CV_8UC3, cv::Scalar(255, 0, 0)));  // all blue
  std::map<std::string, std::string> v = defaults(plugin->spec()).values();
  v["auto_guess"] = "false";
  TestContext ctx({{"image", {{photo_path, std::nullopt}}}, {"strokes", {{strokes, std::nullopt}}}},
                  dir.string(), Params(v));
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
  TestContext ctx = context({{"strokes", {{strokes, std::nullopt}}}});
  EXPECT_EQ(run(ctx), "");
  const cv::Mat m = readMask((dir / "mask.png").string());
  EXPECT_EQ(m.size(), cv::Size(180, 240));
  EXPECT_EQ(m.at<uint8_t>(70, 90), 255);
  EXPECT_EQ(m.at<uint8_t>(20, 10), 0);
}
