// OpenMesh 9 property containers trip a GCC 12 false positive when meshes are built here.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "diffuse.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

using namespace hairgraph;

namespace {

GridFrame boxFrame(int nx, int ny, int nz, double voxel = 1.0) {
  GridFrame f;
  f.nx = nx;
  f.ny = ny;
  f.nz = nz;
  f.voxel = voxel;
  f.origin = -0.5 * voxel * Eigen::Vector3d(nx - 1, ny - 1, nz - 1);
  return f;
}

bool onShell(const GridFrame& f, int i, int j, int k) {
  return i == 0 || j == 0 || k == 0 || i == f.nx - 1 || j == f.ny - 1 || k == f.nz - 1;
}

TriMesh uvSphere(double r, int slices, int stacks, bool open_bottom = false) {
  TriMesh m;
  std::vector<TriMesh::VertexHandle> vh;
  for (int s = 0; s <= stacks; ++s)
    for (int l = 0; l < slices; ++l) {
      const double th = M_PI * s / stacks, ph = 2 * M_PI * l / slices;
      vh.push_back(m.add_vertex(TriMesh::Point(r * std::sin(th) * std::cos(ph), r * std::cos(th),
                                               r * std::sin(th) * std::sin(ph))));
    }
  for (int s = 0; s < stacks; ++s) {
    if (open_bottom && s >= stacks - 2) continue;  // a hole around the bottom pole
    for (int l = 0; l < slices; ++l) {
      const int a = s * slices + l, b = s * slices + (l + 1) % slices;
      const int c = (s + 1) * slices + l, d = (s + 1) * slices + (l + 1) % slices;
      if (s > 0) m.add_face(vh[size_t(a)], vh[size_t(b)], vh[size_t(d)]);
      if (s < stacks - 1) m.add_face(vh[size_t(a)], vh[size_t(d)], vh[size_t(c)]);
    }
  }
  return m;
}

double angleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::min(1.0, double(std::abs(a.normalized().dot(b.normalized()))))) * 180 /
         M_PI;
}

}  // namespace

TEST(Diffuse, TensorEigenvectors) {
  const Eigen::Vector3f d = Eigen::Vector3f(0.3f, -0.9f, 0.2f).normalized();
  EXPECT_LT(angleDeg(tensorOrientation(outerProduct(d), true), d), 1e-3);
  // The paper's "smallest" eigenvector of D D^T is perpendicular to D.
  EXPECT_GT(angleDeg(tensorOrientation(outerProduct(d), false), d), 89.9);
  EXPECT_EQ(tensorOrientation(Tensor6{}).squaredNorm(), 0.f);
}

TEST(Diffuse, ConstantFieldIsExactAndDirichletFixed) {
  GridFrame f = boxFrame(40, 30, 30);
  std::vector<uint8_t> label(f.size(), kUnknown);
  std::vector<Tensor6> v(f.size(), Tensor6{});
  const Tensor6 t = outerProduct(Eigen::Vector3f(0.2f, -0.9f, 0.4f).normalized());
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const size_t idx = f.index(i, j, k);
        if (onShell(f, i, j, k) || (i == 20 && j == 15)) {  // shell and a line of known voxels
          label[idx] = kKnown;
          v[idx] = t;
        } else if (i > 30 && j > 20) {
          label[idx] = kExcluded;  // a Neumann block
        }
      }
  const auto known_before = v;
  LaplaceStats st = solveLaplace(f, label, v, 1e-6);
  std::printf("constant: %zu unknowns, %d iterations, residual %.2e\n", st.unknowns, st.iterations,
              st.relative_residual);
  double err = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    if (label[i] == kKnown) {
      EXPECT_EQ(v[i], known_before[i]);
    }
    if (label[i] == kUnknown)
      for (int q = 0; q < 6; ++q)
        err = std::max(err, double(std::abs(v[i][size_t(q)] - t[size_t(q)])));
  }
  EXPECT_LT(err, 1e-4);
}

