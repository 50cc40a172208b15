/// @file segment.h
/// @brief Hair segmentation of one view (paper 3.1.2): GrabCut from a user's strokes, or from
/// an automatic first guess (face detector + silhouette against the background).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hairgraph {

/// Brightness presets of the paper's segmentation tool (applied to the grey output).
enum class Brightness { None, Brighten, Darken, Contrast };
Brightness parseBrightness(const std::string& name);  ///< "none" | "brighten" | ...; throws Error
/// Applies a preset to an 8-bit BGR image (gamma 0.6 / gamma 1.6 / CLAHE on lightness).
cv::Mat applyBrightness(const cv::Mat& bgr, Brightness preset);

/// The stroke palette (BGR), the colours of the paper's Figure 3.
namespace palette {
const cv::Vec3b kHair(255, 0, 0);            ///< blue brush: hair
const cv::Vec3b kNotHair(0, 0, 255);         ///< red brush: not hair
const cv::Vec3b kHairShape(255, 255, 0);     ///< cyan: filled convex hair shape
const cv::Vec3b kNotHairShape(0, 255, 255);  ///< yellow: filled convex not-hair shape
const cv::Vec3b kRect(0, 255, 0);            ///< green: rectangle outline (GrabCut's rectangle)
}  // namespace palette

/// A stroke of the YAML/JSON stroke-list form (see README.md).
enum class StrokeTool { Hair, NotHair, HairShape, NotHairShape, Rect };
struct Stroke {
  StrokeTool tool = StrokeTool::Hair;
  double width = 12.0;              ///< brush diameter in pixels of `StrokeList::size`
  std::vector<cv::Point2d> points;  ///< polyline / polygon / two rectangle corners
};
struct StrokeList {
  cv::Size size;  ///< image the coordinates refer to; empty = the photo's size
  std::vector<Stroke> strokes;
};
/// Reads a YAML (or JSON) stroke list; throws Error naming the file and the bad entry.
StrokeList readStrokeList(const std::string& path);
/// Paints a stroke list into a stroke image (black background, palette colours) of `size`.
cv::Mat rasterizeStrokes(const StrokeList& list, cv::Size size);

/// What a stroke image says, per pixel, after shapes are filled.
struct StrokeLabels {
  cv::Mat hair;        ///< CV_8U 255 where the user marked hair (brush or filled shape)
  cv::Mat not_hair;    ///< CV_8U 255 where the user marked not hair
  cv::Rect rect;       ///< GrabCut rectangle (empty if none drawn)
  bool empty() const;  ///< no mark at all
};
/// Classifies a stroke image (nearest palette colour within `threshold`, BGR distance, so
/// that JPEG-ish colours count). `photo` (same size, may be empty) lets strokes be painted
/// over a copy of the photo: pixels that equal the photo are not strokes. Cyan / yellow
/// connected components are replaced by their filled convex hulls.
StrokeLabels classifyStrokes(const cv::Mat& strokes, const cv::Mat& photo, double threshold);
/// Scales stroke labels to another image size without losing thin strokes.
StrokeLabels resizeLabels(const StrokeLabels& labels, cv::Size size);

/// Scales an image to `height` rows keeping its aspect ratio (area filter when shrinking).
cv::Mat scaleToHeight(const cv::Mat& img, int height);

struct SegmentOptions {
  std::string view;             ///< for messages
  int iterations = 5;           ///< GrabCut iterations
  bool auto_guess = true;       ///< automatic first guess where strokes leave pixels open
  bool shapes_definite = true;  ///< filled shapes are definite (else probable) labels
  /// Look for the face in the automatic guess. Off for views that see the back of the head,
  /// where a frontal-face detector can only find false faces (and spends 5x its time on a
  /// 2x retry).
  bool find_face = true;
  /// Add dark locks beside the mask (addDarkLocks; off: the masks come nearer the truth, but
  /// long's strands lose F1 @5 mm 0.024, see README).
  bool dark_locks = false;
  /// The reach of addStrandsOverBackdrop: sparse tips beyond its 4 px band, linked to the mask
  /// (on: truer masks, but the strands lose F1 @5 mm 0.002 on average over hull grids, see
  /// README "The reach").
  bool reach = false;
  /// The mask's veil rule (dropSkinMixes' `veil`): a region under this share of hair (this
  /// with a face found) is dropped from the mask. The silhouette keeps it down to a quarter
  /// (0.15 with a face): the veil's strands are real and the hull would carve them.
  float veil_share = 0.25f;
  float veil_face_share = 0.15f;
  /// The mask drops the far veil too (dropSkinMixes' `veil_far`): the silhouette keeps it.
  bool veil_far = false;
  /// With `veil_far`, the mask drops the local veil too: where the far veil's test keeps a
  /// pixel, the lightest pixel beside it, when skin, is the colour behind it (see README, "The
  /// local veil"). The silhouette keeps it.
  bool veil_local = false;
  /// The mask drops the smooth veil too: smooth pixels (shaded skin: an ear's folds, a face's
  /// rim) that the veil rule keeps as half hair or more, but lighter than the hair's mean (see
  /// README, "The smooth veil"). The silhouette keeps them.
  bool veil_smooth = false;
  /// The mask adds the strands over dark clothes (addStrandsOverClothes): the silhouette not.
  bool clothes = false;
};

