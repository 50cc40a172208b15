#include "eval.h"

#include "hairgraph/fs.h"
#include "hairgraph/hairio.h"
#include "hairgraph/image.h"
#include "hairgraph/landmarks.h"
#include "hairgraph/node.h"
#include "hairgraph/paths.h"

#include <gtest/gtest.h>

#include <OpenMesh/Core/IO/MeshIO.hh>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <random>

using namespace hairgraph;
using namespace hairgraph::eval;

namespace {

class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = (std::filesystem::temp_directory_path() /
             ("hairgraph_eval_" + std::to_string(rd()) + std::to_string(rd())))
                .string();
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string operator/(const std::string& n) const { return path_ + "/" + n; }

 private:
  std::string path_;
};

// A tiny "hairstyle": clusters of three roots (a 1 mm triangle each) 5 cm (`gap`) apart along z,
// every strand straight, 10 cm long, tilted 45 deg in the x-y plane: d = (c, -c, 0).
const float kC = float(std::sqrt(0.5));

struct Tiny {
  TriMesh growth;  // template frame; one vertex per strand
  Strands strands;
};

Tiny tiny(const Eigen::Vector3f& shift = Eigen::Vector3f::Zero(), float gap = 5.f) {
  Tiny t;
  const Eigen::Vector3f d(kC, -kC, 0);
  const Eigen::Vector3f off[3] = {{0, 0, 0}, {0, 0, 0.1f}, {0.05f, 0, 0.05f}};
  for (int c = 0; c < 4; ++c) {
    TriMesh::VertexHandle vh[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f r = Eigen::Vector3f(0, 0, gap * c) + off[k] + shift;
      vh[k] = t.growth.add_vertex(TriMesh::Point(r.x(), r.y(), r.z()));
      std::vector<Eigen::Vector3f> p;
      for (int m = 0; m <= 10; ++m) p.push_back(r + float(m) * d);
      t.strands.add(p);
    }
    t.growth.add_face(vh[0], vh[1], vh[2]);
  }
  return t;
}

}  // namespace

TEST(Eval, ResampleSpacingAndTangents) {
  const Tiny t = tiny();
  const OrientedPoints p = resample(t.strands, 0.1);
  EXPECT_EQ(p.size(), 12u * 101u);
  for (size_t i = 0; i < p.size(); ++i)
    EXPECT_NEAR(p.t[i].dot(Eigen::Vector3f(kC, -kC, 0)), 1, 1e-5);
  EXPECT_LT((p.p[1] - p.p[0]).norm() - 0.1f, 1e-5f);
}

TEST(Eval, PointIndexIsExact) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> U(-2, 2);
  OrientedPoints a, b;
  for (int i = 0; i < 3000; ++i) {
    a.p.emplace_back(U(rng), U(rng), U(rng));
    a.t.push_back(Eigen::Vector3f(U(rng), U(rng), U(rng)).normalized());
    b.p.emplace_back(U(rng), U(rng), U(rng));
    b.t.push_back(Eigen::Vector3f(U(rng), U(rng), U(rng)).normalized());
  }
  const double dist = 0.3, ang = 30;
  const double ca = std::cos(ang * M_PI / 180) - 1e-7;
  size_t brute = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    bool hit = false;
    for (size_t j = 0; j < b.size() && !hit; ++j)
      hit = (a.p[i] - b.p[j]).squaredNorm() <= float(dist * dist) &&
            std::abs(a.t[i].dot(b.t[j])) >= ca;
    brute += hit;
  }
  EXPECT_DOUBLE_EQ(matchedFraction(a, b, dist, ang), double(brute) / double(a.size()));
  EXPECT_GT(brute, 100u);
}

TEST(Eval, InterpolationBlendsTriangleGuides) {
  const Tiny t = tiny();
  const Strands s = interpolateGuides(t.strands, t.growth, 400, 7, true, 11);
  EXPECT_GT(s.count(), 12u + 300u);
  EXPECT_LT(s.count(), 12u + 500u);
  // Every interpolated root lies inside its 1 mm triangle, and strands stay straight.
  for (size_t i = 12; i < s.count(); ++i) {
    const Eigen::Vector3f r = s.strand(i)[0];
    EXPECT_NEAR(r.y(), 0, 1e-6);
    EXPECT_NEAR(std::fmod(r.z() + 1, 5.f) - 1, 0.05, 0.051);
    EXPECT_LT(((s.strand(i)[10] - r) - 10 * Eigen::Vector3f(kC, -kC, 0)).norm(), 1e-4);
  }
  TriMesh bad = t.growth;
  bad.add_vertex(TriMesh::Point(0, 0, 0));
  EXPECT_THROW(interpolateGuides(t.strands, bad, 10), Error);
}

