// orient2d: kernels against eq. 2, angles on synthetic lines in the orient_map.h convention,
// confidence, mask, refinement, basis vs exact filtering.
#include "orient2d.h"
#include "hairgraph/paths.h"

#include <hairgraph/node.h>

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

using namespace hairgraph;

namespace {

// Eq. 2 exactly as printed, with (u, v) = (col, row) and the cosine on the rotated coordinate;
// the paper's angle phi corresponds to our line angle theta = pi/2 - phi.
double eq2Printed(double u, double v, double phi, const Orient2dParams& p) {
  const double a = (u * std::cos(phi) + v * std::sin(phi)) / p.sigma_u;
  const double b = (v * std::cos(phi) - u * std::sin(phi)) / p.sigma_v;
  return std::exp(-0.5 * (a * a + b * b)) * std::cos(2 * M_PI * (a * p.sigma_u) / p.lambda);
}

// Sinusoid stripes whose lines run at angle theta: pixel direction (cos t, -sin t).
cv::Mat stripes(int size, double theta, double period) {
  cv::Mat img(size, size, CV_32F);
  const double nc = std::sin(theta), nr = std::cos(theta);  // line normal in (col, row)
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      img.at<float>(y, x) = float(0.5 + 0.5 * std::cos(2 * M_PI * (x * nc + y * nr) / period));
  return img;
}

// Antialiased bright lines (width ~1.5 px, spacing `spacing`) at angle theta on a dark ground.
cv::Mat lines(int size, double theta, double spacing) {
  cv::Mat img(size, size, CV_32F);
  const double nc = std::sin(theta), nr = std::cos(theta);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      double d = std::fmod(x * nc + y * nr + 1000 * spacing, spacing);
      d = std::min(d, spacing - d);
      img.at<float>(y, x) = float(std::max(0.0, 1.0 - d / 1.5));
    }
  return img;
}

cv::Mat fullMask(int size) { return cv::Mat(size, size, CV_8U, cv::Scalar(255)); }

// Median undirected error (radians) against theta over the confident half of the central region
// (pixels whose confidence is at least the median): an even Gabor filter has no response where
// its centre sits on a zero crossing of the pattern, and the orientation there is arbitrary.
double medianError(const OrientMap& m, double theta, int border) {
  std::vector<float> c;
  for (int y = border; y < m.angle.rows - border; ++y)
    for (int x = border; x < m.angle.cols - border; ++x) c.push_back(m.confidence.at<float>(y, x));
  std::nth_element(c.begin(), c.begin() + c.size() / 2, c.end());
  const float cmed = c[c.size() / 2];
  std::vector<double> e;
  for (int y = border; y < m.angle.rows - border; ++y)
    for (int x = border; x < m.angle.cols - border; ++x)
      if (m.confidence.at<float>(y, x) >= cmed)
        e.push_back(orientationDistance(m.angle.at<float>(y, x), theta));
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

double meanInside(const cv::Mat& a, int border) {
  return cv::mean(a(cv::Rect(border, border, a.cols - 2 * border, a.rows - 2 * border)))[0];
}

}  // namespace

TEST(Orient2dKernel, MatchesEq2AtSampleTaps) {
  Orient2dParams p;
  p.supersample = 1;  // point samples: the kernel is eq. 2 at the pixel centres
  for (double theta : {0.0, 0.3, M_PI / 4, 1.2, M_PI / 2, 2.5}) {
    const cv::Mat k = gaborKernel(theta, p, false);
    ASSERT_EQ(k.rows, 9);
    ASSERT_EQ(k.cols, 9);
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 9; ++x)
        EXPECT_NEAR(k.at<float>(y, x), eq2Printed(x - 4, y - 4, M_PI / 2 - theta, p), 1e-6)
            << "theta " << theta << " tap " << x << "," << y;
    EXPECT_NEAR(k.at<float>(4, 4), 1.0, 1e-6);
  }
}