struct SegmentResult {
  cv::Mat mask;  ///< CV_8U, 255 = hair: the truest estimate (at least half of a pixel hair)
  /// CV_8U, 255 = hair: the mask the 3D stages take (hull, orientations, trace): without the
  /// reach's sparse tips and the strands over dark clothes, with the veil between a quarter
  /// and `veil_share` hair (see README, "Mask and silhouette"). The same as `mask` with the
  /// node's defaults.
  cv::Mat silhouette;
  cv::Mat trimap;  ///< GrabCut labels used to start (GC_BGD ... GC_PR_FGD)
  bool face_found = false;
  cv::Rect face;  ///< face rectangle of the automatic guess (if found)
  std::vector<std::string> warnings;
};

/// Automatic first guess as GrabCut labels: border-colour silhouette (background outside),
/// the detected face's skin as not hair, the head region above/around it as probable hair.
/// `support` (optional) receives where the image is textured enough to be hair, `backdrop`
/// (optional) the plain background (off the figure, near a border colour), `silhouette`
/// (optional) the figure: what differs from every border colour.
cv::Mat autoTrimap(const cv::Mat& bgr, bool* face_found = nullptr, cv::Rect* face = nullptr,
                   cv::Mat* support = nullptr, bool find_face = true, cv::Mat* backdrop = nullptr,
                   cv::Mat* silhouette = nullptr);

namespace detail {
/// The automatic guess's labels under the detected `face` (`lab`: the photo in Lab, as
/// bgrToLab gives it): probable hair there becomes probably not hair in the neck's middle
/// and where its colour is far from the crown's hair; in the middle, what is lighter than the
/// crown's median and at least 60 px from `backdrop` (may be empty: none) definitely not hair
/// (the neck's skin through a veil of strands). See README, "The neck through a veil".
void markNeckAndChest(const cv::Mat& lab, const cv::Rect& face, const cv::Mat& backdrop,
                      cv::Mat& trimap);
}  // namespace detail

/// The automatic first guess of one photo (autoTrimap's outputs). It depends on the photo
/// alone, so the `guess` node makes it once per photo and a rerun after new strokes reads it
/// back instead of searching the face and the silhouette again.
struct AutoGuess {
  cv::Mat trimap;      ///< GrabCut labels (GC_BGD ... GC_PR_FGD)
  cv::Mat support;     ///< CV_8U 0/255: textured enough to be hair
  cv::Mat backdrop;    ///< CV_8U 0/255: the plain background
  cv::Mat silhouette;  ///< CV_8U 0/255: the figure
  bool face_found = false;
  cv::Rect face;  ///< the detected face (empty if none)
};
/// autoTrimap with every output kept.
AutoGuess autoGuess(const cv::Mat& bgr, bool find_face);
/// The guess as one CV_8U image (bits 0-1 the trimap label, bit 2 support, 3 backdrop, 4
/// silhouette): a PNG of it is a few kB. The face is not in it (see writeGuess).
cv::Mat packGuess(const AutoGuess& guess);
/// The inverse of packGuess (the face is left empty); throws Error on a value packGuess
/// cannot give. `what` names the file for the message.
AutoGuess unpackGuess(const cv::Mat& packed, const std::string& what);
/// Writes the packed guess (PNG) and its face (YAML: `face: [x, y, width, height]` or
/// `face: []`).
void writeGuess(const AutoGuess& guess, const std::string& png_path, const std::string& face_path);
/// Reads what writeGuess wrote; throws Error naming the file that is damaged.
AutoGuess readGuess(const std::string& png_path, const std::string& face_path);

