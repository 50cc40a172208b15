// Tests of the straight-strand baseline on roots and hulls whose answer is known.
#include "comb.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hairgraph/node.h"

using namespace hairgraph;
using Eigen::Vector3d;

TEST(Comb, OneStraightStrandPerRootInOrder) {
  const std::vector<Vector3d> roots = {{0, 10, 0}, {5, 8, 1}, {-3, 9, 2}};
  const std::vector<Vector3d> normals = {{0, 2, 0}, {1, 0, 0}, {0, 0, 1}};
  CombParams p;
  p.lift = 1;
  p.length = 10;
  p.step = 0.5;
  CombStats st;
  const Strands s = combStrands(roots, normals, p, nullptr, &st);
  ASSERT_EQ(s.count(), roots.size());
  EXPECT_EQ(st.strands, 3u);
  EXPECT_EQ(st.left_hull, 0u);
  for (size_t i = 0; i < roots.size(); ++i) {
    ASSERT_EQ(s.size(i), 2u + 20u);  // root, lift point, 20 steps of 0.5 down
    const Eigen::Vector3f* q = s.strand(i);
    EXPECT_TRUE(q[0].isApprox(roots[i].cast<float>()));
    const Vector3d top = roots[i] + normals[i].normalized();
    EXPECT_NEAR((q[1].cast<double>() - top).norm(), 0, 1e-5);  // a unit step along the normal
    for (size_t k = 2; k < s.size(i); ++k) {                   // then straight down, evenly
      EXPECT_FLOAT_EQ(q[k].x(), q[1].x());
      EXPECT_FLOAT_EQ(q[k].z(), q[1].z());
      EXPECT_NEAR(q[k - 1].y() - q[k].y(), 0.5, 1e-5);
    }
    EXPECT_NEAR(q[1].y() - q[s.size(i) - 1].y(), 10, 1e-4);
  }
}

TEST(Comb, HangsUntilLeavingTheHull) {
  // A hull box x,z in [-5, 5], y in [-20, 20] (voxel 1, centres at integers).
  GridSet g;
  g.frame.nx = 21;
  g.frame.ny = 61;
  g.frame.nz = 21;
  g.frame.voxel = 1;
  g.frame.origin = Vector3d(-10, -30, -10);
  std::vector<float> hull(g.frame.size(), 0.f);
  for (int k = 0; k < g.frame.nz; ++k)
    for (int j = 0; j < g.frame.ny; ++j)
      for (int i = 0; i < g.frame.nx; ++i) {
        const Vector3d c = g.frame.center(i, j, k);
        if (std::abs(c.x()) <= 5 && std::abs(c.z()) <= 5 && std::abs(c.y()) <= 20)
          hull[g.frame.index(i, j, k)] = 1.f;
      }
  g.scalars["hull"] = hull;
  const std::vector<Vector3d> roots = {{0, 10, 0}, {8, 10, 0}};  // inside, outside the hull
  const std::vector<Vector3d> normals = {{0, 1, 0}, {0, 1, 0}};
  CombParams p;
  p.lift = 1;
  p.length = 100;  // longer than the hull: the hull stops it
  p.step = 1;
  CombStats st;
  const Strands s = combStrands(roots, normals, p, &g, &st);
  ASSERT_EQ(s.count(), 2u);
  EXPECT_EQ(st.left_hull, 2u);
  // From y = 11 down to y = -20 (the last voxel inside): 2 + 31 points.
  ASSERT_EQ(s.size(0), 33u);
  EXPECT_NEAR(s.strand(0)[32].y(), -20, 1e-5);
  EXPECT_EQ(s.size(1), 2u);  // outside from the start: root + lift point only
  // The length still caps strands inside the hull.
  p.length = 5;
  const Strands c = combStrands(roots, normals, p, &g, &st);
  EXPECT_EQ(c.size(0), 7u);
  EXPECT_NEAR(c.strand(0)[6].y(), 6, 1e-5);
}

TEST(Comb, RejectsBadInput) {
  const std::vector<Vector3d> roots = {{0, 0, 0}}, normals = {{0, 1, 0}}, none;
  CombParams p;
  p.step = 0;
  EXPECT_THROW(combStrands(roots, normals, p), Error);
  const CombParams q;
  EXPECT_THROW(combStrands(roots, none, q), Error);
}
