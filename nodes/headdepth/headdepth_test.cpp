// The head depth buffers (nodes/trace/head_depth.h): the rasteriser against a known surface,
// the file form round trip and its errors, and trace's mask test with buffers made ahead
// against the same test rasterising the head itself.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hairgraph/fs.h"
#include "hairgraph/mesh.h"
#include "hairgraph/node.h"
#include "head_depth.h"
#include "trace.h"

namespace hairgraph {
namespace {

namespace fs = std::filesystem;

std::string tempDir() {
  const fs::path d =
      fs::temp_directory_path() /
      ("headdepth_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
       ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d.string();
}

/// A closed box [x0,x1] x [y0,y1] x [z0,z1] of 12 triangles.
TriMesh box(double x0, double x1, double y0, double y1, double z0, double z1) {
  TriMesh m;
  TriMesh::VertexHandle v[8];
  for (int i = 0; i < 8; ++i)
    v[i] = m.add_vertex(TriMesh::Point(i & 1 ? x1 : x0, i & 2 ? y1 : y0, i & 4 ? z1 : z0));
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.add_face(v[t[0]], v[t[1]], v[t[2]]);
  return m;
}

bool sameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int r = 0; r < a.rows; ++r)
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  return true;
}

TEST(HeadDepth, BufferIsTheNearSurfaceOfABox) {
  // A box x 10..30, y -20..20, z -5..8 (world = pixel units, nominal camera of a 100 x 100
  // image: col = 50 + x, row = 50 - y). Seen from the front (000) its near face is z = 8;
  // from the side (090, toward +X) the near face is x = 30; from the back (180) z = -5 at
  // depth +5 along the camera's toward (0, 0, -1).
  const TriMesh head = box(10, 30, -20, 20, -5, 8);
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    const char* view;
    double az;
    int col, row;
    float depth;
  } cases[] = {{"000", 0, 70, 50, 8.f}, {"090", 90, 52, 50, 30.f}, {"180", 180, 30, 50, 5.f}};
  for (const Case& c : cases) {
    const Camera cam = Camera::nominal(c.view, c.az, 100, 100);
    const cv::Mat d = headDepthBuffer(cam, head, cv::Size(100, 100));
    ASSERT_EQ(d.type(), CV_32F);
    EXPECT_NEAR(d.at<float>(c.row, c.col), c.depth, 1e-4) << c.view;
    EXPECT_EQ(d.at<float>(5, 5), -inf) << c.view << ": a pixel off the box";
    EXPECT_NEAR(viewToward(cam).dot(cam.towardCamera()), 1.0, 1e-12) << c.view;
  }
  // Off the box's columns in the front view: no surface.
  const cv::Mat front = headDepthBuffer(Camera::nominal("000", 0, 100, 100), head, {100, 100});
  EXPECT_EQ(front.at<float>(50, 20), -inf);
  EXPECT_EQ(front.at<float>(50, 85), -inf);
}

TEST(HeadDepth, FileGivesBackTheBuffersBitForBit) {
  const TriMesh head = box(-12, 14, -30, 25, -9, 11);
  std::vector<HeadDepthView> views;
  for (int a = 0; a < 360; a += 45) {
    char name[8];
    std::snprintf(name, sizeof name, "%03d", a);
    HeadDepthView v;
    v.camera = Camera::nominal(name, a, 97, 131);
    v.camera.elevation_deg = a == 45 ? 3.5 : 0.0;  // a refined camera's fields survive too
    v.depth = headDepthBuffer(v.camera, head, {97, 131});
    views.push_back(v);
  }
  // A view the head misses entirely (an empty box).
  HeadDepthView none;
  none.camera = Camera::nominal("999", 10, 40, 30);
  none.camera.cx = 500;
  none.depth = headDepthBuffer(none.camera, head, {40, 30});
  ASSERT_EQ(cv::countNonZero(none.depth != -std::numeric_limits<float>::infinity()), 0);
  views.push_back(none);
  const std::string path = tempDir() + "/head.hgd";
  writeHeadDepths(path, views);
  const std::vector<HeadDepthView> back = readHeadDepths(path);
  ASSERT_EQ(back.size(), views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    EXPECT_TRUE(sameCamera(back[i].camera, views[i].camera)) << views[i].camera.view;
    EXPECT_TRUE(sameBits(back[i].depth, views[i].depth)) << views[i].camera.view;
  }
  // The same buffers give the same bytes (the cache compares hashes).
  const std::string again = tempDir() + "/again.hgd";
  writeHeadDepths(again, back);
  EXPECT_EQ(readFile(path), readFile(again));
  fs::remove_all(fs::path(path).parent_path());
}

