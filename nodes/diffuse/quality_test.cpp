// Quality figures of hull, orient3d and diffuse on synthetic captures with truth
// (samples/<style>/ from tools/synth). Skipped when the captures are absent. Prints the
// figures that the nodes' READMEs quote; asserts the targets.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "diffuse.h"
#include "hairgraph/paths.h"
#include "hull.h"
#include "orient2d.h"
#include "orient3d.h"
#include "volume_truth.h"

#include <hairgraph/camera.h>
#include <hairgraph/image.h>
#include <hairgraph/mesh.h>
#include <hairgraph/orient_map.h>
#include <hairgraph/pose.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>

using namespace hairgraph;
namespace fs = std::filesystem;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Capture {
  std::string dir;
  std::vector<MaskView> masks;
  std::vector<OrientView> truth_orient;  // truth 2D maps
  std::vector<OrientView> gabor_orient;  // orient2d on the photos (truth masks)
  Pose pose;
  Strands strands;       // world
  TriMesh head, growth;  // world
};

std::string viewName(int az) {
  char b[8];
  std::snprintf(b, sizeof b, "%03d", az);
  return b;
}

TriMesh posed(TriMesh m, const Pose& p) {
  for (auto vh : m.vertices()) {
    const auto& q = m.point(vh);
    const Eigen::Vector3d w = p.apply(Eigen::Vector3d(q[0], q[1], q[2]));
    m.set_point(vh, TriMesh::Point(w.x(), w.y(), w.z()));
  }
  return m;
}

