/// @file image.h
/// @brief Image and mask files: 8-bit PNG and JPEG through libpng/libjpeg, every other format
/// through OpenImageIO (loaded on first use); EXIF orientation applied; writes are atomic
/// (temporary name, then rename).
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace hairgraph {

/// Reads any format OpenImageIO reads (8-bit PNG and JPEG without it, same pixels). Returns
/// CV_8UC1/CV_8UC3 (BGR) for 8-bit files, CV_32FC(n) for float files. EXIF orientation is applied.
/// Throws Error naming the file.
cv::Mat readImage(const std::string& path);
/// Reads an image as 8-bit BGR (CV_8UC3).
cv::Mat readImageBgr(const std::string& path);
/// Reads a mask: CV_8UC1, values 0 or 255 (anything >= 128 counts as hair).
cv::Mat readMask(const std::string& path);
/// Writes PNG/JPEG/EXR/... chosen by extension; 8-bit or float Mats. Atomic.
void writeImage(const std::string& path, const cv::Mat& img);
/// A picture for people (nothing reads it back): as writeImage, but a .png of 8-bit pixels
/// is stored without compression (zlib level 0, no row filter). The same pixels; the zlib
/// work of a 540 x 720 strand overlay falls from 27 ms (level 1, SUB filter) to 1-2 ms (the
/// same zlib through Python, load 9), and its file grows from 0.45 to 1.17 MB.
void writePicture(const std::string& path, const cv::Mat& img);

/// Width and height of an image file without decoding it (throws Error).
cv::Size imageSize(const std::string& path);

}  // namespace hairgraph
