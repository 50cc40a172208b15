// Pose and landmarks on synthetic captures (tools/synth) against their truth: pose from the
// true landmarks and from dlib's detections (single shot and the jittered-crop video).
// Captures: samples/bob, or the folders in $HAIRGRAPH_CAPTURES (colon separated).
#include <gtest/gtest.h>
#include "hairgraph/paths.h"

#include <filesystem>
#include <sstream>

#include "hairgraph/camera.h"
#include "hairgraph/image.h"
#include "hairgraph/landmarks.h"
#include "hairgraph/mesh.h"
#include "hairgraph/node.h"
#include "landmarks.h"
#include "pose.h"

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> captures() {
  std::vector<std::string> out;
  if (const char* e = std::getenv("HAIRGRAPH_CAPTURES")) {
    std::stringstream s(e);
    std::string d;
    while (std::getline(s, d, ':'))
      if (!d.empty()) out.push_back(d);
  } else {
    out.push_back(std::string(HAIRGRAPH_SOURCE_DIR) + "/samples/bob");
  }
  return out;
}

double inner(const Landmarks& a, const Landmarks& b) {
  double s = 0;
  for (int i = 17; i < 68; ++i) s += (a.points[i] - b.points[i]).squaredNorm();
  return std::sqrt(s / 51);
}

}  // namespace

TEST(PoseCapture, TrueAndDetectedLandmarks) {
  const std::string src = HAIRGRAPH_SOURCE_DIR;
  const TriMesh head = readMesh(src + "/assets/ict/head.obj");
  const auto tmpl =
      landmarkVertices(head, readLandmarkIndices(src + "/assets/ict/landmarks.txt"), "head.obj");
  // The paper's template landmarks: detected on renders of the template
  // (assets/ict/landmarks_dlib.txt).
  const std::string calibrated = src + "/assets/ict/landmarks_dlib.txt";
  const auto tmpl_dlib = fs::exists(calibrated) ? readTemplateLandmarks(calibrated, head) : tmpl;
  int ran = 0;
  double worst_true = 0, worst_det = 0, worst_scale = 0;
  double sum_single = 0, sum_video = 0, sum_single_in = 0, sum_video_in = 0;
  int nviews = 0;
  for (const std::string& dir : captures()) {
    if (!fs::exists(dir + "/truth/pose.yaml")) continue;
    const Pose truth = readPose(dir + "/truth/pose.yaml");
    const CameraSet cams = readCameras(dir + "/truth/cameras.yaml");
    std::vector<ViewLandmarks> tv, dv, sv;
    for (const char* view : {"000", "045", "315"}) {
      const std::string lp = dir + "/truth/" + view + ".landmarks.yaml";
      if (!fs::exists(lp)) continue;
      const Camera& c = cams.find(view);
      ViewLandmarks v;
      v.view = view;
      v.azimuth_deg = c.azimuth_deg;
      v.width = c.width;
      v.height = c.height;
      const Landmarks t = readLandmarks(lp);
      v.points = t.points;
      tv.push_back(v);
      const cv::Mat img = readImageBgr(dir + "/" + view + ".jpg");
      LandmarkOptions opt;
      auto r = detectLandmarks(img, opt);
      if (!r) {
        std::cout << dir << " " << view << ": no face found\n";
        continue;
      }
      const double es = landmarkRms(r->single_shot, t), ev = landmarkRms(r->landmarks, t);
      const double esi = inner(r->single_shot, t), evi = inner(r->landmarks, t);
      std::cout << dir << " " << view << ": landmark RMS error single " << es << " px, video " << ev
                << " px (inner 17-67: " << esi << " / " << evi << "), face " << r->face.width
                << " px, confidence " << r->landmarks.confidence << "\n";
      sum_single += es, sum_video += ev, sum_single_in += esi, sum_video_in += evi;
      ++nviews;
      v.points = r->landmarks.points;
      v.weight = r->landmarks.confidence;
      dv.push_back(v);
      v.points = r->single_shot.points;
      sv.push_back(v);
    }
    if (tv.size() < 2) continue;
    ++ran;
    // Was the template head itself rendered (bob) or an ICT identity shape?
    const auto rendered =
        landmarkVertices(readMesh(dir + "/truth/head.obj"),
                         readLandmarkIndices(src + "/assets/ict/landmarks.txt"), dir);
    double dev = 0;
    for (size_t i = 0; i < rendered.size(); ++i)
      dev = std::max(dev, (rendered[i] - tmpl[i]).norm());
    const bool is_template = dev < 1e-3;
    const PoseEstimate et = estimatePose(tv, tmpl, PoseOptions{});
    const double rt = rotationAngleDeg(et.pose.rotation, truth.rotation);
    std::cout << dir << ": pose from true landmarks: rotation error " << rt << " deg, scale error "
              << 100 * (et.pose.scale / truth.scale - 1) << " %, residual "
              << 100 * et.relative_residual << " % of face, translation error "
              << (et.pose.translation - truth.translation).norm() << " px\n";
    if (is_template) worst_true = std::max(worst_true, rt);
    for (int jaw = 1; jaw >= 0; --jaw) {
      for (auto* set : {&sv, &dv}) {
        if (set->size() < 2) continue;
        PoseOptions o;
        o.use_jaw = jaw;
        try {
          const PoseEstimate e = estimatePose(*set, tmpl_dlib, o);
          const double rd = rotationAngleDeg(e.pose.rotation, truth.rotation);
          const double se = 100 * std::abs(e.pose.scale / truth.scale - 1);
          std::cout << dir << ": pose from " << (set == &sv ? "single-shot" : "video")
                    << " landmarks" << (jaw ? "" : " (no jaw)") << ": rotation error " << rd
                    << " deg, scale error " << se << " %, translation error "
                    << (e.pose.translation - truth.translation).norm() << " px, head centre error "
                    << (e.pose.apply(Eigen::Vector3d(0, 3, 0)) -
                        truth.apply(Eigen::Vector3d(0, 3, 0)))
                           .norm()
                    << " px\n";
          if (jaw && set == &dv) {
            worst_det = std::max(worst_det, rd);
            if (is_template) worst_scale = std::max(worst_scale, se);
          }
        } catch (const Error& err) {
          std::cout << dir << ": " << err.what() << "\n";
          if (jaw && set == &dv) worst_det = 1e9;
        }
      }
    }
  }
  if (!ran) GTEST_SKIP() << "no synthetic capture with truth";
  std::cout << "landmark RMS over " << nviews << " views: single " << sum_single / nviews
            << " px, video " << sum_video / nviews << " px; inner points single "
            << sum_single_in / nviews << ", video " << sum_video_in / nviews << "\n";
  // Targets: rotation <= 1 deg from true landmarks of the template head; from detected
  // landmarks <= 3 deg on every head, scale <= 3 % where the template itself was rendered
  // (an identity head's own size differs from the template's by a few per cent).
  EXPECT_LE(worst_true, 1.0);
  EXPECT_LE(worst_det, 3.0);
  EXPECT_LE(worst_scale, 3.0);
}

