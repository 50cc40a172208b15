#include "blur.h"

#include "hairgraph/image.h"
#include "hairgraph/node_test_context.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

// plugin.cpp is listed in TESTS too, so its entry point is linked into the test.
extern "C" const hairgraph::NodeDescriptor* hairgraph_node_descriptor();

namespace {

// A black image with a white right half: its edge is where a blur shows.
cv::Mat stepImage() {
  cv::Mat m(40, 60, CV_8UC3, cv::Scalar::all(0));
  m.colRange(30, 60).setTo(cv::Scalar::all(255));
  return m;
}

}  // namespace

TEST(Blur, SoftensTheEdgeOnlyInsideTheMask) {
  const cv::Mat image = stepImage();
  cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(0));
  mask.rowRange(0, 20).setTo(255);  // the top half only
  const cv::Mat out = hairgraph::blurInside(image, mask, 3.0);
  // Inside: the pixel left of the edge picks up the white side.
  EXPECT_GT(out.at<cv::Vec3b>(10, 29)[0], 60);
  EXPECT_LT(out.at<cv::Vec3b>(10, 29)[0], 195);
  // Outside: the step is untouched.
  EXPECT_EQ(out.at<cv::Vec3b>(30, 29)[0], 0);
  EXPECT_EQ(out.at<cv::Vec3b>(30, 30)[0], 255);
}

TEST(BlurPlugin, BlursInsideTheMaskAndNamesAWrongMask) {
  const hairgraph::NodeDescriptor* d = hairgraph_node_descriptor();
  const hairgraph::View v{"045", 45.0};
  const std::filesystem::path dir = testing::TempDir() + "/blur_plugin_test";
  std::filesystem::create_directories(dir);
  hairgraph::writeImage((dir / "photo.png").string(), stepImage());
  hairgraph::writeImage((dir / "mask.png").string(), cv::Mat(40, 60, CV_8UC1, cv::Scalar(255)));
  hairgraph::writeImage((dir / "small.png").string(), cv::Mat(20, 30, CV_8UC1, cv::Scalar(255)));

  hairgraph::TestNodeContext ctx(d->spec(), dir / "run", "blur[045]", v);
  ctx.setInput("image", (dir / "photo.png").string(), v);
  ctx.setInput("mask", (dir / "mask.png").string(), v);
  ctx.setParam("sigma", "3");  // as written in a graph file
  d->run(ctx);
  EXPECT_TRUE(ctx.warnings().empty());
  const cv::Mat out = hairgraph::readImage(ctx.output("image"));
  EXPECT_GT(out.at<cv::Vec3b>(10, 29)[0], 60);
  EXPECT_TRUE(std::filesystem::exists(ctx.pictureDir() + "/blurred.png"));

  hairgraph::TestNodeContext bad(d->spec(), dir / "bad", "blur[045]", v);
  bad.setInput("image", (dir / "photo.png").string(), v);
  bad.setInput("mask", (dir / "small.png").string(), v);
  try {
    d->run(bad);
    ADD_FAILURE() << "a mask of the wrong size was accepted";
  } catch (const hairgraph::Error& e) {
    EXPECT_NE(std::string(e.what()).find("small.png"), std::string::npos) << e.what();
  }
}
