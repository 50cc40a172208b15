// 2D orientation maps: a 2-channel float EXR ("angle", "confidence") and a picture.
#include "hairgraph/orient_map.h"

#include "hairgraph/fs.h"
#include "hairgraph/image.h"
#include "hairgraph/node.h"

#include <OpenImageIO/imageio.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace hairgraph {

namespace OIIO = OIIO_NAMESPACE;

static constexpr const char* kVersionAttr = "hairgraph:orient_map_version";

OrientMap readOrientMap(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw Error(path + ": cannot read orientation map: " + OIIO::geterror());
  const OIIO::ImageSpec spec = in->spec();
  int ia = -1, ic = -1;
  for (int c = 0; c < spec.nchannels; ++c) {
    if (spec.channel_name(c) == "angle") ia = c;
    if (spec.channel_name(c) == "confidence") ic = c;
  }
  if (ia < 0 || ic < 0)
    throw Error(path + ": not an orientation map (needs channels 'angle' and 'confidence')");
  const int version = spec.get_int_attribute(kVersionAttr, 0);
  if (version != 1)
    throw Error(path + ": orientation map version " + std::to_string(version) + " (attribute " +
                kVersionAttr + "), expected 1");
  if (spec.width <= 0 || spec.height <= 0 || spec.depth > 1)
    throw Error(path + ": orientation map has a bad size");
  std::vector<float> all(size_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
    throw Error(path + ": cannot decode orientation map: " + in->geterror());
  OrientMap m;
  m.angle.create(spec.height, spec.width, CV_32F);
  m.confidence.create(spec.height, spec.width, CV_32F);
  const size_t n = size_t(spec.width) * spec.height;
  float* a = m.angle.ptr<float>();
  float* c = m.confidence.ptr<float>();
  for (size_t i = 0; i < n; ++i) {
    a[i] = all[i * spec.nchannels + ia];
    c[i] = all[i * spec.nchannels + ic];
    if (!std::isfinite(a[i]) || !std::isfinite(c[i]))
      throw Error(path + ": orientation map holds non-finite values");
  }
  return m;
}

void writeOrientMap(const std::string& path, const OrientMap& map) {
  if (map.angle.empty() || map.angle.type() != CV_32F || map.confidence.type() != CV_32F ||
      map.angle.size() != map.confidence.size())
    throw Error(path + ": orientation map needs two CV_32F images of one size");
  const int w = map.angle.cols, h = map.angle.rows;
  std::vector<float> all(size_t(w) * h * 2);
  for (int r = 0; r < h; ++r) {
    const float* a = map.angle.ptr<float>(r);
    const float* c = map.confidence.ptr<float>(r);
    for (int x = 0; x < w; ++x) {
      all[(size_t(r) * w + x) * 2] = a[x];
      all[(size_t(r) * w + x) * 2 + 1] = c[x];
    }
  }
  writeAtomic(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create("exr");
    if (!out) throw Error(path + ": no EXR writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(w, h, 2, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"angle", "confidence"};
    spec.attribute(kVersionAttr, 1);
    // RLE: the map is zero outside the hair, so it packs almost as well as zip (1.20 vs
    // 1.14 MB for a 540 x 720 view) and writes 3.5x faster (30 vs 105 ms).
    spec.attribute("compression", "rle");
    if (!out->open(tmp, spec)) throw Error(path + ": cannot open for writing: " + out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, all.data()))
      throw Error(path + ": write failed: " + out->geterror());
    if (!out->close()) throw Error(path + ": close failed: " + out->geterror());
  });
}

void writeOrientPicture(const std::string& png_path, const OrientMap& map, double max_confidence) {
  if (map.angle.empty() || map.angle.size() != map.confidence.size())
    throw Error(png_path + ": empty or inconsistent orientation map");
  double mx = max_confidence;
  if (mx <= 0) {
    std::vector<float> v;
    for (int r = 0; r < map.confidence.rows; ++r) {
      const float* c = map.confidence.ptr<float>(r);
      for (int x = 0; x < map.confidence.cols; ++x)
        if (c[x] > 0) v.push_back(c[x]);
    }
    if (!v.empty()) {
      const size_t k = std::min(v.size() - 1, size_t(0.99 * double(v.size())));
      std::nth_element(v.begin(), v.begin() + long(k), v.end());
      mx = v[k];
    }
    if (mx <= 0) mx = 1;
  }
  cv::Mat hsv(map.angle.size(), CV_32FC3);
  for (int r = 0; r < hsv.rows; ++r) {
    const float* a = map.angle.ptr<float>(r);
    const float* c = map.confidence.ptr<float>(r);
    cv::Vec3f* o = hsv.ptr<cv::Vec3f>(r);
    for (int x = 0; x < hsv.cols; ++x) {
      // Orientation is mod pi: doubling maps it onto the full hue circle.
      double deg = std::fmod(2.0 * a[x] * 180.0 / M_PI, 360.0);
      if (deg < 0) deg += 360.0;
      o[x] = cv::Vec3f(float(deg), 1.f, float(std::clamp(c[x] / mx, 0.0, 1.0)));
    }
  }
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  cv::Mat out;
  bgr.convertTo(out, CV_8UC3, 255.0);
  writeImage(png_path, out);
}

}  // namespace hairgraph
