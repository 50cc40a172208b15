// PNG and JPEG without OpenImageIO (see image_codecs.h), and the loader of the module that
// handles every other image file.
#include "image_codecs.h"

#include "core_module.h"
#include "hairgraph/node.h"

#include <jpeglib.h>
// After jpeglib.h, which it needs.
#include <jerror.h>
#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <vector>

namespace hairgraph::detail {

namespace {

struct FileCloser {
  void operator()(FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<FILE, FileCloser>;

File openOrThrow(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) throw Error(path + ": cannot read image: " + std::strerror(errno));
  return f;
}

// The first bytes of a file (fewer if it is shorter).
std::string head(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string b(n, '\0');
  in.read(b.data(), std::streamsize(n));
  b.resize(size_t(in.gcount()));
  return b;
}

const unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

bool isPng(const std::string& h) {
  return h.size() >= 8 && std::memcmp(h.data(), kPngSignature, 8) == 0;
}
bool isJpeg(const std::string& h) {
  return h.size() >= 3 && (unsigned char)h[0] == 0xff && (unsigned char)h[1] == 0xd8 &&
         (unsigned char)h[2] == 0xff;
}

// ---- PNG ------------------------------------------------------------------------------

// libpng reports errors by longjmp; the functions that set the jump point hold no C++
// objects, and the message is kept here for the caller to throw.
struct PngState {
  png_structp png = nullptr;
  png_infop info = nullptr;
  char message[256] = "";
  bool writing = false;
  ~PngState() {
    if (writing)
      png_destroy_write_struct(&png, &info);
    else
      png_destroy_read_struct(&png, &info, nullptr);
  }
};

void pngError(png_structp png, png_const_charp msg) {
  auto* s = static_cast<PngState*>(png_get_error_ptr(png));
  std::snprintf(s->message, sizeof s->message, "%s", msg ? msg : "libpng error");
  std::longjmp(png_jmpbuf(png), 1);
}
void pngWarning(png_structp, png_const_charp) {}

struct PngHeader {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0, interlace = 0;
  bool trns = false;
};

bool pngReadHeader(PngState& s, FILE* f, PngHeader& h) {
  if (setjmp(png_jmpbuf(s.png))) return false;
  png_init_io(s.png, f);
  png_read_info(s.png, s.info);
  png_get_IHDR(s.png, s.info, &h.width, &h.height, &h.bit_depth, &h.color_type, &h.interlace,
               nullptr, nullptr);
  h.trns = png_get_valid(s.png, s.info, PNG_INFO_tRNS) != 0;
  return true;
}

bool pngReadRows(PngState& s, png_bytepp rows) {
  if (setjmp(png_jmpbuf(s.png))) return false;
  png_read_image(s.png, rows);
  png_read_end(s.png, nullptr);
  return true;
}

bool pngWrite(PngState& s, FILE* f, int w, int h, int color_type, png_bytepp rows, bool stored) {
  if (setjmp(png_jmpbuf(s.png))) return false;
  png_init_io(s.png, f);
  // What OpenImageIO's PNG writer did with the attributes core gave it: zlib level 1 with
  // the SUB filter encodes a 540 x 720 photo-like picture about 3x faster than level 6 with
  // adaptive filters, for ~35 % more bytes; the oFFs chunk is its image origin. Stored
  // (level 0, no filter: pictures for people) is a copy with two checksums.
  png_set_compression_level(s.png, stored ? 0 : 1);
  png_set_filter(s.png, 0, stored ? PNG_FILTER_NONE : PNG_FILTER_SUB);
  png_set_IHDR(s.png, s.info, png_uint_32(w), png_uint_32(h), 8, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_oFFs(s.png, s.info, 0, 0, PNG_OFFSET_PIXEL);
  png_write_info(s.png, s.info);
  for (int r = 0; r < h; ++r) png_write_row(s.png, rows[r]);
  png_write_end(s.png, s.info);
  return true;
}

// ---- JPEG -----------------------------------------------------------------------------

struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = "";
};

void jpegErrorExit(j_common_ptr c) {
  auto* e = reinterpret_cast<JpegError*>(c->err);
  (*c->err->format_message)(c, e->message);
  std::longjmp(e->jump, 1);
}
void jpegMessage(j_common_ptr) {}
// libjpeg only warns when the data stops early, and fills the rest of the photo with grey:
// for us that is a damaged file.
void jpegEmit(j_common_ptr c, int level) {
  if (level >= 0) return;  // trace messages
  auto* e = reinterpret_cast<JpegError*>(c->err);
  const int code = c->err->msg_code;
  if ((code == JWRN_JPEG_EOF || code == JWRN_HIT_MARKER) && !e->message[0])
    (*c->err->format_message)(c, e->message);
}

struct JpegInfo {
  int width = 0, height = 0, components = 0;
  int orientation = 1;
};

unsigned get16(const unsigned char* p, bool big) {
  return big ? (unsigned(p[0]) << 8 | p[1]) : (unsigned(p[1]) << 8 | p[0]);
}
unsigned get32(const unsigned char* p, bool big) {
  return big ? (get16(p, true) << 16 | get16(p + 2, true))
             : (get16(p + 2, false) << 16 | get16(p, false));
}

// Orientation (tag 0x0112 of IFD0) of an Exif APP1 payload after "Exif\0\0"; 1 if absent.
int exifOrientation(const unsigned char* t, size_t n) {
  if (n < 8) return 1;
  bool big;
  if (t[0] == 'M' && t[1] == 'M')
    big = true;
  else if (t[0] == 'I' && t[1] == 'I')
    big = false;
  else
    return 1;
  const size_t ifd = get32(t + 4, big);
  if (ifd + 2 > n) return 1;
  const unsigned count = get16(t + ifd, big);
  for (unsigned i = 0; i < count; ++i) {
    const size_t e = ifd + 2 + size_t(i) * 12;
    if (e + 12 > n) break;
    if (get16(t + e, big) == 0x0112) return int(get16(t + e + 8, big));
  }
  return 1;
}

// Walks the markers up to the first scan: frame size, components, EXIF orientation.
bool jpegScan(const std::string& path, JpegInfo& info) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[4];
  if (!in.read(reinterpret_cast<char*>(b), 2) || b[0] != 0xff || b[1] != 0xd8) return false;
  bool frame = false;
  while (in.read(reinterpret_cast<char*>(b), 2)) {
    if (b[0] != 0xff) return false;
    unsigned marker = b[1];
    while (marker == 0xff) {  // fill bytes
      if (!in.read(reinterpret_cast<char*>(b + 1), 1)) return false;
      marker = b[1];
    }
    if (marker == 0xd8 || (marker >= 0xd0 && marker <= 0xd7) || marker == 0x01) continue;
    if (marker == 0xda || marker == 0xd9) break;  // start of scan / end of image
    if (!in.read(reinterpret_cast<char*>(b), 2)) return false;
    const unsigned len = get16(b, true);
    if (len < 2) return false;
    std::vector<unsigned char> seg(len - 2);
    if (!in.read(reinterpret_cast<char*>(seg.data()), std::streamsize(seg.size()))) return false;
    const bool sof =
        marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (sof && seg.size() >= 6 && !frame) {
      info.height = int(get16(seg.data() + 1, true));
      info.width = int(get16(seg.data() + 3, true));
      info.components = seg[5];
      frame = true;
    } else if (marker == 0xe1 && seg.size() > 6 && std::memcmp(seg.data(), "Exif\0\0", 6) == 0) {
      info.orientation = exifOrientation(seg.data() + 6, seg.size() - 6);
    }
  }
  return frame && info.width > 0 && info.height > 0;
}

bool jpegDecode(jpeg_decompress_struct& c, JpegError& err, FILE* f, cv::Mat& out, int components) {
  if (setjmp(err.jump)) return false;
  jpeg_create_decompress(&c);
  jpeg_stdio_src(&c, f);
  jpeg_read_header(&c, TRUE);
  c.out_color_space = components == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_start_decompress(&c);
  if (int(c.output_width) != out.cols || int(c.output_height) != out.rows ||
      int(c.output_components) != out.channels()) {
    std::snprintf(err.message, sizeof err.message, "frame header and decoder disagree");
    return false;
  }
  while (c.output_scanline < c.output_height) {
    JSAMPROW row = out.ptr<unsigned char>(int(c.output_scanline));
    jpeg_read_scanlines(&c, &row, 1);
  }
  jpeg_finish_decompress(&c);
  return !err.message[0];
}

// ---- the OpenImageIO module -------------------------------------------------------------

struct Module {
  bool (*read)(const char*, cv::Mat*, std::string*) = nullptr;
  bool (*write)(const char*, const char*, const cv::Mat*, std::string*) = nullptr;
  bool (*size)(const char*, int*, int*, std::string*) = nullptr;
};

const Module& oiioModule() {
  static const Module m = [] {
    const std::string file = "libhairgraph_oiio.so";
    void* h = coreModule(file, "OpenImageIO, for image formats other than 8-bit PNG and JPEG");
    Module r;
    r.read = reinterpret_cast<decltype(r.read)>(coreModuleSymbol(h, file, "hairgraph_oiio_read"));
    r.write =
        reinterpret_cast<decltype(r.write)>(coreModuleSymbol(h, file, "hairgraph_oiio_write"));
    r.size = reinterpret_cast<decltype(r.size)>(coreModuleSymbol(h, file, "hairgraph_oiio_size"));
    return r;
  }();
  return m;
}

}  // namespace

Native readPngNative(const std::string& path, cv::Mat& rgb) {
  File f = openOrThrow(path);
  unsigned char sig[8];
  if (std::fread(sig, 1, 8, f.get()) != 8 || std::memcmp(sig, kPngSignature, 8) != 0)
    return Native::Foreign;
  PngState s;
  s.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &s, pngError, pngWarning);
  if (!s.png) throw Error(path + ": cannot read PNG: out of memory");
  s.info = png_create_info_struct(s.png);
  if (!s.info) throw Error(path + ": cannot read PNG: out of memory");
  png_set_sig_bytes(s.png, 8);
  PngHeader h;
  if (!pngReadHeader(s, f.get(), h)) throw Error(path + ": cannot read PNG: " + s.message);
  int nc = 0;
  switch (h.color_type) {
    case PNG_COLOR_TYPE_GRAY:
      nc = 1;
      break;
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      nc = 2;
      break;
    case PNG_COLOR_TYPE_RGB:
      nc = 3;
      break;
    case PNG_COLOR_TYPE_RGB_ALPHA:
      nc = 4;
      break;
    default:
      return Native::Foreign;  // palette
  }
  if (h.bit_depth != 8 || h.interlace != PNG_INTERLACE_NONE || h.trns || h.width == 0 ||
      h.height == 0 || h.width > 1u << 16 || h.height > 1u << 16)
    return Native::Foreign;
  cv::Mat m(int(h.height), int(h.width), CV_8UC(nc));
  std::vector<png_bytep> rows(h.height);
  for (int r = 0; r < m.rows; ++r) rows[size_t(r)] = m.ptr<unsigned char>(r);
  if (!pngReadRows(s, rows.data())) throw Error(path + ": cannot decode PNG: " + s.message);
  if (nc == 2 || nc == 4) {
    // OpenImageIO premultiplies colour by alpha; with every alpha at 255 that changes nothing
    // and dropping alpha is the same. Translucent pixels go to OpenImageIO.
    cv::Mat alpha;
    cv::extractChannel(m, alpha, nc - 1);
    double lo = 0;
    cv::minMaxLoc(alpha, &lo);
    if (lo < 255) return Native::Foreign;
    cv::Mat colour;
    if (nc == 2)
      cv::extractChannel(m, colour, 0);
    else {
      colour.create(m.size(), CV_8UC3);
      const int from_to[] = {0, 0, 1, 1, 2, 2};
      cv::mixChannels(&m, 1, &colour, 1, from_to, 3);
    }
    m = colour;
  }
  rgb = m;
  return Native::Done;
}