TEST(Diffuse, LinearFieldBetweenTwoFacesIsLinear) {
  // Dirichlet on x = 0 and x = n-1, Neumann elsewhere: the exact solution is linear in x.
  GridFrame f = boxFrame(33, 20, 18);
  std::vector<uint8_t> label(f.size(), kUnknown);
  std::vector<Tensor6> v(f.size(), Tensor6{});
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i : {0, f.nx - 1}) {
        label[f.index(i, j, k)] = kKnown;
        v[f.index(i, j, k)] =
            Tensor6{float(i) / (f.nx - 1), 1.f - float(i) / (f.nx - 1), 0, 0, 0, 0.5f};
      }
  for (bool cascade : {false, true}) {
    auto w = v;
    LaplaceStats st = solveLaplace(f, label, w, 1e-7, 5000, cascade);
    std::printf("linear (cascade %d): %d iterations\n", int(cascade), st.iterations);
    double err = 0;
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          const auto& t = w[f.index(i, j, k)];
          const double x = double(i) / (f.nx - 1);
          err = std::max({err, std::abs(t[0] - x), std::abs(t[1] - (1 - x)), std::abs(t[5] - 0.5)});
        }
    EXPECT_LT(err, 1e-4);
  }
}

TEST(Diffuse, LinearFieldFromShellIsReproduced) {
  // A linear function is discrete-harmonic: Dirichlet values of a*p + b on the shell give it back
  // inside.
  GridFrame f = boxFrame(30, 24, 20);
  std::vector<uint8_t> label(f.size(), kUnknown);
  std::vector<Tensor6> v(f.size(), Tensor6{});
  auto lin = [](int i, int j, int k) { return 0.02f * i - 0.03f * j + 0.01f * k + 0.5f; };
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i)
        if (onShell(f, i, j, k)) {
          label[f.index(i, j, k)] = kKnown;
          v[f.index(i, j, k)] = Tensor6{lin(i, j, k), 0, 0, -lin(i, j, k), 0, 1};
        }
  solveLaplace(f, label, v, 1e-7);
  double err = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        err = std::max(err, double(std::abs(v[f.index(i, j, k)][0] - lin(i, j, k))));
        err = std::max(err, double(std::abs(v[f.index(i, j, k)][3] + lin(i, j, k))));
      }
  EXPECT_LT(err, 1e-4);
}

TEST(Diffuse, SmoothlyTurningOrientationIsInterpolated) {
  // Known orientations on the shell turn with x from vertical to 60 deg; the interior
  // follows within a few degrees of the field.
  GridFrame f = boxFrame(40, 20, 20);
  auto field = [&](int i) {
    const float a = float(M_PI / 3 * i / (f.nx - 1));
    return Eigen::Vector3f(std::sin(a), -std::cos(a), 0.f);
  };
  std::vector<uint8_t> label(f.size(), kUnknown);
  std::vector<Tensor6> v(f.size(), Tensor6{});
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i)
        if (onShell(f, i, j, k)) {
          label[f.index(i, j, k)] = kKnown;
          v[f.index(i, j, k)] = outerProduct(field(i));
        }
  solveLaplace(f, label, v, 1e-5);
  double worst = 0;
  for (int k = 1; k < f.nz - 1; ++k)
    for (int j = 1; j < f.ny - 1; ++j)
      for (int i = 1; i < f.nx - 1; ++i)
        worst = std::max(worst, angleDeg(tensorOrientation(v[f.index(i, j, k)]), field(i)));
  EXPECT_LT(worst, 5.0);
}

TEST(Diffuse, InsideClosedAndOpenSphere) {
  GridFrame f = boxFrame(30, 30, 30, 1.0);
  for (bool open : {false, true}) {
    TriMesh s = uvSphere(10.0, 48, 24, open);
    auto in = insideMesh(f, s);
    size_t wrong = 0, tested = 0;
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          const double r = f.center(i, j, k).norm();
          if (std::abs(r - 10.0) < 1.0) continue;  // surface band
          // Near the hole (radius 2.6 at y = -9.7) many rays leave through it.
          if (open && (f.center(i, j, k) - Eigen::Vector3d(0, -9.7, 0)).norm() < 6) continue;
          ++tested;
          wrong += bool(in[f.index(i, j, k)]) != (r < 10.0);
        }
    EXPECT_EQ(wrong, 0u) << "open " << open << " of " << tested;
  }
}

