// The plugin end to end, with a minimal NodeContext: reads a grey PNG and a mask, writes the
// orientation EXR (readable, same angles as the library) and the picture.
#include "hairgraph/paths.h"
#include "orient2d.h"

#include <hairgraph/image.h>
#include <hairgraph/node.h>
#include <hairgraph/node_test_context.h>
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

const NodeDescriptor* loadPlugin() {
  return loadNodeDescriptor(std::string(HAIRGRAPH_PLUGIN_DIR) + "/orient2d.so");
}

}  // namespace

TEST(Orient2dPlugin, RunsOnFiles) {
  const NodeDescriptor* d = loadPlugin();
  ASSERT_NE(d, nullptr) << dlerror();
  const fs::path dir =
      fs::temp_directory_path() / ("orient2d_plugin_test_" + std::to_string(::getpid()));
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

  const View v045{"045", 45.0};
  TestNodeContext ctx(d->spec(), dir, "orient2d[045]", v045);
  ctx.setInput("image", (dir / "grey.png").string(), v045);
  ctx.setInput("mask", (dir / "mask.png").string(), v045);
  d->run(ctx);
  ASSERT_TRUE(fs::exists(dir / "orient.exr"));
  EXPECT_TRUE(fs::exists(dir / "pictures" / "orient2d_045.png"));
  const OrientMap m = readOrientMap((dir / "orient.exr").string());
  ASSERT_EQ(m.angle.size(), grey.size());
  const OrientMap lib = computeOrientMap(grey, mask);
  EXPECT_EQ(cv::norm(m.angle, lib.angle, cv::NORM_INF), 0.0);
  EXPECT_LT(cv::norm(m.confidence, lib.confidence, cv::NORM_INF),
            1e-3 * cv::norm(lib.confidence, cv::NORM_INF));
  // Outside the mask: nothing.
  EXPECT_EQ(m.confidence.at<float>(2, 2), 0.f);
  // Inside: the lines' angle on the confident pixels near the centre.
  int good = 0, total = 0;
  for (int y = 30; y < 66; ++y)
    for (int x = 30; x < 66; ++x)
      if (m.confidence.at<float>(y, x) >
          0.5f * float(cv::mean(m.confidence(cv::Rect(30, 30, 36, 36)))[0])) {
        ++total;
        good += orientationDistance(m.angle.at<float>(y, x), theta) <= M_PI / 32;
      }
  EXPECT_GT(good, 0.8 * total);

  // A mask of another size is an Error naming the file, not a crash.
  writeImage((dir / "small.png").string(), cv::Mat(10, 10, CV_8U, cv::Scalar(255)));
  TestNodeContext bad(d->spec(), dir, "orient2d[045]", v045);
  bad.setInput("image", (dir / "grey.png").string());
  bad.setInput("mask", (dir / "small.png").string());
  EXPECT_THROW(d->run(bad), Error);
  fs::remove_all(dir);
}
