// segment node: reads a view's photo (+ strokes or a ready mask), writes the hair mask, the
// segmented grey photo, the scaled photo and an overlay picture.
#include <algorithm>
#include <cctype>

#include "hairgraph/image.h"
#include "hairgraph/node.h"
#include "hairgraph/spec.h"
#include "segment.h"

#include <opencv2/imgproc.hpp>

#include <tbb/parallel_invoke.h>
#include <tbb/task_group.h>

namespace {

using namespace hairgraph;

const NodeSpec& spec() {
  static const NodeSpec s{
      "Hair segmentation of one view (paper 3.1.2): GrabCut started from the user's strokes "
      "(stroke image or YAML list, see README) and/or an automatic first guess (face detector, "
      "silhouette against the border colours). A ready mask bypasses GrabCut.",
      {
          inputPort("image", port::kImage, "the view's photo (EXIF orientation applied on read)"),
          optionalInput(
              "strokes", port::kStrokes,
              "stroke image of the photo's size (blue hair, red not hair, cyan/yellow filled "
              "convex shapes, green rectangle) or a .yaml/.json stroke list"),
          optionalInput("mask", port::kMask, "ready hair mask (255 = hair): bypasses GrabCut"),
          optionalInput("guess", port::kFile,
                        "the photo's automatic guess (guess.guess; with `face`): not made again"),
          optionalInput("face", port::kFile, "the guess's face box (guess.face)"),
      },
      {
          outputPort("mask", port::kMask,
                     "hair mask at working height, 255 = hair (at least half of a pixel)", ".png"),
          outputPort("silhouette", port::kMask,
                     "the mask the 3D stages take (hull, orientations, trace): without the "
                     "reach's tips and strands over dark clothes, and with the veil under "
                     "veil_share hair (README)",
                     ".png"),
          outputPort("grey", port::kImage,
                     "segmented grey photo (brightness preset applied), 0 off the silhouette",
                     ".png"),
          outputPort("photo", port::kImage, "the colour photo at working height", ".png"),
          outputPort("overlay", port::kImage, "picture for people: mask and strokes over the photo",
                     ".png"),
      },
      {
          paramSpec("working_height", ParamType::Int, "720", 64, 8192,
                    "photos are scaled to this many rows (aspect kept)"),
          paramSpec("iterations", ParamType::Int, "5", 1, 50, "GrabCut iterations"),
          choiceParam("brightness", "none", {"none", "brighten", "darken", "contrast"},
                      "brightness preset applied to the grey output"),
          boolParam("auto_guess", "true",
                    "automatic first guess (face + silhouette) where strokes leave pixels open"),
          paramSpec("palette_threshold", ParamType::Float, "100", 1, 200,
                    "max BGR distance of a stroke pixel to its palette colour (JPEG tolerance)"),
          boolParam("dark_locks", "false",
                    "add dark locks GrabCut lost beside the mask (ours; truer masks, see README)"),
          boolParam("reach", "false",
                    "add the sparse tips over the backdrop beyond the 4 px band, linked to the "
                    "mask (ours; truer masks; not in the silhouette: see README, \"The reach\")"),
          paramSpec("veil_share", ParamType::Float, "0.25", 0.25, 0.9,
                    "the mask drops a veil over skin under this share of hair (ours; the "
                    "silhouette keeps it down to 0.25: see README, \"Mask and silhouette\")"),
          paramSpec("veil_face_share", ParamType::Float, "0.15", 0.15, 0.9,
                    "the same where a face was found (the silhouette: 0.15)"),
          boolParam("veil_far", "false",
                    "the mask drops, pixel by pixel, skin-coloured pixels of a veil beyond the "
                    "veil rule's skin reach (ours; not in the silhouette: see README, \"The far "
                    "veil\")"),
          boolParam("veil_local", "false",
                    "with veil_far, the far veil's pixels are unmixed against the lightest pixel "
                    "beside them when it is skin (ours; not in the silhouette: see README, \"The "
                    "local veil\")"),
          boolParam("veil_smooth", "false",
                    "the mask drops smooth pixels the veil rule keeps as hair but lighter than "
                    "the hair (shaded skin: an ear's folds; ours; not in the silhouette: see "
                    "README, \"The smooth veil\")"),
          boolParam("clothes", "false",
                    "the mask adds the strands over dark clothes, where no face was found "
                    "(ours; not in the silhouette: see README, \"Strands over dark clothes\")"),
      }};
  return s;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool isStrokeList(const std::string& path) {
  const std::string p = lower(path);
  auto ends = [&](const std::string& e) {
    return p.size() >= e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0;
  };
  return ends(".yaml") || ends(".yml") || ends(".json");
}

std::string sizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

void run(NodeContext& ctx) {
  const Params& p = ctx.params();
  const std::string view = ctx.view() ? ctx.view()->name : std::string("?");
  const std::string who = "segment[" + view + "]";
  const std::string image_path = ctx.input("image");
  // The Lab lattice (lab.h, a few ms once per process) is built on the other core while the
  // first segment of a run (alone in a re-segmenting rerun) reads its photo and strokes.
  tbb::task_group warm;
  warm.run([] { warmLabTables(); });
  cv::Mat original, stroke_image;
  const bool stroke_picture =
      !ctx.hasInput("mask") && ctx.hasInput("strokes") && !isStrokeList(ctx.input("strokes"));
  if (ctx.hasInput("guess") != ctx.hasInput("face"))
    throw Error(who + ": the inputs guess and face come together (both from the guess node)");
  const bool read_guess = !ctx.hasInput("mask") && ctx.hasInput("guess") && p.getBool("auto_guess");
  AutoGuess guess;
  tbb::parallel_invoke([&] { original = readImageBgr(image_path); },
                       [&] {
                         if (stroke_picture) stroke_image = readImage(ctx.input("strokes"));
                         if (read_guess) guess = readGuess(ctx.input("guess"), ctx.input("face"));
                       });
  const cv::Mat photo = scaleToHeight(original, int(p.getInt("working_height")));
  ctx.progress(0.1, "photo read");
  // The photo output needs no mask: encoded on the other core while GrabCut runs on one.
  tbb::task_group photo_out;
  photo_out.run([&] { writeImage(ctx.output("photo"), photo); });

  StrokeLabels labels;
  cv::Mat mask, silhouette;
  std::vector<std::string> warnings;
  if (ctx.hasInput("mask")) {
    const std::string mpath = ctx.input("mask");
    cv::Mat m = readMask(mpath);
    const double ar_m = double(m.cols) / m.rows, ar_p = double(photo.cols) / photo.rows;
    if (std::abs(ar_m - ar_p) > 0.01 * ar_p)
      throw Error(who + ": mask " + mpath + " is " + sizeText(m.size()) + " but the photo " +
                  image_path + " is " + sizeText(original.size()));
    if (m.size() != photo.size()) cv::resize(m, m, photo.size(), 0, 0, cv::INTER_NEAREST);
    mask = m >= 128;
    silhouette = mask;
  } else {
    if (ctx.hasInput("strokes")) {
      const std::string spath = ctx.input("strokes");
      const double thr = p.getFloat("palette_threshold");
      if (isStrokeList(spath)) {
        StrokeList list = readStrokeList(spath);
        labels = resizeLabels(
            classifyStrokes(rasterizeStrokes(list, original.size()), cv::Mat(), thr), photo.size());
      } else {
        const cv::Mat& s = stroke_image;
        if (s.size() == original.size()) {
          labels = resizeLabels(classifyStrokes(s, original, thr), photo.size());
        } else if (s.size() == photo.size()) {
          labels = classifyStrokes(s, photo, thr);
        } else {
          throw Error(who + ": stroke image " + spath + " is " + sizeText(s.size()) +
                      " but the photo " + image_path + " is " + sizeText(original.size()) +
                      "; paint the strokes on an image of the photo's size");
        }
      }
      if (labels.empty())
        ctx.warn(who + ": the strokes file " + spath + " holds no palette-coloured strokes");
    }
    SegmentOptions opt;
    opt.view = view;
    opt.iterations = int(p.getInt("iterations"));
    opt.auto_guess = p.getBool("auto_guess");
    opt.dark_locks = p.getBool("dark_locks");
    opt.reach = p.getBool("reach");
    opt.veil_share = float(p.getFloat("veil_share"));
    opt.veil_face_share = float(p.getFloat("veil_face_share"));
    opt.veil_far = p.getBool("veil_far");
    opt.veil_local = p.getBool("veil_local");
    opt.veil_smooth = p.getBool("veil_smooth");
    opt.clothes = p.getBool("clothes");
    opt.find_face = !ctx.view() || faceMayShow(ctx.view()->azimuth_deg);
    ctx.progress(0.2, "GrabCut");
    // Not waiting for the Lab lattice here: GrabCut does not need it, and it is built on the
    // other core while GrabCut runs (the first Lab conversion after GrabCut, or of the
    // automatic guess when there is none, waits for it: a function-local static).
    SegmentResult r = segmentHair(photo, labels, opt, read_guess ? &guess : nullptr);
    warnings = r.warnings;
    mask = r.mask;
    silhouette = r.silhouette;
  }
  const std::string what = ctx.hasInput("mask") ? who + " (mask " + ctx.input("mask") + ")" : who;
  for (const auto& w : checkMask(mask, what)) warnings.push_back(w);
  for (const auto& w : warnings) ctx.warn(w);

  warm.wait();
  const cv::Mat adjusted = applyBrightness(photo, parseBrightness(p.getString("brightness")));
  // Four PNG encodes (zlib) on both cores; the photo's was done beside GrabCut.
  tbb::parallel_invoke([&] { writeImage(ctx.output("mask"), mask); },
                       [&] { writeImage(ctx.output("silhouette"), silhouette); },
                       [&] { writeImage(ctx.output("grey"), segmentedGrey(adjusted, silhouette)); },
                       [&] {
                         writeImage(ctx.output("overlay"),
                                    overlayPicture(adjusted, mask, labels, silhouette));
                       });
  photo_out.wait();
  ctx.progress(1.0);
}

const NodeDescriptor kDescriptor{kAbiVersion, "segment", 21, &spec, &run};

}  // namespace

HAIRGRAPH_NODE_ENTRY { return &kDescriptor; }
