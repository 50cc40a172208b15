#pragma once
/// @file blur.h
/// @brief The algorithm of the worked example in docs/plugins.md: a Gaussian blur, kept
/// inside a mask.

#include <opencv2/core.hpp>

namespace hairgraph {

/// `image` blurred by a Gaussian of `sigma` pixels. Where `mask` is not empty, pixels
/// outside it (mask 0) keep their value. Throws Error if the mask's size is not the image's.
cv::Mat blurInside(const cv::Mat& image, const cv::Mat& mask, double sigma);

}  // namespace hairgraph
