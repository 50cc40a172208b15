/// @file image_codecs.h
/// @brief Core's own PNG and JPEG codecs (libpng, libjpeg) and the OpenImageIO module for
/// every other file (private to core).
///
/// The pipeline's files are 8-bit PNG (masks, photos, pictures) and JPEG photos; reading and
/// writing them directly keeps OpenImageIO, and the ~260 shared libraries it pulls in, out of
/// every plugin process. A file the native codecs do not take (another format, 16-bit or
/// translucent PNG, a JPEG with an EXIF orientation or CMYK pixels) goes to
/// libhairgraph_oiio.so, loaded on first use, exactly as before.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace hairgraph::detail {

/// What a native reader made of a file.
enum class Native {
  Done,     ///< read: the Mat holds the pixels (RGB order, as OpenImageIO gives them)
  Foreign,  ///< not a file this codec takes: ask OpenImageIO
};

/// Reads an 8-bit grey or RGB PNG (an opaque alpha channel is dropped) into CV_8UC1/CV_8UC3
/// in RGB order; Foreign for other PNGs and non-PNG files. Throws Error (naming the file) on
/// a damaged PNG.
Native readPngNative(const std::string& path, cv::Mat& rgb);
/// Reads a baseline/progressive JPEG (grey or YCbCr, no EXIF orientation other than 1) into
/// CV_8UC1/CV_8UC3, RGB order, decoded as OpenImageIO decodes it (libjpeg defaults).
Native readJpegNative(const std::string& path, cv::Mat& rgb);
/// Writes an 8-bit grey/RGB/RGBA Mat (RGB order) as PNG with the bytes OpenImageIO wrote for
/// it (IHDR, oFFs 0 0, zlib level 1, SUB filter, 8 KB IDAT chunks). `stored`: zlib level 0
/// and no row filter instead (writePicture): the same pixels, about 2.6x the bytes of a
/// photo-like picture, a tenth of the encoding time.
void writePngNative(const std::string& path, const cv::Mat& rgb, bool stored = false);
/// The displayed size of a PNG or JPEG from its header; false for other files or a JPEG whose
/// EXIF orientation is not 1 (the caller asks OpenImageIO).
bool nativeImageSize(const std::string& path, int& w, int& h);

/// OpenImageIO through libhairgraph_oiio.so (loaded on the first call). Errors name the file.
cv::Mat oiioRead(const std::string& path);  ///< RGB order, EXIF orientation applied
/// Writes rgb into tmp in the format of path's extension ext; errors name path.
void oiioWrite(const std::string& path, const std::string& tmp, const std::string& ext,
               const cv::Mat& rgb);
cv::Size oiioSize(const std::string& path);

}  // namespace hairgraph::detail
