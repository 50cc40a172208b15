// Pose tests: exact orthographic projections of the ICT head's landmark vertices under a
// known pose and known per-view camera perturbations, noise, outliers and bad input.
// OpenMesh's property arrays trip GCC 12's -Wmaybe-uninitialized when a test builds a mesh.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "pose.h"
#include "hairgraph/paths.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>
#include <random>
#include <sstream>

#include "hairgraph/node.h"

using namespace hairgraph;

namespace {

const std::string kSource = HAIRGRAPH_SOURCE_DIR;

/// Vertex positions of an OBJ (only 'v' lines): keeps these tests free of the mesh IO.
std::vector<Eigen::Vector3d> objVertices(const std::string& path) {
  std::ifstream in(path);
  std::vector<Eigen::Vector3d> v;
  std::string line;
  while (std::getline(in, line))
    if (line.size() > 2 && line[0] == 'v' && line[1] == ' ') {
      std::istringstream s(line.substr(2));
      Eigen::Vector3d p;
      s >> p.x() >> p.y() >> p.z();
      v.push_back(p);
    }
  return v;
}

std::vector<Eigen::Vector3d> templateLandmarks() {
  static const std::vector<Eigen::Vector3d> lm = [] {
    const auto verts = objVertices(kSource + "/assets/ict/head.obj");
    std::vector<Eigen::Vector3d> out;
    for (int i : readLandmarkIndices(kSource + "/assets/ict/landmarks.txt"))
      out.push_back(verts.at(i));
    return out;
  }();
  return lm;
}

Pose truePose() {
  Pose p;
  p.scale = 17.5;
  p.rotation = (Eigen::AngleAxisd(6 * M_PI / 180, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(-4 * M_PI / 180, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  p.translation = Eigen::Vector3d(4, -30, -20);
  return p;
}

Camera camera(const std::string& view, double az, double scale = 1, double dx = 0, double dy = 0) {
  Camera c;
  c.view = view;
  c.azimuth_deg = az;
  c.width = 540;
  c.height = 720;
  c.scale = scale;
  c.cx = 270 + dx;
  c.cy = 360 + dy;
  return c;
}

std::vector<ViewLandmarks> project(const Pose& pose, const std::vector<Camera>& cams,
                                   double noise = 0, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise);
  std::vector<ViewLandmarks> out;
  for (const auto& c : cams) {
    ViewLandmarks v;
    v.view = c.view;
    v.azimuth_deg = c.azimuth_deg;
    v.width = c.width;
    v.height = c.height;
    for (const auto& x : templateLandmarks()) {
      Eigen::Vector2d q = projectOrtho(c, pose.apply(x));
      if (noise > 0) q += Eigen::Vector2d(n(rng), n(rng));
      v.points.push_back(q);
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace

TEST(Pose, ExactProjectionsNominalCameras) {
  const Pose truth = truePose();
  auto views = project(truth, {camera("000", 0), camera("045", 45), camera("315", 315)});
  PoseEstimate e = estimatePose(views, templateLandmarks(), PoseOptions{});
  EXPECT_LT(rotationAngleDeg(e.pose.rotation, truth.rotation), 1e-4);
  EXPECT_NEAR(e.pose.scale / truth.scale, 1.0, 1e-6);
  EXPECT_LT((e.pose.translation - truth.translation).norm(), 1e-3);
  EXPECT_LT(e.pose.residual, 1e-4);
  EXPECT_LT(e.triangulation.rms, 1e-4);
}

TEST(Pose, PerViewScaleAndOffsetAreRecovered) {
  const Pose truth = truePose();
  std::vector<Camera> cams = {camera("000", 0), camera("045", 45, 1.04, 7, -5),
                              camera("315", 315, 0.97, 7 * 0.97 / 1.04, 3)};
  auto views = project(truth, cams);
  PoseEstimate e = estimatePose(views, templateLandmarks(), PoseOptions{});
  EXPECT_LT(rotationAngleDeg(e.pose.rotation, truth.rotation), 1e-4);
  EXPECT_NEAR(e.pose.scale / truth.scale, 1.0, 1e-6);
  // x and y of the translation are fixed by the front view; depth is a gauge choice.
  EXPECT_NEAR(e.pose.translation.x(), truth.translation.x(), 1e-3);
  EXPECT_NEAR(e.pose.translation.y(), truth.translation.y(), 1e-3);
  for (size_t v = 0; v < 3; ++v) {
    EXPECT_NEAR(e.triangulation.cameras[v].scale, cams[v].scale, 1e-6) << cams[v].view;
    EXPECT_NEAR(e.triangulation.cameras[v].cy, cams[v].cy, 1e-3) << cams[v].view;
  }
  // Reprojection with the refined cameras is exact.
  EXPECT_LT(e.triangulation.rms, 1e-4);
}

TEST(Pose, NoiseAndOutliers) {
  const Pose truth = truePose();
  auto views = project(truth, {camera("000", 0), camera("045", 45), camera("315", 315)}, 1.0);
  PoseEstimate e = estimatePose(views, templateLandmarks(), PoseOptions{});
  const double err = rotationAngleDeg(e.pose.rotation, truth.rotation);
  std::cout << "1 px noise: rotation error " << err << " deg, scale error "
            << 100 * std::abs(e.pose.scale / truth.scale - 1) << " %\n";
  EXPECT_LT(err, 1.0);
  EXPECT_NEAR(e.pose.scale / truth.scale, 1.0, 0.01);
  // Five points of one view thrown 25 px off: the Huber weights keep the pose.
  for (int i : {2, 5, 8, 11, 14}) views[1].points[i] += Eigen::Vector2d(25, -10);
  PoseOptions robust;
  PoseEstimate r = estimatePose(views, templateLandmarks(), robust);
  PoseOptions plain;
  plain.robust = false;
  PoseEstimate p = estimatePose(views, templateLandmarks(), plain);
  const double er = rotationAngleDeg(r.pose.rotation, truth.rotation);
  const double ep = rotationAngleDeg(p.pose.rotation, truth.rotation);
  std::cout << "outliers: robust " << er << " deg, plain " << ep << " deg\n";
  EXPECT_LT(er, 1.0);
  EXPECT_LE(er, ep);
}

TEST(Pose, BadInputIsAnError) {
  const Pose truth = truePose();
  auto views = project(truth, {camera("000", 0), camera("045", 45), camera("315", 315)});
  // One view only.
  EXPECT_THROW(estimatePose({views[0]}, templateLandmarks(), PoseOptions{}), Error);
  // Garbage landmarks in a view.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(100, 500);
  auto bad = views;
  for (auto& p : bad[2].points) p = Eigen::Vector2d(u(rng), u(rng));
  PoseOptions keep_all;  // (by default such a view may be left out: FalseFaceInOneView)
  keep_all.max_view_scale = 0;
  try {
    estimatePose(bad, templateLandmarks(), keep_all);
    FAIL() << "garbage landmarks gave a pose";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("315"), std::string::npos) << e.what();
  }
  // Views swapped (azimuths wrong): the fit is inconsistent or the head turned.
  auto swapped = views;
  std::swap(swapped[1].points, swapped[2].points);
  EXPECT_THROW(estimatePose(swapped, templateLandmarks(), PoseOptions{}), Error);
  // A head turned 90 degrees is not a plausible capture.
  Pose side = truth;
  side.rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_THROW(
      estimatePose(project(side, {camera("000", 0), camera("045", 45), camera("315", 315)}),
                   templateLandmarks(), PoseOptions{}),
      Error);
}

TEST(Pose, IndicesAndMeshTransform) {
  EXPECT_EQ(readLandmarkIndices(kSource + "/assets/ict/landmarks.txt")[30], 4857);
  TriMesh m;
  m.request_vertex_normals();
  m.request_face_normals();
  auto a = m.add_vertex(TriMesh::Point(0, 0, 0)), b = m.add_vertex(TriMesh::Point(1, 0, 0)),
       c = m.add_vertex(TriMesh::Point(0, 1, 0));
  m.add_face(a, b, c);
  m.update_normals();
  Pose p = truePose();
  TriMesh t = transformMesh(m, p);
  const auto q = t.point(b);
  const Eigen::Vector3d e = p.apply(Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(q[0], e.x(), 1e-9);
  EXPECT_NEAR(q[2], e.z(), 1e-9);
  const auto n = t.normal(a);
  const Eigen::Vector3d en = p.rotation * Eigen::Vector3d(0, 0, 1);
  EXPECT_NEAR(n[0], en.x(), 1e-9);
  EXPECT_NEAR(n[1], en.y(), 1e-9);
  EXPECT_THROW(landmarkVertices(m, {0, 5}, "tiny"), Error);
}

// A false face in one view (sintel's 315: dlib found a box half the face's size on the chin)
// fits the others only through its own scale, which the Huber weights cannot catch: the view
// is left out, and the two others are matched without the jaw, whose contour points carry a
// per-view bias (here 12 px outwards in 045, as dlib's on side views) that only a mirrored
// pair of side views cancels.
TEST(Pose, FalseFaceInOneViewIsLeftOut) {
  const Pose truth = truePose();
  auto views = project(truth, {camera("000", 0), camera("045", 45), camera("315", 315)}, 0.5);
  for (int i = 0; i <= 16; ++i) views[1].points[i].x() -= 15;  // the contour, sideways
  // 315's "face": a frontal pattern half the size, on the chin.
  const Eigen::Vector2d chin = views[2].points[8];
  for (size_t i = 0; i < 68; ++i)
    views[2].points[i] =
        chin + 0.5 * (views[0].points[i] - views[0].points[8]) + Eigen::Vector2d(-10, -20);
  const PoseEstimate e = estimatePose(views, templateLandmarks(), PoseOptions{});
  ASSERT_EQ(e.dropped, std::vector<std::string>{"315"});
  ASSERT_EQ(e.triangulation.cameras.size(), 2u);
  for (int i = 0; i <= 16; ++i) EXPECT_FALSE(e.triangulation.used[i]) << i;
  const double err = rotationAngleDeg(e.pose.rotation, truth.rotation);
  EXPECT_LT(err, 0.5);
  EXPECT_NEAR(e.pose.scale / truth.scale, 1.0, 0.01);
  // Kept, the false face turns the head; the two good views with the jaw are biased too.
  PoseOptions keep_all;
  keep_all.max_view_scale = 0;
  const double kept = rotationAngleDeg(
      estimatePose(views, templateLandmarks(), keep_all).pose.rotation, truth.rotation);
  PoseOptions two;
  const double jaw = rotationAngleDeg(
      estimatePose({views[0], views[1]}, templateLandmarks(), two).pose.rotation, truth.rotation);
  std::cout << "false face in 315: left out " << err << " deg, kept " << kept
            << " deg; 000 + 045 with the jaw " << jaw << " deg\n";
  EXPECT_GT(kept, 1.5);
  EXPECT_GT(jaw, 1.5);
  // Faces of the same size are all kept (the per-view scale refines a few per cent).
  auto same = project(truth, {camera("000", 0), camera("045", 45, 1.2), camera("315", 315, 0.9)});
  EXPECT_TRUE(estimatePose(same, templateLandmarks(), PoseOptions{}).dropped.empty());
  // Two views: nothing to leave out, a false face there is the residual check's to judge.
  EXPECT_THROW(estimatePose({views[0], views[2]}, templateLandmarks(), PoseOptions{}), Error);
}
