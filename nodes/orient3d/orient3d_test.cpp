#include "orient3d.h"

#include <hairgraph/node.h>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <cmath>

using namespace hairgraph;

namespace {

// Exact 2D orientation map of a constant 3D direction seen by a camera.
OrientView exactView(int az, const Eigen::Vector3d& dir, int w = 120, int h = 120,
                     float conf = 1.f) {
  char name[8];
  std::snprintf(name, sizeof name, "%03d", az);
  OrientView v{Camera::nominal(name, az, w, h), cv::Mat(h, w, CV_8UC1, cv::Scalar(255)), {}};
  const Eigen::Vector2d d2 = v.camera.project(dir) - v.camera.project(Eigen::Vector3d::Zero());
  double theta = std::atan2(-d2.y(), d2.x());  // pixel direction (cos t, -sin t)
  if (theta < 0) theta += M_PI;
  if (theta >= M_PI) theta -= M_PI;
  v.orient.angle = cv::Mat(h, w, CV_32F, cv::Scalar(float(theta)));
  // A direction along the viewing axis has no 2D orientation: the view knows nothing.
  v.orient.confidence = cv::Mat(h, w, CV_32F, cv::Scalar(d2.norm() < 1e-9 ? 0.f : conf));
  return v;
}

GridFrame cubeFrame(int n, double voxel) {
  GridFrame f;
  f.nx = f.ny = f.nz = n;
  f.voxel = voxel;
  f.origin = Eigen::Vector3d::Constant(-0.5 * voxel * (n - 1));
  return f;
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

}  // namespace

TEST(Orient3d, PlanesGiveTheirCommonLine) {
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.8, 0.5).normalized();
  std::vector<Eigen::Vector3d> n;
  for (double a : {0.0, 1.0, 2.2, 3.9})
    n.push_back(d.unitOrthogonal() * std::cos(a) + d.cross(d.unitOrthogonal()) * std::sin(a));
  double q2 = 0, q4 = 0;
  EXPECT_LT(angleDeg(orientationFromPlanes({n[0], n[1]}, {1, 1}, &q2), d), 1e-6);
  EXPECT_LT(angleDeg(orientationFromPlanes(n, {1, 2, 3, 4}, &q4), d), 1e-6);
  EXPECT_GT(q2, 0.8);
  EXPECT_NEAR(q4, 1.0, 1e-9);
  EXPECT_EQ(orientationFromPlanes({n[0]}, {1}).norm(), 0.0);
  EXPECT_EQ(orientationFromPlanes({n[0], n[0]}, {1, 1}).norm(), 0.0);
}

TEST(Orient3d, TwoExactViewsRecoverDirection) {
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.8, 0.5).normalized();
  std::vector<OrientView> views = {exactView(0, d), exactView(90, d)};
  GridFrame f = cubeFrame(20, 2.0);
  std::vector<float> outer(f.size(), 1.f);
  Orient3dResult r = computeOrientation3d(f, outer, views, Orient3dParams{});
  size_t n = 0;
  double worst = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const auto& o = r.orientation[f.index(i, j, k)];
        const Eigen::Vector3d p = f.center(i, j, k);
        const bool both = p.z() > 0 && p.x() > 0;  // faces both cameras (0: +z, 90: +x)
        EXPECT_EQ(o.squaredNorm() > 0, both) << i << " " << j << " " << k;
        if (!both) continue;
        ++n;
        worst = std::max(worst, angleDeg(o.cast<double>(), d));
        EXPECT_LE(o.y(), 0.f);  // stored pointing down
      }
  EXPECT_EQ(n, size_t(10 * 20 * 10));
  EXPECT_LT(worst, 0.1);
}