TEST(HeadDepth, BadFilesAreClearErrors) {
  const std::string dir = tempDir();
  std::vector<HeadDepthView> views(1);
  views[0].camera = Camera::nominal("000", 0, 20, 10);
  views[0].depth = headDepthBuffer(views[0].camera, box(-3, 3, -2, 2, -1, 1), {20, 10});
  const std::string good = dir + "/good.hgd";
  writeHeadDepths(good, views);
  const std::string bytes = readFile(good);
  auto expectError = [&](const std::string& content, const std::string& what) {
    const std::string p = dir + "/bad.hgd";
    writeFileAtomic(p, content);
    try {
      readHeadDepths(p);
      ADD_FAILURE() << "no error for " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    }
  };
  expectError("not a head depth file at all", "a text file");
  expectError(bytes.substr(0, bytes.size() - 3), "a truncated file");
  expectError(bytes.substr(0, 14), "a file cut in the header");
  expectError(bytes + "x", "trailing bytes");
  std::string big = bytes;
  const uint32_t n = 1u << 30;
  std::memcpy(&big[8], &n, sizeof n);
  expectError(big, "a huge view count");
  EXPECT_THROW(readHeadDepths(dir + "/missing.hgd"), Error);
  // A buffer of the wrong size for its camera is refused when writing.
  views[0].depth = cv::Mat(3, 3, CV_32F, cv::Scalar(0));
  EXPECT_THROW(writeHeadDepths(dir + "/x.hgd", views), Error);
  fs::remove_all(dir);
}

TEST(HeadDepth, MaskTestWithBuffersMadeAheadIsTheMaskTestWithTheHead) {
  // A box head in front of part of a hair mask in eight views; points all around: the
  // views trace counts off the hair are the same whether it rasterises the head itself or
  // reads the buffers (bit for bit the same buffers).
  const TriMesh head = box(-15, 15, -25, 20, -12, 14);
  std::vector<std::pair<Camera, cv::Mat>> views;
  std::vector<cv::Mat> depths;
  for (int a = 0; a < 360; a += 45) {
    char name[8];
    std::snprintf(name, sizeof name, "%03d", a);
    const Camera cam = Camera::nominal(name, a, 120, 140);
    cv::Mat mask = cv::Mat::zeros(140, 120, CV_8U);
    cv::ellipse(mask, {60, 45}, {40, 30}, a, 0, 360, cv::Scalar(255), -1);
    views.emplace_back(cam, mask);
    depths.push_back(headDepthBuffer(cam, head, mask.size()));
  }
  MaskSet rasterised, read;
  rasterised.addAll(views, &head);
  read.addAll(views, depths);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-50, 50);
  int differ = 0, behind_head = 0, total = 0;
  MaskSet no_head;
  no_head.addAll(views, nullptr);
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const int a = rasterised.viewsOff(p, 2), b = read.viewsOff(p, 2);
    differ += a != b;
    behind_head += a != no_head.viewsOff(p, 2);
    ++total;
  }
  EXPECT_EQ(differ, 0) << "of " << total;
  EXPECT_GT(behind_head, 100)
      << "the head must hide points in some views for the test to mean anything";
  std::vector<cv::Mat> short_list(depths.begin(), depths.end() - 1);
  MaskSet bad;
  EXPECT_THROW(bad.addAll(views, short_list), Error);
}

}  // namespace
}  // namespace hairgraph