/// What the automatic guess knows for addStrandsOverBackdrop (CV_8U masks of the photo).
struct StrandCues {
  cv::Mat backdrop;    ///< the plain background
  cv::Mat silhouette;  ///< the figure
  cv::Mat textured;    ///< textured enough to be hair
  cv::Mat guess;       ///< the first guess's (probable) hair
  cv::Mat not_hair;    ///< the user's not-hair strokes (may be empty)
  /// The part of `not_hair` that only the strokes' colours call not hair (may be empty).
  cv::Mat off_colour;
};
/// Adds the pixels that are at least half hair over the plain background: each candidate's
/// colour (linear light) is unmixed into the hair's colour (the mask's core), the backdrop's
/// and, where the figure's smooth non-hair (skin, clothes) is near, its colour; a pixel whose
/// hair share is 0.5 or more and whose colour the mix explains is added. Candidates lie within
/// 4 px of the guess's hair or the mask, textured or off the figure, and nearer (up to 2x) the
/// backdrop than the figure's non-hair. Then the reach: the sparse tips up to 30 px from the
/// guess's hair or the mask (and 3 px from the figure's non-hair), at least half hair by the
/// same mix or by one with the hair's local colour (the core's mean within 40 px), and linked
/// to the mask through gaps of at most 4 px, are added too (unless `reach` is false);
/// `reached` (may be null) gets those. Only adds.
cv::Mat addStrandsOverBackdrop(const cv::Mat& bgr, const cv::Mat& mask, const StrandCues& cues,
                               bool reach = false, cv::Mat* reached = nullptr);
/// The pixels of `pixels` linked to `seeds` through gaps of at most 2 * `bridge` px (their
/// components once dilated by `bridge`, joined with the seeds).
cv::Mat linkedTo(const cv::Mat& pixels, const cv::Mat& seeds, int bridge);
/// The converse, for the mask's pixels over skin: each one within 40 px of enough smooth skin
/// (15 % of the box; `cues.textured` and `cues.silhouette` tell it) is unmixed into the
/// hair's colour (the mask's core), the skin's and, where the backdrop is near, the
/// backdrop's; one whose hair share is under 0.5 and whose colour the mix explains (squared
/// misfit under 0.1 of |hair - skin|^2) is dropped. `keep` (may be empty): never dropped.
/// Only removes. (`cues.guess` and `cues.not_hair` are not used.) `face` (may be empty): the
/// detected face; then only smooth pixels of its skin colours (k-means in Lab of its cheeks,
/// nose and mouth, within 3 spreads) count as skin, as smooth patches of lit hair inside a
/// lock beside a face would otherwise. Last, the veil as a region: each mask pixel's colour
/// averaged at sigma 3 px is unmixed the same way, with the skin's Gaussian mean (sigma 15 px,
/// wherever it holds 2 % of skin); a pixel under a quarter hair (0.15 with a face) whose own
/// colour is under half hair too (unless the backdrop is near) is dropped, where the skin is
/// lighter than the hair. `veil` (may be null) receives the pixels kept whose region is under
/// `veil_share` hair (`veil_face_share` with a face) by the same test: what a truer mask drops
/// beyond the returned one. With `veil_far` (no face found), `veil` also receives the far
/// veil: pixels beyond that skin's reach (under 2 % of it at sigma 15 px) but within the
/// skin's Gaussian mean at sigma 45 px, whose own colour is under half hair against it and
/// lies on the hair-skin line (squared misfit under 0.002 of |hair - skin|^2); and where the
/// skin's mean within reach is as dark as the hair, the same test against the 45 px mean
/// (misfit under 0.02). With
/// `veil_local` too, a far-veil pixel kept by that test joins `veil` when the lightest pixel
/// off the backdrop within 2 px lies under 0.4 hair on the hair-far-skin line (misfit under
/// 0.005) and the pixel's colour unmixes into the hair's mean and that pixel as under half hair;
/// beyond the far skin's reach as well, the same test runs with the far colour the Gaussian
/// mean at 45 px of the figure off the mask (4 px and more from it, lighter than the hair).
/// With `veil_smooth`, a pixel within the skin's reach whose fine detail (grey minus its blur
/// at 1 px, 5 x 5 mean) is under 3 grey levels and whose own colour unmixes as under 1 hair
/// (0.7 with a face) joins `veil` when the veil rule kept it (its region at least `veil_share`
/// hair, or its own colour at half hair or more).
cv::Mat dropSkinMixes(const cv::Mat& bgr, const cv::Mat& mask, const StrandCues& cues,
                      const cv::Mat& keep, const cv::Rect& face = cv::Rect(),
                      cv::Mat* veil = nullptr, float veil_share = 0.0f,
                      float veil_face_share = 0.0f, bool veil_far = false, bool veil_local = false,
                      bool veil_smooth = false);

