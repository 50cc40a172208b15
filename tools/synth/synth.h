/// @file synth.h
/// @brief Synthetic captures: a head with a hairstyle rendered in the eight views, with
/// the truth beside it (docs/architecture.md, "Synthetic captures").
#pragma once

#include "hairstyles.h"
#include "render.h"

#include <hairgraph/camera.h>
#include <hairgraph/orient_map.h>
#include <hairgraph/pose.h>
#include <hairgraph/strands.h>

#include <opencv2/core.hpp>

#include <functional>
#include <string>
#include <vector>

namespace hairgraph {

struct SynthOptions {
  std::string style = "bob";  ///< procedural style (hairStyleNames()), unless hair_path
  uint64_t seed = 1;
  std::string head_path;       ///< OBJ head ("" = assets/ict/head.obj, or the identity)
  std::string head_landmarks;  ///< 68 vertex indices ("" = assets/ict/landmarks.txt for ICT heads)
  int identity = -1;           ///< >= 0: assets/ict/identity00N.obj
  std::string hair_path;       ///< real hair model (.data/.hair/.tfx), template frame cm
  int strands = 0;             ///< rendered strands (0 = the style's default)
  int width = 540, height = 720;
  std::vector<double> azimuths{0, 45, 90, 135, 180, 225, 270, 315};
  double px_per_cm = 0;           ///< pose scale (0 = frame the head and hair automatically)
  float hair_radius_cm = 0.011f;  ///< rendered strand radius (hair is ~0.004; see README)
  RenderSettings render;          ///< supersampling, exposure, noise, background
  double focal_mm = 0;            ///< > 0: perspective, 35 mm-equivalent focal length
  double jitter_deg = 0;          ///< camera azimuth/elevation/roll errors (uniform +-)
  double jitter_px = 0;           ///< camera height (cy) and cx errors (uniform +-)
  bool strokes = true;            ///< write NNN.strokes.png
  int truth_strands = 0;          ///< strands in truth/strands.data (0 = all rendered)
  int jpeg_quality = 90;
};

/// What a capture took.
struct SynthStats {
  size_t strands = 0, points = 0;
  double grow_seconds = 0, render_seconds = 0, total_seconds = 0;
  Pose pose;
};

/// A denser set of strands for rendering a real hair model: the model's strands plus
/// strands blended from a strand and its neighbours (by root), up to `count`.
Strands densifyStrands(const Strands& s, size_t count, uint64_t seed);

/// Where the shipped assets are (HAIRGRAPH_ASSETS or <source>/assets).
std::string synthAssetDir();

/// Makes a capture folder (images, strokes, truth/). `log` receives progress lines.
SynthStats makeSyntheticCapture(const SynthOptions& opts, const std::string& out_dir,
                                const std::function<void(const std::string&)>& log = {});

/// View name of an azimuth: 45 -> "045".
std::string viewName(double azimuth_deg);

/// User-like strokes from a true hair mask: 2-3 blue (BGR 255,0,0) lines inside the hair,
/// 1-2 red (BGR 0,0,255) lines on the background and, if `face` is not empty, one on the
/// face; black elsewhere. Drawn a little sloppily but never on the wrong side by more than
/// a few pixels.
cv::Mat drawStrokes(const cv::Mat& hair_mask, const cv::Mat& face_mask, uint64_t seed);

/// What correctionStrokes drew: wrong regions of at least min_area pixels, and the lines.
struct CorrectionStats {
  size_t regions = 0, blue = 0, red = 0;
};
/// The user's next round (paper 3.1.2: strokes are added until the mask is right): over
/// `strokes` (BGR, as drawStrokes makes them), up to `max_strokes` lines, one in each of the
/// largest regions where `ours` and `truth` (8-bit masks, 255 = hair) disagree: blue in
/// hair `ours` missed, red where `ours` took non-hair for hair. Regions too thin for a line
/// of the strokes' width get none.
CorrectionStats correctionStrokes(const cv::Mat& ours, const cv::Mat& truth, cv::Mat& strokes,
                                  int max_strokes, int min_area);

/// A copy of `capture` (which has truth/) at `out` whose every view's strokes get the next
/// round of correctionStrokes against the run's masks in `masks` (a run's stages/masks).
CorrectionStats correctCapture(const std::string& capture, const std::string& masks,
                               const std::string& out, int strokes_per_view,
                               const std::function<void(const std::string&)>& log = {});

/// Writes an orientation map in orient_map.h's file form with half-float channels.
void writeOrientTruth(const std::string& path, const OrientMap& map);
/// Writes a plain OBJ (v, f; vertex order kept).
void writeObj(const std::string& path, const std::vector<Eigen::Vector3f>& v,
              const std::vector<Eigen::Vector3i>& f);

}  // namespace hairgraph