TEST(Eval, ShiftedByOneCentimetre) {
  // Shifting by s = 1 cm along x moves each point 7.07 mm away from its own strand's line
  // (s has 7.07 mm along d = (c,-c,0) and 7.07 mm across); the other lines of a cluster are
  // within 1 mm, so no point comes within 6.07 mm: nothing matches at 2 or 5 mm. At 10 mm
  // every point matches except, per strand, the one end point whose nearest partner is
  // exactly 10 mm away: precision and recall in [100/101, 1].
  const Tiny truth = tiny(), res = tiny({1, 0, 0});
  const OrientedPoints tp = resample(truth.strands, 0.1);
  const OrientedPoints gp = resample(res.strands, 0.1);
  const Strands interp = interpolateGuides(res.strands, res.growth, 600, 3, true);
  const OrientedPoints ip = resample(interp, 0.1);
  const auto sc = precisionRecall(gp, ip, tp, defaultThresholds());
  ASSERT_EQ(sc.size(), 3u);
  EXPECT_EQ(sc[0].precision, 0);
  EXPECT_EQ(sc[0].recall, 0);
  EXPECT_EQ(sc[1].precision, 0);
  EXPECT_EQ(sc[1].recall, 0);
  EXPECT_EQ(sc[1].f1, 0);
  EXPECT_GE(sc[2].precision, 100.0 / 101 - 1e-9);
  EXPECT_GE(sc[2].recall, 100.0 / 101 - 1e-9);
  EXPECT_GE(sc[2].f1, 100.0 / 101 - 1e-9);
  // The 10 mm match needs the angle too: the same strands turned by 50 deg fail at 45 deg.
  OrientedPoints turned = gp;
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(float(50 * M_PI / 180), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  for (auto& t : turned.t) t = R * t;
  EXPECT_EQ(matchedFraction(turned, tp, 1.0, 45), 0);
}

TEST(Eval, PoseAndMaskAndOrientation) {
  Pose t;
  t.scale = 20;
  t.translation = Eigen::Vector3d(1, 2, 3);
  Pose r = t;
  r.rotation = Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  r.translation += Eigen::Vector3d(20, 0, 0);
  r.scale = 21;
  const PoseError e = poseError(t, r);
  EXPECT_NEAR(e.rotation_deg, 3, 1e-9);
  EXPECT_NEAR(e.translation_cm, 1, 1e-12);
  EXPECT_NEAR(e.scale_percent, 5, 1e-12);
  cv::Mat a(10, 10, CV_8UC1, cv::Scalar(0)), b = a.clone();
  a(cv::Rect(0, 0, 4, 10)).setTo(255);  // 40 px
  b(cv::Rect(2, 0, 4, 10)).setTo(255);  // 40 px, 20 shared
  EXPECT_DOUBLE_EQ(maskIoU(a, b), 20.0 / 60.0);
  OrientMap tm{cv::Mat(10, 10, CV_32F, cv::Scalar(0.1f)), cv::Mat(10, 10, CV_32F, cv::Scalar(1))};
  OrientMap rm{cv::Mat(10, 10, CV_32F, cv::Scalar(float(M_PI - 0.1))),
               cv::Mat(10, 10, CV_32F, cv::Scalar(1))};
  rm.confidence(cv::Rect(0, 0, 2, 10)).setTo(0);
  const AngleStats o = orient2dError(tm, a, rm);  // 0.1 vs pi-0.1: 0.2 rad apart mod pi
  EXPECT_EQ(o.count, 20u);
  EXPECT_DOUBLE_EQ(o.coverage, 0.5);
  EXPECT_NEAR(o.median_deg, 0.2 * 180 / M_PI, 1e-4);
}

namespace {

// Writes a capture truth and a run result of the tiny hairstyle; the result's strands are
// the truth's moved by `shift` (template frame).
void writeCase(const TempDir& d, const Eigen::Vector3f& shift) {
  const Tiny truth = tiny(), res = tiny(shift);
  std::filesystem::create_directories(d / "truth");
  for (const char* s : {"stages/masks", "stages/orient", "stages/landmarks"})
    std::filesystem::create_directories(d / ("out/" + std::string(s)));
  writeUscData(d / "truth/strands.data", truth.strands);
  writeMesh(d / "truth/head.obj", truth.growth);  // roots lie on this "head"
  writeStrands(d / "out/stages/strands.hgs", res.strands);
  writeMesh(d / "out/stages/growth.obj", res.growth);
  Pose pose;
  pose.scale = 10;  // px per cm
  pose.translation = Eigen::Vector3d(5, 0, -3);
  writePose(d / "truth/pose.yaml", pose);
  writePose(d / "out/stages/pose.yaml", pose);
  cv::Mat mask(30, 20, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(5, 5, 10, 20)).setTo(255);
  writeImage(d / "truth/000.mask.png", mask);
  writeImage(d / "out/stages/masks/000.png", mask);
  OrientMap om{cv::Mat(30, 20, CV_32F, cv::Scalar(1.f)), cv::Mat(30, 20, CV_32F, cv::Scalar(0.f))};
  om.confidence.setTo(1.f, mask);
  writeOrientMap(d / "truth/000.orient.exr", om);
  writeOrientMap(d / "out/stages/orient/000.exr", om);
  Landmarks lm;
  lm.view = "000";
  for (int i = 0; i < 68; ++i) lm.points.emplace_back(i, 2 * i);
  writeLandmarks(d / "truth/000.landmarks.yaml", lm);
  writeLandmarks(d / "out/stages/landmarks/000.yaml", lm);
  // Hull and orientation grids in the world frame: the true hair volume and field.
  GridSet g;
  g.frame.voxel = 2.0;  // px
  g.frame.origin = Eigen::Vector3d(-10, -90, -20);
  g.frame.nx = 90;
  g.frame.ny = 60;
  g.frame.nz = 220;
  const VoxelMask vol = voxelizeStrandsInFrame(res.strands, pose, g.frame, 1);
  std::vector<float> hull(vol.on.begin(), vol.on.end()), outer(g.frame.size(), 0.f);
  for (size_t i = 0; i < outer.size(); i += 2) outer[i] = hull[i];
  g.scalars["hull"] = hull;
  g.scalars["outer"] = outer;
  g.vectors["orientation"] = trueOrientation(res.strands, pose, g.frame);
  writeGrids(d / "out/stages/orient3d.vdb", g);
  GridSet h = g;
  h.vectors.clear();
  h.scalars.erase("outer");
  writeGrids(d / "out/stages/hull.vdb", h);
}

}  // namespace

TEST(Eval, TruthAgainstItself) {
  TempDir d;
  writeCase(d, Eigen::Vector3f::Zero());
  Options opt;
  opt.truth_dir = d / "truth";
  opt.result_dir = d / "out";
  const Report r = evaluate(opt);
  ASSERT_EQ(r.views.size(), 1u);
  EXPECT_EQ(*r.views[0].mask_iou, 1.0);
  EXPECT_EQ(r.views[0].orient2d->median_deg, 0.0);
  EXPECT_EQ(r.views[0].orient2d->p90_deg, 0.0);
  EXPECT_EQ(r.views[0].orient2d->coverage, 1.0);
  EXPECT_EQ(r.views[0].landmarks_px->max, 0.0);
  ASSERT_TRUE(r.pose);
  EXPECT_EQ(r.pose->rotation_deg, 0.0);
  EXPECT_EQ(r.pose->translation_cm, 0.0);
  EXPECT_EQ(r.pose->scale_percent, 0.0);
  ASSERT_TRUE(r.hull && r.hull->volume);
  EXPECT_EQ(r.hull->volume->iou, 1.0);
  ASSERT_TRUE(r.orient3d && r.orient3d->outer && r.orient3d->inside);
  EXPECT_GT(r.orient3d->outer->count, 100u);
  EXPECT_GT(r.orient3d->inside->count, 100u);
  EXPECT_LT(r.orient3d->outer->p90_deg, 1e-3);
  EXPECT_LT(r.orient3d->inside->p90_deg, 1e-3);
  ASSERT_TRUE(r.strands);
  EXPECT_EQ(r.strands->guides, 12u);
  EXPECT_GT(r.strands->interpolated, 0u);
  for (const auto& s : r.strands->scores) {
    EXPECT_EQ(s.precision, 1.0);
    EXPECT_EQ(s.recall, 1.0);
    EXPECT_EQ(s.f1, 1.0);
  }
  EXPECT_EQ(r.strands->outside_fraction, 0.0);
  EXPECT_LT(r.strands->root_distance.max, 1e-6);
  EXPECT_TRUE(r.notes.empty()) << r.notes.front();
  const std::string j = toJson(r), t = toTable(r);
  EXPECT_NE(j.find("\"f1\": 1"), std::string::npos);
  EXPECT_NE(t.find("precision"), std::string::npos);
}

TEST(Eval, TrueHairVolumeIsWhatWasRendered) {
  // A real model's file holds few strands; the photos show them densified (hairgraph-synth
  // writes what it rendered as truth/rendered.data). Guides midway between the true
  // clusters (3.5 cm from each, 7 cm apart) lie in the rendered hair but 3 cm off a volume
  // of the file's strands alone, and so would the truth in the guide format (--ceiling).
  TempDir d;
  writeCase(d, Eigen::Vector3f::Zero());
  const Tiny truth = tiny(Eigen::Vector3f::Zero(), 7.f),
             res = tiny(Eigen::Vector3f(0, 0, 3.5f), 7.f);
  writeUscData(d / "truth/strands.data", truth.strands);
  writeStrands(d / "out/stages/strands.hgs", res.strands);
  writeMesh(d / "out/stages/growth.obj", res.growth);
  Options opt;
  opt.truth_dir = d / "truth";
  opt.result_dir = d / "out";
  opt.ceiling_vertices = 8;
  const Report thin = evaluate(opt);
  ASSERT_TRUE(thin.strands && thin.strands->ceiling);
  EXPECT_EQ(thin.strands->volume_from, "strands.data");
  EXPECT_EQ(thin.strands->guides_beyond, 12u);
  EXPECT_EQ(thin.strands->roots_beyond, 12u);
  // Rendered: each cluster blended with the next at 0.1, 0.2, ... (as densifyStrands does
  // between neighbours); the last cluster's guides lie 3.5 cm past the hair's end.
  Strands rendered = truth.strands;
  for (size_t i = 0; i + 3 < truth.strands.count(); ++i)
    for (int w = 1; w < 10; ++w) {
      std::vector<Eigen::Vector3f> p;
      for (size_t k = 0; k < truth.strands.size(i); ++k)
        p.push_back((1 - 0.1f * w) * truth.strands.strand(i)[k] +
                    0.1f * w * truth.strands.strand(i + 3)[k]);
      rendered.add(p);
    }
  writeUscData(d / "truth/rendered.data", rendered);
  const Report full = evaluate(opt);
  ASSERT_TRUE(full.strands && full.strands->ceiling);
  EXPECT_EQ(full.strands->volume_from, "rendered.data");
  EXPECT_EQ(full.strands->volume_strands, rendered.count());
  EXPECT_EQ(full.strands->beyond, (std::vector<size_t>{9, 10, 11}));
  EXPECT_EQ(full.strands->roots_beyond, 3u);
  EXPECT_LT(full.strands->outside_fraction, thin.strands->outside_fraction);
  // The ceiling guides (the nearest true strand pinned on each vertex, 3.5 cm from its root)
  // leave neither volume by more than their roots force.
  EXPECT_TRUE(thin.strands->ceiling->beyond.empty());
  EXPECT_TRUE(full.strands->ceiling->beyond.empty());
  EXPECT_LT(full.strands->ceiling->excursion.max, 1.0);
  // Precision and recall are scored against what was rendered too: the guides lie on the
  // rendered blends halfway between the file's clusters (all but the last cluster's), 3.5 cm
  // from any file strand. --file-truth scores against the file's strands, as before.
  EXPECT_EQ(thin.strands->truth_from, "strands.data");
  EXPECT_EQ(full.strands->truth_from, "rendered.data");
  EXPECT_EQ(full.strands->truth_strands, rendered.count());
  EXPECT_EQ(thin.strands->scores[0].precision, 0.0);
  EXPECT_GT(full.strands->scores[0].precision, 0.7);
  opt.file_truth = true;
  const Report file = evaluate(opt);
  ASSERT_TRUE(file.strands);
  EXPECT_EQ(file.strands->truth_from, "strands.data");
  EXPECT_EQ(file.strands->truth_strands, truth.strands.count());
  EXPECT_EQ(file.strands->scores[0].precision, 0.0);
  EXPECT_EQ(file.strands->volume_from, "rendered.data");
  EXPECT_EQ(file.strands->beyond, full.strands->beyond);
}

TEST(Eval, HullIsScoredAgainstWhatWasRendered) {
  // The hull's true volume is the rendered hair too: a hull made of the file's strands keeps
  // all of them, but only part of a rendering that also holds strands 3 cm beside them. The
  // true orientation stays the file's strands, so the orientation scores do not move.
  TempDir d;
  writeCase(d, Eigen::Vector3f::Zero());
  Options opt;
  opt.truth_dir = d / "truth";
  opt.result_dir = d / "out";
  const Report thin = evaluate(opt);
  ASSERT_TRUE(thin.hull && thin.hull->volume && thin.orient3d && thin.orient3d->outer);
  EXPECT_EQ(thin.hull->volume_from, "strands.data");
  EXPECT_EQ(thin.hull->volume->iou, 1.0);
  Strands rendered = tiny().strands;
  const Strands beside = tiny(Eigen::Vector3f(3, 0, 0)).strands;
  for (size_t i = 0; i < beside.count(); ++i) {
    const Eigen::Vector3f* s = beside.strand(i);
    rendered.add(std::vector<Eigen::Vector3f>(s, s + beside.size(i)));
  }
  writeUscData(d / "truth/rendered.data", rendered);
  const Report full = evaluate(opt);
  ASSERT_TRUE(full.hull && full.hull->volume && full.orient3d && full.orient3d->outer);
  EXPECT_EQ(full.hull->volume_from, "rendered.data");
  EXPECT_EQ(full.orient3d->volume_from, "rendered.data");
  EXPECT_GT(full.hull->volume->truth_voxels, thin.hull->volume->truth_voxels);
  EXPECT_EQ(full.hull->volume->hull_voxels, thin.hull->volume->hull_voxels);
  EXPECT_LT(full.hull->volume->coverage, 0.6);
  EXPECT_LT(full.hull->volume->iou, 0.6);
  EXPECT_EQ(full.orient3d->outer->count, thin.orient3d->outer->count);
  EXPECT_EQ(full.orient3d->outer->median_deg, thin.orient3d->outer->median_deg);
}

TEST(Eval, ShiftedResultEndToEnd) {
  TempDir d;
  writeCase(d, Eigen::Vector3f(1, 0, 0));
  Options opt;
  opt.truth_dir = d / "truth";
  opt.result_dir = d / "out/stages";
  const Report r = evaluate(opt);
  ASSERT_TRUE(r.strands);
  EXPECT_EQ(r.strands->scores[0].f1, 0.0);
  EXPECT_EQ(r.strands->scores[1].f1, 0.0);
  EXPECT_GE(r.strands->scores[2].f1, 100.0 / 101 - 1e-9);
  // Roots 1 cm off along x from 1 mm triangles in the plane y = 0: 0.95 .. 1 cm away.
  EXPECT_GE(r.strands->root_distance.median, 0.95 - 1e-6);
  EXPECT_LE(r.strands->root_distance.max, 1.0 + 1e-6);
  // The hull was built from the shifted strands: 10 px off a 2 px grid, it misses the truth.
  EXPECT_LT(r.hull->volume->iou, 0.5);
}

TEST(Eval, MissingFoldersAreErrors) {
  Options opt;
  opt.truth_dir = "/nonexistent/truth";
  opt.result_dir = "/nonexistent/out";
  EXPECT_THROW(evaluate(opt), Error);
}

TEST(Eval, RootDistanceMatchesBruteForce) {
  // A sphere-like mesh (an icosphere-ish UV sphere) and roots inside, outside and far away.
  TriMesh m;
  const int nu = 24, nv = 12;
  std::vector<TriMesh::VertexHandle> vh;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
      vh.push_back(m.add_vertex(TriMesh::Point(8 * std::sin(th) * std::cos(ph), 8 * std::cos(th),
                                               8 * std::sin(th) * std::sin(ph))));
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const auto a = vh[size_t(j * nu + i)], b = vh[size_t(j * nu + (i + 1) % nu)];
      const auto c = vh[size_t((j + 1) * nu + i)], d = vh[size_t((j + 1) * nu + (i + 1) % nu)];
      if (j > 0) m.add_face(a, b, c);
      if (j + 1 < nv) m.add_face(b, d, c);
    }
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> U(-30, 30);
  Strands s;
  for (int i = 0; i < 200; ++i)
    s.add({Eigen::Vector3f(U(rng), U(rng), U(rng)) * (i % 3 ? 0.3f : 1.f)});
  const DistanceStats fast = rootDistance(s, m);
  // Brute force over all triangles, by sampling their surfaces finely (upper bound) and
  // vertex distances: the exact value must not exceed the sampled minimum.
  std::vector<double> brute;
  for (size_t i = 0; i < s.count(); ++i) {
    const Eigen::Vector3f p = s.strand(i)[0];
    double best = 1e300;
    for (auto f : m.faces()) {
      Eigen::Vector3f v[3];
      int k = 0;
      for (auto fv : m.fv_range(f))
        v[k++] = Eigen::Vector3d(m.point(fv)[0], m.point(fv)[1], m.point(fv)[2]).cast<float>();
      for (int a = 0; a <= 20; ++a)
        for (int b = 0; a + b <= 20; ++b)
          best = std::min(
              best,
              double(
                  (p - (v[0] + (v[1] - v[0]) * (a / 20.f) + (v[2] - v[0]) * (b / 20.f))).norm()));
    }
    brute.push_back(best);
  }
  const DistanceStats b = stats(brute);
  EXPECT_EQ(fast.count, 200u);
  EXPECT_LE(fast.max, b.max + 1e-5);
  EXPECT_NEAR(fast.median, b.median, 0.05);
  EXPECT_NEAR(fast.max, b.max, 0.05);
}