TEST(Orient3d, EightExactViewsRecoverDirection) {
  // (An exactly horizontal direction projects to horizontal lines in every view around Y, so
  // all planes coincide and it is undetermined: the test tilts it by 17 deg.)
  for (const Eigen::Vector3d& d : {Eigen::Vector3d(0.3, -0.8, 0.5), Eigen::Vector3d(1, -0.3, 0),
                                   Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(-0.2, 0.1, 1)}) {
    std::vector<OrientView> views;
    for (int az = 0; az < 360; az += 45) views.push_back(exactView(az, d.normalized()));
    GridFrame f = cubeFrame(16, 2.0);
    std::vector<float> outer(f.size(), 1.f);
    Orient3dResult r = computeOrientation3d(f, outer, views, Orient3dParams{});
    double worst = 0;
    size_t solved = 0;
    for (size_t i = 0; i < f.size(); ++i) {
      if (r.orientation[i].squaredNorm() == 0) continue;
      ++solved;
      worst = std::max(worst, angleDeg(r.orientation[i].cast<double>(), d));
    }
    EXPECT_GT(solved, f.size() * 9 / 10) << d.transpose();
    EXPECT_LT(worst, 0.1) << d.transpose();
    EXPECT_EQ(r.outer, f.size());
    EXPECT_GT(r.by_views[3] + r.by_views[4], 0u);
  }
}

TEST(Orient3d, ConfidenceWeightingResistsAnUnsureWrongView) {
  // Three views see the true direction with confidence 1; a fourth, wrong one has
  // confidence 0.05. Weighting by confidence keeps the truth; eq. 4 as printed (weights
  // 1/c^2) follows the unsure view.
  const Eigen::Vector3d d = Eigen::Vector3d(0.2, -1, 0.3).normalized();
  const Eigen::Vector3d wrong = Eigen::Vector3d(1, 0.1, 0).normalized();
  std::vector<OrientView> views = {exactView(0, d), exactView(45, d), exactView(90, d),
                                   exactView(315, wrong, 120, 120, 0.05f)};
  GridFrame f = cubeFrame(6, 2.0);
  std::vector<float> outer(f.size(), 0.f);
  const int probe[3] = {3, 3, 5};  // x,z > 0-ish: seen by all four
  outer[f.index(probe[0], probe[1], probe[2])] = 1;
  Orient3dParams pc, pp;
  pp.weighting = Weighting::Paper;
  auto rc = computeOrientation3d(f, outer, views, pc);
  auto rp = computeOrientation3d(f, outer, views, pp);
  const size_t idx = f.index(probe[0], probe[1], probe[2]);
  ASSERT_GT(rc.orientation[idx].squaredNorm(), 0);
  EXPECT_LT(angleDeg(rc.orientation[idx].cast<double>(), d), 3.0);
  EXPECT_GT(angleDeg(rp.orientation[idx].cast<double>(), d), 10.0);
}

TEST(Orient3d, BilinearSamplingWrapsAngles) {
  OrientMap m{cv::Mat(2, 2, CV_32F, cv::Scalar(0.f)), cv::Mat(2, 2, CV_32F, cv::Scalar(1.f))};
  m.angle.at<float>(0, 1) = float(M_PI - 0.02);  // nearly the same orientation as 0
  m.angle.at<float>(1, 1) = float(M_PI - 0.02);
  double t = 1;
  ASSERT_TRUE(sampleOrientation(m, 1.0, 1.0, &t));
  const double dist = std::min(t, M_PI - t);
  EXPECT_LT(dist, 0.011);
  m.confidence.setTo(0);
  EXPECT_FALSE(sampleOrientation(m, 1.0, 1.0, &t));
}

TEST(Orient3d, MismatchedSizesThrow) {
  std::vector<OrientView> views = {exactView(0, Eigen::Vector3d::UnitY())};
  views[0].mask = cv::Mat(10, 10, CV_8UC1, cv::Scalar(255));
  GridFrame f = cubeFrame(4, 1.0);
  EXPECT_THROW(computeOrientation3d(f, std::vector<float>(f.size(), 1.f), views, Orient3dParams{}),
               Error);
}
