#include "hairgraph/camera.h"
#include "hairgraph/landmarks.h"
#include "hairgraph/node.h"
#include "hairgraph/pose.h"
#include "test_util.h"

#include <Eigen/Geometry>
#include <cstdio>

using namespace hairgraph;

TEST(Landmarks, RoundTripAndValidation) {
  detail::TempDir d;
  Landmarks lm;
  lm.view = "045";
  lm.confidence = 0.75;
  for (int i = 0; i < 68; ++i) lm.points.emplace_back(i * 1.1 + 1.0 / 3, 700 - i * 0.3);
  writeLandmarks(d.file("l.yaml"), lm);
  Landmarks r = readLandmarks(d.file("l.yaml"));
  EXPECT_EQ(r.view, "045");
  EXPECT_EQ(r.confidence, 0.75);
  ASSERT_EQ(r.points.size(), 68u);
  for (int i = 0; i < 68; ++i) EXPECT_EQ(r.points[size_t(i)], lm.points[size_t(i)]);
  writeFileAtomic(d.file("short.yaml"), "version: 1\nview: '000'\npoints: [[1, 2], [3, 4]]\n");
  EXPECT_THROW(readLandmarks(d.file("short.yaml")), Error);
  writeFileAtomic(d.file("v2.yaml"), "version: 2\npoints: []\n");
  EXPECT_THROW(readLandmarks(d.file("v2.yaml")), Error);
  writeFileAtomic(d.file("bad.yaml"), "version: 1\npoints: [[1, 2\n");
  EXPECT_THROW(readLandmarks(d.file("bad.yaml")), Error);
  try {
    readLandmarks(d.file("short.yaml"));
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("points"), std::string::npos);
  }
  lm.points.pop_back();
  EXPECT_THROW(writeLandmarks(d.file("x.yaml"), lm), Error);
}

TEST(Pose, RoundTripAndValidation) {
  detail::TempDir d;
  Pose p;
  p.scale = 7.123456789012345;
  p.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  p.translation = Eigen::Vector3d(1.5, -2.25, 1e-3);
  p.residual = 0.8;
  writePose(d.file("p.yaml"), p);
  Pose r = readPose(d.file("p.yaml"));
  EXPECT_EQ(r.scale, p.scale);
  EXPECT_EQ(r.rotation, p.rotation);
  EXPECT_EQ(r.translation, p.translation);
  EXPECT_EQ(r.residual, p.residual);
  const Eigen::Vector3d q(3, 4, 5);
  EXPECT_LT((r.applyInverse(r.apply(q)) - q).norm(), 1e-12);
  writeFileAtomic(d.file("r8.yaml"),
                  "version: 1\nscale: 1\nrotation: [1,0,0,0,1,0,0,0]\ntranslation: [0,0,0]\n");
  EXPECT_THROW(readPose(d.file("r8.yaml")), Error);
  writeFileAtomic(d.file("nr.yaml"),
                  "version: 1\nscale: 1\nrotation: [2,0,0,0,1,0,0,0,1]\ntranslation: [0,0,0]\n");
  EXPECT_THROW(readPose(d.file("nr.yaml")), Error);
  writeFileAtomic(d.file("ns.yaml"),
                  "version: 1\nrotation: [1,0,0,0,1,0,0,0,1]\ntranslation: [0,0,0]\n");
  EXPECT_THROW(readPose(d.file("ns.yaml")), Error);
  writeFileAtomic(d.file("txt.yaml"),
                  "version: 1\nscale: abc\nrotation: [1,0,0,0,1,0,0,0,1]\ntranslation: [0,0,0]\n");
  EXPECT_THROW(readPose(d.file("txt.yaml")), Error);
  writeFileAtomic(d.file("list.yaml"), "- 1\n- 2\n");
  EXPECT_THROW(readPose(d.file("list.yaml")), Error);
  EXPECT_THROW(readPose(d.file("missing.yaml")), Error);
}

TEST(Camera, NominalFormulas) {
  const double eps = 1e-12;
  Camera c0 = Camera::nominal("000", 0, 540, 720);
  EXPECT_EQ(c0.cx, 270);
  EXPECT_EQ(c0.cy, 360);
  // Azimuth 0: +X (subject's left) projects right of centre, +Y above.
  EXPECT_GT(c0.project({10, 0, 0}).x(), 270);
  EXPECT_LT(c0.project({0, 10, 0}).y(), 360);
  EXPECT_LT((c0.project({10, 20, 30}) - Eigen::Vector2d(280, 340)).norm(), eps);
  EXPECT_LT((c0.towardCamera() - Eigen::Vector3d(0, 0, 1)).norm(), eps);
  // Azimuth 90: the face (+Z) projects left of centre.
  Camera c90 = Camera::nominal("090", 90, 540, 720);
  EXPECT_LT(c90.project({0, 0, 10}).x(), 270 - 9.999);
  EXPECT_LT((c90.towardCamera() - Eigen::Vector3d(1, 0, 0)).norm(), eps);
  Camera c45 = Camera::nominal("045", 45, 540, 720);
  const double a = 45 * M_PI / 180;
  EXPECT_LT((c45.right() - Eigen::Vector3d(std::cos(a), 0, -std::sin(a))).norm(), eps);
  EXPECT_LT((c45.towardCamera() - Eigen::Vector3d(std::sin(a), 0, std::cos(a))).norm(), eps);
  EXPECT_LT((c45.up() - Eigen::Vector3d(0, 1, 0)).norm(), eps);
  // liftDirection inverts the projection of directions.
  const Eigen::Vector3d w = c45.liftDirection({3, -4});
  EXPECT_NEAR(w.norm(), 1, eps);
  const Eigen::Vector2d dp = c45.project(w) - c45.project({0, 0, 0});
  EXPECT_LT((dp - Eigen::Vector2d(0.6, -0.8)).norm(), 1e-12);
  EXPECT_NEAR(w.dot(c45.towardCamera()), 0, eps);
}