TEST(Eval, VolumeDistanceIsTheExactDistanceTransform) {
  // A random sparse voxel set; the transform must equal the brute-force distance between
  // voxel centres, inside the frame and in its padding.
  VoxelMask m;
  m.frame.voxel = 0.5;
  m.frame.origin = Eigen::Vector3d(-3, 1, 2);
  m.frame.nx = 13;
  m.frame.ny = 9;
  m.frame.nz = 11;
  m.on.assign(m.frame.size(), 0);
  std::mt19937 rng(7);
  std::vector<Eigen::Vector3d> centres;
  for (size_t i = 0; i < m.frame.size(); ++i)
    if (rng() % 40 == 0) m.on[i] = 1;
  for (int k = 0; k < m.frame.nz; ++k)
    for (int j = 0; j < m.frame.ny; ++j)
      for (int i = 0; i < m.frame.nx; ++i)
        if (m.on[m.frame.index(i, j, k)])
          centres.push_back(m.frame.origin + 0.5 * Eigen::Vector3d(i, j, k));
  ASSERT_GT(centres.size(), 5u);
  const VolumeDistance dist(m, 2.0);
  std::uniform_int_distribution<int> I(-6, 18);
  for (int n = 0; n < 500; ++n) {
    const Eigen::Vector3d p = m.frame.origin + 0.5 * Eigen::Vector3d(I(rng), I(rng), I(rng));
    double best = 1e300;
    for (const auto& c : centres) best = std::min(best, (p - c).norm());
    const Eigen::Vector3d v = (p - m.frame.origin) / 0.5;
    const bool padded = v.minCoeff() >= -4 && v.x() <= 16 && v.y() <= 12 && v.z() <= 14;
    if (padded)
      EXPECT_NEAR(dist(p), best, 1e-5) << p.transpose();
    else
      EXPECT_TRUE(dist(p) == 2.0 && best >= 2.0) << p.transpose();
  }
  // Beyond the padded frame: at least the reach.
  EXPECT_GE(dist(m.frame.origin - Eigen::Vector3d(10, 0, 0)), 2.0);
  // Inside a filled voxel: 0.
  EXPECT_EQ(dist(centres[0]), 0.0);
}

