/// @file guide.h
/// @brief The capture guide's template: the ICT head's silhouette and face features seen
/// from each capture azimuth (orthographic, the frame of camera.h), as small polylines the
/// page draws over the camera picture.
#pragma once

#include <string>
#include <vector>

namespace hairgraph::studio {

/// 2D points in centimetres: u to the image's right, v down from the head's top (crown).
using Polyline = std::vector<std::pair<double, double>>;

struct GuideView {
  int azimuth = 0;
  Polyline outline;                ///< closed silhouette, outer boundary only
  std::vector<Polyline> features;  ///< eyes, brows, nose, mouth where the face is seen
};

struct Guide {
  double chin = 0.0;             ///< crown to chin, cm (the page scales this to its head height)
  double bottom = 0.0;           ///< crown to the mesh's lowest point (the neck's cut), cm
  std::vector<GuideView> views;  ///< 0, 45, ..., 315
};

/// Projects `head_obj` for the eight azimuths: the triangles are filled into a mask at
/// `cm_per_pixel`, its outer contour is traced and simplified to within a pixel.
/// `landmarks_txt` (68 dlib landmarks, template frame, cm) gives the chin and the features.
/// Throws Error naming the file when one cannot be read.
Guide projectGuide(const std::string& head_obj, const std::string& landmarks_txt,
                   double cm_per_pixel = 0.05);

/// The guide as JSON (`{"units": "cm", "chin", "bottom", "views": [{"azimuth", "outline":
/// [u0, v0, u1, v1, ...], "features": [[...], ...]}]}`), coordinates rounded to 0.01 cm.
std::string guideJson(const Guide& guide);

}  // namespace hairgraph::studio