TEST(Diffuse, BelowOpenBottomIsTheColumnsThroughTheHole) {
  // A sphere of radius 10 open around its bottom pole (the hole's rim: radius 2.59 at y
  // -9.66): a vertical line through the hole crosses the sphere once (its top), any other
  // line twice or not at all. The columns through the hole are marked below the top's
  // crossing, no other voxel; a closed sphere marks nothing.
  GridFrame f = boxFrame(30, 30, 30, 1.0);
  for (uint8_t b : belowOpenBottom(f, uvSphere(10.0, 48, 24, false))) ASSERT_EQ(b, 0);
  const auto below = belowOpenBottom(f, uvSphere(10.0, 48, 24, true));
  size_t marked_columns = 0, wrong = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i) {
      const Eigen::Vector3d c = f.center(i, 0, k);
      const double rho = std::hypot(c.x(), c.z());
      if (rho > 2.4 && rho < 2.8) continue;  // the rim's polygon
      const bool through = rho <= 2.4;
      marked_columns += through && below[f.index(i, 0, k)];
      for (int j = 0; j < f.ny; ++j) {
        const double y = f.center(i, j, k).y(), top = std::sqrt(100 - rho * rho);
        if (through && std::abs(y - top) < 0.5) continue;  // the top's tessellation
        wrong += bool(below[f.index(i, j, k)]) != (through && y < top);
      }
    }
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(marked_columns, 16u);  // centres at +-0.5, +-1.5: 4 x 4 within 2.4 of the axis
}

TEST(Diffuse, MeshVoxelsGetTriangleNormals) {
  GridFrame f = boxFrame(10, 10, 10, 1.0);
  TriMesh m;
  auto a = m.add_vertex(TriMesh::Point(-3, -3, 0.2)), b = m.add_vertex(TriMesh::Point(3, -3, 0.2));
  auto c = m.add_vertex(TriMesh::Point(3, 3, 0.2)), d = m.add_vertex(TriMesh::Point(-3, 3, 0.2));
  m.add_face(a, b, c);
  m.add_face(a, c, d);
  auto n = meshVoxelNormals(f, m);
  size_t hit = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const auto& v = n[f.index(i, j, k)];
        if (v.squaredNorm() == 0) continue;
        ++hit;
        EXPECT_NEAR(std::abs(f.center(i, j, k).z() - 0.2), 0.0, 0.51);
        EXPECT_NEAR(v.z(), 1.f, 1e-6);
      }
  EXPECT_EQ(hit, 49u);  // 7 x 7 voxel centres within [-3, 3]^2 on the slab z = 0.5
}

TEST(Diffuse, FullNodeOnSphereShell) {
  // Hull = ball; outer voxels oriented by a vertical field; a head sphere inside; a growth
  // patch on top. The solved field is vertical where not near the growth patch, and the
  // head voxels are flagged.
  GridFrame f = boxFrame(48, 48, 48, 1.0);
  std::vector<float> hull(f.size(), 0.f);
  std::vector<Eigen::Vector3f> orient(f.size(), Eigen::Vector3f::Zero());
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const double r = f.center(i, j, k).norm();
        if (r < 22) hull[f.index(i, j, k)] = 1;
        if (r < 22 && r > 21) orient[f.index(i, j, k)] = Eigen::Vector3f(0, -1, 0);
      }
  TriMesh head = uvSphere(12.0, 48, 24);
  TriMesh growth;
  {
    auto a = growth.add_vertex(TriMesh::Point(-3, 12.5, -3)),
         b = growth.add_vertex(TriMesh::Point(3, 12.5, -3));
    auto c = growth.add_vertex(TriMesh::Point(3, 12.5, 3)),
         d = growth.add_vertex(TriMesh::Point(-3, 12.5, 3));
    growth.add_face(a, c, b);
    growth.add_face(a, d, c);
  }
  auto t0 = std::chrono::steady_clock::now();
  DiffuseResult r = diffuseOrientation(f, hull, orient, growth, head, DiffuseParams{});
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("sphere node: %zu unknowns, %d iterations, %.3f s (inside %.3f, solve %.3f)\n",
              r.stats.unknowns, r.stats.iterations, sec, r.seconds_inside, r.seconds_solve);
  size_t head_vox = 0, hull_unoriented = 0;
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const size_t idx = f.index(i, j, k);
        const double rr = f.center(i, j, k).norm();
        if (rr < 11) {
          EXPECT_TRUE(r.inside_head[idx]);
        }
        if (rr > 13) {
          EXPECT_FALSE(r.inside_head[idx]);
        }
        head_vox += r.inside_head[idx];
        if (hull[idx] > 0 && r.orientation[idx].squaredNorm() == 0) ++hull_unoriented;
        if (hull[idx] > 0 && rr > 14 && std::abs(f.center(i, j, k).y()) < 8) {
          EXPECT_LT(angleDeg(r.orientation[idx], Eigen::Vector3f(0, -1, 0)), 2.0);
        }
      }
  EXPECT_GT(head_vox, 5000u);
  EXPECT_EQ(hull_unoriented, 0u);
  EXPECT_GT(std::count(r.growth.begin(), r.growth.end(), 1), 30);
}