TEST(Eval, ExcursionOfAStrandLeavingTheVolume) {
  // Volume: one true strand along -y; a guide follows it for 5 cm, then turns 3 cm sideways.
  Strands truth;
  truth.add({Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0, -10, 0)});
  const VoxelMask vol = voxelizeStrands(truth, 0.5, 1);
  const VolumeDistance dist(vol, 10);
  Strands g;
  g.add({Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0, -5, 0)});
  g.add({Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0, -5, 0), Eigen::Vector3f(3, -5, 0)});
  const std::vector<double> ex = strandExcursions(g, dist, 0.1);
  ASSERT_EQ(ex.size(), 2u);
  EXPECT_EQ(ex[0], 0.0);
  // The volume reaches one voxel (0.5 cm) beyond the strand: 3 - 0.5 up to voxel rounding.
  EXPECT_NEAR(ex[1], 2.5, 0.26);
}

TEST(Eval, ExcursionDiscountsOnlyWhatTheRootForces) {
  // Volume: one true strand along -y. Both guides are rooted 3 cm off it (a growth mesh on
  // another head than the hair's): one runs to the strand and down it, the other down
  // beside it, 3 cm away all along.
  Strands truth;
  truth.add({Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(0, -10, 0)});
  const VoxelMask vol = voxelizeStrands(truth, 0.5, 1);
  const VolumeDistance dist(vol, 10);
  Strands g;
  g.add({Eigen::Vector3f(3, 0, 0), Eigen::Vector3f(0, -1, 0), Eigen::Vector3f(0, -10, 0)});
  g.add({Eigen::Vector3f(3, 0, 0), Eigen::Vector3f(3, -10, 0)});
  const std::vector<double> ex = strandExcursions(g, dist, 0.1);
  ASSERT_EQ(ex.size(), 2u);
  // The first is never farther off than its root forces (its chord to the strand closes
  // in at nearly 1 cm per cm: a few mm of voxel rounding at most).
  EXPECT_LT(ex[0], 0.5);
  EXPECT_GE(ex[0], 0.0);
  // The second is 3 - 0.5 cm off the dilated volume where the root's 2.5 cm no longer
  // excuse it (past 2.5 cm of arc).
  EXPECT_NEAR(ex[1], 2.5, 0.26);
}

