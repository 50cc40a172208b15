// BGR -> Lab as OpenCV 4's float path computes it (modules/imgproc/src/color_lab.cpp:
// initLUTforLABLUVs16, trilinearInterpolate, RGB2Lab_f with useInterpolation): the same
// lattice from the same cv::softfloat arithmetic (OpenCV exports it), and the same integer
// interpolation. Only the lattice is built, not OpenCV's other colour tables.
#include "lab.h"

#include <tbb/parallel_for.h>
#include <opencv2/core/softfloat.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace hairgraph {

namespace {

constexpr int kLutShift = 5;                   // lab_lut_shift
constexpr int kLutDim = (1 << kLutShift) + 1;  // LAB_LUT_DIM, 33
constexpr int kBaseShift = 14;                 // lab_base_shift
constexpr int kBase = 1 << kBaseShift;         // LAB_BASE
constexpr int kTriShift = 8 - kLutShift + 1;   // trilinear_shift, 4
constexpr int kTriBase = 1 << kTriShift;       // TRILINEAR_BASE, 16

struct Tables {
  // Per lattice cell, the 8 corners' L, then a, then b (OpenCV's RGB2LabLUT_s16 layout).
  std::vector<int16_t> lut;
  std::vector<int16_t> weights;  // trilinearLUT
};

// OpenCV's applyGamma, in its softdouble arithmetic.
cv::softfloat applyGamma(cv::softfloat x) {
  const cv::softdouble xd = x;
  const cv::softdouble threshold = cv::softdouble(809) / cv::softdouble(20000);
  const cv::softdouble low_scale = cv::softdouble(323) / cv::softdouble(25);
  const cv::softdouble power = cv::softdouble(12) / cv::softdouble(5);
  const cv::softdouble shift = cv::softdouble(11) / cv::softdouble(200);
  return xd <= threshold ? xd / low_scale
                         : cv::pow((xd + shift) / (cv::softdouble::one() + shift), power);
}

Tables buildTables() {
  using cv::softdouble;
  using cv::softfloat;
  // sRGB2XYZ_D65 and the D65 white point, OpenCV's exact doubles.
  const softdouble m[9] = {
      softdouble::fromRaw(0x3fda65a14488c60d), softdouble::fromRaw(0x3fd6e297396d0918),
      softdouble::fromRaw(0x3fc71819d2391d58), softdouble::fromRaw(0x3fcb38cda6e75ff6),
      softdouble::fromRaw(0x3fe6e297396d0918), softdouble::fromRaw(0x3fb279aae6c8f755),
      softdouble::fromRaw(0x3f93cc4ac6cdaf4b), softdouble::fromRaw(0x3fbe836eb4e98138),
      softdouble::fromRaw(0x3fee68427418d691)};
  const softdouble white[3] = {softdouble::fromRaw(0x3fee6a22b3892ee8), softdouble::one(),
                               softdouble::fromRaw(0x3ff16b8950763a19)};
  const softdouble scale_white[3] = {softdouble::one() / white[0], softdouble::one(),
                                     softdouble::one() / white[2]};
  softfloat s[9];  // scaledCoeffs: rows X, Y, Z; columns blue, green, red
  for (int i = 0; i < 3; ++i) {
    s[i * 3 + 0] = m[i * 3 + 2] * scale_white[i];
    s[i * 3 + 1] = m[i * 3 + 1] * scale_white[i];
    s[i * 3 + 2] = m[i * 3 + 0] * scale_white[i];
  }
  const softfloat lthresh = softfloat(216) / softfloat(24389);
  const softfloat lscale = softfloat(841) / softfloat(108);
  const softfloat lbias = softfloat(16) / softfloat(116);
  const softfloat lld(kLutDim - 1), f116(116), f16(16), f500(500), f200(200), f100(100), f128(128),
      f256(256), lbase(kBase);
  const softfloat f9033 = softfloat(29 * 29 * 29) / softfloat(27);
  // The lattice's 33 levels per channel after the sRGB curve.
  std::array<softfloat, kLutDim> level;
  for (int i = 0; i < kLutDim; ++i) level[size_t(i)] = applyGamma(softfloat(i) / lld);
  auto f = [&](const softfloat& t) {
    return t > lthresh ? cv::cbrt(t) : cv::mulAdd(t, lscale, lbias);
  };
  std::vector<int16_t> prev(size_t(kLutDim) * kLutDim * kLutDim * 3);
  // One thread, no TBB: this runs inside tables()'s static initialisation, often in segment's
  // background task. When segment then threw (bad strokes), the task group's cancellation
  // reached a parallel_for here, which returned with part of the lattice unset, and that
  // damaged lattice served every later segment of the process: wrong masks, silently (seen as
  // SegmentPlugin.GuessNodeGivesTheSameMask failing after the bad-input tests; a studio
  // session would keep it). Serial, the build cannot be cut short; it runs once per process.
  for (int p = 0; p < kLutDim; ++p) {
    for (int q = 0; q < kLutDim; ++q)
      for (int r = 0; r < kLutDim; ++r) {
        // p, q, r are the blue, green and red lattice coordinates (OpenCV's scaledCoeffs
        // take sRGB2XYZ's columns in that order).
        const softfloat B = level[size_t(p)], G = level[size_t(q)], R = level[size_t(r)];
        const softfloat X = B * s[0] + G * s[1] + R * s[2];
        const softfloat Y = B * s[3] + G * s[4] + R * s[5];
        const softfloat Z = B * s[6] + G * s[7] + R * s[8];
        const softfloat FX = f(X), FY = f(Y), FZ = f(Z);
        const softfloat L = Y > lthresh ? (f116 * FY - f16) : (f9033 * Y);
        const softfloat a = f500 * (FX - FY);
        const softfloat b = f200 * (FY - FZ);
        const size_t idx =
            size_t(p) * 3 + size_t(q) * kLutDim * 3 + size_t(r) * kLutDim * kLutDim * 3;
        prev[idx] = int16_t(cvRound(lbase * L / f100));
        prev[idx + 1] = int16_t(cvRound(lbase * (a + f128) / f256));
        prev[idx + 2] = int16_t(cvRound(lbase * (b + f128) / f256));
      }
  }
  Tables t;
  t.lut.resize(size_t(kLutDim) * kLutDim * kLutDim * 3 * 8);
  for (int p = 0; p < kLutDim; ++p)
    for (int q = 0; q < kLutDim; ++q)
      for (int r = 0; r < kLutDim; ++r)
        for (int p_ = 0; p_ < 2; ++p_)
          for (int q_ = 0; q_ < 2; ++q_)
            for (int r_ = 0; r_ < 2; ++r_) {  // fill_one
              const size_t old = size_t(std::min(p + p_, kLutDim - 1)) * 3 +
                                 size_t(std::min(q + q_, kLutDim - 1)) * kLutDim * 3 +
                                 size_t(std::min(r + r_, kLutDim - 1)) * kLutDim * kLutDim * 3;
              const size_t now = size_t(p) * 3 * 8 + size_t(q) * kLutDim * 3 * 8 +
                                 size_t(r) * kLutDim * kLutDim * 3 * 8 + 4 * p_ + 2 * q_ + r_;
              t.lut[now] = prev[old];
              t.lut[now + 8] = prev[old + 1];
              t.lut[now + 16] = prev[old + 2];
            }
  t.weights.resize(size_t(kTriBase) * kTriBase * kTriBase * 8);
  for (int p = 0; p < kTriBase; ++p)
    for (int q = 0; q < kTriBase; ++q)
      for (int r = 0; r < kTriBase; ++r) {
        const int pp = kTriBase - p, qq = kTriBase - q, rr = kTriBase - r;
        int16_t* w = &t.weights[size_t(8 * p + 8 * kTriBase * q + 8 * kTriBase * kTriBase * r)];
        w[0] = int16_t(pp * qq * rr);
        w[1] = int16_t(pp * qq * r);
        w[2] = int16_t(pp * q * rr);
        w[3] = int16_t(pp * q * r);
        w[4] = int16_t(p * qq * rr);
        w[5] = int16_t(p * qq * r);
        w[6] = int16_t(p * q * rr);
        w[7] = int16_t(p * q * r);
      }
  return t;
}

const Tables& tables() {
  static const Tables t = buildTables();
  return t;
}

int descale(int x, int n) { return (x + (1 << (n - 1))) >> n; }  // CV_DESCALE

}  // namespace