TEST(Orient2dKernel, SupersampledIsPixelAverage) {
  Orient2dParams p;  // supersample 10
  for (double theta : {0.0, 0.7, 2.0}) {
    const cv::Mat k = gaborKernel(theta, p, false);
    // Independent fine midpoint integration (40 x 40) of eq. 2 over a few pixels' areas.
    for (auto [x, y] : {std::pair{4, 4}, std::pair{5, 4}, std::pair{2, 7}, std::pair{0, 0}}) {
      double acc = 0;
      for (int j = 0; j < 40; ++j)
        for (int i = 0; i < 40; ++i)
          acc += eq2Printed(x - 4 - 0.5 + (i + 0.5) / 40, y - 4 - 0.5 + (j + 0.5) / 40,
                            M_PI / 2 - theta, p);
      EXPECT_NEAR(k.at<float>(y, x), acc / 1600, 2e-3) << "theta " << theta;
    }
    // Supersampling lowers the centre tap below the point value 1 (averaging over a peak).
    EXPECT_LT(k.at<float>(4, 4), 0.95);
    EXPECT_GT(k.at<float>(4, 4), 0.7);
  }
}

TEST(Orient2dKernel, SumsAsExpected) {
  Orient2dParams p;
  for (double theta : {0.0, 0.4, M_PI / 4, 1.9}) {
    // Raw kernel: the sum equals the integral of eq. 2 over the 9 x 9 pixel square.
    const cv::Mat raw = gaborKernel(theta, p, false);
    double integral = 0;
    const int N = 360;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i)
        integral +=
            eq2Printed(-4.5 + 9.0 * (i + 0.5) / N, -4.5 + 9.0 * (j + 0.5) / N, M_PI / 2 - theta, p);
    integral *= (9.0 / N) * (9.0 / N);
    EXPECT_NEAR(cv::sum(raw)[0], integral, 2e-3);
    // Over the whole plane the integral is 2 pi su sv exp(-0.5 (2 pi su / lambda)^2) ~ 0.50;
    // the 9 x 9 window keeps most of it.
    EXPECT_GT(cv::sum(raw)[0], 0.2);
    // Zero-mean kernel: sums to 0, so flat regions give no response.
    const cv::Mat k = gaborKernel(theta, p, true);
    EXPECT_NEAR(cv::sum(k)[0], 0.0, 1e-5);
    // Point symmetric (correlation = convolution).
    cv::Mat flipped;
    cv::flip(k, flipped, -1);
    EXPECT_LT(cv::norm(k, flipped, cv::NORM_INF), 1e-6);
  }
}

TEST(Orient2dKernel, QuarterTurnIsRotation) {
  // The kernel for theta + pi/2 is the kernel for theta rotated by 90 degrees.
  Orient2dParams p;
  const cv::Mat k0 = gaborKernel(0.0, p), k90 = gaborKernel(M_PI / 2, p);
  cv::Mat rot;
  cv::rotate(k0, rot, cv::ROTATE_90_CLOCKWISE);
  EXPECT_LT(cv::norm(rot, k90, cv::NORM_INF), 1e-5);
  // theta = 0: lines along +col; the cosine varies down the rows, constant along a row's middle.
  EXPECT_NEAR(k0.at<float>(4, 0), k0.at<float>(4, 8), 1e-6);
  EXPECT_GT(k0.at<float>(4, 3), k0.at<float>(3, 4));
}

TEST(Orient2dBasis, SmallAndAccurate) {
  OrientationFilter f;
  EXPECT_LT(f.basisSize(), 20);
  EXPECT_LE(f.basisError(), 1e-4);
  Orient2dParams exact;
  exact.basis_tolerance = 0;
  OrientationFilter e(exact);
  EXPECT_EQ(e.basisSize(), 32);
}

// Every one of the 32 orientations (and a point between bins) on stripes and antialiased lines,
// with the SVD basis (default) and exact filtering, before and after refinement.
class Orient2dAngles : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(Orient2dAngles, ComeOutAtTheirAngle) {
  Orient2dParams p;
  p.basis_tolerance = GetParam().first;
  p.smooth = GetParam().second;
  p.refine = 0;
  OrientationFilter f0(p);
  p.refine = 3;
  OrientationFilter f3(p);
  const double bin = M_PI / 32;
  const int size = 72;
  OrientMap m;
  for (int i = 0; i < 32; ++i)
    for (double off : {0.0, 0.4}) {
      const double theta = (i + off) * bin;
      // On a bin: that bin (within half a bin, i.e. exactly). Between bins (0.4 of the way):
      // one of the two neighbouring bins. With the smoothing, within a bin: on the flanks of
      // axis-aligned lines F(t) = F(-t) exactly, the tie goes to the first orientation, and the
      // average leans toward it (about 4 degrees on these perfectly symmetric lines).
      const double allowed = off == 0.0 && p.smooth == 0 ? 0.5 * bin : bin;
      f0.compute(stripes(size, theta, 4.0), fullMask(size), m);
      EXPECT_LE(medianError(m, theta, 12), allowed) << "stripes, bin " << i << " + " << off;
      f0.compute(lines(size, theta, 6.0), fullMask(size), m);
      EXPECT_LE(medianError(m, theta, 12), allowed) << "lines, bin " << i << " + " << off;
      // Refinement keeps a clean field where it is (between bins near the axes it may drift by
      // up to 1.5 bins: the confidence map's ridges are thin and the pixel grid pulls them).
      f3.compute(lines(size, theta, 6.0), fullMask(size), m);
      EXPECT_LE(medianError(m, theta, 20), off == 0.0 ? allowed : 1.5 * bin)
          << "refined lines, bin " << i << " + " << off;
    }
}