// Writes the calibrated template landmarks from a hairless render of the template head:
//   hairgraph-synth --out T --style short --strands 1 --views 0 45 315 --no-strokes
//   HAIRGRAPH_TEMPLATE_CAPTURE=T HAIRGRAPH_CALIBRATE_OUT=assets/ict/landmarks_dlib.txt (one line)
//     build/bin/pose_capture_test --gtest_filter=*Calibrate*
TEST(PoseCapture, CalibrateTemplateLandmarks) {
  const char* cap = std::getenv("HAIRGRAPH_TEMPLATE_CAPTURE");
  const char* out = std::getenv("HAIRGRAPH_CALIBRATE_OUT");
  if (!cap || !out) GTEST_SKIP() << "set HAIRGRAPH_TEMPLATE_CAPTURE and HAIRGRAPH_CALIBRATE_OUT";
  const std::string dir = cap;
  const Pose truth = readPose(dir + "/truth/pose.yaml");
  const CameraSet cams = readCameras(dir + "/truth/cameras.yaml");
  std::vector<ViewLandmarks> views;
  for (const char* view : {"000", "045", "315"}) {
    const Camera& c = cams.find(view);
    auto r = detectLandmarks(readImageBgr(dir + "/" + view + ".jpg"), LandmarkOptions{});
    ASSERT_TRUE(r.has_value()) << view;
    ViewLandmarks v;
    v.view = view;
    v.azimuth_deg = c.azimuth_deg;
    v.width = c.width;
    v.height = c.height;
    v.points = r->landmarks.points;
    views.push_back(v);
  }
  PoseOptions o;
  const auto pts = templateFromImages(views, truth, o);
  writeTemplateLandmarks(out, pts,
                         "dlib landmarks (64 jittered crops, median) on hairless renders of "
                         "assets/ict/head.obj in views 000/045/315, triangulated (pose node)");
  const std::string src = HAIRGRAPH_SOURCE_DIR;
  const TriMesh head = readMesh(src + "/assets/ict/head.obj");
  const auto verts =
      landmarkVertices(head, readLandmarkIndices(src + "/assets/ict/landmarks.txt"), "head.obj");
  double s = 0;
  for (size_t i = 0; i < pts.size(); ++i) s += (pts[i] - verts[i]).squaredNorm();
  std::cout << "calibrated vs vertex landmarks: RMS " << std::sqrt(s / pts.size()) << " cm\n";
}
