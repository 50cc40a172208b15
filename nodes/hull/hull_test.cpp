#include "hull.h"

#include <hairgraph/node.h>

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

using namespace hairgraph;

namespace {

const int kAz[8] = {0, 45, 90, 135, 180, 225, 270, 315};

// Exact orthographic silhouettes of a sphere (radius r, centre c) in nominal cameras.
std::vector<MaskView> sphereViews(double r, const Eigen::Vector3d& c, int w = 240, int h = 240) {
  std::vector<MaskView> views;
  for (int az : kAz) {
    char name[8];
    std::snprintf(name, sizeof name, "%03d", az);
    MaskView v{Camera::nominal(name, az, w, h), cv::Mat::zeros(h, w, CV_8UC1)};
    const Eigen::Vector2d pc = v.camera.project(c);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if ((Eigen::Vector2d(x + 0.5, y + 0.5) - pc).norm() <= r) v.mask.at<uint8_t>(y, x) = 255;
    views.push_back(std::move(v));
  }
  return views;
}

double sphereIoU(const HullResult& h, double r, const Eigen::Vector3d& c) {
  std::vector<uint8_t> truth(h.frame.size(), 0);
  for (int k = 0; k < h.frame.nz; ++k)
    for (int j = 0; j < h.frame.ny; ++j)
      for (int i = 0; i < h.frame.nx; ++i)
        truth[h.frame.index(i, j, k)] = (h.frame.center(i, j, k) - c).norm() <= r;
  return volumeIoU(h.hull, truth);
}

}  // namespace

TEST(Hull, SphereFromAllViewsMatchesAnalyticSphere) {
  const Eigen::Vector3d c(6, -4, 3);
  auto views = sphereViews(70, c);
  HullParams p;
  p.min_views = 7;  // hair in all 8 views
  HullResult h = computeHull(views, p);
  EXPECT_EQ(std::max({h.frame.nx, h.frame.ny, h.frame.nz}), 90);
  const double iou = sphereIoU(h, 70, c);
  std::printf("sphere IoU (all 8 views) = %.4f, grid %d x %d x %d, voxel %.3f\n", iou, h.frame.nx,
              h.frame.ny, h.frame.nz, h.frame.voxel);
  EXPECT_GT(iou, 0.9);
}

TEST(Hull, PaperThresholdIsLooserThanAllViews) {
  // The paper's rule (hair in more than 3 of 8 views): 8 orthographic views 45 deg apart are
  // only 4 distinct silhouette directions (opposite views are mirror images), so "more than 3
  // views" means "inside 2 of the 4 silhouette cylinders" and the hull bulges along the
  // diagonals. It must contain the all-views hull; its IoU against the sphere is printed.
  const Eigen::Vector3d c(0, 0, 0);
  auto views = sphereViews(70, c);
  HullParams all;
  all.min_views = 7;
  HullResult loose = computeHull(views, HullParams{});
  HullResult tight = computeHull(views, all);
  const double iou = sphereIoU(loose, 70, c);
  std::printf("sphere IoU (min_views 3) = %.4f\n", iou);
  // Every filled voxel of the tight hull lies in the loose one (compare world positions).
  size_t missing = 0, total = 0;
  const auto& ft = tight.frame;
  const auto& fl = loose.frame;
  for (int k = 0; k < ft.nz; ++k)
    for (int j = 0; j < ft.ny; ++j)
      for (int i = 0; i < ft.nx; ++i) {
        if (!tight.hull[ft.index(i, j, k)]) continue;
        ++total;
        const Eigen::Vector3d v = fl.toVoxel(ft.center(i, j, k)).array().round();
        const int a = int(v.x()), b = int(v.y()), cc = int(v.z());
        if (!fl.inside(a, b, cc) || !loose.hull[fl.index(a, b, cc)]) ++missing;
      }
  EXPECT_LT(double(missing) / double(total), 0.01);
  EXPECT_LT(iou, 0.5);
}

TEST(Hull, GridIsTightAndPadded) {
  auto views = sphereViews(60, Eigen::Vector3d::Zero());
  HullParams p;
  p.min_views = 7;
  HullResult h = computeHull(views, p);
  const auto& f = h.frame;
  // Filled voxels reach to within padding (+1) of every face of the grid, never the border.
  int lo[3] = {1 << 30, 1 << 30, 1 << 30}, hi[3] = {-1, -1, -1};
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i)
        if (h.hull[f.index(i, j, k)]) {
          int c[3] = {i, j, k};
          for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], c[d]), hi[d] = std::max(hi[d], c[d]);
        }
  const int n[3] = {f.nx, f.ny, f.nz};
  for (int d = 0; d < 3; ++d) {
    EXPECT_GE(lo[d], 1);
    EXPECT_LE(lo[d], p.padding + 1);
    EXPECT_LE(n[d] - 1 - hi[d], p.padding + 1);
    EXPECT_GE(n[d] - 1 - hi[d], 1);
  }
}

