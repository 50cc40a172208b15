// bgrToLab gives OpenCV's float Lab bit for bit (it replaces cvtColor to skip OpenCV's table
// set-up, so it must not move any mask).
#include "lab.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cstring>

using namespace hairgraph;

namespace {

cv::Mat openCvLab(const cv::Mat& bgr) {
  cv::Mat f, lab;
  bgr.convertTo(f, CV_32F, 1.0 / 255.0);
  cv::cvtColor(f, lab, cv::COLOR_BGR2Lab);
  return lab;
}

size_t mismatches(const cv::Mat& a, const cv::Mat& b) {
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.type(), b.type());
  size_t bad = 0;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
      bad += std::memcmp(&a.at<cv::Vec3f>(y, x), &b.at<cv::Vec3f>(y, x), sizeof(cv::Vec3f)) != 0;
  return bad;
}

}  // namespace

TEST(Lab, EveryEightBitColourIsOpenCvs) {
  cv::Mat all(4096, 4096, CV_8UC3);
  for (int i = 0; i < 1 << 24; ++i)
    all.at<cv::Vec3b>(i / 4096, i % 4096) =
        cv::Vec3b(uint8_t(i), uint8_t(i >> 8), uint8_t(i >> 16));
  EXPECT_EQ(mismatches(bgrToLab(all), openCvLab(all)), 0u);
  // Known values: white is L 100, a = b = 0; pure red is far into +a.
  const cv::Mat w = bgrToLab(cv::Mat(1, 1, CV_8UC3, cv::Scalar(255, 255, 255)));
  EXPECT_FLOAT_EQ(w.at<cv::Vec3f>(0, 0)[0], 100.f);
  EXPECT_FLOAT_EQ(w.at<cv::Vec3f>(0, 0)[1], 0.f);
  const cv::Mat r = bgrToLab(cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 255)));
  EXPECT_NEAR(r.at<cv::Vec3f>(0, 0)[0], 53.2, 0.2);
  EXPECT_NEAR(r.at<cv::Vec3f>(0, 0)[1], 80.1, 0.2);
}

// Odd sizes and a view into a larger image (row ends where OpenCV's vector loops stop).
TEST(Lab, OddSizesAndRoisAreOpenCvs) {
  cv::Mat img(37, 541, CV_8UC3);
  cv::theRNG().state = 7;
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
  EXPECT_EQ(mismatches(bgrToLab(img), openCvLab(img)), 0u);
  const cv::Mat roi = img(cv::Rect(3, 5, 101, 17));
  EXPECT_EQ(mismatches(bgrToLab(roi), openCvLab(roi)), 0u);
}