TEST(Diffuse, PaperSizeGridTiming) {
  // 90 x 67 x 67 ellipsoidal hull, outer voxels known with a swirling field, a head inside.
  GridFrame f = boxFrame(90, 67, 67, 1.0);
  std::vector<float> hull(f.size(), 0.f);
  std::vector<Eigen::Vector3f> orient(f.size(), Eigen::Vector3f::Zero());
  auto inEll = [&](int i, int j, int k) {
    const Eigen::Vector3d p = f.center(i, j, k);
    return (p.x() / 44) * (p.x() / 44) + (p.y() / 32.5) * (p.y() / 32.5) +
               (p.z() / 32.5) * (p.z() / 32.5) <
           1;
  };
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        if (!inEll(i, j, k)) continue;
        hull[f.index(i, j, k)] = 1;
        bool outer = false;
        for (int d = -1; d <= 1; d += 2)
          outer = outer || !inEll(i + d, j, k) || !inEll(i, j + d, k) || !inEll(i, j, k + d);
        if (outer) {
          const Eigen::Vector3d p = f.center(i, j, k);
          orient[f.index(i, j, k)] =
              Eigen::Vector3f(float(-p.z()), -40.f, float(p.x())).normalized();
        }
      }
  TriMesh head = uvSphere(20.0, 64, 32);
  TriMesh growth = uvSphere(21.0, 32, 16);
  auto t0 = std::chrono::steady_clock::now();
  DiffuseResult r = diffuseOrientation(f, hull, orient, growth, head, DiffuseParams{});
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "90x67x67: %zu unknowns, %d iterations, residual %.1e, total %.3f s (growth %.3f, "
      "inside %.3f, solve %.3f, eigen %.3f)\n",
      r.stats.unknowns, r.stats.iterations, r.stats.relative_residual, sec, r.seconds_growth,
      r.seconds_inside, r.seconds_solve, r.seconds_eigen);
  EXPECT_LE(r.stats.relative_residual, 1e-4);
}

TEST(Diffuse, BendTowardGravity) {
  const Eigen::Vector3f side(1, 0, 0), crown(0, 1, 0);
  EXPECT_EQ(bendTowardGravity(side, 0), side);  // the paper's normal, bit for bit
  const float c = float(std::sqrt(0.5));
  EXPECT_LT((bendTowardGravity(side, 45) - Eigen::Vector3f(c, -c, 0)).norm(), 1e-6f);
  EXPECT_LT((bendTowardGravity(side, 90) - Eigen::Vector3f(0, -1, 0)).norm(), 1e-6f);
  EXPECT_EQ(bendTowardGravity(crown, 45), crown);  // level scalp: no downhill direction
  // A tilted normal turns within its vertical plane and stays unit.
  const Eigen::Vector3f n = Eigen::Vector3f(0, 1, 1).normalized();
  const Eigen::Vector3f b = bendTowardGravity(n, 30);
  EXPECT_NEAR(b.norm(), 1.f, 1e-6f);
  EXPECT_NEAR(b.x(), 0.f, 1e-6f);
  EXPECT_NEAR(angleDeg(b, n), 30.0, 1e-3);
}