TEST(Eval, UShapesAndWhatIsNotOne) {
  auto line = [](std::initializer_list<float> ys) {
    std::vector<Eigen::Vector3f> p;
    float x = 0;
    for (float y : ys) p.emplace_back(x += 0.5f, y, 0);
    return p;
  };
  // Down 10 cm, back up 6: a U.
  auto u = line({0, -2, -4, -6, -8, -10, -8, -6, -4});
  EXPECT_TRUE(isUShape(u.data(), u.size(), 2));
  // Down 10, the tip lifts 1.5 cm (an S-tip): not a U at 2 cm.
  auto s = line({0, -2, -4, -6, -8, -10, -9, -8.5f});
  EXPECT_FALSE(isUShape(s.data(), s.size(), 2));
  // A root that rises first, then falls (a quiff): not a U.
  auto q = line({0, 2, 3, 2, 0, -3, -6});
  EXPECT_FALSE(isUShape(q.data(), q.size(), 2));
  // Curls of 1.2 cm on the way down: not a U.
  std::vector<Eigen::Vector3f> c;
  for (int k = 0; k < 200; ++k) {
    const float t = 0.1f * k;
    c.emplace_back(0.6f * std::cos(t * 3), -t + 0.6f * std::sin(t * 3), 0.6f * std::sin(t * 3));
  }
  EXPECT_FALSE(isUShape(c.data(), c.size(), 2));
  // A U in the middle of a long strand, its global lowest point at the tip.
  auto m = line({0, -4, -8, -4, 0, -5, -10, -15});
  EXPECT_TRUE(isUShape(m.data(), m.size(), 2));
}

