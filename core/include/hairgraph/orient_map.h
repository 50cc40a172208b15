/// @file orient_map.h
/// @brief 2D orientation maps: per-pixel undirected orientation and confidence.
///
/// Angle convention: theta in [0, pi) is measured counter-clockwise from the image's +x
/// (column) axis with image-up positive, i.e. the direction in pixel (col, row) units is
/// (cos theta, -sin theta). File form: a 2-channel float EXR (channels "angle",
/// "confidence", attribute "hairgraph:orient_map_version" = 1); a picture PNG shows hue =
/// 2*angle, brightness = confidence (normalised), like the paper's Figure 5.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace hairgraph {

struct OrientMap {
  cv::Mat angle;       ///< CV_32F, radians in [0, pi)
  cv::Mat confidence;  ///< CV_32F, >= 0; 0 where unknown (outside the mask)
};

OrientMap readOrientMap(const std::string& path);
namespace detail {
/// readOrientMap through Imf::InputFile alone (readOrientMap's path for anything but its own
/// scanline form, and the reference its faster read is tested against).
OrientMap readOrientMapImf(const std::string& path);
}  // namespace detail
void writeOrientMap(const std::string& path, const OrientMap& map);
/// Picture for people: hue = orientation, value = confidence / max_confidence
/// (max_confidence <= 0: the map's 99th percentile). Written atomically as PNG.
void writeOrientPicture(const std::string& png_path, const OrientMap& map,
                        double max_confidence = 0.0);

}  // namespace hairgraph
