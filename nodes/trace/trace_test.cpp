// Tests of the tracker on fields whose integral curves are known.
#include "trace.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <functional>
#include <random>

#include "hairgraph/node.h"

using namespace hairgraph;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {

/// A cubic grid of n^3 voxels, voxel edge h, voxel (0,0,0) at the origin, orientation from
/// f(centre), hull from inside(centre).
GridSet makeGrid(int n, double h, const std::function<Vector3d(const Vector3d&)>& f,
                 const std::function<bool(const Vector3d&)>& inside = nullptr) {
  GridSet g;
  g.frame.nx = g.frame.ny = g.frame.nz = n;
  g.frame.voxel = h;
  g.frame.origin = Vector3d::Zero();
  auto& o = g.vectors["orientation"];
  auto& hull = g.scalars["hull"];
  o.resize(g.frame.size());
  hull.resize(g.frame.size());
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const Vector3d c = g.frame.center(i, j, k);
        const size_t idx = g.frame.index(i, j, k);
        o[idx] = f(c).normalized().cast<float>();
        hull[idx] = (!inside || inside(c)) ? 1.f : 0.f;
      }
  return g;
}

/// The grid's inside_head from head(centre).
void setHead(GridSet& g, const std::function<bool(const Vector3d&)>& head) {
  auto& h = g.scalars["inside_head"];
  h.assign(g.frame.size(), 0.f);
  for (size_t idx = 0; idx < g.frame.size(); ++idx) {
    const Eigen::Vector3i v = g.frame.coords(idx);
    h[idx] = head(g.frame.center(v.x(), v.y(), v.z())) ? 1.f : 0.f;
  }
}

TraceParams rawParams() {
  TraceParams p;
  p.smooth_iterations = 0;
  return p;
}

std::vector<Vector3f> trace(const GridSet& g, const Vector3d& p0, const Vector3d& n,
                            const TraceParams& p, TraceStop* why = nullptr,
                            UncertainCause* cause = nullptr) {
  OrientationField field(g);
  std::vector<Vector3f> out;
  TraceStop w = traceStrand(field, p0, n, p, out, cause);
  if (why) *why = w;
  return out;
}

}  // namespace

TEST(Trace, BentNormalTurnsTowardGravity) {
  const Vector3d b = bentNormal({0, 0, 1}, 45);
  EXPECT_NEAR(b.x(), 0, 1e-12);
  EXPECT_NEAR(b.y(), -std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(b.z(), std::sqrt(0.5), 1e-12);
  const Vector3d d = bentNormal({2, 0, 0}, 90);  // need not be unit
  EXPECT_NEAR((d - Vector3d(0, -1, 0)).norm(), 0, 1e-12);
  // Along Y there is no axis: unchanged.
  EXPECT_NEAR((bentNormal({0, 1, 0}, 45) - Vector3d(0, 1, 0)).norm(), 0, 1e-12);
  // An upward-tilted normal still bends toward -Y by exactly G.
  const Vector3d n = Vector3d(0, 1, 1).normalized();
  EXPECT_NEAR(std::acos(bentNormal(n, 30).dot(n)) * 180 / M_PI, 30, 1e-9);
  EXPECT_LT(bentNormal(n, 30).y(), n.y());
}

TEST(Trace, InterpolatesTensorsNotVectors) {
  // Two voxels holding D and -D: a vector average would cancel; the tensor blend does not.
  GridSet g = makeGrid(2, 1.0, [](const Vector3d&) { return Vector3d(1, 0, 0); });
  auto& o = g.vectors["orientation"];
  for (size_t i = 0; i < o.size(); i += 2) o[i] = -o[i];
  OrientationField f(g);
  Vector3d d;
  ASSERT_TRUE(f.orientation({0.5, 0.5, 0.5}, d));
  EXPECT_NEAR(std::abs(d.x()), 1, 1e-9);
  // Perpendicular orientations blend to the bisector at equal weight (up to sign).
  GridSet h = makeGrid(2, 1.0, [](const Vector3d& c) {
    return c.x() < 0.5 ? Vector3d(1, 0, 0) : Vector3d(0, 1, 0);
  });
  OrientationField fh(h);
  ASSERT_TRUE(fh.orientation({0.25, 0.5, 0.5}, d));  // 75 % (1,0,0), 25 % (0,1,0)
  EXPECT_GT(std::abs(d.x()), std::abs(d.y()));
  EXPECT_NEAR(d.z(), 0, 1e-9);
  // No orientation anywhere near: no answer.
  EXPECT_FALSE(f.orientation({10, 10, 10}, d));
}

TEST(Trace, FollowsStraightField) {
  const int n = 40;
  const double h = 0.5;
  GridSet g = makeGrid(n, h, [](const Vector3d&) { return Vector3d(0, -1, 0); });
  TraceParams p = rawParams();
  p.max_length = 1e6;
  const Vector3d root(10, 18, 10);
  TraceStop why;
  auto s = trace(g, root, {0, 0, 1}, p, &why);  // bent by 45 deg: within theta_max of -Y
  ASSERT_GT(s.size(), 30u);
  EXPECT_EQ(why, TraceStop::Score);
  EXPECT_EQ(s[0], root.cast<float>());
  for (size_t k = 1; k < s.size(); ++k) {
    EXPECT_NEAR(s[k].x(), root.x(), 1e-4);
    EXPECT_NEAR(s[k].z(), root.z(), 1e-4);
    EXPECT_NEAR(s[k - 1].y() - s[k].y(), 0.75 * h, 1e-4);  // delta = 0.75 voxel
  }
  // It runs down to the bottom of the grid (where the hull ends) and a little beyond.
  EXPECT_LT(s.back().y(), 0.0);
  EXPECT_GT(s.back().y(), -0.5 * h - 4 * 0.75 * h - 1e-4);
}

TEST(Trace, SignFlipsOfTheFieldDoNotMatter) {
  const int n = 40;
  std::mt19937 rng(7);
  auto field = [](const Vector3d& c) { return Vector3d(0.3, -1, 0.2 * std::sin(c.y())); };
  GridSet a = makeGrid(n, 0.5, field);
  GridSet b = a;
  for (auto& o : b.vectors["orientation"])
    if (rng() & 1) o = -o;
  for (Vector3d normal : {Vector3d(0, 0, 1), Vector3d(0, 0, -1), Vector3d(1, 0, 0)}) {
    TraceParams p;
    p.bend_deg = 70;
    auto sa = trace(a, {8, 18, 10}, normal, p);
    auto sb = trace(b, {8, 18, 10}, normal, p);
    ASSERT_EQ(sa.size(), sb.size());
    for (size_t k = 0; k < sa.size(); ++k) EXPECT_LT((sa[k] - sb[k]).norm(), 1e-4);
    if (normal.z() > 0) {
      EXPECT_GT(sa.size(), 20u);
    }
  }
  // Rule 2 also keeps a strand going the way it started when the field points backward.
  GridSet up = makeGrid(n, 0.5, [](const Vector3d&) { return Vector3d(0, 1, 0); });
  auto s = trace(up, {10, 18, 10}, {0, 0, 1}, rawParams());
  EXPECT_LT(s.back().y(), 0.0);
}

TEST(Trace, FollowsCircularField) {
  // Orientation tangent to circles about the X axis through c: integral curves are circles.
  const int n = 64;
  const double h = 0.25;
  const Vector3d c(8, 8, 8);
  GridSet g = makeGrid(n, h, [&](const Vector3d& q) {
    Vector3d r = q - c;
    r.x() = 0;
    return Vector3d(1, 0, 0).cross(r);
  });
  const double radius = 6.0;         // 24 voxels
  TraceParams p;                     // the paper's settings, smoothing included
  p.max_length = M_PI * radius / h;  // half a turn
  const Vector3d root = c + Vector3d(0, radius, 0);
  TraceStop why;
  auto s = trace(g, root, {0, 0, 1}, p, &why);
  smoothStrand(s, p.smooth_iterations, p.smooth_alpha * h);
  EXPECT_EQ(why, TraceStop::MaxLength);
  double worst = 0;
  for (const auto& q : s) {
    Vector3d r = q.cast<double>() - c;
    EXPECT_NEAR(r.x(), 0, 1e-4);
    r.x() = 0;
    worst = std::max(worst, std::abs(r.norm() - radius));
  }
  // Explicit Euler drifts outward by about pi delta / 2 per half turn (1.2 voxels here).
  EXPECT_LT(worst, 1.5 * h);
  // It really went half way round: the end is near the bottom of the circle.
  EXPECT_LT((s.back().cast<double>() - (c - Vector3d(0, radius, 0))).norm(), 2.0 * radius * 0.15);
  std::printf("circle r=%.0f voxels, half turn: worst radius error %.2f voxels\n", radius / h,
              worst / h);
}

TEST(Trace, LeavingTheHullStopsAfterMaxScoreOutsidePoints) {
  const int n = 40;
  const double h = 0.5;
  for (int max_score : {2, 4, 7}) {
    GridSet g = makeGrid(
        n, h, [](const Vector3d&) { return Vector3d(0, -1, 0); },
        [](const Vector3d& c) { return c.y() > 6.0; });
    TraceParams p = rawParams();
    p.max_score = max_score;
    OrientationField f(g);
    TraceStop why;
    UncertainCause cause;
    auto s = trace(g, {10, 18, 10}, {0, 0, 1}, p, &why, &cause);
    EXPECT_EQ(why, TraceStop::Score);
    EXPECT_EQ(cause, UncertainCause::OutsideHull);
    int outside = 0;
    for (const auto& q : s) outside += f.insideHull(q.cast<double>()) ? 0 : 1;
    // The last certain step lands outside; then max_score - 1 uncertain steps until the
    // score reaches 0: max_score points outside the hull.
    EXPECT_EQ(outside, max_score) << "max_score " << max_score;
    for (size_t k = 0; k + max_score < s.size(); ++k)
      EXPECT_TRUE(f.insideHull(s[k].cast<double>()));
  }
}

TEST(Trace, SharpTurnStops) {
  // Down the upper half, then the field turns by 90 degrees: the strand must not follow it.
  const int n = 40;
  const double h = 0.5;
  GridSet g = makeGrid(n, h, [](const Vector3d& c) {
    return c.y() > 10.0 ? Vector3d(0, -1, 0) : Vector3d(1, 0, 0);
  });
  UncertainCause cause;
  auto s = trace(g, {5, 18, 10}, {0, 0, 1}, rawParams(), nullptr, &cause);
  EXPECT_EQ(cause, UncertainCause::SharpTurn);
  for (const auto& q : s) EXPECT_LT(q.x() - 5.0, 4 * h);
  EXPECT_GT(s.back().y(), 10.0 - 6 * h);
}

TEST(Trace, OneStrandPerRootAlways) {
  const int n = 30;
  const double h = 0.5;
  GridSet g = makeGrid(
      n, h, [](const Vector3d&) { return Vector3d(0, -1, 0); },
      [](const Vector3d& c) { return c.x() < 10.0; });
  // Unknown orientation in one corner.
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) g.vectors["orientation"][g.frame.index(i, j, k)].setZero();
  OrientationField f(g);
  std::vector<Vector3d> roots = {{5, 12, 5}, {12, 12, 5}, {1, 2, 1},  {100, 100, 100},
                                 {5, 12, 5}, {-3, 4, 2},  {7, 14, 7}, {2, 2, 2}};
  std::vector<Vector3d> normals = {{0, 0, 1}, {0, 0, 1}, {1, 0, 0},  {0, 0, 1},
                                   {0, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, -1}};
  TraceStats st;
  Strands s = traceStrands(f, roots, normals, TraceParams(), &st);
  ASSERT_EQ(s.count(), roots.size());
  EXPECT_EQ(st.strands, roots.size());
  for (size_t i = 0; i < roots.size(); ++i) {
    EXPECT_GE(s.size(i), 2u);
    EXPECT_EQ(s.strand(i)[0], roots[i].cast<float>()) << i;  // the root is the vertex
    for (size_t k = 0; k < s.size(i); ++k) EXPECT_TRUE(s.strand(i)[k].allFinite());
  }
  // Roots outside the hull / grid, or in the unknown corner, get the 2-point bent normal.
  for (size_t i : {1u, 2u, 3u, 5u, 7u}) {
    ASSERT_EQ(s.size(i), 2u) << i;
    const Vector3d b = bentNormal(normals[i], 45);
    const Vector3d e = (s.strand(i)[1] - s.strand(i)[0]).cast<double>();
    EXPECT_NEAR((e - 0.75 * h * b).norm(), 0, 1e-5) << i;
  }
  EXPECT_EQ(st.fallback, 5u);
  EXPECT_GT(s.size(0), 10u);
}

