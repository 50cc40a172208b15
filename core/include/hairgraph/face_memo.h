/// @file face_memo.h
/// @brief The face detector's answers for grey images already searched in this process.
///
/// segment searches the front views for a face to mark skin as not hair, and landmarks then
/// searches the same pixels again (its photo input is segment's photo, written losslessly):
/// a cold run paid three detections twice. The answers are kept by the hash of the exact
/// pixels searched, so a caller gets the detector's own answer or nothing. Plain data here
/// (hairgraph_core does not link dlib); dlib_models.h wraps it for the detector.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace hairgraph {

/// One detection as dlib gives it (dlib::rect_detection).
struct FaceHit {
  double confidence = 0;
  unsigned long weight_index = 0;
  long left = 0, top = 0, right = 0, bottom = 0;
};

/// A key for an 8-bit one-channel image: its size and every pixel (rows, not the stride).
uint64_t faceSearchKey(const cv::Mat& grey);

/// The detections stored under `key`, if this process searched that image already.
bool findFaceHits(uint64_t key, std::vector<FaceHit>* hits);

/// Stores a search's detections (a bounded number of recent searches is kept).
void storeFaceHits(uint64_t key, const std::vector<FaceHit>& hits);

}  // namespace hairgraph