TEST(Hull, OuterIsTheShell) {
  GridFrame f;
  f.nx = f.ny = f.nz = 7;
  std::vector<uint8_t> filled(f.size(), 0);
  for (int k = 1; k < 6; ++k)
    for (int j = 1; j < 6; ++j)
      for (int i = 1; i < 6; ++i) filled[f.index(i, j, k)] = 1;
  auto outer = outerVoxels(f, filled);
  int n = 0;
  for (auto o : outer) n += o;
  EXPECT_EQ(n, 125 - 27);
  EXPECT_FALSE(outer[f.index(3, 3, 3)]);
  EXPECT_TRUE(outer[f.index(1, 3, 3)]);
}

TEST(Hull, MorphologyRemovesIslandsAndKeepsBlocks) {
  GridFrame f;
  f.nx = f.ny = f.nz = 20;
  std::vector<uint8_t> filled(f.size(), 0);
  for (int k = 4; k < 14; ++k)
    for (int j = 4; j < 14; ++j)
      for (int i = 4; i < 14; ++i) filled[f.index(i, j, k)] = 1;
  filled[f.index(17, 17, 17)] = 1;  // floating island
  erodeDilate(f, filled, 2, 2);
  EXPECT_FALSE(filled[f.index(17, 17, 17)]);
  EXPECT_TRUE(filled[f.index(8, 8, 8)]);
  EXPECT_TRUE(filled[f.index(4, 8, 8)]);  // face centres survive an opening of a box
}

TEST(Hull, EmptyViewWarnsAndAllEmptyThrows) {
  auto views = sphereViews(50, Eigen::Vector3d::Zero(), 160, 160);
  views[2].mask.setTo(0);
  HullResult h = computeHull(views, HullParams{});
  ASSERT_EQ(h.warnings.size(), 1u);
  EXPECT_NE(h.warnings[0].find("090"), std::string::npos);
  for (auto& v : views) v.mask.setTo(0);
  EXPECT_THROW(computeHull(views, HullParams{}), Error);
}

TEST(Hull, AllHairViewWarns) {
  auto views = sphereViews(50, Eigen::Vector3d::Zero(), 160, 160);
  views[3].mask.setTo(255);
  HullResult h = computeHull(views, HullParams{});
  ASSERT_EQ(h.warnings.size(), 1u);
  EXPECT_NE(h.warnings[0].find("135"), std::string::npos);
}

TEST(Hull, MaskCameraSizeMismatchThrows) {
  auto views = sphereViews(50, Eigen::Vector3d::Zero(), 160, 160);
  views[1].camera.width = 100;
  EXPECT_THROW(computeHull(views, HullParams{}), Error);
}

TEST(Hull, FillMaskHolesFillsOnlyEnclosedNotHair) {
  // A ring of hair (hole inside) and a "C" open to the image border.
  cv::Mat m = cv::Mat::zeros(60, 100, CV_8UC1);
  cv::circle(m, cv::Point(25, 30), 20, cv::Scalar(255), cv::FILLED);
  cv::circle(m, cv::Point(25, 30), 8, cv::Scalar(0), cv::FILLED);  // the hole
  cv::rectangle(m, cv::Rect(60, 10, 40, 40), cv::Scalar(255), cv::FILLED);
  cv::rectangle(m, cv::Rect(70, 20, 30, 20), cv::Scalar(0), cv::FILLED);  // open to the right edge
  const int hole = cv::countNonZero(m == 0) - cv::countNonZero(fillMaskHoles(m) == 0);
  size_t filled = 0;
  const cv::Mat f = fillMaskHoles(m, &filled);
  EXPECT_EQ(int(filled), hole);
  EXPECT_GT(filled, 150u);                // the disc of radius 8
  EXPECT_EQ(f.at<uint8_t>(30, 25), 255);  // hole centre: filled
  EXPECT_EQ(f.at<uint8_t>(30, 85), 0);    // inside the C: reaches the border, kept
  EXPECT_EQ(f.at<uint8_t>(5, 5), 0);      // background
  EXPECT_EQ(cv::countNonZero((f >= 128) & (m < 128)), int(filled));
  EXPECT_EQ(cv::countNonZero((m >= 128) & (f < 128)), 0);  // hair stays hair
}

