/// @file lab.h
/// @brief BGR (8-bit) -> CIE Lab (float), the same numbers as OpenCV's
/// `cvtColor(bgr / 255 as CV_32F, COLOR_BGR2Lab)` without OpenCV's table set-up.
///
/// OpenCV converts float sRGB to Lab by trilinear interpolation (integer weights) in a
/// 33^3 lattice of Lab values; its first Lab conversion in a process builds that lattice and
/// a dozen other colour tables with software floating point (~1.3 G instructions, 0.1-0.2 s,
/// on a re-segmenting rerun's critical path). This builds only that lattice, from the same
/// cv::softfloat operations (0.37 G instructions for a process's first conversion against
/// cvtColor's 1.36 G, callgrind of a one-pixel conversion; over both cores), and
/// interpolates as OpenCV does: every one of the 2^24 8-bit colours gives OpenCV's value bit
/// for bit (`Lab.EveryEightBitColourIsOpenCvs`).
#pragma once

#include <opencv2/core.hpp>

namespace hairgraph {

/// `bgr` CV_8UC3 -> CV_32FC3 Lab (L 0..100, a and b about -128..127), OpenCV's values.
cv::Mat bgrToLab(const cv::Mat& bgr);

}  // namespace hairgraph
