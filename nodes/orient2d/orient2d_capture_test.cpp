// orient2d on a synthetic capture with truth (samples/<style>/, written by tools/synth): median
// undirected angle error on the confident pixels inside the true mask. Skipped when the sample
// is absent.
#include "hairgraph/paths.h"
#include "orient2d.h"

#include <hairgraph/image.h>
#include <hairgraph/orient_map.h>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {

struct CaptureErrors {
  std::vector<double>
      confident;            // degrees, pixels with confidence >= the view's median in the mask
  std::vector<double> all;  // degrees, every pixel of the true mask with a true orientation
  int views = 0;
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

std::string findPhoto(const fs::path& dir, const std::string& view) {
  for (const char* ext : {".jpg", ".png", ".jpeg"})
    if (fs::exists(dir / (view + ext))) return (dir / (view + ext)).string();
  return {};
}

// Runs every view of the capture the way the pipeline would see it: the photo in grey, zero
// outside the (true) mask.
CaptureErrors evaluate(const fs::path& dir, const Orient2dParams& p) {
  CaptureErrors out;
  OrientationFilter filter(p);
  OrientMap m;
  for (const char* view : {"000", "045", "090", "135", "180", "225", "270", "315"}) {
    const std::string photo = findPhoto(dir, view);
    const fs::path truth_mask = dir / "truth" / (std::string(view) + ".mask.png");
    const fs::path truth_orient = dir / "truth" / (std::string(view) + ".orient.exr");
    if (photo.empty() || !fs::exists(truth_mask) || !fs::exists(truth_orient)) continue;
    cv::Mat grey;
    cv::cvtColor(readImageBgr(photo), grey, cv::COLOR_BGR2GRAY);
    const cv::Mat mask = readMask(truth_mask.string());
    const OrientMap truth = readOrientMap(truth_orient.string());
    if (grey.size() != mask.size() || truth.angle.size() != mask.size()) {
      ADD_FAILURE() << view << ": photo, mask and truth sizes differ";
      continue;
    }
    grey.setTo(0, mask == 0);
    filter.compute(grey, mask, m);
    std::vector<float> conf;
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x)
        if (mask.at<uchar>(y, x) && truth.confidence.at<float>(y, x) > 0)
          conf.push_back(m.confidence.at<float>(y, x));
    if (conf.empty()) continue;
    std::vector<float> sorted = conf;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const float cmed = sorted[sorted.size() / 2];
    std::vector<double> view_conf, view_all;
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x) {
        if (!mask.at<uchar>(y, x) || truth.confidence.at<float>(y, x) <= 0) continue;
        const double e =
            orientationDistance(m.angle.at<float>(y, x), truth.angle.at<float>(y, x)) * 180 / M_PI;
        view_all.push_back(e);
        if (m.confidence.at<float>(y, x) >= cmed) view_conf.push_back(e);
      }
    std::printf("  view %s: median error %.2f deg (confident half), %.2f deg (all)\n", view,
                median(view_conf), median(view_all));
    out.all.insert(out.all.end(), view_all.begin(), view_all.end());
    out.confident.insert(out.confident.end(), view_conf.begin(), view_conf.end());
    ++out.views;
  }
  return out;
}

class Orient2dCapture : public ::testing::TestWithParam<const char*> {};

TEST_P(Orient2dCapture, MedianErrorOnConfidentPixels) {
  const fs::path dir = fs::path(HAIRGRAPH_SOURCE_DIR) / "samples" / GetParam();
  if (!fs::exists(dir / "truth")) {
    GTEST_SKIP() << dir << " is absent";
  }
  // The default (the paper's parameters, smooth 2), then the paper's method alone (smooth 0),
  // and without refinement, for the record.
  const std::vector<std::pair<int, double>> configs{{3, 2.0}, {3, 0.0}, {0, 2.0}, {0, 0.0}};
  for (auto [refine, smooth] : configs) {
    Orient2dParams p;
    p.refine = refine;
    p.smooth = smooth;
    std::printf("%s, refine %d, smooth %.1f:\n", GetParam(), refine, smooth);
    const CaptureErrors e = evaluate(dir, p);
    ASSERT_GT(e.views, 0) << "no view of " << dir << " has a photo and its truth";
    const double med = median(e.confident), med_all = median(e.all);
    std::printf(
        "%s, refine %d, smooth %.1f: median error %.2f deg on confident pixels, %.2f deg on all "
        "(%d views)\n",
        GetParam(), refine, smooth, med, med_all, e.views);
    RecordProperty("median_error_deg_refine" + std::to_string(refine) + "_smooth" +
                       std::to_string(int(smooth)),
                   std::to_string(med));
    if (refine == 3 && smooth == 2.0 && std::string(GetParam()) == "bob") {
      // Defaults. Issue 5's target is 10 deg; measured on bob (sample of commit 740e2d1):
      // 5.4 deg (confident half), 7.4 deg (all).
      EXPECT_LE(med, 6.0);
      EXPECT_LE(med_all, 8.5);
    } else if (refine == 3 && smooth == 2.0) {
      EXPECT_LE(med, 10.0);  // issue 5's target for the other styles (long: 4.9 measured)
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Samples, Orient2dCapture, ::testing::Values("bob", "long"));

}  // namespace