// countHairViews adds per-index products instead of projecting every voxel centre: the votes
// must be exactly those of projecting each centre with AffineProjection (same pixel for every
// voxel, also on pixel edges), for tilted, rolled and scaled cameras and an odd frame.
TEST(HullVotes, SeparableSumsAreTheProjection) {
  std::mt19937 rng(7);
  std::vector<MaskView> views;
  const int w = 301, h = 377;
  for (int v = 0; v < 8; ++v) {
    Camera c = Camera::nominal("v" + std::to_string(v), 45.0 * v + 3.3, w, h);
    c.elevation_deg = v == 2 ? 12.5 : 0.0;
    c.roll_deg = v == 5 ? -7.25 : 0.0;
    c.scale = v == 6 ? 1.37 : 1.0;
    cv::Mat m(h, w, CV_8UC1);
    cv::randu(m, 0, 256);
    views.push_back({c, m});
  }
  GridFrame f;
  f.nx = 37, f.ny = 29, f.nz = 23;
  f.voxel = 4.75;  // centres land on pixel edges now and then
  f.origin = Eigen::Vector3d(-88.0, -61.5, -50.25);
  const std::vector<uint8_t> votes = countHairViews(f, views);
  size_t differ = 0, some = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        int n = 0;
        for (const auto& v : views) {
          const Eigen::Vector2d px = detail::AffineProjection(v.camera)(f.center(i, j, k));
          const int c = int(std::floor(px.x())), r = int(std::floor(px.y()));
          if (c >= 0 && r >= 0 && c < w && r < h && v.mask.at<uint8_t>(r, c) >= 128) ++n;
        }
        differ += votes[f.index(i, j, k)] != n;
        some += n > 0;
      }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(some, f.size() / 2);  // the frame is seen, not off every image
}

TEST(Hull, SnappedFrameIsALatticeCoveringTheBox) {
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-31.7, 12.2, -8.9),
                                Eigen::Vector3d(40.3, 77.9, 50.1));
  const GridFrame f = snappedFrameForBox(box, 90, 16);
  // The voxel is one of 16 sizes per octave, within half a rung of the box's 90th.
  const double m = std::log2(f.voxel) * 16;
  EXPECT_NEAR(m, std::round(m), 1e-9);
  EXPECT_NEAR(std::log2(f.voxel / (72.0 / 90)), 0, 0.5 / 16 + 1e-9);
  for (int d = 0; d < 3; ++d) {
    const double o = f.origin[d] / f.voxel;
    EXPECT_NEAR(o, std::round(o), 1e-9) << d;  // centres at whole multiples of the voxel
    const int n = d == 0 ? f.nx : d == 1 ? f.ny : f.nz;
    EXPECT_LE(f.origin[d], box.min()[d]);
    EXPECT_GE(f.origin[d] + (n - 1) * f.voxel, box.max()[d]);
    EXPECT_LT(f.origin[d] + (n - 2) * f.voxel, box.max()[d]);
  }
  // rungs 0 is frameForBox.
  const GridFrame g = snappedFrameForBox(box, 90, 0), h = frameForBox(box, 90);
  EXPECT_EQ(g.voxel, h.voxel);
  EXPECT_EQ(g.origin, h.origin);
}

TEST(Hull, SnappedGridStaysPutWhenTheHairGrows) {
  // A sphere's silhouettes; then a small lock (a ball of radius 4 under the sphere, in every
  // view) is added, as re-segmenting adds a missed lock: the hull's box grows by a few
  // voxels, and every voxel of the grid centred on it moves. Snapped to the lattice, the
  // voxels stay put: the grid gains slices below, and the hull is the same voxel for voxel
  // away from the lock.
  const Eigen::Vector3d c(6, -4, 3), lock = c + Eigen::Vector3d(20, -72, 0);
  auto views = sphereViews(70, c);
  auto edited = views;
  for (auto& v : edited) {
    v.mask = v.mask.clone();
    const Eigen::Vector2d pc = v.camera.project(lock);
    cv::circle(v.mask, cv::Point(int(std::lround(pc.x())), int(std::lround(pc.y()))), 4,
               cv::Scalar(255), cv::FILLED);
  }
  HullParams p;
  p.min_views = 5;
  const HullResult a = computeHull(views, p), b = computeHull(edited, p);
  EXPECT_NE(a.frame.origin, b.frame.origin);  // centred on the box: every voxel moved
  p.snap = 16;
  const HullResult s = computeHull(views, p), t = computeHull(edited, p);
  EXPECT_EQ(s.frame.voxel, t.frame.voxel);
  // The same lattice: a voxel centre of one grid is a voxel centre of the other.
  size_t compared = 0, differ = 0;
  for (int k = 0; k < s.frame.nz; ++k)
    for (int j = 0; j < s.frame.ny; ++j)
      for (int i = 0; i < s.frame.nx; ++i) {
        const Eigen::Vector3d x = s.frame.center(i, j, k);
        const Eigen::Vector3d u = (x - t.frame.origin) / t.frame.voxel;
        ASSERT_NEAR((u - u.array().round().matrix()).norm(), 0, 1e-6);
        const Eigen::Vector3i q = u.array().round().cast<int>();
        if (!t.frame.inside(q.x(), q.y(), q.z()) || (x - lock).norm() < 20) continue;
        ++compared;
        differ += s.hull[s.frame.index(i, j, k)] != t.hull[t.frame.index(q.x(), q.y(), q.z())];
      }
  EXPECT_GT(compared, s.frame.size() / 2);
  EXPECT_EQ(differ, 0u);
  // The snapped hull is as good a sphere as the centred one.
  EXPECT_NEAR(sphereIoU(s, 70, c), sphereIoU(a, 70, c), 0.01);
}