TEST(Trace, SmoothingKeepsRootAndStraightLines) {
  std::vector<Vector3f> line;
  for (int k = 0; k < 20; ++k) line.emplace_back(1.f, 2.f - 0.3f * k, 3.f);
  auto copy = line;
  smoothStrand(copy, 5, 0.5);
  for (size_t k = 0; k < line.size(); ++k) EXPECT_LT((copy[k] - line[k]).norm(), 1e-4);
  // A zigzag gets straighter but keeps its root and overall course.
  std::vector<Vector3f> zig;
  for (int k = 0; k < 40; ++k) zig.emplace_back((k % 2) ? 0.2f : -0.2f, -0.5f * k, 0.f);
  auto sm = zig;
  smoothStrand(sm, 5, 0.5);
  EXPECT_EQ(sm[0], zig[0]);
  double amp = 0;
  for (size_t k = 5; k + 5 < sm.size(); ++k)
    amp = std::max(amp, double(std::abs(sm[k].x() - sm[k + 1].x())));
  EXPECT_LT(amp, 0.2);  // was 0.4 between neighbours
  EXPECT_NEAR(sm.back().y(), zig.back().y(), 0.5);
}

TEST(TraceDepth, SolidSliceIsDeepRingIsShallow) {
  // A solid box hull (2 empty voxels around it) and, in a second grid, a ring of it 3
  // voxels thick round an empty core: the box's centre is as deep as its half width, the
  // ring never deeper than its half thickness; the top layer is shallow by the column rule.
  const int n = 41;
  auto box = [](const Vector3d& c) {
    return c.x() >= 2 && c.x() <= 38 && c.y() >= 2 && c.y() <= 38 && c.z() >= 2 && c.z() <= 38;
  };
  const GridSet solid = makeGrid(
      n, 1.0, [](const Vector3d&) { return Vector3d(0, -1, 0); }, box);
  const OrientationField f(solid, true);
  EXPECT_NEAR(f.depth({20, 10, 20}), 19, 1e-6);  // 18 hull voxels to the x, z sides
  EXPECT_NEAR(f.depth({20, 38, 20}), 1, 1e-6);   // the top layer: one voxel in its column
  EXPECT_NEAR(f.depth({20, 35, 20}), 4, 1e-6);   // four down from the top
  EXPECT_NEAR(f.depth({2, 10, 20}), 1, 1e-6);    // on the side
  EXPECT_EQ(f.depth({0, 10, 20}), 0);            // outside the hull
  EXPECT_NEAR(f.depth({5, 10, 5}), 4, 1e-6);     // Euclidean in the slice, not per axis
  EXPECT_NEAR(f.depth({10, 10, 12}), 9, 1e-6);
  auto ring = [&](const Vector3d& c) {
    const double r = std::hypot(c.x() - 20, c.z() - 20);
    return box(c) && r >= 12 && r <= 15;
  };
  const GridSet hollow = makeGrid(
      n, 1.0, [](const Vector3d&) { return Vector3d(0, -1, 0); }, ring);
  const OrientationField h(hollow, true);
  float deepest = 0;
  for (size_t i = 0; i < hollow.frame.size(); ++i) deepest = std::max(deepest, h.depthGrid()[i]);
  EXPECT_LE(deepest, 2.5f);
  EXPECT_GE(deepest, 1.5f);
  // Without depth the field refuses the depth query rather than answering 0.
  const OrientationField plain(solid);
  EXPECT_THROW(plain.depth({20, 10, 20}), Error);
  // Without a hull grid there is no layer to measure: depth 0, the test never stops a strand.
  GridSet no_hull = solid;
  no_hull.scalars.erase("hull");
  EXPECT_EQ(OrientationField(no_hull, true).depth({20, 10, 20}), 0);
}