/// Adds the strands over dark clothes: pixels off the mask within 30 px of it, on the figure
/// off the backdrop and not under a not-hair stroke, whose colour (linear light) unmixes into
/// the hair's local colour (the mask core's Gaussian mean, sigma 15 px) and the clothes' (the
/// Gaussian mean of the figure's non-hair darker than 0.35 of the hair's mean lightness,
/// textured or not: strands over a shirt texture it) as at least half hair, on the line
/// between them (squared misfit under 0.05 of |hair - clothes|^2), linked to the mask through
/// gaps of at most 4 px. Only adds.
cv::Mat addStrandsOverClothes(const cv::Mat& bgr, const cv::Mat& mask, const StrandCues& cues);

/// Adds dark locks GrabCut lost beside the mask: connected regions off the backdrop, not
/// under a not-hair stroke, of the hair's chromaticity (k-means of the mask core's Lab a, b,
/// within 3 spreads) and darker than its lightness's first quartile, that touch the mask.
/// Only adds.
cv::Mat addDarkLocks(const cv::Mat& bgr, const cv::Mat& mask, const StrandCues& cues);

/// The mask's islands that are not hair: components apart from the largest that are smaller
/// than `min_fraction` of it (specks), or whose holes, filled, make them more than 1.5 times
/// their area (outlines: rings round a dark shape, straps, a shadowed hollow of the
/// shoulders, whose edges the texture cue took for hair), or that lie farther from the
/// largest than 0.3 of its box's longer side, are dropped unless `keep` (may be empty: the
/// user's hair) touches them. Only removes; returns a 0 / 255 mask.
cv::Mat dropIslands(const cv::Mat& mask, const cv::Mat& keep, double min_fraction);

/// Whether a face can show in a view at this azimuth (degrees): within 90 deg of the front.
bool faceMayShow(double azimuth_deg);

/// Builds the BGR -> Lab lattice (lab.h; a few ms, once per process), so that a caller can
/// have it done on another thread ahead of segmentHair.
void warmLabTables();

/// Colour check of a mask against the user's strokes: colour models (k-means in Lab) of the
/// hair (`hair_samples`: the user's hair strokes) and of what is not hair on the figure
/// (`other_samples`); returns the `candidates` pixels farther than 3 cluster spreads from
/// the hair's colours and nearer than that (and nearer than to the hair) to the other
/// colours. Returns no pixel when either sample has fewer than 200 pixels or the two
/// overlap (more than 10 % of one sample within 3 spreads of the other's model).
cv::Mat offHairColour(const cv::Mat& bgr, const cv::Mat& hair_samples, const cv::Mat& other_samples,
                      const cv::Mat& candidates);

/// Segments hair in an 8-bit BGR photo (working size). `labels` may be empty (no strokes).
/// `guess` (optional): the photo's automatic guess made before (autoGuess, the same photo
/// and `options.find_face`); without it the guess is made here. Throws Error if its size is
/// not the photo's.
SegmentResult segmentHair(const cv::Mat& bgr, const StrokeLabels& labels,
                          const SegmentOptions& options, const AutoGuess* guess = nullptr);

/// Drops the mask's boundary pixels (8 px band) that are less than half hair by their colour
/// between the local hair and background colours (linear light). `keep` (may be empty): the
/// user's definite hair, never dropped. `alpha` (optional) receives the coverage estimate
/// (-1 where none was made).
cv::Mat refineByCoverage(const cv::Mat& bgr, const cv::Mat& mask, const cv::Mat& keep,
                         cv::Mat* alpha = nullptr);

/// Sanity of a final mask: throws Error if (almost) everything is hair, returns warnings
/// for no hair or suspiciously much hair. `what` names the view / file.
std::vector<std::string> checkMask(const cv::Mat& mask, const std::string& what);

/// Grey photo with 0 outside the mask (orient2d's input).
cv::Mat segmentedGrey(const cv::Mat& bgr, const cv::Mat& mask);
/// The overlay's tints (BGR): the hair of both masks, the mask's own pixels (the reach's tips,
/// the strands over dark clothes),
/// the silhouette's own (the veil the 3D stages keep and the mask leaves out).
namespace overlay_colour {
const cv::Vec3b kHair(0, 255, 0);              ///< green: hair in both
const cv::Vec3b kMaskOnly(0, 140, 255);        ///< orange: the mask's only (tips, over clothes)
const cv::Vec3b kSilhouetteOnly(255, 0, 255);  ///< magenta: the silhouette's only (the veil)
}  // namespace overlay_colour
/// Picture for people: hair tinted, background dimmed, outline (of the mask) and strokes
/// drawn; with `silhouette` (may be empty), where it and the mask differ in their own tints.
cv::Mat overlayPicture(const cv::Mat& bgr, const cv::Mat& mask, const StrokeLabels& labels,
                       const cv::Mat& silhouette = cv::Mat());

/// Intersection over union of two masks (>= 128 counts), 1 if both are empty.
double maskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace hairgraph
