// pose node: 3D landmarks from the landmark views, the template head matched onto them, the
// posed head and growth mesh, and the refined cameras. A pose file overrides the estimate.
#include <map>

#include "hairgraph/camera.h"
#include "hairgraph/image.h"
#include "hairgraph/landmarks.h"
#include "hairgraph/mesh.h"
#include "hairgraph/node.h"
#include "hairgraph/pose.h"
#include "hairgraph/spec.h"
#include "pose.h"

namespace {

using namespace hairgraph;

const NodeSpec& spec() {
  static const NodeSpec s{
      "Head pose (paper 3.1.3): orthographic least squares for the 68 3D landmarks from the "
      "landmark views (each view with its own 2D scale and offset; the view nearest the front "
      "keeps the nominal camera), then Umeyama shape matching with scale of the template "
      "head's landmark vertices. A bad fit is an error. A pose file overrides the estimate.",
      {
          listInput("landmarks", port::kLandmarks, "68 landmarks of each landmark view"),
          inputPort("head", port::kMesh, "template head mesh (template frame, cm)"),
          inputPort("head_landmarks", port::kFile,
                    "68 vertex indices of the template head, or 68 rows x y z (cm) calibrated on "
                    "renders"),
          inputPort("growth", port::kMesh, "template growth mesh (template frame, cm)"),
          optionalInput("manual", port::kPose, "the user's pose.yaml: overrides the estimate"),
          optionalListInput("images", port::kImage,
                            "photos at working height (segment.photo), for the views' image sizes"),
      },
      {
          outputPort("pose", port::kPose, "template -> world similarity and its residual", ".yaml"),
          outputPort("head", port::kMesh,
                     "the template head posed into the world frame (binary PLY: it is read by "
                     "three nodes, 6x faster than OBJ)",
                     ".ply"),
          outputPort("growth", port::kMesh, "the growth mesh posed into the world frame", ".obj"),
          outputPort("cameras", port::kCameras, "every view's camera (landmark views refined)",
                     ".yaml"),
      },
      {
          boolParam("use_jaw", "true",
                    "use the jaw-contour landmarks 0-16 (silhouette points on side views)"),
          boolParam("robust", "true", "Huber-reweighted triangulation and trimmed shape matching"),
          paramSpec("max_residual", ParamType::Float, "0.15", 0.001, 10,
                    "error above this RMS landmark residual (fraction of the face size)"),
          paramSpec(
              "max_rotation_deg", ParamType::Float, "50", 0, 180,
              "error if the head is turned more than this from upright facing the front view"),
          paramSpec("max_view_scale", ParamType::Float, "1.3", 0, 100,
                    "a view whose face comes out this many times larger or smaller than the "
                    "views' median is a wrong detection and left out (0 = never)"),
          paramSpec("image_size", ParamType::FloatList, "[540, 720]", 1, 100000,
                    "width, height of the photos when the images port is not connected"),
      }};
  return s;
}

void run(NodeContext& ctx) {
  const Params& p = ctx.params();
  // Image sizes per view (for the nominal cameras' centres).
  std::map<std::string, cv::Size> sizes;
  for (const auto& f : ctx.inputs("images"))
    if (f.view) sizes[f.view->name] = imageSize(f.path);
  const std::vector<double> fallback = p.getFloatList("image_size");
  if (fallback.size() != 2) throw Error("pose: image_size must be [width, height]");
  auto sizeOf = [&](const std::string& view) {
    auto it = sizes.find(view);
    if (it != sizes.end()) return it->second;
    if (!sizes.empty()) return sizes.begin()->second;
    return cv::Size(int(fallback[0]), int(fallback[1]));
  };
  auto azimuthOf = [&](const std::string& view, const std::string& file) {
    for (const auto& v : ctx.views())
      if (v.name == view) return v.azimuth_deg;
    throw Error(file + ": view '" + view + "' is not a view of the capture");
  };

  const std::string head_path = ctx.input("head");
  const TriMesh head = readMesh(head_path);
  const TriMesh growth = readMesh(ctx.input("growth"));
  Pose pose;
  std::map<std::string, Camera> refined;
  if (ctx.hasInput("manual")) {
    pose = readPose(ctx.input("manual"));
    if (!(pose.scale > 0)) throw Error(ctx.input("manual") + ": the pose's scale must be positive");
  } else {
    const std::string idx_path = ctx.input("head_landmarks");
    const auto tmpl = readTemplateLandmarks(idx_path, head);
    std::vector<ViewLandmarks> views;
    for (const auto& f : ctx.inputs("landmarks")) {
      const Landmarks lm = readLandmarks(f.path);
      ViewLandmarks v;
      v.view = f.view ? f.view->name : lm.view;
      v.azimuth_deg = f.view ? f.view->azimuth_deg : azimuthOf(v.view, f.path);
      const cv::Size sz = sizeOf(v.view);
      v.width = sz.width;
      v.height = sz.height;
      v.points = lm.points;
      v.weight = std::max(0.05, lm.confidence);
      if (v.points.size() != tmpl.size())
        throw Error(f.path + ": " + std::to_string(v.points.size()) +
                    " landmarks, the template has " + std::to_string(tmpl.size()));
      views.push_back(v);
    }
    PoseOptions opt;
    opt.use_jaw = p.getBool("use_jaw");
    opt.robust = p.getBool("robust");
    opt.max_residual = p.getFloat("max_residual");
    opt.max_rotation_deg = p.getFloat("max_rotation_deg");
    opt.max_view_scale = p.getFloat("max_view_scale");
    ctx.progress(0.3, "fitting");
    const PoseEstimate e = estimatePose(views, tmpl, opt);
    pose = e.pose;
    for (const auto& v : e.dropped)
      ctx.warn("pose: the landmarks of view " + v +
               " are left out: their face is another size than the other views' (a wrong "
               "detection?); check its landmark picture or give them by hand");
    for (const auto& c : e.triangulation.cameras) refined[c.view] = c;
    if (e.relative_residual > 0.5 * opt.max_residual)
      ctx.warn("pose: large landmark residual (" + std::to_string(100 * e.relative_residual) +
               " % of the face size); check the landmark pictures");
  }
  CameraSet cams;
  for (const auto& v : ctx.views()) {
    auto it = refined.find(v.name);
    if (it != refined.end()) {
      cams.cameras.push_back(it->second);
    } else {
      const cv::Size sz = sizeOf(v.name);
      Camera c;
      c.view = v.name;
      c.azimuth_deg = v.azimuth_deg;
      c.width = sz.width;
      c.height = sz.height;
      c.cx = 0.5 * sz.width;
      c.cy = 0.5 * sz.height;
      cams.cameras.push_back(c);
    }
  }
  writePose(ctx.output("pose"), pose);
  writeMesh(ctx.output("head"), transformMesh(head, pose));
  writeMesh(ctx.output("growth"), transformMesh(growth, pose));
  writeCameras(ctx.output("cameras"), cams);
  ctx.progress(1.0);
}

const NodeDescriptor kDescriptor{kAbiVersion, "pose", 3, &spec, &run};

}  // namespace

HAIRGRAPH_NODE_ENTRY { return &kDescriptor; }