TEST(TraceDepth, StrandRunningIntoASolidSliceStops) {
  // Field along +x through a solid box: without the depth test the strand crosses the box;
  // with depth_max 5 it ends where it is 5 voxels deep, every point within the limit.
  const int n = 41;
  auto box = [](const Vector3d& c) {
    return c.x() >= 2 && c.x() <= 38 && c.y() >= 2 && c.y() <= 38 && c.z() >= 2 && c.z() <= 38;
  };
  const GridSet g = makeGrid(
      n, 1.0, [](const Vector3d&) { return Vector3d(1, 0, 0); }, box);
  TraceParams p = rawParams();
  p.bend_deg = 0;
  const Vector3d root(2, 20, 20), normal(1, 0, 0);
  TraceStop why;
  const auto free_run = trace(g, root, normal, p, &why);
  EXPECT_GT(free_run.back().x(), 36);
  p.depth_max = 5;
  const OrientationField f(g, true);
  std::vector<Vector3f> out;
  why = traceStrand(f, root, normal, p, out);
  EXPECT_EQ(why, TraceStop::Depth);
  ASSERT_GE(out.size(), 2u);
  for (const auto& q : out) EXPECT_LE(f.depth(q.cast<double>()), 5.0);
  EXPECT_GT(out.back().x(), 5.5);  // depth 5 reaches to x = 6.5 (nearest voxel x 6)
  EXPECT_LT(out.back().x(), 6.5 + 1e-4);
}

TEST(TraceDepth, SlideCarriesAStrandDownTheLayerInsteadOfIntoTheCore) {
  // Hair hanging down a thin wall onto a wide block (long hair onto the shoulders, whose
  // hull is solid): field straight down, the root on top of the wall (x 8..12), 8 voxels in
  // from the block's x = 2 side. With depth_max 5 the strand stops on entering the block; with
  // the slide it is pushed out toward that side until it is back in the 5-voxel layer, then
  // follows the field down the side to the bottom, every point within the limit.
  const int n = 41;
  auto hull = [](const Vector3d& c) {
    const bool z = c.z() >= 2 && c.z() <= 38;
    const bool wall = c.x() >= 8 && c.x() <= 12 && c.y() > 20 && c.y() <= 38;
    const bool block = c.x() >= 2 && c.x() <= 38 && c.y() >= 2 && c.y() <= 20;
    return z && (wall || block);
  };
  const GridSet g = makeGrid(
      n, 1.0, [](const Vector3d&) { return Vector3d(0, -1, 0); }, hull);
  const OrientationField f(g, true);
  TraceParams p = rawParams();
  p.bend_deg = 0;
  p.depth_max = 5;
  const Vector3d root(10, 38, 20), normal(0, -1, 0);
  std::vector<Vector3f> out;
  EXPECT_EQ(traceStrand(f, root, normal, p, out), TraceStop::Depth);
  EXPECT_GT(out.back().y(), 18);
  p.slide_max_steps = 100;
  EXPECT_NE(traceStrand(f, root, normal, p, out), TraceStop::Depth);
  EXPECT_LT(out.back().y(), 6);  // reached the bottom of the block
  for (const auto& q : out) {
    EXPECT_LE(f.depth(q.cast<double>()), 5.0);
    EXPECT_GE(q.x(), 2.0);  // slid toward the near side, never out of the hull
    EXPECT_NEAR(q.z(), 20.0, 1e-4);
  }
  EXPECT_LT(out.back().x(), 7.5);
  // Below the slide the strand runs straight down again: it follows the field, not the push.
  const size_t k = out.size() - 3;
  EXPECT_NEAR((out[k + 1] - out[k]).normalized().y(), -1.0, 1e-4);
  // A budget of one slid step is spent before the strand is back in the layer: it stops.
  p.slide_max_steps = 1;
  EXPECT_EQ(traceStrand(f, root, normal, p, out), TraceStop::Depth);
}

TEST(TraceDepth, SlideOnlyWhereTheHullGoesOnBelow) {
  // The wall of the test above onto a block 18 voxels tall (hair lying on the shoulders: the
  // hull goes on far below) and onto one 4 voxels tall (a tail near the bottom of the hull,
  // where the hair ends). With slide_below 10 the strand still slides down the tall block's
  // side to its bottom; at the shallow block it stops where it enters, as without the slide,
  // while an unguarded slide carries it down to the hull's bottom.
  const int n = 41;
  auto hullWithBlockFrom = [](double bottom) {
    return [bottom](const Vector3d& c) {
      const bool z = c.z() >= 2 && c.z() <= 38;
      const bool wall = c.x() >= 8 && c.x() <= 12 && c.y() > 20 && c.y() <= 38;
      const bool block = c.x() >= 2 && c.x() <= 38 && c.y() >= bottom && c.y() <= 20;
      return z && (wall || block);
    };
  };
  auto down = [](const Vector3d&) { return Vector3d(0, -1, 0); };
  const GridSet tall = makeGrid(n, 1.0, down, hullWithBlockFrom(2));
  const GridSet shallow = makeGrid(n, 1.0, down, hullWithBlockFrom(17));
  const OrientationField ft(tall, true), fs(shallow, true);
  // The hull below a voxel, in its column: the tall block's y 2..20 and the wall above it.
  EXPECT_NEAR(ft.hullBelow({20, 10, 20}), 8, 1e-6);
  EXPECT_NEAR(ft.hullBelow({10, 30, 20}), 28, 1e-6);
  EXPECT_NEAR(fs.hullBelow({10, 30, 20}), 13, 1e-6);
  EXPECT_EQ(ft.hullBelow({20, 30, 20}), 0);  // outside the hull, beside the wall
  EXPECT_EQ(ft.hullBelow({20, 2, 20}), 0);   // the block's bottom layer
  EXPECT_THROW(OrientationField(tall).hullBelow({20, 10, 20}), Error);

  TraceParams p = rawParams();
  p.bend_deg = 0;
  p.depth_max = 5;
  p.slide_max_steps = 100;
  const Vector3d root(10, 38, 20), normal(0, -1, 0);
  std::vector<Vector3f> out;
  // Unguarded, the strand slides down the shallow block too, to the bottom of the hull.
  traceStrand(fs, root, normal, p, out);
  EXPECT_LT(out.back().y(), 17.5);
  p.slide_below = 10;
  EXPECT_NE(traceStrand(ft, root, normal, p, out), TraceStop::Depth);
  EXPECT_LT(out.back().y(), 6);  // the tall block: down its side to the bottom
  for (const auto& q : out) EXPECT_LE(ft.depth(q.cast<double>()), 5.0);
  EXPECT_EQ(traceStrand(fs, root, normal, p, out), TraceStop::Depth);
  EXPECT_GT(out.back().y(), 18);  // the shallow block: ends on entering it
  for (const auto& q : out) EXPECT_LE(fs.depth(q.cast<double>()), 5.0);
}

