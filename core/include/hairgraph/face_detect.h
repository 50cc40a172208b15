/// @file face_detect.h
/// @brief The frontal face detector on an OpenCV grey image, each image searched once per
/// process (face_memo.h). Header-only: include it only from sources that link dlib and
/// hairgraph_core.
#pragma once

#include <dlib/opencv/cv_image.h>

#include <vector>

#include "hairgraph/dlib_models.h"
#include "hairgraph/face_memo.h"

namespace hairgraph {

/// The frontal face detector's detections in an 8-bit grey image, as
/// threadFaceDetector()(image, detections) gives them; an image this process has searched
/// before (the same size and pixels, face_memo.h) is not searched again.
inline std::vector<dlib::rect_detection> detectFaces(const cv::Mat& grey) {
  const uint64_t key = faceSearchKey(grey);
  std::vector<FaceHit> hits;
  std::vector<dlib::rect_detection> faces;
  if (findFaceHits(key, &hits)) {
    for (const FaceHit& h : hits)
      faces.push_back(
          {h.confidence, h.weight_index, dlib::rectangle(h.left, h.top, h.right, h.bottom)});
    return faces;
  }
  const cv::Mat g = grey.isContinuous() ? grey : grey.clone();
  dlib::cv_image<unsigned char> img(g);
  threadFaceDetector()(img, faces);
  for (const auto& f : faces)
    hits.push_back({f.detection_confidence, f.weight_index, f.rect.left(), f.rect.top(),
                    f.rect.right(), f.rect.bottom()});
  storeFaceHits(key, hits);
  return faces;
}

}  // namespace hairgraph
