// orient2d speed on a 540 x 720 view: one core per view, and 8 views on 2 cores.
//   build/bin/orient2d_bench [--benchmark_filter=...]
#include "hairgraph/paths.h"
#include "orient2d.h"

#include <hairgraph/image.h>

#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace hairgraph;

namespace {

constexpr int kW = 540, kH = 720;

// Hair-like grey image: wavy strands plus noise.
cv::Mat hairImage(int seed) {
  cv::Mat img(kH, kW, CV_8U);
  std::mt19937 rng(seed);
  std::normal_distribution<float> N(0.f, 20.f);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const double s = std::cos(2 * M_PI * (x + 15 * std::sin(y / 40.0) + 0.0005 * y * y) / 5.0);
      img.at<uchar>(y, x) = cv::saturate_cast<uchar>(128 + 60 * s + N(rng));
    }
  return img;
}

// mask: 0 = whole image, 1 = a head-of-hair ellipse (about 45% of the image).
cv::Mat makeMask(int kind) {
  if (kind == 0) return cv::Mat(kH, kW, CV_8U, cv::Scalar(255));
  cv::Mat m(kH, kW, CV_8U, cv::Scalar(0));
  cv::ellipse(m, {kW / 2, kH / 2 - 40}, {220, 300}, 0, 0, 360, cv::Scalar(255), -1);
  cv::ellipse(m, {kW / 2, kH / 2 + 40}, {120, 150}, 0, 0, 360, cv::Scalar(0), -1);  // the face
  return m;
}

// One view on one core. Args: mask kind, exact (0 = SVD basis, 1 = every kernel).
void BM_OneView(benchmark::State& state) {
  Orient2dParams p;
  if (state.range(1)) p.basis_tolerance = 0;
  OrientationFilter f(p);
  const cv::Mat img = hairImage(1), mask = makeMask(int(state.range(0)));
  OrientMap out;
  tbb::task_arena arena(1);
  for (auto _ : state) arena.execute([&] { f.compute(img, mask, out); });
  state.counters["basis"] = f.basisSize();
  state.counters["mask_px"] = cv::countNonZero(mask);
}
BENCHMARK(BM_OneView)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"mask", "exact"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Eight views on two cores, a filter per view (as eight node instances would run).
void BM_EightViews(benchmark::State& state) {
  std::vector<std::unique_ptr<OrientationFilter>> filters;
  std::vector<cv::Mat> imgs;
  std::vector<OrientMap> outs(8);
  for (int v = 0; v < 8; ++v) {
    filters.emplace_back(new OrientationFilter());
    imgs.push_back(hairImage(v));
  }
  const cv::Mat mask = makeMask(int(state.range(0)));
  tbb::task_arena arena(2);
  for (auto _ : state)
    arena.execute([&] {
      tbb::parallel_for(0, 8, [&](int v) { filters[v]->compute(imgs[v], mask, outs[v]); });
    });
}
BENCHMARK(BM_EightViews)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("mask")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

// The synthetic bob capture (samples/bob, when present): grey photos masked by the true masks.
struct Capture {
  std::vector<cv::Mat> grey, mask;
};
const Capture& bob() {
  static const Capture c = [] {
    Capture c;
    const std::string dir = std::string(HAIRGRAPH_SOURCE_DIR) + "/samples/bob/";
    for (const char* v : {"000", "045", "090", "135", "180", "225", "270", "315"}) {
      const std::string photo = dir + v + ".jpg", mask = dir + "truth/" + v + ".mask.png";
      if (!std::filesystem::exists(photo) || !std::filesystem::exists(mask)) continue;
      cv::Mat g;
      cv::cvtColor(readImageBgr(photo), g, cv::COLOR_BGR2GRAY);
      cv::Mat m = readMask(mask);
      g.setTo(0, m == 0);
      c.grey.push_back(g);
      c.mask.push_back(m);
    }
    return c;
  }();
  return c;
}

void BM_BobOneView(benchmark::State& state) {
  const Capture& c = bob();
  if (c.grey.empty()) {
    state.SkipWithError("samples/bob is absent");
    return;
  }
  OrientationFilter f;
  OrientMap out;
  tbb::task_arena arena(1);
  size_t i = 0;
  for (auto _ : state) {
    arena.execute([&] { f.compute(c.grey[i % c.grey.size()], c.mask[i % c.grey.size()], out); });
    ++i;
  }
  state.counters["mask_px"] = cv::countNonZero(c.mask[0]);
}
BENCHMARK(BM_BobOneView)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BobEightViews(benchmark::State& state) {
  const Capture& c = bob();
  if (c.grey.empty()) {
    state.SkipWithError("samples/bob is absent");
    return;
  }
  const int n = int(c.grey.size());
  std::vector<std::unique_ptr<OrientationFilter>> filters;
  for (int v = 0; v < n; ++v) filters.emplace_back(new OrientationFilter());
  std::vector<OrientMap> outs(n);
  tbb::task_arena arena(2);
  for (auto _ : state)
    arena.execute([&] {
      tbb::parallel_for(0, n, [&](int v) { filters[v]->compute(c.grey[v], c.mask[v], outs[v]); });
    });
  state.counters["views"] = n;
}
BENCHMARK(BM_BobEightViews)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

// Building the bank (32 supersampled kernels + SVD).
void BM_BuildBank(benchmark::State& state) {
  for (auto _ : state) {
    OrientationFilter f;
    benchmark::DoNotOptimize(f.basisSize());
  }
}
BENCHMARK(BM_BuildBank)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