TEST(Eval, CeilingPicksTheNearestRootedStrandAndPinsIt) {
  // Three true strands near each of four vertices, roots 3, 1 and 2 mm away, in an order
  // that differs per vertex; each strand straight down, of a length that names it.
  const std::vector<Eigen::Vector3f> verts = {{0, 0, 0}, {5, 0, 0}, {0, 0, 5}, {5, 1, 5}};
  const std::vector<Eigen::Vector3f> dirs = {{1, 0, 0}, {0, 0, 1}, {-0.6f, 0, 0.8f}};
  const float off[3] = {0.3f, 0.1f, 0.2f};
  Strands truth;
  std::vector<size_t> nearest(verts.size());
  std::vector<float> length(verts.size() * 3);
  for (size_t v = 0; v < verts.size(); ++v)
    for (size_t k = 0; k < 3; ++k) {
      const size_t j = (k + v) % 3;  // which offset this strand gets
      const Eigen::Vector3f root = verts[v] + off[j] * dirs[k];
      const float len = 2.f + float(truth.count()) * 0.25f;
      if (j == 1) nearest[v] = truth.count();
      length[truth.count()] = len;
      truth.add(
          {root, root + Eigen::Vector3f(0, -0.5f * len, 0), root + Eigen::Vector3f(0, -len, 0)});
    }
  const CeilingGuides c = ceilingGuides(truth, verts, 8);
  ASSERT_EQ(c.guides.count(), verts.size());
  ASSERT_EQ(c.chosen.size(), verts.size());
  for (size_t v = 0; v < verts.size(); ++v) {
    EXPECT_EQ(c.chosen[v], nearest[v]) << "vertex " << v;
    ASSERT_EQ(c.guides.size(v), 8u);
    const Eigen::Vector3f* g = c.guides.strand(v);
    EXPECT_EQ(g[0], verts[v]);  // pinned on its vertex, exactly
    const Eigen::Vector3f tip = truth.strand(nearest[v])[2];
    EXPECT_LT((g[7] - tip).norm(), 1e-6f);
    // Seven equal edges along the pinned polyline (root moved 1 mm, then straight down).
    double arc = 0;
    std::vector<double> edges;
    for (int k = 0; k < 7; ++k) edges.push_back((g[k + 1] - g[k]).norm());
    for (double e : edges) arc += e;
    for (double e : edges) EXPECT_NEAR(e, arc / 7, 0.02 * arc / 7);
    EXPECT_NEAR(arc, length[nearest[v]], 0.1);
  }
  EXPECT_NEAR(c.root_offset.median, 0.1, 1e-6);
  EXPECT_NEAR(c.root_offset.max, 0.1, 1e-6);
  EXPECT_THROW(ceilingGuides(truth, verts, 1), Error);
  EXPECT_THROW(ceilingGuides(Strands{}, verts, 8), Error);
}

