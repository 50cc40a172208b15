// trace + trim on the real volume chain of a synthetic capture: truth masks and truth 2D
// orientation maps -> hull -> orient3d -> diffuse -> trace (posed shipped growth mesh) -> trim,
// compared with the true strands in the template frame (the measures: precision at
// 10 mm / 45 deg, guides leaving the true hair by more than 2 cm). Skipped without samples.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "diffuse.h"
#include "eval.h"
#include "hairgraph/mesh_roots.h"
#include "hairgraph/paths.h"
#include "hull.h"
#include "orient3d.h"
#include "trace.h"
#include "trace_picture.h"
#include "trim.h"
#include "volume_truth.h"

#include <hairgraph/camera.h>
#include <hairgraph/image.h>
#include <hairgraph/mesh.h>
#include <hairgraph/orient_map.h>
#include <hairgraph/pose.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <unordered_map>

using namespace hairgraph;
namespace fs = std::filesystem;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {

/// True strand points with unit tangents, hashed in 1 cm cells (template frame).
class TrueHair {
 public:
  explicit TrueHair(const Strands& s) {
    for (size_t i = 0; i < s.count(); ++i)
      for (size_t k = 0; k + 1 < s.size(i); ++k) {
        const Vector3f a = s.strand(i)[k], b = s.strand(i)[k + 1];
        const float len = (b - a).norm();
        if (len <= 0) continue;
        const int sub = std::max(1, int(std::ceil(len / 0.1f)));  // 1 mm samples
        for (int q = 0; q < sub; ++q) {
          const Vector3f p = a + (b - a) * ((q + 0.5f) / sub);
          cells_[key(p)].push_back({p, (b - a) / len});
        }
      }
  }
  /// Distance to the nearest true point (capped at `cap` cm), and whether a true point within
  /// `radius` has a tangent within `angle_deg` of t (orientation: t and -t alike).
  void query(const Vector3f& p, const Vector3f& t, float radius, float angle_deg, float cap,
             float* nearest, bool* match) const {
    const float cos_max = std::cos(angle_deg * float(M_PI) / 180.f);
    float best = cap;
    bool ok = false;
    const int r = int(std::ceil(cap));
    const Eigen::Vector3i c = cell(p);
    for (int dz = -r; dz <= r; ++dz)
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          auto it = cells_.find(key(Eigen::Vector3i(c + Eigen::Vector3i(dx, dy, dz))));
          if (it == cells_.end()) continue;
          for (const auto& e : it->second) {
            const float d = (e.p - p).norm();
            best = std::min(best, d);
            if (d <= radius && std::abs(e.t.dot(t)) >= cos_max) ok = true;
          }
        }
    *nearest = best;
    *match = ok;
  }

 private:
  struct Entry {
    Vector3f p, t;
  };
  static Eigen::Vector3i cell(const Vector3f& p) {
    return {int(std::floor(p.x())), int(std::floor(p.y())), int(std::floor(p.z()))};
  }
  static int64_t key(const Eigen::Vector3i& c) {
    return (int64_t(c.x() + 1000) * 2000 + (c.y() + 1000)) * 2000 + (c.z() + 1000);
  }
  static int64_t key(const Vector3f& p) { return key(cell(p)); }
  std::unordered_map<int64_t, std::vector<Entry>> cells_;
};

std::string viewName(int az) {
  char b[8];
  std::snprintf(b, sizeof b, "%03d", az);
  return b;
}

TriMesh posed(TriMesh m, const Pose& p) {
  for (auto vh : m.vertices()) {
    const auto& q = m.point(vh);
    const Vector3d w = p.apply(Vector3d(q[0], q[1], q[2]));
    m.set_point(vh, TriMesh::Point(w.x(), w.y(), w.z()));
    const auto& n = m.normal(vh);
    const Vector3d nw = p.applyDirection(Vector3d(n[0], n[1], n[2])).normalized();
    m.set_normal(vh, TriMesh::Normal(nw.x(), nw.y(), nw.z()));
  }
  return m;
}

}  // namespace

