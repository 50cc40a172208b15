// The growth mesh lies on the template head's scalp, points outward, and spares the face.
#include <gtest/gtest.h>
#include "hairgraph/paths.h"

#include <Eigen/Geometry>
#include <fstream>
#include <iterator>

#include "growth_mesh.h"

using namespace hairgraph;
using Eigen::Vector3d;

namespace {
const std::string kAssets = std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/";

TriMesh readObj(const std::string& path) { return readMesh(path); }

const TriMesh& head() {
  static const TriMesh h = [] {
    TriMesh m = readObj(kAssets + "head.obj");
    m.update_normals();
    return m;
  }();
  return h;
}

Vector3d P(const TriMesh& m, TriMesh::VertexHandle v) {
  const auto& p = m.point(v);
  return {p[0], p[1], p[2]};
}

/// The facts every growth mesh of the ICT head must have.
void checkGrowthMesh(const TriMesh& g, int target) {
  const TriMesh& h = head();
  ASSERT_EQ(h.n_vertices(), 26719u);
  EXPECT_NEAR(double(g.n_vertices()), target, 0.1 * target);

  // Landmarks: the brow (points 17-26) and the front of the ear line (jaw points 0, 16).
  std::ifstream in(kAssets + "landmarks.txt");
  std::vector<int> lm{std::istream_iterator<int>(in), std::istream_iterator<int>()};
  ASSERT_EQ(lm.size(), 68u);
  double brow_y = -1e9;
  for (int i = 17; i <= 26; ++i) brow_y = std::max(brow_y, P(h, TriMesh::VertexHandle(lm[i])).y());
  const double front_z =
      std::min(P(h, TriMesh::VertexHandle(lm[0])).z(), P(h, TriMesh::VertexHandle(lm[16])).z());
  const double chin_y = P(h, TriMesh::VertexHandle(lm[8])).y();

  SurfaceProjector surface(h);
  Vector3d centre = Vector3d::Zero();
  for (auto v : h.vertices()) centre += P(h, v);
  centre /= double(h.n_vertices());
  double worst = 0;
  for (auto v : g.vertices()) {
    const Vector3d p = P(g, v);
    Vector3d n_head;
    const Vector3d q = surface.closest(p, &n_head);
    worst = std::max(worst, (q - p).norm());
    const auto& nn = g.normal(v);
    const Vector3d n(nn[0], nn[1], nn[2]);
    EXPECT_NEAR(n.norm(), 1.0, 1e-3);
    EXPECT_GT(n.dot(n_head), 0.9) << "vertex " << v.idx();
    EXPECT_GT(n.dot(p - centre), 0.0) << "vertex " << v.idx();
    if (p.z() > front_z) {
      EXPECT_GT(p.y(), brow_y) << "vertex " << v.idx() << " on the face";
    }
    EXPECT_GT(p.y(), chin_y) << "vertex " << v.idx() << " on the neck";
    const auto t = g.texcoord2D(v);
    EXPECT_TRUE(t[0] >= 0 && t[0] <= 1 && t[1] >= 0 && t[1] <= 1);
  }
  EXPECT_LT(worst, 1e-3);  // cm: on the head surface
  const GrowthMeshStats s = growthMeshStats(g);
  EXPECT_GT(s.min_angle_deg, 20.0);
  EXPECT_LT(s.frac_below_25deg, 0.1);
  // Covers the scalp: from the front hairline to the nape, ear to ear.
  double ymin = 1e9, zmin = 1e9, zmax = -1e9, xmin = 1e9, xmax = -1e9;
  for (auto v : g.vertices()) {
    const Vector3d p = P(g, v);
    ymin = std::min(ymin, p.y()), zmin = std::min(zmin, p.z()), zmax = std::max(zmax, p.z());
    xmin = std::min(xmin, p.x()), xmax = std::max(xmax, p.x());
  }
  EXPECT_LT(ymin, 0.0);   // the nape is below the ear tops
  EXPECT_GT(zmax, 4.0);   // the front hairline
  EXPECT_LT(zmin, -8.0);  // the back of the head
  EXPECT_LT(xmin, -6.0);
  EXPECT_GT(xmax, 6.0);
}
}  // namespace

TEST(GrowthMesh, BuiltFromTheHead) {
  for (int target : {200, 123}) {
    GrowthMeshParams p;
    p.roots = target;
    const TriMesh g = makeGrowthMesh(head(), p);
    checkGrowthMesh(g, target);
  }
}

TEST(GrowthMesh, ShippedAssetIsValid) {
  const TriMesh g = readObj(kAssets + "growth_mesh.obj");
  checkGrowthMesh(g, 200);
}

TEST(GrowthMesh, RejectsAForeignHead) {
  TriMesh small;
  small.add_vertex({0, 0, 0});
  EXPECT_THROW(makeGrowthMesh(small, GrowthMeshParams()), std::runtime_error);
}