TEST(Diffuse, HairCombedDownOverTheHeadNeedsBentGrowthVoxels) {
  // Hair lying on a head (ball of radius 12): a 4-voxel layer over the upper half, combed
  // down along the scalp (the true field: gravity along the sphere). Its outer voxels
  // carry that field; the growth mesh is the scalp itself.
  GridFrame f = boxFrame(40, 40, 40, 1.0);
  auto trueDir = [](const Eigen::Vector3d& p) -> Eigen::Vector3f {
    const Eigen::Vector3d n = p.normalized(), g(0, -1, 0);
    const Eigen::Vector3d t = g - g.dot(n) * n;
    return t.norm() > 1e-6 ? Eigen::Vector3f(t.normalized().cast<float>())
                           : Eigen::Vector3f::Zero();
  };
  std::vector<float> hull(f.size(), 0.f);
  std::vector<Eigen::Vector3f> orient(f.size(), Eigen::Vector3f::Zero());
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const Eigen::Vector3d p = f.center(i, j, k);
        const double r = p.norm();
        if (p.y() < 0 || r > 16.5) continue;
        hull[f.index(i, j, k)] = 1;
        if (r > 15.5) orient[f.index(i, j, k)] = trueDir(p);
      }
  TriMesh head = uvSphere(12.0, 64, 32);
  TriMesh scalp = uvSphere(12.3, 64, 32);
  scalp.request_vertex_status();
  scalp.request_edge_status();
  scalp.request_face_status();
  for (auto v : scalp.vertices())  // the growth mesh: the upper half only
    if (scalp.point(v)[1] < 0.5) scalp.delete_vertex(v, true);
  scalp.garbage_collection();
  // The field next to the scalp (radius 12.8-14, just above the growth voxels): the
  // hair lies along it, so the paper's normals, standing out of the scalp, are ~90 deg off
  // there and send strands out of a thin layer (trace's "left the hull" on harolongo).
  auto nearScalpError = [&](double bend) {
    DiffuseParams p;
    p.growth_bend_deg = bend;
    const DiffuseResult r = diffuseOrientation(f, hull, orient, scalp, head, p);
    std::vector<double> err;
    for (size_t idx = 0; idx < f.size(); ++idx) {
      const Eigen::Vector3i ijk = f.coords(idx);
      const Eigen::Vector3d c = f.center(ijk.x(), ijk.y(), ijk.z());
      const double rr = c.norm();
      if (!hull[idx] || r.known[idx] || r.inside_head[idx] || rr < 12.8 || rr > 14) continue;
      if (c.y() < 3 || Eigen::Vector2d(c.x(), c.z()).norm() < 5) continue;
      err.push_back(angleDeg(r.orientation[idx], trueDir(c)));
    }
    std::sort(err.begin(), err.end());
    EXPECT_GT(err.size(), 500u);
    return err.empty() ? 180.0 : err[err.size() / 2];
  };
  const double paper_err = nearScalpError(0), bent_err = nearScalpError(45);
  std::printf("combed layer: near-scalp median error, normals %.1f deg, bent 45 %.1f deg\n",
              paper_err, bent_err);
  EXPECT_GT(paper_err, 75.0);
  EXPECT_LT(bent_err, 45.0);
}