TEST(TraceDepth, FallCarriesAStrandDownABodyClearOfTheHead) {
  // Long hair over the shoulders and back: a thin wall of hair (x 8..12) onto a wide solid
  // block (y 2..20, the body the hull cannot see), the field straight down, and a head (with
  // its neck) above the block beside the wall, a short second wall (x 26..30) under its
  // overhang. With depth_max 5 both strands end on entering the block. With the fall the
  // wall's strand, clear of the head, goes on straight down to the block's bottom; the one
  // under the head (the hollow between neck and curtain) still ends there, and so does the
  // wall's when the neck reaches down into the block (the slice holds head: beside the neck).
  const int n = 41;
  auto hull = [](const Vector3d& c) {
    const bool z = c.z() >= 2 && c.z() <= 38;
    const bool wall = c.x() >= 8 && c.x() <= 12 && c.y() > 20 && c.y() <= 38;
    const bool wall2 = c.x() >= 26 && c.x() <= 30 && c.y() > 20 && c.y() <= 24;
    const bool head = c.x() >= 20 && c.x() <= 34 && c.y() >= 25 && c.y() <= 36;
    const bool block = c.x() >= 2 && c.x() <= 38 && c.y() >= 2 && c.y() <= 20;
    return z && (wall || wall2 || head || block);
  };
  auto withHead = [&](double neck_bottom) {
    GridSet g = makeGrid(
        n, 1.0, [](const Vector3d&) { return Vector3d(0, -1, 0); }, hull);
    setHead(g, [&](const Vector3d& c) {
      const bool head =
          c.x() >= 21 && c.x() <= 33 && c.y() >= 26 && c.y() <= 35 && c.z() >= 15 && c.z() <= 25;
      const bool neck = c.x() >= 22 && c.x() <= 25 && c.y() >= neck_bottom && c.y() < 26 &&
                        c.z() >= 18 && c.z() <= 22;
      return head || neck;
    });
    return g;
  };
  const GridSet above = withHead(21), into = withHead(12);
  const OrientationField fa(above, true), fi(into, true);
  EXPECT_TRUE(fa.clearOfHead({10, 15, 20}));
  EXPECT_FALSE(fa.clearOfHead({28, 15, 20}));  // under the head
  EXPECT_FALSE(fa.clearOfHead({10, 30, 20}));  // beside the head, in its slices
  EXPECT_FALSE(fi.clearOfHead({10, 15, 20}));  // the neck reaches this slice
  EXPECT_TRUE(fi.clearOfHead({10, 8, 20}));    // below the neck
  EXPECT_THROW(OrientationField(above).clearOfHead({10, 15, 20}), Error);

  TraceParams p = rawParams();
  p.bend_deg = 0;
  p.depth_max = 5;
  const Vector3d wall_root(10, 38, 20), under_root(28, 24, 20), normal(0, -1, 0);
  std::vector<Vector3f> out;
  bool fell = true;
  EXPECT_EQ(traceStrand(fa, wall_root, normal, p, out, nullptr, nullptr, &fell), TraceStop::Depth);
  EXPECT_GT(out.back().y(), 18);
  EXPECT_FALSE(fell);
  p.fall_below = 10;
  EXPECT_EQ(traceStrand(fa, wall_root, normal, p, out, nullptr, nullptr, &fell), TraceStop::Fell);
  EXPECT_TRUE(fell);
  EXPECT_LT(out.back().y(), 3);  // the block's bottom (its last voxel centre y 2)
  for (const auto& q : out) {
    EXPECT_TRUE(fa.insideHull(q.cast<double>()));
    EXPECT_NEAR(q.x(), 10.0, 1e-4);
    EXPECT_NEAR(q.z(), 20.0, 1e-4);
  }
  // Under the head's overhang: ends on entering the block, fall or not.
  EXPECT_EQ(traceStrand(fa, under_root, normal, p, out, nullptr, nullptr, &fell), TraceStop::Depth);
  EXPECT_GT(out.back().y(), 18);
  EXPECT_FALSE(fell);
  // Beside a neck that reaches into the block: ends too.
  EXPECT_EQ(traceStrand(fi, wall_root, normal, p, out, nullptr, nullptr, &fell), TraceStop::Depth);
  EXPECT_GT(out.back().y(), 18);
  // Not enough hull below: ends too (the block has 18 voxels under its top).
  p.fall_below = 25;
  EXPECT_EQ(traceStrand(fa, wall_root, normal, p, out, nullptr, nullptr, &fell), TraceStop::Depth);
  EXPECT_GT(out.back().y(), 18);
  // traceStrands counts the strands that fell.
  p.fall_below = 10;
  TraceStats st;
  traceStrands(fa, {wall_root, under_root}, {normal, normal}, p, &st);
  EXPECT_EQ(st.fell, 1u);
  EXPECT_EQ(st.stopped_by_fall, 1u);
  EXPECT_EQ(st.stopped_by_depth, 1u);
}