cv::Mat bgrToLab(const cv::Mat& bgr) {
  CV_Assert(bgr.type() == CV_8UC3);
  const Tables& t = tables();
  // The float image OpenCV's callers hand it (convertTo's rounding), then its clip and
  // cvRound(x * LAB_BASE): per 8-bit level, so a table of 256.
  cv::Mat levels(1, 256, CV_8U), lf;
  for (int i = 0; i < 256; ++i) levels.at<uint8_t>(i) = uint8_t(i);
  levels.convertTo(lf, CV_32F, 1.0 / 255.0);
  std::array<int, 256> fixed{};
  for (int i = 0; i < 256; ++i) {
    const float v = std::min(1.f, std::max(0.f, lf.at<float>(i)));
    fixed[size_t(i)] = int(std::lrint(v * float(kBase)));
  }
  cv::Mat lab(bgr.size(), CV_32FC3);
  tbb::parallel_for(0, bgr.rows, [&](int y) {
    const cv::Vec3b* src = bgr.ptr<cv::Vec3b>(y);
    cv::Vec3f* dst = lab.ptr<cv::Vec3f>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      // The lattice's first axis is blue (OpenCV's RGB2Lab_f reads src[blueIdx] first).
      const int cx = fixed[src[x][0]], cy = fixed[src[x][1]], cz = fixed[src[x][2]];
      const int tx = cx >> (kBaseShift - kLutShift), ty = cy >> (kBaseShift - kLutShift),
                tz = cz >> (kBaseShift - kLutShift);
      const int16_t* base =
          &t.lut[size_t(3 * 8 * tx + 3 * 8 * kLutDim * ty + 3 * 8 * kLutDim * kLutDim * tz)];
      constexpr int mask = (1 << kTriShift) - 1;
      const int wx = (cx >> (kBaseShift - 8 - 1)) & mask, wy = (cy >> (kBaseShift - 8 - 1)) & mask,
                wz = (cz >> (kBaseShift - 8 - 1)) & mask;
      const int16_t* w =
          &t.weights[size_t(8 * wx + 8 * kTriBase * wy + 8 * kTriBase * kTriBase * wz)];
      int sl = 0, sa = 0, sb = 0;
      for (int i = 0; i < 8; ++i) {
        sl += base[i] * w[i];
        sa += base[i + 8] * w[i];
        sb += base[i + 16] * w[i];
      }
      const int il = descale(sl, kTriShift * 3), ia = descale(sa, kTriShift * 3),
                ib = descale(sb, kTriShift * 3);
      const float L = float(il) * 1.0f / float(kBase), a = float(ia) * 1.0f / float(kBase),
                  b = float(ib) * 1.0f / float(kBase);
      dst[x] = cv::Vec3f(L * 100.0f, a * 256.0f - 128.0f, b * 256.0f - 128.0f);
    }
  });
  return lab;
}

}  // namespace hairgraph