Native readJpegNative(const std::string& path, cv::Mat& rgb) {
  JpegInfo info;
  if (!isJpeg(head(path, 3)) || !jpegScan(path, info)) return Native::Foreign;
  if (info.orientation != 1 || (info.components != 1 && info.components != 3))
    return Native::Foreign;
  File f = openOrThrow(path);
  cv::Mat m(info.height, info.width, CV_8UC(info.components));
  jpeg_decompress_struct c{};
  JpegError err{};
  c.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpegErrorExit;
  err.mgr.output_message = jpegMessage;
  err.mgr.emit_message = jpegEmit;
  const bool ok = jpegDecode(c, err, f.get(), m, info.components);
  jpeg_destroy_decompress(&c);
  if (!ok) throw Error(path + ": cannot decode JPEG (cut off or damaged?): " + err.message);
  rgb = m;
  return Native::Done;
}

void writePngNative(const std::string& path, const cv::Mat& rgb, bool stored) {
  CV_Assert(rgb.depth() == CV_8U &&
            (rgb.channels() == 1 || rgb.channels() == 3 || rgb.channels() == 4));
  const int color_type = rgb.channels() == 1   ? PNG_COLOR_TYPE_GRAY
                         : rgb.channels() == 3 ? PNG_COLOR_TYPE_RGB
                                               : PNG_COLOR_TYPE_RGB_ALPHA;
  File f(std::fopen(path.c_str(), "wb"));
  if (!f) throw Error(path + ": cannot open for writing: " + std::strerror(errno));
  PngState s;
  s.writing = true;
  s.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &s, pngError, pngWarning);
  if (!s.png) throw Error(path + ": cannot write PNG: out of memory");
  s.info = png_create_info_struct(s.png);
  if (!s.info) throw Error(path + ": cannot write PNG: out of memory");
  std::vector<png_bytep> rows(size_t(rgb.rows));
  for (int r = 0; r < rgb.rows; ++r) rows[size_t(r)] = const_cast<png_bytep>(rgb.ptr<uchar>(r));
  if (!pngWrite(s, f.get(), rgb.cols, rgb.rows, color_type, rows.data(), stored))
    throw Error(path + ": write failed: " + s.message);
  FILE* raw = f.release();
  if (std::fclose(raw) != 0) throw Error(path + ": close failed: " + std::strerror(errno));
}