TEST(TracePipeline, SyntheticBobThroughTheVolumeChain) {
  const char* samples = std::getenv("HAIRGRAPH_SAMPLES_DIR");
  const std::string dir = samples ? std::string(samples) + "/bob" : truth::sampleDir("bob");
  if (!truth::haveSample(dir)) GTEST_SKIP() << "no synthetic capture in " << dir;
  const std::string t = dir + "/truth/";
  CameraSet cams;
  const bool have_cams = fs::exists(t + "cameras.yaml");
  if (have_cams) cams = readCameras(t + "cameras.yaml");
  std::vector<MaskView> masks;
  std::vector<OrientView> orient;
  for (int az = 0; az < 360; az += 45) {
    const std::string v = viewName(az);
    if (!fs::exists(t + v + ".mask.png") || !fs::exists(t + v + ".orient.exr")) continue;
    cv::Mat mask = readMask(t + v + ".mask.png");
    const Camera cam = have_cams ? cams.find(v) : Camera::nominal(v, az, mask.cols, mask.rows);
    masks.push_back({cam, mask});
    orient.push_back({cam, mask, readOrientMap(t + v + ".orient.exr")});
  }
  if (masks.size() < 4) GTEST_SKIP() << "capture incomplete: " << masks.size() << " views";
  const Pose pose = readPose(t + "pose.yaml");
  const Strands truth_template = truth::readUscData(t + "strands.data");
  const TriMesh head = posed(readMesh(t + "head.obj"), pose);
  TriMesh growth =
      posed(readMesh(std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/growth_mesh.obj"), pose);

  // The hull node's default (a voxel is in when it is hair in more than 3 of 8 views) leaves
  // spikes of non-hair volume that strands run into; a stricter hull shows what trace does
  // when the volume is right.
  for (int min_views : {HullParams{}.min_views, 5}) {
    HullParams hp;
    hp.min_views = min_views;
    const HullResult hull = computeHull(masks, hp);
    const GridFrame& f = hull.frame;
    const std::vector<float> outer(hull.outer.begin(), hull.outer.end());
    const std::vector<float> hullf(hull.hull.begin(), hull.hull.end());
    const Orient3dResult o3 = computeOrientation3d(f, outer, orient, Orient3dParams{});
    const DiffuseResult d =
        diffuseOrientation(f, hullf, o3.orientation, growth, head, DiffuseParams{});

    GridSet g;
    g.frame = f;
    g.vectors["orientation"] = d.orientation;
    g.scalars["hull"] = hullf;
    g.scalars["inside_head"].assign(d.inside_head.begin(), d.inside_head.end());
    const OrientationField field(g);
    std::vector<Vector3d> roots, normals;
    meshRoots(growth, roots, normals);

    TraceParams tp;
    TraceStats st;
    const auto t0 = std::chrono::steady_clock::now();
    const Strands traced = traceStrands(field, roots, normals, tp, &st);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    TrimStats ts;
    const Strands trimmed = trimStrands(traced, 0.3, &ts);
    ASSERT_EQ(trimmed.count(), growth.n_vertices());
    writeStrandPictures(testing::TempDir() + "trace_pipeline_bob_mv" + std::to_string(min_views),
                        trimmed, &roots);

    // Compare in the template frame (cm).
    const TrueHair hair(truth_template);
    size_t pts = 0, matched = 0, leaving = 0, u_shapes = 0;
    double len_sum = 0;
    float worst = 0;
    for (size_t s = 0; s < trimmed.count(); ++s) {
      std::vector<Vector3f> p(trimmed.size(s));
      for (size_t k = 0; k < p.size(); ++k)
        p[k] = pose.applyInverse(trimmed.strand(s)[k].cast<double>()).cast<float>();
      float strand_worst = 0;
      for (size_t k = 1; k < p.size(); ++k) {
        len_sum += (p[k] - p[k - 1]).norm();
        const Vector3f tan = (p[std::min(k + 1, p.size() - 1)] - p[k - 1]).normalized();
        float nearest;
        bool match;
        hair.query(p[k], tan, 1.0f, 45.f, 3.f, &nearest, &match);
        ++pts;
        matched += match ? 1 : 0;
        strand_worst = std::max(strand_worst, nearest);
      }
      leaving += strand_worst > 2.f ? 1 : 0;
      u_shapes += eval::isUShape(p.data(), p.size(), 2.0) ? 1 : 0;  // hairgraph-eval's measure
      worst = std::max(worst, strand_worst);
    }
    const double precision = pts ? double(matched) / double(pts) : 0;
    std::printf(
        "bob pipeline (truth masks + truth 2D maps, hull min_views %d): grid %dx%dx%d, %zu roots "
        "(%zu outside the "
        "hull), trace %.1f ms: %zu fallback, %zu by score, %zu by max_length; mean length %.1f "
        "cm; trim cut %zu U-shapes; precision at 10 mm / 45 deg %.3f over %zu points; %zu guides "
        "leave the true hair by > 2 cm (worst %.2f cm, capped at 3)\n",
        min_views, f.nx, f.ny, f.nz, st.strands, st.roots_outside_hull, ms, st.fallback,
        st.stopped_by_score, st.stopped_by_length, len_sum / double(trimmed.count()), ts.trimmed,
        precision, pts, leaving, worst);
    std::printf("pictures: %strace_pipeline_bob_mv%d_front.png, _side.png\n",
                testing::TempDir().c_str(), min_views);
    std::printf("U-shapes left after trim (fall and rise by > 2 cm): %zu\n", u_shapes);
    EXPECT_EQ(u_shapes, 0u);
    if (min_views == 5) {
      EXPECT_GT(precision, 0.8);
      EXPECT_LE(leaving, 10u);
    }
  }
}
