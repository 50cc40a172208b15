// Tests of the U-shape heuristic on strands whose shape is known.
#include "trim.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace hairgraph;
using Eigen::Vector3f;

namespace {
Strands one(const std::vector<Vector3f>& p) {
  Strands s;
  s.add(p);
  return s;
}
}  // namespace

TEST(Trim, CutsUShapeAtTheBottom) {
  // Down 10 points, then back up 10: a U.
  std::vector<Vector3f> u;
  for (int k = 0; k <= 10; ++k) u.emplace_back(0.1f * k, 10.f - k, 0.f);
  for (int k = 1; k <= 10; ++k) u.emplace_back(1.f + 0.1f * k, float(k), 0.f);
  ASSERT_EQ(uShapeKeep(u.data(), u.size(), 0.3), 11u);  // root .. the lowest point
  TrimStats st;
  Strands t = trimStrands(one(u), 0.3, &st);
  ASSERT_EQ(t.count(), 1u);
  EXPECT_EQ(t.size(0), 11u);
  EXPECT_EQ(t.strand(0)[0], u[0]);  // keeps the root
  EXPECT_FLOAT_EQ(t.strand(0)[10].y(), 0.f);
  EXPECT_EQ(st.trimmed, 1u);
  EXPECT_EQ(st.points_removed, 10u);
}

TEST(Trim, KeepsSShape) {
  // Down a long way, a short rise of the tip (an S / flipped-up end), as the paper allows.
  std::vector<Vector3f> s;
  for (int k = 0; k < 30; ++k) s.emplace_back(std::sin(0.3f * k), 10.f - 0.5f * k, 0.f);
  for (int k = 1; k <= 5; ++k) s.emplace_back(std::sin(0.3f * (30 + k)), -4.5f + 0.3f * k, 0.f);
  EXPECT_EQ(uShapeKeep(s.data(), s.size(), 0.3), s.size());
  // And a strand that wiggles up and down a little on its way down is kept.
  std::vector<Vector3f> w;
  for (int k = 0; k < 60; ++k) w.emplace_back(0.f, -0.5f * k + 0.45f * std::sin(1.3f * k), 0.f);
  int rising = 0;
  for (size_t k = 1; k < w.size(); ++k) rising += w[k].y() > w[k - 1].y();
  ASSERT_GT(rising, 0);
  EXPECT_EQ(uShapeKeep(w.data(), w.size(), 0.3), w.size());
  TrimStats st;
  Strands t = trimStrands(one(s), 0.3, &st);
  EXPECT_EQ(st.trimmed, 0u);
  EXPECT_EQ(t.points, s);
}

TEST(Trim, FollowsTheInequalitiesExactly) {
  // y: 0, -1, -2, -1, 0 (n = 5): i = 2 (1-based), rises at k = 4, 5: 2 > mu (5 - 2 - 1) for
  // mu < 1 -> trim at j = 3 (1-based), the bottom; keep 3 points.
  std::vector<Vector3f> v = {{0, 0, 0}, {0, -1, 0}, {0, -2, 0}, {0, -1, 0}, {0, 0, 0}};
  EXPECT_EQ(uShapeKeep(v.data(), 5, 0.3), 3u);
  EXPECT_EQ(uShapeKeep(v.data(), 5, 0.99), 3u);
  EXPECT_EQ(uShapeKeep(v.data(), 5, 1.0), 5u);  // 2 > 2 is false
  // A strand that first rises (out of the crown) then falls is no U.
  std::vector<Vector3f> a = {{0, 0, 0}, {0, 1, 0}, {0, 2, 0}, {0, 1, 0}, {0, 0, 0}, {0, -1, 0}};
  EXPECT_EQ(uShapeKeep(a.data(), a.size(), 0.3), a.size());
  // Short strands are never cut below 2 points; flat ones are untouched.
  std::vector<Vector3f> two = {{0, 0, 0}, {0, 1, 0}};
  EXPECT_EQ(uShapeKeep(two.data(), 2, 0.3), 2u);
  std::vector<Vector3f> flat(8, Vector3f(0, 0, 0));
  EXPECT_EQ(uShapeKeep(flat.data(), flat.size(), 0.3), flat.size());
}

