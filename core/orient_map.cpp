// 2D orientation maps: a 2-channel float EXR ("angle", "confidence") and a picture.
#include "hairgraph/orient_map.h"

#include "hairgraph/fs.h"
#include "hairgraph/image.h"
#include "hairgraph/node.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/openexr.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace hairgraph {

static constexpr const char* kVersionAttr = "hairgraph:orient_map_version";

namespace {

// The orientation maps' own form (one scanline part, "angle" and "confidence" at full
// resolution, version 1) through OpenEXR's core C API, which unpacks each decoded line
// into float slices with a plain copy; Imf::InputFile converts an RLE file's floats byte
// by byte from XDR (0.31 G instructions of orient3d's eight reads). The same decoder and
// the same values (ImageCodecs.OrientMapFastReadIsTheLibrarysRead); anything else (other
// channels too), a damaged file included, returns false and goes through Imf::InputFile, whose
// messages the errors keep.
bool readOrientMapFast(const std::string& path, OrientMap& m) {
  exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
  init.error_handler_fn = [](exr_const_context_t, exr_result_t, const char*) {};
  init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
  exr_context_t ctx = nullptr;
  if (exr_start_read(&ctx, path.c_str(), &init) != EXR_ERR_SUCCESS) {
    exr_finish(&ctx);
    return false;
  }
  struct Finish {
    exr_context_t* c;
    ~Finish() { exr_finish(c); }
  } finish{&ctx};
  int parts = 0;
  exr_storage_t storage;
  int32_t version = 0;
  const exr_attr_chlist_t* channels = nullptr;
  exr_attr_box2i_t dw;
  int32_t lines = 0;
  if (exr_get_count(ctx, &parts) != EXR_ERR_SUCCESS || parts != 1 ||
      exr_get_storage(ctx, 0, &storage) != EXR_ERR_SUCCESS || storage != EXR_STORAGE_SCANLINE ||
      exr_attr_get_int(ctx, 0, kVersionAttr, &version) != EXR_ERR_SUCCESS || version != 1 ||
      exr_get_channels(ctx, 0, &channels) != EXR_ERR_SUCCESS || !channels ||
      exr_get_data_window(ctx, 0, &dw) != EXR_ERR_SUCCESS ||
      exr_get_scanlines_per_chunk(ctx, 0, &lines) != EXR_ERR_SUCCESS || lines <= 0)
    return false;
  bool angle = false, confidence = false;
  for (int c = 0; c < channels->num_channels; ++c) {
    const exr_attr_chlist_entry_t& e = channels->entries[c];
    if (e.x_sampling != 1 || e.y_sampling != 1) return false;
    const std::string name(e.name.str, size_t(e.name.length));
    angle |= name == "angle";
    confidence |= name == "confidence";
  }
  if (!angle || !confidence || channels->num_channels != 2) return false;
  const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
  if (w <= 0 || h <= 0) return false;
  m.angle.create(h, w, CV_32F);
  m.confidence.create(h, w, CV_32F);
  exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
  bool ok = true;
  for (int y = dw.min.y; ok && y <= dw.max.y; y += lines) {
    exr_chunk_info_t chunk;
    ok = exr_read_scanline_chunk_info(ctx, 0, y, &chunk) == EXR_ERR_SUCCESS;
    if (!ok) break;
    ok = (y == dw.min.y ? exr_decoding_initialize(ctx, 0, &chunk, &dec)
                        : exr_decoding_update(ctx, 0, &chunk, &dec)) == EXR_ERR_SUCCESS;
    if (!ok) break;
    const int row = chunk.start_y - dw.min.y;
    if (row < 0 || row + chunk.height > h) {
      ok = false;
      break;
    }
    for (int c = 0; c < dec.channel_count; ++c) {
      exr_coding_channel_info_t& ch = dec.channels[c];
      const std::string name(ch.channel_name);
      cv::Mat* dst = name == "angle" ? &m.angle : name == "confidence" ? &m.confidence : nullptr;
      ch.user_bytes_per_element = 4;
      ch.user_data_type = EXR_PIXEL_FLOAT;
      ch.user_pixel_stride = 4;
      ch.user_line_stride = int32_t(4 * w);
      if (!dst) {
        ok = false;
        break;
      }
      ch.decode_to_ptr = dst->ptr<uint8_t>(row);
    }
    if (y == dw.min.y) ok = exr_decoding_choose_default_routines(ctx, 0, &dec) == EXR_ERR_SUCCESS;
    ok = ok && exr_decoding_run(ctx, 0, &dec) == EXR_ERR_SUCCESS;
  }
  exr_decoding_destroy(ctx, &dec);
  return ok;
}

}  // namespace