bool nativeImageSize(const std::string& path, int& w, int& h) {
  const std::string b = head(path, 24);
  if (isPng(b)) {
    if (b.size() < 24 || b.compare(12, 4, "IHDR") != 0) return false;
    const auto* p = reinterpret_cast<const unsigned char*>(b.data());
    w = int(get32(p + 16, true)), h = int(get32(p + 20, true));
    return w > 0 && h > 0;
  }
  JpegInfo info;
  if (!isJpeg(b) || !jpegScan(path, info) || info.orientation != 1) return false;
  w = info.width, h = info.height;
  return true;
}

cv::Mat oiioRead(const std::string& path) {
  const Module& m = oiioModule();
  cv::Mat out;
  std::string err;
  if (!m.read(path.c_str(), &out, &err)) throw Error(path + ": " + err);
  return out;
}

void oiioWrite(const std::string& path, const std::string& tmp, const std::string& ext,
               const cv::Mat& rgb) {
  const Module& m = oiioModule();
  std::string err;
  if (!m.write(tmp.c_str(), ext.c_str(), &rgb, &err)) throw Error(path + ": " + err);
}

cv::Size oiioSize(const std::string& path) {
  const Module& m = oiioModule();
  int w = 0, h = 0;
  std::string err;
  if (!m.size(path.c_str(), &w, &h, &err)) throw Error(path + ": " + err);
  return {w, h};
}

}  // namespace hairgraph::detail