TEST(Eval, CeilingOfTrueStrandsOnTheVerticesIsOne) {
  // The result is the truth shifted by 1 cm (F1 0 at 5 mm), but the ceiling is built from
  // the truth on the true growth mesh, whose vertices are the true roots: straight strands
  // resampled to 8 points lose nothing, so it scores 1 everywhere.
  TempDir d;
  writeCase(d, Eigen::Vector3f(1, 0, 0));
  Options opt;
  opt.truth_dir = d / "truth";
  opt.result_dir = d / "out";
  opt.growth_mesh = d / "truth/head.obj";  // the unshifted growth mesh
  opt.ceiling_vertices = 8;
  const Report r = evaluate(opt);
  ASSERT_TRUE(r.strands);
  ASSERT_TRUE(r.strands->ceiling);
  EXPECT_EQ(r.strands->scores[1].f1, 0.0);
  const auto& c = *r.strands->ceiling;
  EXPECT_EQ(c.vertices, 8);
  EXPECT_EQ(c.distinct, 12u);
  EXPECT_LT(c.root_offset.max, 1e-6);
  ASSERT_EQ(c.scores.size(), 3u);
  for (const auto& s : c.scores) {
    EXPECT_EQ(s.precision, 1.0);
    EXPECT_EQ(s.recall, 1.0);
    EXPECT_EQ(s.f1, 1.0);
  }
  EXPECT_NE(toJson(r).find("\"ceiling\": {\"vertices\": 8"), std::string::npos);
  EXPECT_NE(toTable(r).find("ceiling (m = 8)"), std::string::npos);
  // Without the option there is no ceiling.
  opt.ceiling_vertices = 0;
  EXPECT_FALSE(evaluate(opt).strands->ceiling);
}

TEST(Eval, CeilingOfTightCurlsNeedsMoreVertices) {
  // Helices (radius 1 cm, 1 cm a turn, 3 turns, 19 cm of hair) rooted on a 4 x 4 grid of
  // vertices 3 cm apart: 7 edges cut each 0.43 turn of curl short (a chord's middle 8 mm
  // inside the curl, its ends 77 deg off the curl's tangent), 63 edges follow it within
  // 0.1 mm and 9 deg.
  TempDir d;
  std::filesystem::create_directories(d / "truth");
  std::filesystem::create_directories(d / "out/stages");
  TriMesh growth;
  std::vector<TriMesh::VertexHandle> vh;
  Strands truth;
  const double r = 1.0, pitch = 1.0, turns = 3;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3f root(3.f * i, 0, 3.f * j);
      vh.push_back(growth.add_vertex(TriMesh::Point(root.x(), root.y(), root.z())));
      std::vector<Eigen::Vector3f> p;
      for (int k = 0; k <= 600; ++k) {
        const double a = 2 * M_PI * turns * k / 600;
        p.push_back(root + Eigen::Vector3f(float(r * (std::cos(a) - 1)),
                                           float(-pitch * a / (2 * M_PI)), float(r * std::sin(a))));
      }
      truth.add(p);
    }
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const int a = 4 * j + i;
      growth.add_face(vh[a], vh[a + 4], vh[a + 1]);
      growth.add_face(vh[a + 1], vh[a + 4], vh[a + 5]);
    }
  writeUscData(d / "truth/strands.data", truth);
  writeStrands(d / "out/stages/strands.hgs", truth);
  writeMesh(d / "out/stages/growth.obj", growth);
  Options opt;
  opt.truth_dir = d / "truth";
  opt.result_dir = d / "out";
  opt.ceiling_vertices = 8;
  const Report r8 = evaluate(opt);
  opt.ceiling_vertices = 64;
  const Report r64 = evaluate(opt);
  ASSERT_TRUE(r8.strands && r8.strands->ceiling && r64.strands && r64.strands->ceiling);
  const auto &c8 = r8.strands->ceiling->scores, &c64 = r64.strands->ceiling->scores;
  for (size_t t = 0; t < 3; ++t) EXPECT_GT(c64[t].f1, 0.95) << t;
  EXPECT_LT(c8[1].f1, 0.3);
  EXPECT_LT(c8[1].precision, 0.3);
  // Both pick the true strands themselves.
  EXPECT_EQ(r8.strands->ceiling->distinct, 16u);
  EXPECT_LT(r8.strands->ceiling->root_offset.max, 1e-6);
}

namespace {
Pose makePose(double scale, const Eigen::Vector3d& axis, double deg, const Eigen::Vector3d& t) {
  Pose p;
  p.scale = scale;
  p.rotation = Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized()).toRotationMatrix();
  p.translation = t;
  return p;
}
}  // namespace

