/// @file toy_image.h
/// @brief Tiny 8-bit image IO for the toy test nodes (OpenImageIO), independent of core's.
#pragma once

#include <OpenImageIO/imageio.h>

#include <string>
#include <vector>

#include "hairgraph/node.h"

namespace hairgraph::toy {

struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<unsigned char> pixels;
};

inline Image readImage(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw Error("cannot read image " + path);
  Image img;
  img.width = in->spec().width;
  img.height = in->spec().height;
  img.channels = in->spec().nchannels;
  img.pixels.resize((size_t)img.width * img.height * img.channels);
  if (!in->read_image(0, 0, 0, img.channels, OIIO::TypeDesc::UINT8, img.pixels.data()))
    throw Error("cannot decode image " + path);
  return img;
}

inline void writeImage(const std::string& path, const Image& img) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw Error("cannot write image " + path);
  OIIO::ImageSpec spec(img.width, img.height, img.channels, OIIO::TypeDesc::UINT8);
  if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, img.pixels.data()) ||
      !out->close())
    throw Error("cannot write image " + path);
}

}  // namespace hairgraph::toy