TEST(Camera, ElevationAndRoll) {
  const double eps = 1e-12;
  for (double az : {0.0, 45.0, 135.0, 270.0}) {
    Camera c = Camera::nominal("x", az, 100, 100);
    c.elevation_deg = 30;
    c.roll_deg = 10;
    const Eigen::Vector3d r = c.right(), u = c.up(), f = c.towardCamera();
    EXPECT_NEAR(r.norm(), 1, eps);
    EXPECT_NEAR(u.norm(), 1, eps);
    EXPECT_NEAR(r.dot(u), 0, eps);
    EXPECT_LT((r.cross(u) - f).norm(), 1e-12);  // right-handed
  }
  // Elevation 30: the camera is above, so the toward-camera vector points up by 30 deg and
  // a point on the vertical axis foreshortens by cos 30.
  Camera e = Camera::nominal("000", 0, 100, 100);
  e.elevation_deg = 30;
  EXPECT_NEAR(e.towardCamera().y(), 0.5, 1e-12);
  EXPECT_NEAR(e.project({0, 10, 0}).y(), 50 - 10 * std::cos(M_PI / 6), 1e-12);
  // The top of a head facing the camera (+Y) and the face (+Z, toward the camera) both
  // shift: a point in front of the head moves down in the image when seen from above.
  EXPECT_GT(e.project({0, 0, 10}).y(), 50);
  EXPECT_NEAR(e.right().x(), 1, 1e-12);
  // Roll 90: image right becomes world up.
  Camera q = Camera::nominal("000", 0, 100, 100);
  q.roll_deg = 90;
  EXPECT_LT((q.right() - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  EXPECT_LT((q.up() - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((q.towardCamera() - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
}

TEST(Camera, FileRoundTripAndValidation) {
  detail::TempDir d;
  CameraSet s;
  for (int i = 0; i < 8; ++i) {
    char view[8];
    std::snprintf(view, sizeof view, "%03d", i * 45);
    Camera c = Camera::nominal(view, i * 45, 540, 720);
    c.scale = 1.0 + i * 0.01;
    c.elevation_deg = i * 0.5;
    c.roll_deg = -i * 0.25;
    s.cameras.push_back(c);
  }
  writeCameras(d.file("c.yaml"), s);
  CameraSet r = readCameras(d.file("c.yaml"));
  ASSERT_EQ(r.cameras.size(), 8u);
  for (size_t i = 0; i < 8; ++i) {
    const Camera &a = s.cameras[i], &b = r.cameras[i];
    EXPECT_EQ(a.view, b.view);
    EXPECT_EQ(a.azimuth_deg, b.azimuth_deg);
    EXPECT_EQ(a.elevation_deg, b.elevation_deg);
    EXPECT_EQ(a.roll_deg, b.roll_deg);
    EXPECT_EQ(a.scale, b.scale);
    EXPECT_EQ(a.cx, b.cx);
    EXPECT_EQ(a.cy, b.cy);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
  }
  EXPECT_EQ(r.find("090").azimuth_deg, 90);
  EXPECT_THROW(r.find("999"), Error);
  writeFileAtomic(d.file("nocx.yaml"),
                  "version: 1\ncameras:\n  - {view: '000', azimuth_deg: 0, cy: 3}\n");
  EXPECT_THROW(readCameras(d.file("nocx.yaml")), Error);
  try {
    readCameras(d.file("nocx.yaml"));
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cameras[0].cx"), std::string::npos) << e.what();
  }
  writeFileAtomic(d.file("dup.yaml"),
                  "version: 1\ncameras:\n  - {view: '000', azimuth_deg: 0, cx: 1, cy: 3}\n"
                  "  - {view: '000', azimuth_deg: 0, cx: 1, cy: 3}\n");
  EXPECT_THROW(readCameras(d.file("dup.yaml")), Error);
  writeFileAtomic(d.file("nov.yaml"), "cameras: []\n");
  EXPECT_THROW(readCameras(d.file("nov.yaml")), Error);
}