TEST(Eval, HeadFitRecoversTheTemplatesPoseOnAHeadInAnotherFrame) {
  // A real model's head is not in the template's frame: here the "true head" is the ICT
  // head moved into a frame F (origin 7 cm off, turned 10 deg) with its neck and shoulders
  // cut off, and the capture's true pose T maps that frame to the world. The template's
  // true pose is T F; the run's pose is that perturbed by 2 deg, 0.5 cm and 1 %.
  const TriMesh tmpl = readMesh(std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/head.obj");
  const Pose F = makePose(1.0, {0.2, 1, 0.1}, 10, {1.0, -2.0, 7.0});
  const Pose T = makePose(17.0, {1, 0, 0}, 3, {5.0, -10.0, 80.0});
  const Pose truth_of_template = compose(T, F);
  TriMesh head;
  std::vector<TriMesh::VertexHandle> map(tmpl.n_vertices());
  for (auto v : tmpl.vertices()) {
    const auto& q = tmpl.point(v);
    const Eigen::Vector3d p = F.apply(Eigen::Vector3d(q[0], q[1], q[2]));
    map[size_t(v.idx())] = head.add_vertex(TriMesh::Point(p.x(), p.y(), p.z()));
  }
  for (auto f : tmpl.faces()) {
    std::vector<TriMesh::VertexHandle> fv;
    bool neck = false;
    for (auto v : tmpl.fv_range(f)) {
      fv.push_back(map[size_t(v.idx())]);
      neck = neck || tmpl.point(v)[1] < -8;
    }
    if (!neck && fv.size() == 3) head.add_face(fv);
  }
  const Pose err = makePose(1.01, {0, 1, 0.3}, 2, {0, 0, 0});
  Pose ours = compose(truth_of_template, err);
  ours.translation += Eigen::Vector3d(0.3, -0.2, 0.35) * T.scale;  // ~0.5 cm
  const PoseError naive = poseError(T, ours);
  EXPECT_GT(naive.translation_cm, 5);  // what the eval reported before: the two frames
  const HeadFit fit = fitTemplateHead(tmpl, head, T, ours);
  const PoseError e = poseError(truth_of_template, fit.pose);
  EXPECT_LT(e.rotation_deg, 0.05);
  EXPECT_LT(e.translation_cm, 0.02);
  EXPECT_LT(std::abs(e.scale_percent), 0.05);
  EXPECT_LT(fit.after.median, 1e-3);
  EXPECT_GT(fit.before.median, 0.1);
  // The run's error against the fit is the perturbation.
  const PoseError mine = poseError(fit.pose, ours);
  EXPECT_NEAR(mine.rotation_deg, 2.0, 0.05);
  EXPECT_NEAR(mine.scale_percent, 1.0, 0.05);
}

TEST(Eval, ComposeAndInverseAreSimilarities) {
  const Pose a = makePose(2.0, {1, 2, 3}, 30, {1, 2, 3});
  const Pose b = makePose(0.5, {-1, 0, 2}, 70, {-4, 0, 1});
  const Eigen::Vector3d p(0.3, -1.2, 2.5);
  EXPECT_LT((compose(a, b).apply(p) - a.apply(b.apply(p))).norm(), 1e-12);
  EXPECT_LT((inverse(a).apply(a.apply(p)) - p).norm(), 1e-12);
}

TEST(Eval, TrueFieldReplacesTheOrientationWhereTrueStrandsPass) {
  // The result's field points along x everywhere; the truth's strands run along (c, -c, 0).
  TempDir d;
  writeCase(d, Eigen::Vector3f(1, 0, 0));
  GridSet g = readGrids(d / "out/stages/orient3d.vdb");
  for (auto& o : g.vectors["orientation"]) o = Eigen::Vector3f(1, 0, 0);
  for (auto& h : g.scalars["hull"]) h = 1;
  auto& outer_grid = g.scalars["outer"];  // every third voxel "outer"
  for (size_t i = 0; i < outer_grid.size(); ++i) outer_grid[i] = i % 3 == 0 ? 1.f : 0.f;
  writeGrids(d / "out/stages/diffuse.vdb", g);
  writeGrids(d / "out/stages/orient3d.vdb", g);
  Options opt;
  opt.truth_dir = d / "truth";
  opt.result_dir = d / "out";
  opt.true_field_out = d / "field.vdb";
  opt.true_outer_out = d / "outer.vdb";
  evaluate(opt);
  const Strands truth = readUscData(d / "truth/strands.data");
  const Pose pose = readPose(d / "truth/pose.yaml");
  const auto tru = trueOrientation(truth, pose, g.frame);
  const GridSet f = readGrids(d / "field.vdb"), o = readGrids(d / "outer.vdb");
  const auto& outer = g.scalar("outer");
  size_t on = 0, kept = 0, outer_on = 0;
  for (size_t i = 0; i < g.frame.size(); ++i) {
    const Eigen::Vector3f a = f.vector("orientation")[i], b = o.vector("orientation")[i];
    if (tru[i].squaredNorm() > 0) {
      ++on;
      EXPECT_LT(std::abs(std::abs(a.dot(Eigen::Vector3f(kC, -kC, 0))) - 1), 1e-4f);
      if (outer[i] > 0.5f) {
        ++outer_on;
        EXPECT_EQ(b, tru[i]);
      } else {
        EXPECT_EQ(b, Eigen::Vector3f(1, 0, 0));
      }
    } else {
      ++kept;
      EXPECT_EQ(a, Eigen::Vector3f(1, 0, 0));
    }
  }
  EXPECT_GT(on, 100u);
  EXPECT_GT(kept, 100u);
  EXPECT_GT(outer_on, 20u);
  EXPECT_LT(outer_on, on);
}
