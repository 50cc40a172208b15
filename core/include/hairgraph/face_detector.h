/// @file face_detector.h
/// @brief dlib's HOG frontal face detector, built once per process and copied per thread.
///
/// dlib ships the detector as compressed text that takes ~0.75 s to decode, and every node
/// thread needs its own detector (it is not const-callable). The build decodes it once and
/// stores it in dlib's plain serialised form (hairgraph-facedetector), which loads in ~10 ms;
/// without that file the detector is decoded as before. Header-only: include it only from
/// sources that link dlib.
#pragma once

#include <dlib/image_processing/frontal_face_detector.h>

#include <fstream>
#include <string>

#include "hairgraph/paths.h"

namespace hairgraph {

/// Where the build stores the decoded detector.
inline std::string faceDetectorDataPath() {
  return std::string(HAIRGRAPH_DATA_DIR) + "/frontal_face_detector.dat";
}

namespace detail {

/// The process's prototype: from the build's file when it reads back whole, else decoded.
inline const dlib::frontal_face_detector& faceDetectorPrototype() {
  static const dlib::frontal_face_detector prototype = [] {
    dlib::frontal_face_detector d;
    std::ifstream in(faceDetectorDataPath(), std::ios::binary);
    if (in) {
      try {
        dlib::deserialize(d, in);
        // A detector without its five HOG filters is a truncated file, not a model.
        if (d.num_detectors() > 0) return d;
      } catch (const std::exception&) {
        // A damaged file costs only time: fall through to dlib's own copy.
      }
    }
    return dlib::get_frontal_face_detector();
  }();
  return prototype;
}

}  // namespace detail

/// This thread's detector, copied from the process's prototype on first use (~0.3 ms).
inline dlib::frontal_face_detector& threadFaceDetector() {
  thread_local dlib::frontal_face_detector detector = detail::faceDetectorPrototype();
  return detector;
}

}  // namespace hairgraph
