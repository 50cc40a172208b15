// The photo header reader behind readPhotoSize (capture.h), with a C entry point: the
// runtime library finds it with dlsym, so that it need not link OpenImageIO itself.
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <string>
#include <utility>

namespace {

void say(char* why, size_t n, const std::string& text) {
  if (n) std::snprintf(why, n, "%s", text.c_str());
}

}  // namespace

/// 1 and the displayed size, or 0 and a message naming the file.
extern "C" __attribute__((visibility("default"))) int hairgraph_photo_size(const char* path,
                                                                           int* width, int* height,
                                                                           char* why,
                                                                           size_t why_size) {
  try {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
      std::string e = OIIO::geterror();
      say(why, why_size, std::string("cannot read photo ") + path + (e.empty() ? "" : ": " + e));
      return 0;
    }
    const OIIO::ImageSpec& spec = in->spec();
    int w = spec.width, h = spec.height;
    int orientation = spec.get_int_attribute("Orientation", 1);
    in->close();
    if (w <= 0 || h <= 0) {
      say(why, why_size, std::string("photo ") + path + " has no pixels");
      return 0;
    }
    if (orientation >= 5 && orientation <= 8) std::swap(w, h);
    *width = w;
    *height = h;
    return 1;
  } catch (const std::exception& e) {
    say(why, why_size, std::string("cannot read photo ") + path + ": " + e.what());
    return 0;
  }
}
