/// @file landmarks.h
/// @brief 68 facial landmarks of one view with dlib (HOG face detector + 68-point shape
/// predictor), stabilised by the paper's "video trick" (3.1.3): many jittered, zoomed crops,
/// each refined from the previous estimate, then a per-coordinate median.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "hairgraph/landmarks.h"

namespace hairgraph {

/// Debian's libdlib-data model (iBUG 300-W, 68 points).
constexpr const char* kDefaultShapeModel = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

struct LandmarkOptions {
  int jitter_crops = 64;    ///< frames of the "video"; 0 = one shot on the detection
  double max_shift = 0.06;  ///< translation jitter, fraction of the face size
  double min_zoom = 0.8;    ///< zoom jitter range (face size in the crop / nominal)
  double max_zoom = 1.25;
  double face_pixels = 220.0;  ///< nominal face-box size in a crop
  unsigned seed = 1;           ///< jitter sequence (deterministic)
  std::string model = kDefaultShapeModel;
};

struct LandmarkResult {
  Landmarks landmarks;    ///< 68 points in the photo's pixels, confidence set
  cv::Rect2d face;        ///< detector's face rectangle
  double spread = 0.0;    ///< median per-point spread over the frames, fraction of face size
  Landmarks single_shot;  ///< the shape predictor's answer on the detection alone
};

/// Detects the largest face and its landmarks in an 8-bit BGR (or grey) image. Returns
/// nullopt when no face is found. Throws Error if the model file cannot be read.
std::optional<LandmarkResult> detectLandmarks(const cv::Mat& image, const LandmarkOptions& options);

/// Loads the shape predictor once per process (about 1.2 s); later calls are free.
void preloadShapeModel(const std::string& path = kDefaultShapeModel);

/// RMS distance between corresponding points (pixels); throws Error if counts differ.
double landmarkRms(const Landmarks& a, const Landmarks& b);

/// Picture for people: the points (numbered contours) over the photo.
cv::Mat drawLandmarks(const cv::Mat& image, const Landmarks& lm);

/// The message of the "no face" error, with how to give landmarks by hand.
std::string noFaceMessage(const std::string& view, const std::string& image_path);

}  // namespace hairgraph