// (basis tolerance, smooth): the paper's per-pixel argmax with the basis and exact, and the
// default.
INSTANTIATE_TEST_SUITE_P(BasisExactSmooth, Orient2dAngles,
                         ::testing::Values(std::pair{1e-4, 0.0}, std::pair{0.0, 0.0},
                                           std::pair{1e-4, 2.0}));

TEST(Orient2d, ConfidenceHigherOnStripesThanNoise) {
  std::mt19937 rng(5);
  std::normal_distribution<float> N(0.f, 1.f);
  cv::Mat noise(72, 72, CV_32F);
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 72; ++x) noise.at<float>(y, x) = N(rng);
  for (auto [refine, smooth] : {std::pair{0, 0.0}, std::pair{3, 0.0}, std::pair{3, 2.0}}) {
    Orient2dParams p;
    p.refine = refine;
    p.smooth = smooth;
    OrientationFilter f(p);
    for (double theta : {0.2, 1.0, 2.2}) {
      // Noise with the same mean and standard deviation as the lines: equal contrast.
      const cv::Mat img = lines(72, theta, 6.0);
      cv::Scalar mu, sd;
      cv::meanStdDev(img, mu, sd);
      const cv::Mat same_contrast = mu[0] + noise * sd[0];
      const double on_lines = meanInside(f.compute(img, fullMask(72)).confidence, 12);
      const double on_noise = meanInside(f.compute(same_contrast, fullMask(72)).confidence, 12);
      EXPECT_GT(on_lines, 1.3 * on_noise)
          << "refine " << refine << " smooth " << smooth << " theta " << theta;
    }
  }
}

TEST(Orient2d, MaskRespected) {
  const int size = 80;
  cv::Mat mask(size, size, CV_8U, cv::Scalar(0));
  cv::circle(mask, {40, 40}, 25, cv::Scalar(255), -1);
  cv::Mat img = lines(size, 0.7, 6.0);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> U(0.f, 1.f);
  cv::Mat other = img.clone();
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      if (!mask.at<uchar>(y, x)) other.at<float>(y, x) = U(rng);  // garbage outside the mask
  OrientationFilter f;
  const OrientMap a = f.compute(img, mask);
  const OrientMap b = f.compute(other, mask);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      if (!mask.at<uchar>(y, x)) {
        ASSERT_EQ(a.confidence.at<float>(y, x), 0.f);
        ASSERT_EQ(a.angle.at<float>(y, x), 0.f);
      } else {
        ASSERT_EQ(a.angle.at<float>(y, x), b.angle.at<float>(y, x));
        ASSERT_EQ(a.confidence.at<float>(y, x), b.confidence.at<float>(y, x));
      }
    }
  EXPECT_GT(cv::mean(a.confidence, mask)[0], 0.0);
  // An empty mask gives an all-zero map of the image's size.
  const OrientMap e = f.compute(img, cv::Mat::zeros(size, size, CV_8U));
  EXPECT_EQ(e.angle.size(), img.size());
  EXPECT_EQ(cv::countNonZero(e.confidence), 0);
}

TEST(Orient2d, BasisAgreesWithExactFiltering) {
  // Wavy lines plus noise: a field with every angle.
  const int size = 160;
  cv::Mat img(size, size, CV_32F);
  std::mt19937 rng(3);
  std::normal_distribution<float> N(0.f, 0.15f);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      img.at<float>(y, x) =
          float(0.5 +
                0.5 * std::cos(2 * M_PI * (y + 12 * std::sin(x / 17.0) + 0.002 * x * x) / 5.0)) +
          N(rng);
  Orient2dParams p;
  p.smooth = 0;  // the filter bank itself
  OrientationFilter fast(p);
  p.basis_tolerance = 0;
  OrientationFilter exact(p);
  const OrientMap a = fast.compute(img, fullMask(size));
  const OrientMap b = exact.compute(img, fullMask(size));
  int same = 0, total = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      ++total;
      same +=
          orientationDistance(a.angle.at<float>(y, x), b.angle.at<float>(y, x)) < M_PI / 32 * 1.01;
    }
  EXPECT_GT(double(same) / total, 0.99);  // within one bin
  EXPECT_LT(cv::norm(a.confidence, b.confidence, cv::NORM_L2) / cv::norm(b.confidence, cv::NORM_L2),
            0.01);
}