// OpenEXR directly (not OpenImageIO, which core no longer links: image_codecs.h). The file
// form is unchanged: channels "angle" and "confidence" (float; half is read too), the int
// attribute hairgraph:orient_map_version = 1, no compression (RLE before orient2d version 2).
OrientMap readOrientMap(const std::string& path) {
  OrientMap fast;
  if (readOrientMapFast(path, fast)) {
    const size_t n = fast.angle.total();
    const float* a = fast.angle.ptr<float>();
    const float* c = fast.confidence.ptr<float>();
    for (size_t i = 0; i < n; ++i)
      if (!std::isfinite(a[i]) || !std::isfinite(c[i]))
        throw Error(path + ": orientation map holds non-finite values");
    return fast;
  }
  return detail::readOrientMapImf(path);
}

OrientMap detail::readOrientMapImf(const std::string& path) {
  try {
    Imf::InputFile in(path.c_str());
    const Imf::Header& h = in.header();
    const Imf::ChannelList& ch = h.channels();
    if (!ch.findChannel("angle") || !ch.findChannel("confidence"))
      throw Error(path + ": not an orientation map (needs channels 'angle' and 'confidence')");
    const auto* v = h.findTypedAttribute<Imf::IntAttribute>(kVersionAttr);
    const int version = v ? v->value() : 0;
    if (version != 1)
      throw Error(path + ": orientation map version " + std::to_string(version) + " (attribute " +
                  kVersionAttr + "), expected 1");
    const Imath::Box2i dw = h.dataWindow();
    const int w = dw.max.x - dw.min.x + 1, hgt = dw.max.y - dw.min.y + 1;
    if (w <= 0 || hgt <= 0) throw Error(path + ": orientation map has a bad size");
    OrientMap m;
    m.angle.create(hgt, w, CV_32F);
    m.confidence.create(hgt, w, CV_32F);
    // Slices are addressed from the data window's origin.
    const size_t xs = sizeof(float), ys = sizeof(float) * size_t(w);
    const ptrdiff_t origin =
        ptrdiff_t(dw.min.x) * ptrdiff_t(xs) + ptrdiff_t(dw.min.y) * ptrdiff_t(ys);
    Imf::FrameBuffer fb;
    fb.insert("angle",
              Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(m.angle.data) - origin, xs, ys));
    fb.insert("confidence",
              Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(m.confidence.data) - origin, xs, ys));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    const size_t n = size_t(w) * size_t(hgt);
    const float* a = m.angle.ptr<float>();
    const float* c = m.confidence.ptr<float>();
    for (size_t i = 0; i < n; ++i)
      if (!std::isfinite(a[i]) || !std::isfinite(c[i]))
        throw Error(path + ": orientation map holds non-finite values");
    return m;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read orientation map: " + e.what());
  }
}

void writeOrientMap(const std::string& path, const OrientMap& map) {
  if (map.angle.empty() || map.angle.type() != CV_32F || map.confidence.type() != CV_32F ||
      map.angle.size() != map.confidence.size())
    throw Error(path + ": orientation map needs two CV_32F images of one size");
  const int w = map.angle.cols, h = map.angle.rows;
  const cv::Mat a = map.angle.isContinuous() ? map.angle : map.angle.clone();
  const cv::Mat c = map.confidence.isContinuous() ? map.confidence : map.confidence.clone();
  writeAtomic(path, [&](const std::string& tmp) {
    try {
      Imf::Header header(w, h);
      header.channels().insert("angle", Imf::Channel(Imf::FLOAT));
      header.channels().insert("confidence", Imf::Channel(Imf::FLOAT));
      header.insert(kVersionAttr, Imf::IntAttribute(1));
      // Uncompressed: orient3d reads all eight maps again whenever one view's strokes
      // change, and OpenEXR decodes RLE byte by byte (47 M instructions a 540 x 720 map,
      // against 6 M for the plain floats: 0.37 G of orient3d's 1.78 G in that rerun), for
      // 3.12 MB a 540 x 720 view instead of RLE's 1.1-1.2 MB (zip packs no better and writes
      // 3.5x slower than RLE).
      header.compression() = Imf::NO_COMPRESSION;
      Imf::OutputFile out(tmp.c_str(), header);
      const size_t xs = sizeof(float), ys = sizeof(float) * size_t(w);
      Imf::FrameBuffer fb;
      fb.insert(
          "angle",
          Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(a.data)), xs, ys));
      fb.insert(
          "confidence",
          Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(c.data)), xs, ys));
      out.setFrameBuffer(fb);
      out.writePixels(h);
    } catch (const std::exception& e) {
      throw Error(path + ": cannot write orientation map: " + e.what());
    }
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