TEST(TraceBody, StrandEndsWhereItRunsUnderTheNecksCut) {
  // The head mesh ends at the neck (inside_head: a skull, x 4..15, y 32..39, on a neck, x
  // 4..7, z 8..11, down to y 20), the body below it is not in inside_head, and the hull is
  // one solid block (the slices that cameras on a circle see as solid). The field runs down
  // and toward -x (1 across for 2 down): a strand rooted beside the neck, under the skull's
  // overhang, at x 12, y 24, reaches the neck's columns (x <= 7.5) below the cut (y < 20),
  // inside the body, and without the body test runs on through it. With markBody(5, 0) it
  // ends before its first point in the neck's columns below y 20; the skull's overhang
  // (lowest head voxel 12 above the neck's) is not body, and growing the neck's columns by
  // 2 voxels ends the strand 2 voxels (4 down) sooner.
  const int n = 41;
  GridSet g = makeGrid(
      n, 1.0, [](const Vector3d&) { return Vector3d(-1, -2, 0); },
      [](const Vector3d& c) { return c.x() >= 1 && c.x() <= 20 && c.z() >= 1 && c.z() <= 20; });
  setHead(g, [](const Vector3d& c) {
    const bool skull =
        c.x() >= 4 && c.x() <= 15 && c.y() >= 32 && c.y() <= 39 && c.z() >= 4 && c.z() <= 15;
    const bool neck =
        c.x() >= 4 && c.x() <= 7 && c.y() >= 20 && c.y() < 32 && c.z() >= 8 && c.z() <= 11;
    return skull || neck;
  });
  OrientationField f(g);
  EXPECT_FALSE(f.inBody({6, 10, 10}));  // nothing marked yet
  EXPECT_EQ(f.markBody(5, 0), size_t(4 * 4 * 20));
  EXPECT_TRUE(f.inBody({6, 10, 10}));
  EXPECT_TRUE(f.inBody({4, 0, 8}));
  EXPECT_FALSE(f.inBody({6, 20, 10}));   // the neck itself is head
  EXPECT_FALSE(f.inBody({12, 10, 10}));  // under the skull's overhang only
  EXPECT_FALSE(f.inBody({6, 10, 13}));   // beside the neck

  TraceParams p = rawParams();
  p.bend_deg = 0;
  const Vector3d root(12, 24, 10), normal = Vector3d(-1, -2, 0).normalized();
  std::vector<Vector3f> out;
  // Without the test the strand runs through the body to the hull's side (x 1).
  EXPECT_EQ(traceStrand(f, root, normal, p, out), TraceStop::Score);
  EXPECT_LT(out.back().x(), 2.5);
  p.body_test = true;
  EXPECT_EQ(traceStrand(f, root, normal, p, out), TraceStop::Body);
  for (const auto& q : out) EXPECT_FALSE(f.inBody(q.cast<double>()));
  // The last point is the last one before x 7.5 (steps of 0.75 voxel along (-1, -2) / sqrt 5).
  EXPECT_GT(out.back().x(), 7.5);
  EXPECT_LT(out.back().x(), 7.5 + 0.75 / std::sqrt(5.0) + 1e-6);
  EXPECT_LT(out.back().y(), 20);
  // A rise below the skull's 12 voxels keeps the overhang out; 12 takes it in.
  OrientationField wide(g);
  EXPECT_EQ(wide.markBody(12, 0), size_t(4 * 4 * 20 + (12 * 12 - 4 * 4) * 32));
  // Grown by 2 voxels the neck's columns reach x 9: the strand ends there.
  OrientationField grown(g);
  grown.markBody(5, 2);
  EXPECT_TRUE(grown.inBody({9, 10, 10}));
  EXPECT_EQ(traceStrand(grown, root, normal, p, out), TraceStop::Body);
  EXPECT_GT(out.back().x(), 9.5);
  EXPECT_LT(out.back().x(), 9.5 + 0.75 / std::sqrt(5.0) + 1e-6);
  // No inside_head grid, or the head's lowest slice the grid's bottom: nothing is body.
  GridSet cut = g;
  cut.scalars["inside_head"].assign(g.frame.size(), 0.f);
  for (int j = 0; j < n; ++j) cut.scalars["inside_head"][g.frame.index(5, j, 9)] = 1.f;
  OrientationField fc(cut);
  EXPECT_EQ(fc.markBody(5, 0), 0u);
  // A hull that ends 3 voxels under the neck's cut (short hair): the cut is the hull's.
  GridSet shallow = g;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < 17; ++j)
      for (int i = 0; i < n; ++i) shallow.scalars["hull"][g.frame.index(i, j, k)] = 0.f;
  OrientationField fs(shallow);
  EXPECT_EQ(fs.markBody(5, 0), 0u);
  EXPECT_EQ(fs.markBody(3, 0), size_t(4 * 4 * 20));
  GridSet none = g;
  none.scalars.erase("inside_head");
  OrientationField fn(none);
  EXPECT_EQ(fn.markBody(5, 0), 0u);
  // traceStrands counts them.
  TraceStats st;
  traceStrands(f, {root}, {normal}, p, &st);
  EXPECT_EQ(st.stopped_by_body, 1u);
}

/// A box x, z in [lo, hi], y in [y0, y1] as a triangle mesh: its top and four walls, and
/// its bottom too when `closed` (the bust is open below).
// Diffuse's below_bust for a bust over the columns with centres in [lo, hi) in x and z, open
// below with its top at y `top`: those columns below it (diffuse_test checks the crossings).
void addBust(GridSet& g, double lo, double hi, double top) {
  auto& b = g.scalars["below_bust"];
  b.resize(g.frame.size(), 0.f);
  for (size_t idx = 0; idx < g.frame.size(); ++idx) {
    const Vector3d c =
        g.frame.center(g.frame.coords(idx).x(), g.frame.coords(idx).y(), g.frame.coords(idx).z());
    if (c.x() >= lo && c.x() < hi && c.z() >= lo && c.z() < hi && c.y() < top) b[idx] = 1.f;
  }
}

TEST(TraceBody, StrandEndsInTheBodyBelowTheBustsOpenBottom) {
  // The head mesh is a bust open below (a box x, z 10..30, y 20..35.5 without its bottom):
  // diffuse's below_bust is its footprint's columns below its top (one crossing each); its
  // inside as diffuse marks it ends at y 28 (the ray vote loses the open bottom), and the
  // hull is one solid block down to the grid's bottom (the body the cameras cannot tell from
  // the hair in front of and behind it). The field runs down and toward -x (1 across for 2
  // down): a strand rooted beside the bust at x 36, y 24 passes under its open bottom (x <
  // 30 from y 12 down) and without the test runs on through the body. markBust makes every
  // column of the bust's footprint body below y 28, and the strand ends before its first
  // point there; the columns beside the bust are not body.
  const int n = 41;
  GridSet g = makeGrid(
      n, 1.0, [](const Vector3d&) { return Vector3d(-1, -2, 0); },
      [](const Vector3d& c) { return c.x() >= 1 && c.x() <= 39 && c.z() >= 1 && c.z() <= 39; });
  setHead(g, [](const Vector3d& c) {
    return c.x() >= 10 && c.x() <= 30 && c.z() >= 10 && c.z() <= 30 && c.y() >= 28 && c.y() <= 35;
  });
  // Without below_bust there is nothing to mark: an error, not a silent pass.
  OrientationField none(g);
  EXPECT_THROW(none.markBust(), Error);
  addBust(g, 10, 30, 35.5);
  OrientationField f(g);
  // 20 x 20 columns (centres 10..29), body below their lowest head voxel (y 28).
  EXPECT_EQ(f.markBust(), size_t(20 * 20 * 28));
  EXPECT_TRUE(f.inBody({20, 10, 20}));   // under the bust
  EXPECT_TRUE(f.inBody({20, 25, 20}));   // inside it, below diffuse's inside
  EXPECT_FALSE(f.inBody({20, 30, 20}));  // the head
  EXPECT_FALSE(f.inBody({34, 10, 20}));  // beside the bust
  EXPECT_FALSE(f.inBody({20, 10, 34}));

  TraceParams p = rawParams();
  p.bend_deg = 0;
  const Vector3d root(36, 24, 20), normal = Vector3d(-1, -2, 0).normalized();
  std::vector<Vector3f> out;
  // Without the test the strand runs on under the bust, through the body, to the grid's
  // bottom.
  EXPECT_EQ(traceStrand(f, root, normal, p, out), TraceStop::Score);
  EXPECT_LT(out.back().x(), 26);
  EXPECT_LT(out.back().y(), 1);
  p.body_test = true;
  EXPECT_EQ(traceStrand(f, root, normal, p, out), TraceStop::Body);
  for (const auto& q : out) EXPECT_FALSE(f.inBody(q.cast<double>()));
  // The last point is the last one before x 29.5 (the nearest voxel then is 29, in the
  // footprint; steps of 0.75 voxel along (-1, -2) / sqrt 5), below the bust's bottom.
  EXPECT_GT(out.back().x(), 29.5);
  EXPECT_LT(out.back().x(), 29.5 + 0.75 / std::sqrt(5.0) + 1e-6);
  EXPECT_LT(out.back().y(), 20);
  // Without diffuse's inside the bust's own inside is body too, below its top (y 35.5).
  GridSet bare = g;
  bare.scalars.erase("inside_head");
  OrientationField fb(bare);
  EXPECT_EQ(fb.markBust(), size_t(20 * 20 * 36));
  // markBody's voxels stay, the bust's are added to them: here every head column (x, z
  // 10..30 inclusive) is a neck column of markBody's, the bust's footprint among them.
  OrientationField both(g);
  EXPECT_EQ(both.markBody(5, 0), size_t(21 * 21 * 28));
  EXPECT_EQ(both.markBust(), size_t(21 * 21 * 28));
  // A second bust over x, z 0..20: its 300 columns without head are body below its top.
  addBust(g, 0, 20, 35.5);
  OrientationField two(g);
  EXPECT_EQ(two.markBody(5, 0), size_t(21 * 21 * 28));
  EXPECT_EQ(two.markBust(), size_t(21 * 21 * 28 + 300 * 36));
}

