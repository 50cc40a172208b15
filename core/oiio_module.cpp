// libhairgraph_oiio.so: the image formats core does not read or write itself, through
// OpenImageIO. Core loads it with dlopen on the first such file (image_codecs.h): linking
// OpenImageIO into core made every plugin process bind its ~260 shared libraries (0.2-0.4 s)
// before the first node could run, for the PNG, JPEG and EXR files the pipeline uses.
#include "image_codecs.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <opencv2/imgproc.hpp>

namespace {

namespace OIIO = OIIO_NAMESPACE;

bool isFloatType(OIIO::TypeDesc t) {
  return t.basetype == OIIO::TypeDesc::FLOAT || t.basetype == OIIO::TypeDesc::HALF ||
         t.basetype == OIIO::TypeDesc::DOUBLE;
}

bool readImpl(const std::string& path, cv::Mat& out, std::string& err) {
  // Read through ImageInput, not ImageBuf(path): that goes through OpenImageIO's shared
  // ImageCache, which keeps a file's header by name, so a long-lived process (the studio)
  // reading a rewritten file of another size decoded it into a buffer of the old size.
  auto in = OIIO::ImageInput::open(path);
  if (!in) return err = "cannot read image: " + OIIO::geterror(), false;
  const OIIO::ImageSpec spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    return err = "image has no pixels", false;
  const bool fl = isFloatType(spec.format);
  const OIIO::TypeDesc want = fl ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
  const int nc = spec.nchannels;
  const int keep = fl ? nc : (nc >= 3 ? 3 : 1);  // 8-bit: grey or RGB, alpha dropped
  const int type = fl ? CV_32FC(keep) : CV_8UC(keep);
  cv::Mat m(spec.height, spec.width, type);
  if (!in->read_image(0, 0, 0, keep, want, m.data) || in->has_error())
    return err = "cannot decode image: " + in->geterror(), false;
  in->close();

  const int orientation = spec.get_int_attribute("Orientation", 1);
  if (orientation != 1) {
    OIIO::ImageSpec stored(spec.width, spec.height, keep, want);
    stored.attribute("Orientation", orientation);
    const OIIO::ImageBuf wrapped(stored, m.data);  // wraps m's pixels, no copy
    const OIIO::ImageBuf r = OIIO::ImageBufAlgo::reorient(wrapped);
    if (r.has_error()) return err = "cannot apply EXIF orientation: " + r.geterror(), false;
    cv::Mat o(r.spec().height, r.spec().width, type);
    if (!r.get_pixels(r.roi(), want, o.data))
      return err = "cannot apply EXIF orientation: " + r.geterror(), false;
    m = o;
  }
  out = m;
  return true;
}

bool writeImpl(const std::string& tmp, const std::string& ext, const cv::Mat& m, std::string& err) {
  const OIIO::TypeDesc mtype = m.depth() == CV_8U ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
  OIIO::TypeDesc ftype = mtype;
  if (ext == "png" || ext == "jpg" || ext == "jpeg") ftype = OIIO::TypeDesc::UINT8;
  if (ext == "exr") ftype = OIIO::TypeDesc::FLOAT;
  // The file name is a temporary one: the writer is chosen by the real name's extension.
  auto out = OIIO::ImageOutput::create(ext);
  if (!out) return err = "no image writer for '." + ext + "': " + OIIO::geterror(), false;
  OIIO::ImageSpec spec(m.cols, m.rows, m.channels(), ftype);
  if (ext == "jpg" || ext == "jpeg") spec.attribute("Compression", "jpeg:95");
  if (ext == "exr") spec.attribute("compression", "zip");
  if (!out->open(tmp, spec)) return err = "cannot open for writing: " + out->geterror(), false;
  if (!out->write_image(mtype, m.data)) return err = "write failed: " + out->geterror(), false;
  if (!out->close()) return err = "close failed: " + out->geterror(), false;
  return true;
}

bool sizeImpl(const std::string& path, int& w, int& h, std::string& err) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return err = "cannot read image: " + OIIO::geterror(), false;
  const OIIO::ImageSpec& spec = in->spec();
  w = spec.width, h = spec.height;
  const int orient = spec.get_int_attribute("Orientation", 1);
  if (orient >= 5 && orient <= 8) std::swap(w, h);
  if (w <= 0 || h <= 0) return err = "image has no pixels", false;
  return true;
}

// Exceptions must not cross the C entry points.
template <class F>
bool guarded(std::string* err, F f) {
  try {
    return f();
  } catch (const std::exception& e) {
    *err = e.what();
    return false;
  }
}

}  // namespace

extern "C" __attribute__((visibility("default"))) bool hairgraph_oiio_read(const char* path,
                                                                           cv::Mat* out,
                                                                           std::string* err) {
  return guarded(err, [&] { return readImpl(path, *out, *err); });
}

extern "C" __attribute__((visibility("default"))) bool hairgraph_oiio_write(const char* tmp,
                                                                            const char* ext,
                                                                            const cv::Mat* m,
                                                                            std::string* err) {
  return guarded(err, [&] { return writeImpl(tmp, ext, *m, *err); });
}

extern "C" __attribute__((visibility("default"))) bool hairgraph_oiio_size(const char* path, int* w,
                                                                           int* h,
                                                                           std::string* err) {
  return guarded(err, [&] { return sizeImpl(path, *w, *h, *err); });
}
