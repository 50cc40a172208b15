// Its own executable: the Lab lattice is built once per process, and this test needs the first
// build. segment builds it in a background task; when segment then throws (bad strokes), that
// task group is cancelled while the lattice is being built. The lattice must come out whole
// anyway, or every later segment of the process (a studio session) gets wrong masks.
#include "lab.h"

#include <gtest/gtest.h>
#include <tbb/task_group.h>

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstring>
#include <thread>

using namespace hairgraph;

TEST(LabCancel, ALatticeBuildCancelledMidwayStillGivesOpenCvsLab) {
  {
    tbb::task_group warm;
    warm.run([] { bgrToLab(cv::Mat(1, 1, CV_8UC3, cv::Scalar::all(128))); });
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // the build has started
    warm.cancel();
    warm.wait();
  }
  cv::Mat all(4096, 4096, CV_8UC3);
  for (int i = 0; i < 1 << 24; ++i)
    all.at<cv::Vec3b>(i / 4096, i % 4096) =
        cv::Vec3b(uint8_t(i), uint8_t(i >> 8), uint8_t(i >> 16));
  cv::Mat f, want;
  all.convertTo(f, CV_32F, 1.0 / 255.0);
  cv::cvtColor(f, want, cv::COLOR_BGR2Lab);
  const cv::Mat got = bgrToLab(all);
  size_t bad = 0;
  for (int y = 0; y < got.rows; ++y)
    bad += std::memcmp(got.ptr(y), want.ptr(y), size_t(got.cols) * sizeof(cv::Vec3f)) != 0;
  EXPECT_EQ(bad, 0u) << "rows of the 2^24 colours that differ from OpenCV's Lab";
}