TEST(TraceMasks, StrandLeavingAKnownMaskStops) {
  // Two views (front, side) of a 100 x 100 image, nominal cameras (world = pixels, image
  // centre at the origin); hair where x < 10 in the front view and everywhere in the side
  // view. A strand along +x stops before it is more than mask_margin voxels past x = 10
  // with mask_views 1, and runs on without masks.
  const int n = 41;
  GridSet g = makeGrid(n, 1.0, [](const Vector3d&) { return Vector3d(1, 0, 0); });
  g.frame.origin = Vector3d(-20, -20, -20);
  cv::Mat front(100, 100, CV_8UC1, cv::Scalar(0)), side(100, 100, CV_8UC1, cv::Scalar(255));
  front(cv::Rect(0, 0, 60, 100)).setTo(255);  // columns 0..59: x < 10 (col = 50 + x)
  MaskSet masks;
  masks.add(Camera::nominal("000", 0, 100, 100), front);
  masks.add(Camera::nominal("090", 90, 100, 100), side);
  EXPECT_EQ(masks.viewsOff({0, 0, 0}, 0), 0);
  EXPECT_EQ(masks.viewsOff({12.5, 0, 0}, 2), 1);  // pixel 62: 3 px off the hair
  EXPECT_EQ(masks.viewsOff({12.5, 0, 0}, 3), 0);
  EXPECT_EQ(masks.viewsOff({0, 60, 0}, 1000), 2);  // off both images
  const OrientationField f(g);
  TraceParams p = rawParams();
  p.bend_deg = 0;
  p.mask_views = 1;
  p.mask_margin = 2;
  std::vector<Vector3f> out;
  const Vector3d root(-10, 0, 0), normal(1, 0, 0);
  EXPECT_EQ(traceStrand(f, root, normal, p, out, nullptr, &masks), TraceStop::Masks);
  for (const auto& q : out) EXPECT_EQ(masks.viewsOff(q.cast<double>(), 2), 0);
  EXPECT_GT(out.back().x(), 11.5);  // the last point within 2 px of hair column 59
  EXPECT_LT(out.back().x(), 12.5);
  traceStrand(f, root, normal, p, out);  // no masks: across the grid
  EXPECT_GT(out.back().x(), 19);
  p.mask_views = 2;  // only one view says "not hair": not enough
  traceStrand(f, root, normal, p, out, nullptr, &masks);
  EXPECT_GT(out.back().x(), 19);
}

TEST(TraceMasks, ViewsSeeingThroughTheHeadSayNothing) {
  // The front view's not-hair at x >= 10 is a head in front of the hair there (a square
  // facing the camera at z = 5, x 10..30, y -30..30 in world = pixel units): with the head
  // given, a point behind it is not off that view's hair; one in front of it, or beside it
  // (x > 30), is.
  cv::Mat front(100, 100, CV_8UC1, cv::Scalar(0));
  front(cv::Rect(0, 0, 60, 100)).setTo(255);
  TriMesh head;
  const auto a = head.add_vertex(TriMesh::Point(10, -30, 5));
  const auto b = head.add_vertex(TriMesh::Point(30, -30, 5));
  const auto c = head.add_vertex(TriMesh::Point(30, 30, 5));
  const auto d = head.add_vertex(TriMesh::Point(10, 30, 5));
  head.add_face(a, b, c);
  head.add_face(a, c, d);
  MaskSet plain, with_head;
  plain.add(Camera::nominal("000", 0, 100, 100), front);
  with_head.add(Camera::nominal("000", 0, 100, 100), front, &head);
  EXPECT_EQ(plain.viewsOff({20, 0, 0}, 2), 1);
  EXPECT_EQ(with_head.viewsOff({20, 0, 0}, 2), 0);
  EXPECT_EQ(with_head.viewsOff({20, 0, 2}, 2), 0);    // 3 behind its surface
  EXPECT_EQ(with_head.viewsOff({20, 0, 4}, 2), 1);    // within the margin of its surface
  EXPECT_EQ(with_head.viewsOff({20, 0, 10}, 2), 1);   // in front of the head
  EXPECT_EQ(with_head.viewsOff({31.5, 0, 0}, 2), 1);  // beside it
  EXPECT_EQ(with_head.viewsOff({20, 40, 0}, 2), 1);   // above it
}

namespace {
// The layer tests' scalp: a patch tilted 20 deg (downhill toward +z), the head below it and
// a hull layer 1.5 voxels thick above it; as diffuse seeds them, the growth voxels of the
// patch around o (within 6 voxels, up to 1 voxel above the scalp) hold the normal bent 45 deg
// toward gravity, the rest of the layer the hair lying downhill along the scalp.
struct ThinLayer {
  Vector3d n{0, std::cos(20 * M_PI / 180), std::sin(20 * M_PI / 180)};
  Vector3d o{24, 24, 10};
  GridSet grid;
  ThinLayer() {
    const Vector3d bent = bentNormal(n, 45);
    const Vector3d downhill(0, -n.z(), n.y());
    grid = makeGrid(
        48, 1,
        [&](const Vector3d& c) { return above(c) < 1 && (c - o).norm() < 6 ? bent : downhill; },
        [&](const Vector3d& c) { return above(c) > -6 && above(c) <= 1.5; });
    setHead(grid, [&](const Vector3d& c) { return above(c) < 0; });
  }
  double above(const Vector3d& c) const { return (c - o).dot(n); }
};

double strandLength(const std::vector<Vector3f>& s) {
  double l = 0;
  for (size_t k = 1; k < s.size(); ++k) l += (s[k] - s[k - 1]).norm();
  return l;
}
}  // namespace

TEST(TraceLayer, StrandStaysInAThinLayerOverTheScalpWithTheLayerStart) {
  // A scalp patch tilted 20 deg (downhill toward +z), the head below it and a hull layer 1.5
  // voxels thick above it. As diffuse seeds them, the growth voxels of the root's scalp patch
  // (within 6 voxels of it, up to 1 voxel above the scalp) hold the normal bent 45 deg toward
  // gravity; the rest of the layer holds the hair lying downhill along the scalp. With the paper's
  // start the strand climbs out of the layer along the bent normal within a few steps; with the
  // layer start (layers under 3 voxels: at most atan(1.5 / 8) = 11 deg off the scalp for the first
  // 8 voxels) it stays in the layer and runs down it to the grid's edge.
  const ThinLayer L;
  const Vector3d &n = L.n, &o = L.o;
  auto above = [&](const Vector3d& c) { return L.above(c); };
  OrientationField field(L.grid);
  const double t = layerAbove(field, o, n, 3);
  EXPECT_NEAR(t, 1.5, 0.5);
  EXPECT_EQ(layerAbove(field, o + 4 * n, n, 3), 0);  // outside the hull
  EXPECT_EQ(layerAbove(field, o, -n, 3), 3);         // the head's side goes on

  TraceParams p = rawParams();
  std::vector<Vector3f> paper, layer;
  traceStrand(field, o, n, p, paper);
  p.layer_thin = 3;
  p.layer_ahead = 8;
  traceStrand(field, o, n, p, layer);
  auto length = strandLength;
  EXPECT_LT(length(paper), 8);
  EXPECT_GT(length(layer), 25);
  // It stays in the layer: every point but the root above the scalp and within half a voxel
  // of the layer's top (the hull's voxels cut the tilted layer raggedly).
  for (size_t k = 1; k < layer.size(); ++k) {
    const double s = above(layer[k].cast<double>());
    EXPECT_GT(s, 0) << k;
    EXPECT_LE(s, 2) << k;
  }
  // The first steps keep at most atan(t / 8) off the scalp.
  const Vector3d first = (layer[1] - layer[0]).cast<double>().normalized();
  EXPECT_LE(first.dot(n), std::sin(std::atan(t / 8)) + 1e-6);
  // A layer as thick as layer_thin (or thicker) keeps the paper's start exactly.
  p.layer_thin = t;
  std::vector<Vector3f> thick;
  traceStrand(field, o, n, p, thick);
  ASSERT_EQ(thick.size(), paper.size());
  for (size_t k = 0; k < thick.size(); ++k) EXPECT_EQ(thick[k], paper[k]) << k;
}

