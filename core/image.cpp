// Image files through OpenImageIO; cv::Mat in OpenCV's BGR order.
#include "hairgraph/image.h"

#include "hairgraph/fs.h"
#include "hairgraph/node.h"
#include "path_util.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>

namespace hairgraph {

namespace OIIO = OIIO_NAMESPACE;

namespace {

bool isFloatType(OIIO::TypeDesc t) {
  return t.basetype == OIIO::TypeDesc::FLOAT || t.basetype == OIIO::TypeDesc::HALF ||
         t.basetype == OIIO::TypeDesc::DOUBLE;
}

// Converts n interleaved channels to OpenCV's order: RGB -> BGR, RGBA -> BGRA.
void toBgr(cv::Mat& m) {
  if (m.channels() == 3)
    cv::cvtColor(m, m, cv::COLOR_RGB2BGR);
  else if (m.channels() == 4)
    cv::cvtColor(m, m, cv::COLOR_RGBA2BGRA);
}

}  // namespace

cv::Mat readImage(const std::string& path) {
  // Read through ImageInput, not ImageBuf(path): that goes through OpenImageIO's shared
  // ImageCache, which keeps a file's header by name, so a long-lived process (the studio)
  // reading a rewritten file of another size decoded it into a buffer of the old size.
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw Error(path + ": cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw Error(path + ": image has no pixels");
  const bool fl = isFloatType(spec.format);
  const OIIO::TypeDesc want = fl ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
  const int nc = spec.nchannels;
  const int keep = fl ? nc : (nc >= 3 ? 3 : 1);  // 8-bit: grey or BGR, alpha dropped
  const int type = fl ? CV_32FC(keep) : CV_8UC(keep);
  cv::Mat m(spec.height, spec.width, type);
  if (!in->read_image(0, 0, 0, keep, want, m.data) || in->has_error())
    throw Error(path + ": cannot decode image: " + in->geterror());
  in->close();

  const int orientation = spec.get_int_attribute("Orientation", 1);
  if (orientation != 1) {
    OIIO::ImageSpec stored(spec.width, spec.height, keep, want);
    stored.attribute("Orientation", orientation);
    const OIIO::ImageBuf wrapped(stored, m.data);  // wraps m's pixels, no copy
    const OIIO::ImageBuf r = OIIO::ImageBufAlgo::reorient(wrapped);
    if (r.has_error()) throw Error(path + ": cannot apply EXIF orientation: " + r.geterror());
    cv::Mat o(r.spec().height, r.spec().width, type);
    if (!r.get_pixels(r.roi(), want, o.data))
      throw Error(path + ": cannot apply EXIF orientation: " + r.geterror());
    m = o;
  }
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

void writeImage(const std::string& path, const cv::Mat& img) {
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
  const OIIO::TypeDesc mtype = m.depth() == CV_8U ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
  OIIO::TypeDesc ftype = mtype;
  if (ext == "png" || ext == "jpg" || ext == "jpeg") ftype = OIIO::TypeDesc::UINT8;
  if (ext == "exr") ftype = OIIO::TypeDesc::FLOAT;
  writeAtomic(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out) throw Error(path + ": no image writer for '." + ext + "': " + OIIO::geterror());
    OIIO::ImageSpec spec(m.cols, m.rows, m.channels(), ftype);
    if (ext == "jpg" || ext == "jpeg") spec.attribute("Compression", "jpeg:95");
    if (ext == "png") {
      // zlib level 1 with the SUB row filter encodes a 540 x 720 photo-like picture about
      // 3x faster than OIIO's default (level 6, adaptive filters) for ~35 % more bytes;
      // the pixels are the same, and every run writes a dozen of these.
      spec.attribute("png:compressionLevel", 1);
      spec.attribute("png:filter", 0x10);  // PNG_FILTER_SUB
    }
    if (ext == "exr") spec.attribute("compression", "zip");
    if (!out->open(tmp, spec)) throw Error(path + ": cannot open for writing: " + out->geterror());
    if (!out->write_image(mtype, m.data)) throw Error(path + ": write failed: " + out->geterror());
    if (!out->close()) throw Error(path + ": close failed: " + out->geterror());
  });
}

cv::Size imageSize(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw Error(path + ": cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  int w = spec.width, h = spec.height;
  const int orient = spec.get_int_attribute("Orientation", 1);
  if (orient >= 5 && orient <= 8) std::swap(w, h);
  return {w, h};
}

}  // namespace hairgraph