TEST(Diffuse, FlattenTurnsObservedVoxelsAlongTheHull) {
  // A slab of hull (y in [4, 9]) across the grid; its top voxels observed 30 deg out of it.
  const GridFrame f = boxFrame(24, 14, 24);
  std::vector<float> hull(f.size(), 0.f);
  std::vector<Eigen::Vector3f> orient(f.size(), Eigen::Vector3f::Zero());
  const Eigen::Vector3f out(float(std::cos(M_PI / 6)), float(std::sin(M_PI / 6)), 0.f);
  for (int k = 0; k < f.nz; ++k)
    for (int j = 4; j <= 9; ++j)
      for (int i = 0; i < f.nx; ++i) {
        hull[f.index(i, j, k)] = 1.f;
        if (j == 9) orient[f.index(i, j, k)] = out;
      }
  EXPECT_LT(angleDeg(hullNormal(f, std::vector<uint8_t>(hull.begin(), hull.end()), 12, 9, 12),
                     Eigen::Vector3f(0, 1, 0)),
            1e-3);
  const size_t mid = f.index(12, 9, 12);
  DiffuseParams p;
  DiffuseResult off = diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p);
  EXPECT_NEAR(angleDeg(off.orientation[mid], Eigen::Vector3f(1, 0, 0)), 30.0, 1e-3);
  p.flatten = 1;
  DiffuseResult on = diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p);
  EXPECT_LT(angleDeg(on.orientation[mid], Eigen::Vector3f(1, 0, 0)), 1e-3);
  // The interior, diffused from the top and free at the bottom, follows the flattened top
  // (within the grid's edges, where the normal tilts out of the grid's sides).
  EXPECT_GT(angleDeg(off.orientation[f.index(12, 6, 12)], Eigen::Vector3f(1, 0, 0)), 29.0);
  EXPECT_LT(angleDeg(on.orientation[f.index(12, 6, 12)], Eigen::Vector3f(1, 0, 0)), 2.0);
  p.flatten = 0.5;
  DiffuseResult half = diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p);
  EXPECT_NEAR(angleDeg(half.orientation[mid], Eigen::Vector3f(1, 0, 0)),
              std::atan(0.5 * std::tan(M_PI / 6)) * 180 / M_PI, 1e-2);
  // Steeper than flatten_deg (30 > 20): left as observed. Far from any head: left as observed.
  p.flatten = 1;
  p.flatten_deg = 20;
  EXPECT_NEAR(
      angleDeg(diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p).orientation[mid],
               Eigen::Vector3f(1, 0, 0)),
      30.0, 1e-3);
  p.flatten_deg = 45;
  p.flatten_near = 3;
  EXPECT_NEAR(
      angleDeg(diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p).orientation[mid],
               Eigen::Vector3f(1, 0, 0)),
      30.0, 1e-3);
}

TEST(Diffuse, FlattenOnlyWhereStrandsLeaveTheHullCoherently) {
  // The slab of the test above, observed on both faces 30 deg out of the surface: on the top
  // along (cos 30, sin 30, 0), which pointing down (as trace walks strands) enters the hull;
  // on the bottom along (cos 30, -sin 30, 0), which pointing down leaves it.
  const GridFrame f = boxFrame(24, 14, 24);
  std::vector<float> hull(f.size(), 0.f);
  std::vector<Eigen::Vector3f> orient(f.size(), Eigen::Vector3f::Zero());
  const float c30 = float(std::cos(M_PI / 6)), s30 = float(std::sin(M_PI / 6));
  for (int k = 0; k < f.nz; ++k)
    for (int j = 4; j <= 9; ++j)
      for (int i = 0; i < f.nx; ++i) {
        hull[f.index(i, j, k)] = 1.f;
        if (j == 9) orient[f.index(i, j, k)] = Eigen::Vector3f(c30, s30, 0);
        if (j == 4) orient[f.index(i, j, k)] = Eigen::Vector3f(c30, -s30, 0);
      }
  const size_t top = f.index(12, 9, 12), bottom = f.index(12, 4, 12);
  const Eigen::Vector3f x(1, 0, 0);
  DiffuseParams p;
  p.flatten = 1;
  p.flatten_deg = 60;
  DiffuseResult both = diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p);
  EXPECT_LT(angleDeg(both.orientation[top], x), 1e-3);
  EXPECT_LT(angleDeg(both.orientation[bottom], x), 1e-3);
  p.flatten_leaving = true;
  DiffuseResult leaving = diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p);
  EXPECT_NEAR(angleDeg(leaving.orientation[top], x), 30.0, 1e-3);  // enters: as observed
  EXPECT_LT(angleDeg(leaving.orientation[bottom], x), 1e-3);       // leaves: along the hull
  // The bottom observed incoherently (neighbours alternate between two directions 90 deg
  // apart in the surface, both 30 deg out of it): left as observed with flatten_coherent_deg.
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i)
      if ((i + k) % 2) orient[f.index(i, 4, k)] = Eigen::Vector3f(0, -s30, c30);
  p.flatten_coherent_deg = 25;
  DiffuseResult coherent = diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p);
  EXPECT_NEAR(angleDeg(coherent.orientation[bottom], x), 30.0, 1e-3);
  p.flatten_coherent_deg = 90;
  EXPECT_LT(
      angleDeg(diffuseOrientation(f, hull, orient, TriMesh(), TriMesh(), p).orientation[bottom], x),
      1e-3);
}
