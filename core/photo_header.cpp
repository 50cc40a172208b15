// The photo header reader behind readPhotoSize (capture.h), with a C entry point: the
// runtime library finds it with dlsym, so that it need not link the image codecs itself.
#include "hairgraph/image.h"

#include <cstdio>
#include <string>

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
    const cv::Size s = hairgraph::imageSize(path);  // the header only; EXIF orientation applied
    if (s.width <= 0 || s.height <= 0) {
      say(why, why_size, std::string("photo ") + path + " has no pixels");
      return 0;
    }
    *width = s.width;
    *height = s.height;
    return 1;
  } catch (const std::exception& e) {
    say(why, why_size, std::string("cannot read photo ") + path + ": " + e.what());
    return 0;
  }
}
