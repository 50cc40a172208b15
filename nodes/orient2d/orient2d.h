/// @file orient2d.h
/// @brief 2D hair orientation and confidence from a bank of Gabor filters (paper 3.2.1, eq. 2-3).
///
/// Reading of eq. 2. As printed, K_theta(u, v) = exp(-0.5 (a^2 + b^2)) cos(2 pi u / lambda) with
/// a = (u cos t + v sin t) / sigma_u, b = (v cos t - u sin t) / sigma_v. The cosine must use the
/// rotated coordinate (u' = sigma_u a, as in Chai et al. 2012), otherwise the kernel is not
/// oriented. Such a kernel oscillates along u' and is elongated (sigma_v > sigma_u) along v': it
/// responds most to lines running along v', i.e. perpendicular to (cos t, sin t). Our kernel "at
/// theta" is the one that responds most to lines AT theta in the orient_map.h convention (pixel
/// direction (cos theta, -sin theta)): its oscillation axis is the line's normal n = (sin theta,
/// cos theta) in (col, row) pixel units, so
///   u' = dc sin(theta) + dr cos(theta),  v' = dc cos(theta) - dr sin(theta)   (dc, dr: pixel
///   offsets) K_theta = exp(-0.5 (u'^2 / sigma_u^2 + v'^2 / sigma_v^2)) cos(2 pi u' / lambda).
/// That is the printed formula with (u, v) = (col, row) and its angle = pi/2 - theta.
///
/// Each kernel pixel is the mean of the continuous kernel over a supersample x supersample grid of
/// the pixel's area. The kernel is then made zero-mean (its mean subtracted from every tap) so that
/// flat regions, e.g. the uniform interior of the confidence map, give no response.
///
/// Speed: the 32 kernels span a low-dimensional space (they are rotations of one band-limited
/// filter). The bank is factored by SVD into R basis filters (R ~ 10-12 at tolerance 1e-4) and
/// F_theta = |sum_r W[theta][r] (B_r * I)|; `basis_tolerance` = 0 filters with every kernel
/// directly. Work is restricted to the rows and per-row spans of the mask.
#pragma once

#include <hairgraph/orient_map.h>

#include <memory>
#include <opencv2/core.hpp>
#include <vector>

namespace hairgraph {

/// Parameters, with the paper's defaults.
struct Orient2dParams {
  int kernel = 9;                 ///< kernel size (odd), pixels
  double sigma_u = 1.8;           ///< Gaussian sigma across the line (along the cosine), pixels
  double sigma_v = 2.4;           ///< Gaussian sigma along the line, pixels
  double lambda = 4.0;            ///< cosine wavelength, pixels
  int orientations = 32;          ///< orientations over [0, pi)
  int supersample = 10;           ///< each kernel pixel averaged over supersample^2 samples
  int refine = 3;                 ///< refinement passes on the confidence map
  double basis_tolerance = 1e-4;  ///< relative Frobenius error of the SVD basis; 0 = exact
  /// Not in the paper: Gaussian sigma (pixels) of a confidence-weighted average of the final
  /// field's doubled-angle vectors w (cos 2t, sin 2t); angle and confidence become that mean's
  /// angle and length. 0 = the paper's per-pixel argmax. See README (synthetic-capture figures).
  double smooth = 2.0;
};

/// Continuous kernel (eq. 2, our reading) at pixel offset (dc, dr) for line angle theta.
double gaborValue(double dc, double dr, double theta, const Orient2dParams& p);

/// Discrete kernel (kernel x kernel, CV_32F, row = dr + r, col = dc + r), supersampled; zero-mean
/// when asked.
cv::Mat gaborKernel(double theta, const Orient2dParams& p, bool zero_mean = true);

/// Undirected angular distance in [0, pi/2] between two orientations (radians).
double orientationDistance(double a, double b);

/// The filter bank, its SVD basis and per-thread work buffers; reuse it across images so nothing
/// is allocated per call once the sizes are known.
class OrientationFilter {
 public:
  explicit OrientationFilter(const Orient2dParams& p = {});
  ~OrientationFilter();
  OrientationFilter(const OrientationFilter&) = delete;
  OrientationFilter& operator=(const OrientationFilter&) = delete;

  /// grey: CV_8UC1 (scaled to [0, 1]) or CV_32FC1; mask: CV_8UC1, nonzero = hair, same size.
  /// The image is zeroed outside the mask (it is "the segmented image"); out.angle in [0, pi) and
  /// out.confidence (eq. 3, radians * sqrt(response); with smooth > 0 the length of the smoothed
  /// doubled-angle mean) are 0 outside the mask. Runs 1 + refine passes, then the smoothing.
  void compute(const cv::Mat& grey, const cv::Mat& mask, OrientMap& out);
  OrientMap compute(const cv::Mat& grey, const cv::Mat& mask);

  const Orient2dParams& params() const { return p_; }
  /// Zero-mean kernels, one per orientation (orientation i at angle i pi / orientations).
  const std::vector<cv::Mat>& kernels() const { return kernels_; }
  /// Number of basis filters actually convolved (orientations when exact).
  int basisSize() const { return basis_size_; }
  /// Relative Frobenius error of the bank rebuilt from the basis.
  double basisError() const { return basis_error_; }

 private:
  struct Impl;
  Orient2dParams p_;
  std::vector<cv::Mat> kernels_;
  int basis_size_ = 0;
  double basis_error_ = 0.0;
  std::unique_ptr<Impl> impl_;
};

namespace detail {
/// Tests: false forces the portable loops instead of the AVX2 + FMA kernels (process-wide).
void useSimd(bool enabled);
}  // namespace detail

/// One-shot convenience wrapper.
OrientMap computeOrientMap(const cv::Mat& grey, const cv::Mat& mask, const Orient2dParams& p = {});

}  // namespace hairgraph
