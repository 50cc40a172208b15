// Image files: 8-bit PNG and JPEG with libpng/libjpeg, everything else through the
// OpenImageIO module (image_codecs.h); cv::Mat in OpenCV's BGR order.
#include "hairgraph/image.h"

#include "hairgraph/fs.h"
#include "hairgraph/node.h"
#include "image_codecs.h"
#include "path_util.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>

namespace hairgraph {

namespace {

// Converts n interleaved channels to OpenCV's order: RGB -> BGR, RGBA -> BGRA.
void toBgr(cv::Mat& m) {
  if (m.channels() == 3)
    cv::cvtColor(m, m, cv::COLOR_RGB2BGR);
  else if (m.channels() == 4)
    cv::cvtColor(m, m, cv::COLOR_RGBA2BGRA);
}

}  // namespace

cv::Mat readImage(const std::string& path) {
  cv::Mat m;
  if (detail::readPngNative(path, m) != detail::Native::Done &&
      detail::readJpegNative(path, m) != detail::Native::Done)
    m = detail::oiioRead(path);
  toBgr(m);
  return m;
}

cv::Mat readImageBgr(const std::string& path) {
  cv::Mat m = readImage(path);
  if (m.depth() != CV_8U) {
    cv::Mat t;
    m.convertTo(t, CV_8U, 255.0);
    m = t;
  }
  if (m.channels() == 1)
    cv::cvtColor(m, m, cv::COLOR_GRAY2BGR);
  else if (m.channels() == 2) {
    cv::Mat c0;
    cv::extractChannel(m, c0, 0);
    cv::cvtColor(c0, m, cv::COLOR_GRAY2BGR);
  } else if (m.channels() == 4)
    cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  return m;
}

cv::Mat readMask(const std::string& path) {
  cv::Mat m = readImage(path);
  cv::Mat grey;
  if (m.channels() == 1) {
    grey = m;
  } else if (m.channels() >= 3) {
    // A colour mask: hair where any colour channel is bright.
    std::vector<cv::Mat> ch;
    cv::split(m, ch);
    grey = ch[0].clone();
    for (size_t c = 1; c < 3; ++c) cv::max(grey, ch[c], grey);
  } else {
    cv::extractChannel(m, grey, 0);
  }
  if (grey.depth() != CV_8U) {
    cv::Mat t;
    grey.convertTo(t, CV_8U, 255.0);
    grey = t;
  }
  cv::Mat out;
  cv::threshold(grey, out, 127.5, 255, cv::THRESH_BINARY);
  return out;
}

namespace {

void write(const std::string& path, const cv::Mat& img, bool picture) {
  if (img.empty()) throw Error(path + ": refusing to write an empty image");
  const std::string ext = detail::lowerExt(path);
  if (ext.empty()) throw Error(path + ": no file extension to choose the image format");
  cv::Mat m = img;
  if (m.depth() != CV_8U && m.depth() != CV_32F) {
    cv::Mat t;
    if (m.depth() == CV_64F || m.depth() == CV_16F)
      m.convertTo(t, CV_32F);
    else
      m.convertTo(t, CV_8U);
    m = t;
  }
  // Never convert in place: m may share the caller's pixels.
  cv::Mat rgb;
  if (m.channels() == 3)
    cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
  else if (m.channels() == 4)
    cv::cvtColor(m, rgb, cv::COLOR_BGRA2RGBA);
  else
    rgb = m.isContinuous() ? m : m.clone();
  m = rgb;
  writeAtomic(path, [&](const std::string& tmp) {
    if (ext == "png" && m.depth() == CV_8U && m.channels() != 2)
      detail::writePngNative(tmp, m, picture);
    else
      detail::oiioWrite(path, tmp, ext, m);
  });
}

}  // namespace

void writeImage(const std::string& path, const cv::Mat& img) { write(path, img, false); }
void writePicture(const std::string& path, const cv::Mat& img) { write(path, img, true); }

cv::Size imageSize(const std::string& path) {
  int w = 0, h = 0;
  if (detail::nativeImageSize(path, w, h)) return {w, h};
  return detail::oiioSize(path);
}

}  // namespace hairgraph