TEST(Orient2d, EightBitInputScaled) {
  cv::Mat f = lines(64, 1.3, 6.0);
  cv::Mat u8;
  f.convertTo(u8, CV_8U, 255.0);
  cv::Mat back;
  u8.convertTo(back, CV_32F, 1.0 / 255.0);
  OrientationFilter filter;
  const OrientMap a = filter.compute(u8, fullMask(64));
  const OrientMap b = filter.compute(back, fullMask(64));
  EXPECT_LT(cv::norm(a.confidence, b.confidence, cv::NORM_INF), 1e-4);
}

TEST(Orient2d, PortableLoopsAgreeWithSimdKernels) {
  const int size = 101;  // odd width: exercises the vector tails
  cv::Mat img(size, size + 6, CV_32F);
  std::mt19937 rng(9);
  std::normal_distribution<float> N(0.f, 0.1f);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<float>(y, x) =
          float(0.5 + 0.5 * std::cos(2 * M_PI * (x + 9 * std::sin(y / 13.0)) / 5.0)) + N(rng);
  cv::Mat mask(img.size(), CV_8U, cv::Scalar(0));
  cv::ellipse(mask, {53, 50}, {45, 38}, 20, 0, 360, cv::Scalar(255), -1);
  for (double tol : {1e-4, 0.0}) {
    Orient2dParams p;
    p.basis_tolerance = tol;
    p.smooth = 0;  // the kernels themselves
    OrientationFilter f(p);
    const OrientMap a = f.compute(img, mask);
    detail::useSimd(false);
    const OrientMap b = f.compute(img, mask);
    detail::useSimd(true);
    int same = 0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) same += a.angle.at<float>(y, x) == b.angle.at<float>(y, x);
    EXPECT_GE(same, int(0.999 * img.total()));
    EXPECT_LT(
        cv::norm(a.confidence, b.confidence, cv::NORM_L2) / cv::norm(b.confidence, cv::NORM_L2),
        1e-3);
  }
}

// A flow field of thin antialiased strands with a known smooth orientation: the error on the
// confident half of the pixels is small, before and after refinement.
TEST(Orient2dQuality, SyntheticStrandField) {
  const int W = 320, H = 360;
  auto field = [](double x, double y) {
    return 1.1 + 0.7 * std::sin(x / 70.0) * std::cos(y / 90.0);
  };
  cv::Mat img(H, W, CV_8U, cv::Scalar(25));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(0, W), uy(0, H), ui(90, 230);
  for (int s = 0; s < 2500; ++s) {
    double x = ux(rng), y = uy(rng);
    const cv::Scalar colour(ui(rng));
    for (int dir : {1, -1}) {
      double px = x, py = y;
      for (int k = 0; k < 40; ++k) {
        const double t = field(px, py);
        const double nx = px + dir * 1.5 * std::cos(t), ny = py - dir * 1.5 * std::sin(t);
        cv::line(img, cv::Point(int(px * 16), int(py * 16)), cv::Point(int(nx * 16), int(ny * 16)),
                 colour, 1, cv::LINE_AA, 4);
        px = nx;
        py = ny;
      }
    }
  }
  cv::Mat mask(H, W, CV_8U, cv::Scalar(0));
  cv::rectangle(mask, cv::Rect(10, 10, W - 20, H - 20), cv::Scalar(255), -1);
  for (auto [refine, smooth] : {std::pair{0, 0.0}, std::pair{3, 0.0}, std::pair{3, 2.0}}) {
    Orient2dParams p;
    p.refine = refine;
    p.smooth = smooth;
    const OrientMap m = computeOrientMap(img, mask, p);
    std::vector<float> conf;
    for (int y = 20; y < H - 20; ++y)
      for (int x = 20; x < W - 20; ++x) conf.push_back(m.confidence.at<float>(y, x));
    std::nth_element(conf.begin(), conf.begin() + conf.size() / 2, conf.end());
    const float cmed = conf[conf.size() / 2];
    std::vector<double> err;
    for (int y = 20; y < H - 20; ++y)
      for (int x = 20; x < W - 20; ++x)
        if (m.confidence.at<float>(y, x) >= cmed)
          err.push_back(orientationDistance(m.angle.at<float>(y, x), std::fmod(field(x, y), M_PI)));
    std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
    const double med_deg = err[err.size() / 2] * 180 / M_PI;
    std::printf(
        "strand field, refine %d, smooth %.0f: median error %.2f deg on the confident half\n",
        refine, smooth, med_deg);
    EXPECT_LT(med_deg, 6.0) << "refine " << refine << " smooth " << smooth;
  }
}