TEST(TraceLayer, RetryRestartsAStubWithTheLayerStartAndKeepsALongPaperStrand) {
  // The layer test's scalp patch (tilted 20 deg, downhill toward +z, hull layer 1.5 voxels
  // thick). Root A sits in the growth voxels holding the bent normal: the paper's strand climbs
  // out at once (a stub). Root B, 14 voxels across the slope, sits in hair lying downhill: the
  // paper's strand runs down the layer. With the retry (layer_retry 8 voxels) A gets the layer
  // start's strand exactly and B keeps the paper's exactly, although both roots' layers are thin.
  const ThinLayer L;
  const Vector3d &n = L.n, &o = L.o;
  auto above = [&](const Vector3d& c) { return L.above(c); };
  OrientationField field(L.grid);
  const Vector3d rootA = o, rootB = o + Vector3d(-14, 0, 0) + 0.5 * n;
  ASSERT_LT(layerAbove(field, rootA, n, 3), 3);
  ASSERT_LT(layerAbove(field, rootB, n, 3), 3);
  auto length = strandLength;
  auto same = [](const std::vector<Vector3f>& x, const std::vector<Vector3f>& y) {
    if (x.size() != y.size()) return false;
    for (size_t k = 0; k < x.size(); ++k)
      if (x[k] != y[k]) return false;
    return true;
  };
  TraceParams p = rawParams();
  std::vector<Vector3f> paperA, paperB, layerA, layerB, retryA, retryB;
  traceStrand(field, rootA, n, p, paperA);
  traceStrand(field, rootB, n, p, paperB);
  p.layer_thin = 3;
  p.layer_ahead = 8;
  traceStrand(field, rootA, n, p, layerA);
  traceStrand(field, rootB, n, p, layerB);
  p.layer_retry = 8;
  const TraceStop whyA = traceStrand(field, rootA, n, p, retryA);
  traceStrand(field, rootB, n, p, retryB);
  EXPECT_LT(length(paperA), 8);   // the stub
  EXPECT_GT(length(paperB), 25);  // the paper's start carries B
  EXPECT_GT(length(layerA), 25);
  EXPECT_TRUE(same(retryA, layerA));
  EXPECT_NE(whyA, TraceStop::Fallback);
  EXPECT_TRUE(same(retryB, paperB));
  for (size_t k = 1; k < retryA.size(); ++k) {  // A's strand in the layer, as the layer test's
    const double s = above(retryA[k].cast<double>());
    EXPECT_GT(s, 0) << k;
    EXPECT_LE(s, 2) << k;
  }
  // A retry threshold under the stub's length keeps the stub: the paper's strand exactly.
  p.layer_retry = 0.5 * length(paperA);
  std::vector<Vector3f> kept;
  traceStrand(field, rootA, n, p, kept);
  EXPECT_TRUE(same(kept, paperA));
}

TEST(TraceBody, DrapeCarriesAStrandOverTheShoulderAndDownPastItsEdge) {
  // A shoulder: diffuse's below_bust over x 0..30, z 10..30, its top sloping down toward +x
  // (y 26 - x / 2: 26 at the neck, 11 at the shoulder's edge), the hull one solid block
  // (x, z 1..39) to the grid's bottom, the field straight down (hair hangs; the diffused
  // field is vertical over the body too). A strand from x 12, y 36 comes down onto the
  // shoulder: the body test ends it there. With the drape it slides down the shoulder's top,
  // one voxel above it, to its edge (x 30), and falls straight down beside it to the hull's
  // bottom, every point in the hull and none in the body.
  const int n = 41;
  GridSet g = makeGrid(
      n, 1.0, [](const Vector3d&) { return Vector3d(0, -1, 0); },
      [](const Vector3d& c) { return c.x() >= 1 && c.x() <= 39 && c.z() >= 1 && c.z() <= 39; });
  auto shoulder = [](double x) { return 26 - x / 2; };
  auto& b = g.scalars["below_bust"];
  b.assign(g.frame.size(), 0.f);
  for (size_t idx = 0; idx < g.frame.size(); ++idx) {
    const Eigen::Vector3i v = g.frame.coords(idx);
    const Vector3d c = g.frame.center(v.x(), v.y(), v.z());
    if (c.x() < 30 && c.z() >= 10 && c.z() < 30 && c.y() < shoulder(c.x())) b[idx] = 1.f;
  }
  OrientationField f(g);
  f.markBust();
  EXPECT_EQ(f.bodyTop({12, 5, 20}), 19);  // y < 20 at x 12
  EXPECT_EQ(f.bodyTop({34, 5, 20}), -1);
  Vector3d dir;
  ASSERT_TRUE(f.bodyDownhill({12, 25, 20}, dir));
  EXPECT_GT(dir.x(), 0.99);  // downhill is +x
  EXPECT_FALSE(f.bodyDownhill({34, 25, 20}, dir));

  TraceParams p = rawParams();
  p.bend_deg = 0;
  p.body_test = true;
  const Vector3d root(12, 36, 20), down(0, -1, 0);
  std::vector<Vector3f> out;
  EXPECT_EQ(traceStrand(f, root, down, p, out), TraceStop::Body);
  EXPECT_GT(out.back().y(), 19);
  EXPECT_LT(out.back().x(), 12.01);
  p.drape_steps = 40;
  bool draped = false, fell = false;
  EXPECT_EQ(traceStrand(f, root, down, p, out, nullptr, nullptr, &fell, &draped), TraceStop::Fell);
  EXPECT_TRUE(draped);
  EXPECT_TRUE(fell);
  for (const auto& q : out) {
    const Vector3d c = q.cast<double>();
    EXPECT_FALSE(f.inBody(c));
    EXPECT_TRUE(f.insideHull(c));
    // Over the shoulder, on it: within 2 voxels above its top.
    if (c.x() > 12.5 && c.x() < 29.5) {
      EXPECT_LT(c.y() - shoulder(c.x()), 2.0) << c.transpose();
    }
  }
  // Past the edge it hangs beside the body, down to the hull's bottom.
  EXPECT_GT(out.back().x(), 29.5);
  EXPECT_LT(out.back().x(), 31.5);
  EXPECT_LT(out.back().y(), 1);
  EXPECT_NEAR(out.back().z(), 20, 1e-6);
  // Too few drape steps for the 18 voxels to the edge: the body test ends it on the shoulder.
  p.drape_steps = 5;
  EXPECT_EQ(traceStrand(f, root, down, p, out), TraceStop::Body);
  EXPECT_LT(out.back().x(), 17);

  // Where it must not: no hair beyond the shoulder (the hull ends at its edge, x 30) ends the
  // strand at the edge, in the hull; a flat body (no slope to slide down) ends it on top.
  p.drape_steps = 40;
  GridSet narrow = g;
  for (size_t idx = 0; idx < g.frame.size(); ++idx)
    if (g.frame.coords(idx).x() >= 30) narrow.scalars["hull"][idx] = 0.f;
  OrientationField fn(narrow);
  fn.markBust();
  EXPECT_EQ(traceStrand(fn, root, down, p, out), TraceStop::Body);
  for (const auto& q : out) EXPECT_TRUE(fn.insideHull(q.cast<double>()));
  EXPECT_GT(out.back().y(), 10);
  GridSet flat = g;
  for (size_t idx = 0; idx < g.frame.size(); ++idx) {
    const Eigen::Vector3i v = g.frame.coords(idx);
    flat.scalars["below_bust"][idx] =
        v.z() >= 5 && v.z() < 35 && v.x() >= 2 && v.x() < 38 && v.y() < 20;
  }
  OrientationField ff(flat);
  ff.markBust();
  EXPECT_EQ(traceStrand(ff, root, down, p, out), TraceStop::Body);
  EXPECT_NEAR(out.back().x(), 12, 1e-6);
  // drape_out 4: past the edge it goes on outward and down at 45 deg for 4 voxels across
  // (the hair leaves a shoulder at a tangent), then falls.
  p.drape_out = 4;
  EXPECT_EQ(traceStrand(f, root, down, p, out), TraceStop::Fell);
  EXPECT_GT(out.back().x(), 33);
  EXPECT_LT(out.back().x(), 35.5);
  for (const auto& q : out) EXPECT_FALSE(f.inBody(q.cast<double>()));
  p.drape_out = 0;

  // drape_gap: the hull is a thin wall (x 11..13, z 19..21) down to a solid block (y <= 24)
  // over the shoulder: the depth test (3 voxels) ends the strand on entering the block, 5
  // voxels above the shoulder's top (y 20 at x 12). A gap of 6 drapes it there; 2 does not.
  GridSet wall = g;
  for (size_t idx = 0; idx < g.frame.size(); ++idx) {
    const Eigen::Vector3i v = g.frame.coords(idx);
    const bool in_wall = v.x() >= 11 && v.x() <= 13 && v.z() >= 19 && v.z() <= 21;
    if (v.y() > 24 && !in_wall) wall.scalars["hull"][idx] = 0.f;
  }
  OrientationField fw(wall, true);
  fw.markBust();
  p.depth_max = 3;
  EXPECT_EQ(traceStrand(fw, root, down, p, out), TraceStop::Depth);
  EXPECT_GT(out.back().y(), 23);
  p.drape_gap = 2;
  EXPECT_EQ(traceStrand(fw, root, down, p, out), TraceStop::Depth);
  p.drape_gap = 6;
  EXPECT_EQ(traceStrand(fw, root, down, p, out), TraceStop::Fell);
  EXPECT_GT(out.back().x(), 29.5);
  EXPECT_LT(out.back().y(), 1);
  for (const auto& q : out) {
    EXPECT_FALSE(fw.inBody(q.cast<double>()));
    EXPECT_TRUE(fw.insideHull(q.cast<double>()));
  }
  p.drape_gap = 0;
  p.depth_max = 0;
  // traceStrands counts the draped strands.
  TraceStats st;
  traceStrands(f, {root}, {down}, p, &st);
  EXPECT_EQ(st.draped, 1u);
  EXPECT_EQ(st.stopped_by_fall, 1u);
}

