/// @file capture.h
/// @brief A capture folder: one photo per view (named by azimuth) plus optional per-view
/// strokes, masks and landmarks, and optional capture-level pose and cameras.
///
/// Default layout: `000.jpg` ... `315.jpg` (any format OpenImageIO reads; the name is the
/// azimuth in degrees), `NNN.strokes.png`, `NNN.mask.png`, `NNN.landmarks.yaml`,
/// `pose.yaml`, `cameras.yaml`. An optional `capture.yaml` replaces the scan:
/// ```yaml
/// views:
///   - { name: "000", image: front.jpg, azimuth: 0, strokes: front_strokes.png }
///   - { name: "090", image: side.png, azimuth: 90 }
/// pose: pose.yaml        # optional
/// cameras: cameras.yaml  # optional
/// ```
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hairgraph/node.h"

namespace hairgraph {

/// The files of one view; empty strings for absent optional files. Paths are absolute.
struct CaptureView {
  View view;
  std::string image;
  std::string strokes;
  std::string mask;
  std::string landmarks;
  /// The file for a capture input kind ("image", "strokes", "mask", "landmarks").
  const std::string& file(const std::string& kind) const;
};

/// Width and height of a photo as displayed (EXIF orientations 5..8 swap them), from its
/// header. Throws Error naming the file if it cannot be read or has no pixels. Loads
/// hairgraph_core (OpenImageIO) on first use.
std::pair<int, int> readPhotoSize(const std::string& path);
using PhotoSizeReader = std::function<std::pair<int, int>(const std::string&)>;

struct Capture {
  std::string dir;                 ///< absolute
  std::vector<CaptureView> views;  ///< sorted by azimuth
  std::string pose;                ///< optional pose.yaml (absolute) or empty
  std::string cameras;             ///< optional cameras.yaml (absolute) or empty
  int width = 0, height = 0;       ///< common photo size (EXIF orientation applied)

  /// Reads a capture folder. Throws Error for a missing folder, no views, missing or
  /// duplicate views, unreadable photos and photos of different sizes. `photo_size` reads a
  /// photo's size (a run passes the cache's memo of it, Cache::photoSize).
  static Capture load(const std::string& dir, const PhotoSizeReader& photo_size = readPhotoSize);
  const CaptureView* find(const std::string& view_name) const;
  std::vector<View> viewList() const;
};

/// Per-view capture input kinds with their port types, and whether they are optional.
struct CaptureKind {
  const char* name;
  const char* port_type;
  bool per_view;
};
/// image, strokes, mask, landmarks (per view), pose, cameras (capture level).
const std::vector<CaptureKind>& captureKinds();

}  // namespace hairgraph