// The plugin's descriptor: ports of the architecture contract, params with the paper's defaults
// (the same as Orient2dParams').
TEST(Orient2dPlugin, DescriptorMatchesContract) {
  const std::string path = std::string(HAIRGRAPH_PLUGIN_DIR) + "/orient2d.so";
  void* lib = dlopen(path.c_str(), RTLD_LAZY | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  using Entry = const NodeDescriptor* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(lib, HAIRGRAPH_ENTRY_NAME));
  ASSERT_NE(entry, nullptr);
  const NodeDescriptor* d = entry();
  EXPECT_EQ(d->abi_version, kAbiVersion);
  EXPECT_STREQ(d->type_name, "orient2d");
  const NodeSpec& spec = d->spec();
  ASSERT_EQ(spec.inputs.size(), 2u);
  EXPECT_EQ(spec.inputs[0].name, "image");
  EXPECT_EQ(spec.inputs[0].type, port::kImage);
  EXPECT_EQ(spec.inputs[1].name, "mask");
  EXPECT_EQ(spec.inputs[1].type, port::kMask);
  ASSERT_EQ(spec.outputs.size(), 1u);
  EXPECT_EQ(spec.outputs[0].name, "orient");
  EXPECT_EQ(spec.outputs[0].type, port::kOrientMap);
  EXPECT_EQ(spec.outputs[0].extension, ".exr");
  const Orient2dParams def;
  std::map<std::string, double> expected{{"kernel", def.kernel},
                                         {"sigma_u", def.sigma_u},
                                         {"sigma_v", def.sigma_v},
                                         {"lambda", def.lambda},
                                         {"orientations", def.orientations},
                                         {"supersample", def.supersample},
                                         {"refine", def.refine},
                                         {"basis_tolerance", def.basis_tolerance},
                                         {"smooth", def.smooth}};
  EXPECT_EQ(spec.params.size(), expected.size());
  for (const ParamSpec& ps : spec.params) {
    ASSERT_TRUE(expected.count(ps.name)) << ps.name;
    EXPECT_DOUBLE_EQ(std::stod(ps.default_value), expected[ps.name]) << ps.name;
    EXPECT_FALSE(ps.doc.empty()) << ps.name;
  }
}

// Other kernel sizes (including one beyond the even/odd SIMD path) and orientation counts (odd:
// the mirror pairing has no self-mirrored pi/2): lines still come out at their angle, and the
// SIMD and portable paths agree.
TEST(Orient2d, OtherKernelSizesAndOrientationCounts) {
  for (auto [kernel, n] :
       {std::pair{7, 32}, std::pair{11, 16}, std::pair{17, 32}, std::pair{9, 31}}) {
    Orient2dParams p;
    p.kernel = kernel;
    p.orientations = n;
    p.refine = 1;
    p.smooth = 0;
    OrientationFilter f(p);
    for (int i : {0, 3, n / 2, n - 2}) {
      const double theta = i * M_PI / n;
      const OrientMap m = f.compute(lines(80, theta, 6.0), fullMask(80));
      EXPECT_LE(medianError(m, theta, 20), 0.5 * M_PI / n + 1e-6)
          << "kernel " << kernel << " orientations " << n << " bin " << i;
      detail::useSimd(false);
      const OrientMap b = f.compute(lines(80, theta, 6.0), fullMask(80));
      detail::useSimd(true);
      EXPECT_LT(
          cv::norm(m.confidence, b.confidence, cv::NORM_L2) / cv::norm(b.confidence, cv::NORM_L2),
          1e-3)
          << "kernel " << kernel << " orientations " << n;
    }
  }
  EXPECT_THROW(OrientationFilter(Orient2dParams{8}), Error);  // even kernel size
}
