// The plugin end to end, with a minimal NodeContext: reads a grey PNG and a mask, writes the
// orientation EXR (readable, same angles as the library) and the picture.
#include "hairgraph/paths.h"
#include "orient2d.h"

#include <hairgraph/image.h>
#include <hairgraph/node.h>
#include <hairgraph/orient_map.h>

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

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
  std::string output(const std::string& port) const override { return dir_ + "/" + port + ".exr"; }
  std::string pictureDir() const override { return dir_ + "/pictures"; }
  void progress(double, const std::string&) const override {}
  void warn(const std::string&) const override {}

 private:
  std::string id_ = "orient2d[045]";
  std::map<std::string, std::vector<InputFile>> inputs_;
  std::string dir_;
  Params params_;
  std::optional<View> view_;
  std::vector<View> views_;
};

const NodeDescriptor* loadPlugin() {
  const std::string path = std::string(HAIRGRAPH_PLUGIN_DIR) + "/orient2d.so";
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

}  // namespace

TEST(Orient2dPlugin, RunsOnFiles) {
  const NodeDescriptor* d = loadPlugin();
  ASSERT_NE(d, nullptr) << dlerror();
  const fs::path dir = fs::temp_directory_path() / ("orient2d_plugin_test_" + std::to_string(::getpid()));
  fs::create_directories(dir / "pictures");
  // Lines at 30 degrees inside a disc.
  const int size = 96;
  const double theta = M_PI / 6;
  cv::Mat grey(size, size, CV_8U), mask(size, size, CV_8U, cv::Scalar(0));
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      double t = std::fmod(x * std::sin(theta) + y * std::cos(theta) + 600, 6.0);
      t = std::min(t, 6.0 - t);
      grey.at<uchar>(y, x) = cv::saturate_cast<uchar>(40 + 200 * std::max(0.0, 1 - t / 1.5));
    }
  cv::circle(mask, {48, 48}, 40, cv::Scalar(255), -1);
  grey.setTo(0, mask == 0);
  writeImage((dir / "grey.png").string(), grey);
  writeImage((dir / "mask.png").string(), mask);

  TestContext ctx({{"image", {InputFile{(dir / "grey.png").string(), View{"045", 45.0}}}},
                   {"mask", {InputFile{(dir / "mask.png").string(), View{"045", 45.0}}}}},
                  dir.string(), defaults(d->spec()));
  d->run(ctx);
  ASSERT_TRUE(fs::exists(dir / "orient.exr"));
  EXPECT_TRUE(fs::exists(dir / "pictures" / "orient2d_045.png"));
  const OrientMap m = readOrientMap((dir / "orient.exr").string());
  ASSERT_EQ(m.angle.size(), grey.size());
  const OrientMap lib = computeOrientMap(grey, mask);
  EXPECT_EQ(cv::norm(m.angle, lib.angle, cv::NORM_INF), 0.0);
  EXPECT_LT(cv::norm(m.confidence, lib.confidence, cv::NORM_INF), 1e-3 * cv::norm(lib.confidence, cv::NORM_INF));
  // Outside the mask: nothing.
  EXPECT_EQ(m.confidence.at<float>(2, 2), 0.f);
  // Inside: the lines' angle on the confident pixels near the centre.
  int good = 0, total = 0;
  for (int y = 30; y < 66; ++y)
    for (int x = 30; x < 66; ++x)
      if (m.confidence.at<float>(y, x) > 0.5f * float(cv::mean(m.confidence(cv::Rect(30, 30, 36, 36)))[0])) {
        ++total;
        good += orientationDistance(m.angle.at<float>(y, x), theta) <= M_PI / 32;
      }
  EXPECT_GT(good, 0.8 * total);

  // A mask of another size is an Error naming the file, not a crash.
  writeImage((dir / "small.png").string(), cv::Mat(10, 10, CV_8U, cv::Scalar(255)));
  TestContext bad({{"image", {InputFile{(dir / "grey.png").string(), {}}}},
                   {"mask", {InputFile{(dir / "small.png").string(), {}}}}},
                  dir.string(), defaults(d->spec()));
  EXPECT_THROW(d->run(bad), Error);
  fs::remove_all(dir);
}