TEST(Trim, OneStrandInOneStrandOut) {
  Strands in;
  for (int s = 0; s < 50; ++s) {
    std::vector<Vector3f> p;
    const int n = 2 + s % 17;
    for (int k = 0; k < n; ++k) p.emplace_back(float(s), float((k * (s + 3)) % 7) - k, 0.f);
    in.add(p);
  }
  TrimStats st;
  Strands out = trimStrands(in, 0.3, &st);
  ASSERT_EQ(out.count(), in.count());
  for (size_t s = 0; s < in.count(); ++s) {
    EXPECT_GE(out.size(s), 2u);
    EXPECT_LE(out.size(s), in.size(s));
    EXPECT_EQ(out.strand(s)[0], in.strand(s)[0]);
  }
  EXPECT_EQ(st.strands, 50u);
}

// A curl that sinks 4 units and climbs back 3 in small steps with many small falls on the way:
// too few rising vertices for the paper's count (it keeps it), deep enough for the deep-U rule,
// which cuts it at its lowest point; a shallower climb (1 unit) is kept.
TEST(Trim, DeepURuleCutsASlowClimbTheCountMisses) {
  std::vector<Vector3f> c;
  for (int k = 0; k <= 40; ++k) c.emplace_back(0.05f * k, 10.f - 0.1f * k, 0.f);  // to y 6
  const size_t bottom = c.size() - 1;
  float y = 6.f;
  for (int k = 0; k < 10; ++k) {  // up 0.5, down 0.2, three times a unit of climb: +3 in all
    for (int u = 0; u < 5; ++u) c.emplace_back(2.f + 0.1f * k, y += 0.1f, 0.f);
    for (int d = 0; d < 8; ++d) c.emplace_back(2.f + 0.1f * k, y -= 0.025f, 0.f);
  }
  ASSERT_NEAR(y - 6.f, 3.f, 1e-3);
  ASSERT_EQ(uShapeKeep(c.data(), c.size(), 0.3), c.size());  // the paper's count keeps it
  EXPECT_EQ(deepUKeep(c.data(), c.size(), 2.0), bottom + 1);
  EXPECT_EQ(deepUKeep(c.data(), c.size(), 3.5), c.size());  // not that deep
  EXPECT_EQ(deepUKeep(c.data(), c.size(), 0.0), c.size());  // off
  TrimStats st;
  const Strands t = trimStrands(one(c), 0.3, &st, 2.0);
  EXPECT_EQ(t.size(0), bottom + 1);
  EXPECT_EQ(st.trimmed, 1u);
  EXPECT_EQ(st.deep_trimmed, 1u);
  EXPECT_FLOAT_EQ(t.strand(0)[bottom].y(), 6.f);
}

// Strands that only fall, and an S whose tip lifts less than the depth, are never cut by it.
TEST(Trim, DeepURuleKeepsFallsAndShallowTips) {
  std::vector<Vector3f> fall, s;
  for (int k = 0; k < 30; ++k) fall.emplace_back(std::sin(0.5f * k), 10.f - 0.4f * k, 0.f);
  for (int k = 0; k < 30; ++k) s.emplace_back(0.f, 10.f - 0.4f * k, 0.1f * k);
  for (int k = 1; k <= 6; ++k) s.emplace_back(0.f, s[29].y() + 0.25f * k, 3.f);  // +1.5
  EXPECT_EQ(deepUKeep(fall.data(), fall.size(), 2.0), fall.size());
  EXPECT_EQ(deepUKeep(s.data(), s.size(), 2.0), s.size());
  EXPECT_EQ(deepUKeep(s.data(), s.size(), 1.0), 30u);  // deeper than 1: cut at the bottom
}