TEST(TraceHang, StrandRunningFlatBesideTheNeckEndsAndAHangingOneGoesOn) {
  // A skull (x, z 10..30, y 30..38) on a neck (x, z 17..23, y 20..29: the head's lowest
  // slice is 20) in a solid hull (x, z 1..39), as the hull under curly hair: solid beside the
  // neck and under the jaw, where every view sees hair. The field runs straight down above
  // y 27 and nearly flat toward +z (73 deg from straight down) below: a strand rooted beside
  // the skull at x 5 comes down and then runs forward beside the neck, through the block,
  // to the hull's side. With the hang test (70 deg, the zone 8 voxels above the head's cut,
  // no body) it ends before its first flat step in the zone; with a field straight down
  // everywhere it hangs on to the hull's bottom.
  const int n = 41;
  auto inHull = [](const Vector3d& c) {
    return c.x() >= 1 && c.x() <= 39 && c.z() >= 1 && c.z() <= 39;
  };
  auto head = [](const Vector3d& c) {
    const bool skull =
        c.x() >= 10 && c.x() <= 30 && c.y() >= 30 && c.y() <= 38 && c.z() >= 10 && c.z() <= 30;
    const bool neck =
        c.x() >= 17 && c.x() <= 23 && c.y() >= 20 && c.y() < 30 && c.z() >= 17 && c.z() <= 23;
    return skull || neck;
  };
  GridSet g = makeGrid(
      n, 1.0,
      [](const Vector3d& c) { return c.y() > 27 ? Vector3d(0, -1, 0) : Vector3d(0, -0.3, 1); },
      inHull);
  setHead(g, head);
  GridSet down = makeGrid(
      n, 1.0, [](const Vector3d&) { return Vector3d(0, -1, 0); }, inHull);
  setHead(down, head);
  OrientationField f(g), fd(down);

  // The zone: beside the neck or under the skull's overhang, up to y 28; not over the head.
  EXPECT_TRUE(f.unsupported({5, 25, 20}, 8, 8));
  EXPECT_TRUE(f.unsupported({20, 15, 12}, 8, 8));    // under the skull, below the neck's cut
  EXPECT_FALSE(f.unsupported({5, 29.5, 20}, 8, 8));  // above the zone
  EXPECT_FALSE(f.unsupported({20, 25, 20}, 8, 8));   // the neck's column: head below
  GridSet nohead = g;
  nohead.scalars.erase("inside_head");
  EXPECT_FALSE(OrientationField(nohead).unsupported({5, 25, 20}, 8, 8));

  TraceParams p = rawParams();
  p.bend_deg = 0;
  p.theta_max_deg = 89;  // the turn is not what ends it
  const Vector3d root(5, 36, 20), normal(0, -1, 0);
  std::vector<Vector3f> out;
  EXPECT_EQ(traceStrand(f, root, normal, p, out), TraceStop::Score);
  EXPECT_GT(out.back().z(), 38);  // ran forward to the hull's side
  p.hang_deg = 70;
  p.hang_rise = 8;
  p.hang_gap = 8;
  EXPECT_EQ(traceStrand(f, root, normal, p, out), TraceStop::Hang);
  EXPECT_LT(out.back().z(), 21);  // ended where it turned, not 19 voxels on
  EXPECT_GT(out.back().y(), 25);
  for (const auto& q : out) EXPECT_LT(std::abs(q.x() - 5), 1e-4);
  // Hanging straight down it goes on through the zone to the hull's bottom.
  EXPECT_NE(traceStrand(fd, root, normal, p, out), TraceStop::Hang);
  EXPECT_LT(out.back().y(), 1);
  // A body top within hang_gap below holds the hair up (it lies on the shoulder).
  addBust(g, 24, 40, 20);
  OrientationField fb(g);
  fb.markBust();
  EXPECT_FALSE(fb.unsupported({35, 25, 35}, 8, 8));   // 6 voxels above the body's top
  EXPECT_TRUE(fb.unsupported({35, 27.5, 35}, 8, 8));  // 8.5 above it
  // traceStrands counts them.
  TraceStats st;
  traceStrands(f, {root}, {normal}, p, &st);
  EXPECT_EQ(st.stopped_by_hang, 1u);
}