bool loadCapture(const std::string& style, Capture& c, bool gabor) {
  c.dir = truth::sampleDir(style);
  if (!truth::haveSample(c.dir)) return false;
  const std::string t = c.dir + "/truth/";
  CameraSet cams;
  const bool have_cams = fs::exists(t + "cameras.yaml");
  if (have_cams) cams = readCameras(t + "cameras.yaml");
  for (int az = 0; az < 360; az += 45) {
    const std::string v = viewName(az);
    if (!fs::exists(t + v + ".mask.png")) continue;
    cv::Mat mask = readMask(t + v + ".mask.png");
    Camera cam = have_cams ? cams.find(v) : Camera::nominal(v, az, mask.cols, mask.rows);
    c.masks.push_back({cam, mask});
    c.truth_orient.push_back({cam, mask, readOrientMap(t + v + ".orient.exr")});
    if (gabor) {
      std::string photo = c.dir + "/" + v + ".jpg";
      if (!fs::exists(photo)) photo = c.dir + "/" + v + ".png";
      cv::Mat grey;
      cv::cvtColor(readImageBgr(photo), grey, cv::COLOR_BGR2GRAY);
      grey.setTo(0, mask < 128);
      c.gabor_orient.push_back({cam, mask, computeOrientMap(grey, mask)});
    }
  }
  c.pose = readPose(t + "pose.yaml");
  c.strands = truth::toWorld(truth::readUscData(t + "strands.data"), c.pose);
  c.head = posed(readMesh(t + "head.obj"), c.pose);
  c.growth =
      posed(readMesh(std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/growth_mesh.obj"), c.pose);
  return !c.masks.empty();
}

/// True hair volume on a grid: voxels within one voxel of a true strand, closed (2 dilations,
/// 2 erosions) to fill the gaps between strands, plus the voxels inside the head that hair
/// encloses from above (the hull cannot see through hair to the head under it).
std::vector<uint8_t> trueVolume(const GridFrame& f, const truth::TruthField& t,
                                const std::vector<uint8_t>& inside_head, bool with_head) {
  std::vector<uint8_t> v(f.size(), 0);
  for (size_t i = 0; i < f.size(); ++i) v[i] = t.count[i] > 0;
  erodeDilate(f, v, 0, 3);
  erodeDilate(f, v, 2, 0);
  if (with_head)
    for (size_t i = 0; i < f.size(); ++i) v[i] = v[i] || inside_head[i];
  return v;
}

}  // namespace

class Quality : public ::testing::TestWithParam<std::string> {};

TEST_P(Quality, HullOrient3dDiffuse) {
  Capture c;
  auto t0 = std::chrono::steady_clock::now();
  if (!loadCapture(GetParam(), c, true)) GTEST_SKIP() << "no synthetic capture " << GetParam();
  std::printf("[%s] loaded (with orient2d) in %.2f s\n", GetParam().c_str(), since(t0));

  // 2D check of the orient2d maps against the true maps (median undirected difference on
  // the true mask, confident pixels), to tell 2D errors from 3D ones.
  for (size_t v = 0; v < c.gabor_orient.size(); ++v) {
    for (int side : {1, 7}) {
      std::vector<double> d, dm;
      const OrientMap g = smoothOrientMap(c.gabor_orient[v].orient, side);
      const auto& t = c.truth_orient[v].orient;
      double wsum = 0, werr = 0;
      for (int r = 0; r < g.angle.rows; r += 2)
        for (int col = 0; col < g.angle.cols; col += 2)
          if (c.masks[v].mask.at<uint8_t>(r, col) >= 128 && t.confidence.at<float>(r, col) > 0 &&
              g.confidence.at<float>(r, col) > 0) {
            double a = std::abs(double(g.angle.at<float>(r, col)) - t.angle.at<float>(r, col));
            a = std::min(a, M_PI - a) * 180 / M_PI;
            d.push_back(a);
            double m =
                std::abs(M_PI - double(g.angle.at<float>(r, col)) - t.angle.at<float>(r, col));
            m = std::fmod(m, M_PI);
            dm.push_back(std::min(m, M_PI - m) * 180 / M_PI);
            wsum += g.confidence.at<float>(r, col);
            werr += a * g.confidence.at<float>(r, col);
          }
      std::printf(
          "[%s] orient2d view %s (box %d): median 2D error %.1f deg, confidence-weighted "
          "mean %.1f deg; mirrored (pi - angle) median %.1f\n",
          GetParam().c_str(), c.masks[v].camera.view.c_str(), side, truth::median(d), werr / wsum,
          truth::median(dm));
    }
  }

  // ---- hull
  HullResult hull;
  for (int mv : {3, 4, 5, 6, 7}) {
    HullParams hp;
    hp.min_views = mv;
    t0 = std::chrono::steady_clock::now();
    HullResult h = computeHull(c.masks, hp);
    const double sec = since(t0);
    const truth::TruthField tf = truth::strandField(h.frame, c.strands);
    std::vector<uint8_t> in_hull(h.hull.begin(), h.hull.end());
    const auto head = insideMesh(h.frame, c.head);
    const double iou_head = volumeIoU(h.hull, trueVolume(h.frame, tf, head, true));
    const double iou_hair = volumeIoU(h.hull, trueVolume(h.frame, tf, head, false));
    size_t pts = 0, in = 0;  // fraction of true strand samples inside the hull
    for (size_t i = 0; i < h.frame.size(); ++i) {
      pts += size_t(tf.count[i]);
      if (h.hull[i]) in += size_t(tf.count[i]);
    }
    std::printf(
        "[%s] hull min_views %d: grid %dx%dx%d, IoU vs hair+covered head %.3f, vs hair "
        "only %.3f, strand samples inside %.3f, %.3f s\n",
        GetParam().c_str(), mv, h.frame.nx, h.frame.ny, h.frame.nz, iou_head, iou_hair,
        double(in) / double(pts), sec);
    if (mv == HullParams{}.min_views) {
      hull = h;
      EXPECT_GT(double(in) / double(pts), 0.95);  // the hull keeps the hair
    }
  }
  const GridFrame& f = hull.frame;
  const std::vector<float> outer(hull.outer.begin(), hull.outer.end());
  const std::vector<float> hullf(hull.hull.begin(), hull.hull.end());
  const truth::TruthField tf = truth::strandField(f, c.strands);
  const truth::TruthField near = truth::widen(f, tf, 1);

  // ---- orient3d
  auto outerError = [&](const Orient3dResult& r, size_t* n_eval) {
    std::vector<double> err;
    for (size_t i = 0; i < f.size(); ++i)
      if (hull.outer[i] && r.orientation[i].squaredNorm() > 0 && near.count[i] >= 4)
        err.push_back(truth::angleDeg(r.orientation[i], truth::principal(near.tensor[i])));
    if (n_eval) *n_eval = err.size();
    return err;
  };
  {
    // Sensitivity: the true maps with a constant per-view rotation / with per-pixel noise.
    for (double noise : {5.0, 10.0, 20.0}) {
      for (int kind = 0; kind < 2; ++kind) {
        std::vector<OrientView> noisy = c.truth_orient;
        cv::RNG rng(7);
        for (auto& v : noisy) {
          v.orient.angle = v.orient.angle.clone();
          const double bias = (kind == 0 ? rng.uniform(-1.0, 1.0) * noise : 0) * M_PI / 180;
          for (int r = 0; r < v.orient.angle.rows; ++r)
            for (int x = 0; x < v.orient.angle.cols; ++x) {
              float& a = v.orient.angle.at<float>(r, x);
              a += float(kind == 1 ? rng.gaussian(noise * M_PI / 180) : bias);
              a = std::fmod(a + float(4 * M_PI), float(M_PI));
            }
        }
        Orient3dResult r = computeOrientation3d(f, outer, noisy, Orient3dParams{});
        auto err = outerError(r, nullptr);
        std::printf("[%s] orient3d truth maps + %s %.0f deg: median %.1f deg\n", GetParam().c_str(),
                    kind == 0 ? "per-view rotation up to" : "per-pixel gaussian", noise,
                    truth::median(err));
      }
    }
  }
  {
    const int side = int(std::lround(f.voxel)) | 1;
    std::vector<OrientMap> st, sg;
    for (size_t v = 0; v < c.truth_orient.size(); ++v) {
      st.push_back(smoothOrientMap(c.truth_orient[v].orient, side));
      sg.push_back(smoothOrientMap(c.gabor_orient[v].orient, side));
    }
    const Eigen::Vector3d centre =
        f.origin + 0.5 * f.voxel * Eigen::Vector3d(f.nx - 1, f.ny - 1, f.nz - 1);
    std::vector<double> e2d, e2d_in, dist_edge;
    for (size_t i = 0; i < f.size(); ++i) {
      if (!(hull.outer[i] && near.count[i] >= 4)) continue;
      const Eigen::Vector3i ijk = f.coords(i);
      const Eigen::Vector3d pos = f.center(ijk.x(), ijk.y(), ijk.z());
      for (size_t v = 0; v < c.truth_orient.size(); ++v) {
        const Camera& cam = c.truth_orient[v].camera;
        if (!((pos - centre).dot(cam.towardCamera()) > 0)) continue;
        const Eigen::Vector2d px = cam.project(pos);
        const int col = int(px.x()), row = int(px.y());
        if (col < 0 || row < 0 || col >= cam.width || row >= cam.height ||
            c.masks[v].mask.at<uint8_t>(row, col) < 128)
          continue;
        double a, b;
        if (!sampleOrientation(st[v], px.x(), px.y(), &a) ||
            !sampleOrientation(sg[v], px.x(), px.y(), &b))
          continue;
        double d = std::abs(a - b);
        d = std::min(d, M_PI - d) * 180 / M_PI;
        e2d.push_back(d);
      }
    }
    std::printf(
        "[%s] orient2d vs truth 2D at the projections of evaluated outer voxels: %zu samples, "
        "median %.1f deg, p75 %.1f\n",
        GetParam().c_str(), e2d.size(), truth::median(e2d), truth::percentile(e2d, 0.75));
  }
  Orient3dResult best, from_truth;
  for (const char* maps : {"truth", "orient2d"}) {
    for (const char* w : {"confidence", "paper", "uniform", "confidence/point", "confidence/LS",
                          "confidence/prior"}) {
      Orient3dParams op;
      const bool point = std::string(w) == "confidence/point",
                 ls = std::string(w) == "confidence/LS";
      const bool prior = std::string(w) == "confidence/prior";
      op.weighting = parseWeighting(point || ls || prior ? "confidence" : w);
      if (prior) op.prior = true;
      if (point) op.footprint = 0;
      if (ls) op.robust_rounds = 0;
      t0 = std::chrono::steady_clock::now();
      Orient3dResult r = computeOrientation3d(
          f, outer, std::string(maps) == "truth" ? c.truth_orient : c.gabor_orient, op);
      const double sec = since(t0);
      size_t n = 0;
      auto err = outerError(r, &n);
      {
        std::vector<double> steep, flat, goodq, badq;
        for (size_t i = 0; i < f.size(); ++i)
          if (hull.outer[i] && r.orientation[i].squaredNorm() > 0 && near.count[i] >= 4) {
            const Eigen::Vector3f tdir = truth::principal(near.tensor[i]);
            const double e = truth::angleDeg(r.orientation[i], tdir);
            (std::abs(tdir.y()) > 0.5f ? steep : flat).push_back(e);
            (r.confidence[i] > 0.3f ? goodq : badq).push_back(e);
          }
        std::printf(
            "    truth |y| > 0.5: %zu voxels median %.1f; flatter: %zu median %.1f; "
            "confidence > 0.3: %zu median %.1f; lower: %zu median %.1f\n",
            steep.size(), truth::median(steep), flat.size(), truth::median(flat), goodq.size(),
            truth::median(goodq), badq.size(), truth::median(badq));
      }
      std::printf(
          "[%s] orient3d %-8s maps, weighting %-10s: %zu/%zu outer oriented, %zu near "
          "truth, median %.1f deg, p75 %.1f, %.3f s\n",
          GetParam().c_str(), maps, w, r.solved, r.outer, n, truth::median(err),
          truth::percentile(err, 0.75), sec);
      if (std::string(w) != "confidence") continue;
      if (std::string(maps) == "truth") {
        from_truth = r;
        EXPECT_LE(truth::median(err), 15.0);  // orient3d itself, from exact 2D maps
      } else {
        best = r;  // the pipeline's figure (depends on orient2d): printed, not asserted
      }
    }
  }

  // ---- diffuse, from the outer field of the true 2D maps (diffusion alone) and of orient2d's
  for (int run = 0; run < 3; ++run) {
    const bool largest = run != 1;
    const char* src = run == 2 ? "orient2d" : "truth";
    DiffuseParams dp;
    dp.largest = largest;
    t0 = std::chrono::steady_clock::now();
    DiffuseResult d = diffuseOrientation(
        f, hullf, run == 2 ? best.orientation : from_truth.orientation, c.growth, c.head, dp);
    const double sec = since(t0);
    std::vector<double> err, err_all;
    for (size_t i = 0; i < f.size(); ++i) {
      if (!hull.hull[i] || tf.count[i] < 2 || d.orientation[i].squaredNorm() == 0) continue;
      const double e = truth::angleDeg(d.orientation[i], truth::principal(tf.tensor[i]));
      err_all.push_back(e);
      if (!hull.outer[i] && !d.known[i]) err.push_back(e);
    }
    size_t growth = 0, head = 0;
    for (size_t i = 0; i < f.size(); ++i) growth += d.growth[i], head += d.inside_head[i];
    std::printf(
        "[%s] diffuse (%s outer) eigenvector %-8s: interior voxels on strands %zu, median %.1f "
        "deg, "
        "p75 %.1f; all hull voxels on strands median %.1f; %zu unknowns, %d CG it, "
        "growth voxels %zu, head voxels %zu; %.3f s (inside %.3f, solve %.3f)\n",
        GetParam().c_str(), src, largest ? "largest" : "smallest", err.size(), truth::median(err),
        truth::percentile(err, 0.75), truth::median(err_all), d.stats.unknowns, d.stats.iterations,
        growth, head, sec, d.seconds_inside, d.seconds_solve);
    if (run == 0) {
      EXPECT_LE(truth::median(err), 25.0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Styles, Quality, ::testing::Values("bob", "long"));
