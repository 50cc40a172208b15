#include "diffuse.h"

#include <hairgraph/node.h>

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace hairgraph {

Tensor6 outerProduct(const Eigen::Vector3f& d) {
  return {d.x() * d.x(), d.x() * d.y(), d.x() * d.z(), d.y() * d.y(), d.y() * d.z(), d.z() * d.z()};
}

Eigen::Vector3f tensorOrientation(const Tensor6& t, bool largest) {
  Eigen::Matrix3d m;
  m << t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5];
  if (m.cwiseAbs().maxCoeff() == 0) return Eigen::Vector3f::Zero();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(m);
  Eigen::Vector3d v = es.eigenvectors().col(largest ? 2 : 0).normalized();
  if (v.y() > 0) v = -v;  // D ~ -D: store the downward-pointing one
  return v.cast<float>();
}

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

constexpr int kBlock = 4096;
const int kD6[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

using Acc6 = std::array<double, 6>;
using Acc12 = std::array<double, 12>;

/// Blocked deterministic parallel sum of f(u) (N channels) over [0, n).
template <class Acc, class F>
Acc reduceN(size_t n, F f) {
  const size_t nb = (n + kBlock - 1) / kBlock;
  std::vector<Acc> part(nb, Acc{});
  tbb::parallel_for(size_t(0), nb, [&](size_t b) {
    Acc a{};
    const size_t e = std::min(n, (b + 1) * kBlock);
    for (size_t u = b * kBlock; u < e; ++u) f(u, a);
    part[b] = a;
  });
  Acc s{};
  for (const auto& a : part)
    for (size_t c = 0; c < s.size(); ++c) s[c] += a[c];
  return s;
}
template <class F>
Acc6 reduce6(size_t n, F f) {
  return reduceN<Acc6>(n, f);
}

template <class F>
void forBlocks(size_t n, F f) {
  const size_t nb = (n + kBlock - 1) / kBlock;
  tbb::parallel_for(size_t(0), nb, [&](size_t b) {
    const size_t e = std::min(n, (b + 1) * kBlock);
    for (size_t u = b * kBlock; u < e; ++u) f(u);
  });
}

/// Jacobi-preconditioned CG for the six channels in lockstep, from the values already at
/// the unknown voxels.
LaplaceStats cgSolve(const GridFrame& f, const std::vector<uint8_t>& label,
                     std::vector<Tensor6>& values, double tol, int max_it) {
  LaplaceStats st;
  std::vector<int32_t> id(f.size(), -1);
  std::vector<size_t> vox;
  for (size_t i = 0; i < f.size(); ++i)
    if (label[i] == kUnknown) {
      id[i] = int32_t(vox.size());
      vox.push_back(i);
    }
  const size_t n = vox.size();
  st.unknowns = n;
  if (n == 0) return st;
  std::vector<std::array<int32_t, 6>> nb(n);
  std::vector<float> diag(n);
  std::vector<Tensor6> b(n), x(n), r(n), z(n), p(n), ap(n);
  forBlocks(n, [&](size_t u) {
    const size_t v = vox[u];
    const Eigen::Vector3i ijk = f.coords(v);
    const int i = ijk.x(), j = ijk.y(), k = ijk.z();
    int deg = 0;
    Tensor6 rhs{};
    for (int d = 0; d < 6; ++d) {
      nb[u][size_t(d)] = -1;
      const int a = i + kD6[d][0], bb = j + kD6[d][1], c = k + kD6[d][2];
      if (!f.inside(a, bb, c)) continue;
      const size_t w = f.index(a, bb, c);
      if (label[w] == kExcluded) continue;
      ++deg;
      if (label[w] == kKnown)
        for (int q = 0; q < 6; ++q) rhs[size_t(q)] += values[w][size_t(q)];
      else
        nb[u][size_t(d)] = id[w];
    }
    diag[u] = float(deg);
    b[u] = rhs;
    x[u] = deg ? values[v] : Tensor6{};
  });
  auto apply = [&](const std::vector<Tensor6>& in, std::vector<Tensor6>& out) {
    forBlocks(n, [&](size_t u) {
      Tensor6 s;
      for (int q = 0; q < 6; ++q) s[size_t(q)] = diag[u] * in[u][size_t(q)];
      for (int d = 0; d < 6; ++d) {
        const int32_t w = nb[u][size_t(d)];
        if (w < 0) continue;
        for (int q = 0; q < 6; ++q) s[size_t(q)] -= in[size_t(w)][size_t(q)];
      }
      out[u] = s;
    });
  };
  apply(x, ap);
  Acc6 bnorm = reduce6(n, [&](size_t u, Acc6& a) {
    for (int q = 0; q < 6; ++q) {
      r[u][size_t(q)] = b[u][size_t(q)] - ap[u][size_t(q)];
      z[u][size_t(q)] = diag[u] > 0 ? r[u][size_t(q)] / diag[u] : 0.f;
      p[u][size_t(q)] = z[u][size_t(q)];
      a[size_t(q)] += double(b[u][size_t(q)]) * b[u][size_t(q)];
    }
  });
  Acc6 rz = reduce6(n, [&](size_t u, Acc6& a) {
    for (int q = 0; q < 6; ++q) a[size_t(q)] += double(r[u][size_t(q)]) * z[u][size_t(q)];
  });
  // Channels whose right-hand side is zero have the zero solution.
  std::array<bool, 6> active{};
  for (int q = 0; q < 6; ++q) {
    active[size_t(q)] = bnorm[size_t(q)] > 0;
    if (!active[size_t(q)])
      for (size_t u = 0; u < n; ++u) x[u][size_t(q)] = 0;
  }
  auto worst = [&](const Acc6& rr) {
    double w = 0;
    for (int q = 0; q < 6; ++q)
      if (active[size_t(q)]) w = std::max(w, std::sqrt(rr[size_t(q)] / bnorm[size_t(q)]));
    return w;
  };
  Acc6 rr = reduce6(n, [&](size_t u, Acc6& a) {
    for (int q = 0; q < 6; ++q) a[size_t(q)] += double(r[u][size_t(q)]) * r[u][size_t(q)];
  });
  st.relative_residual = worst(rr);
  int it = 0;
  // Three passes per iteration: A p with p.Ap; the x/r/z update with r.z and r.r; p.
  while (st.relative_residual > tol && it < max_it) {
    Acc6 pap = reduce6(n, [&](size_t u, Acc6& a) {
      Tensor6 s;
      for (int q = 0; q < 6; ++q) s[size_t(q)] = diag[u] * p[u][size_t(q)];
      for (int d = 0; d < 6; ++d) {
        const int32_t w = nb[u][size_t(d)];
        if (w < 0) continue;
        for (int q = 0; q < 6; ++q) s[size_t(q)] -= p[size_t(w)][size_t(q)];
      }
      ap[u] = s;
      for (int q = 0; q < 6; ++q) a[size_t(q)] += double(p[u][size_t(q)]) * s[size_t(q)];
    });
    std::array<float, 6> alpha{};
    for (int q = 0; q < 6; ++q)
      alpha[size_t(q)] =
          active[size_t(q)] && pap[size_t(q)] > 0 ? float(rz[size_t(q)] / pap[size_t(q)]) : 0.f;
    Acc12 sums = reduceN<Acc12>(n, [&](size_t u, Acc12& a) {
      const float inv = diag[u] > 0 ? 1.f / diag[u] : 0.f;
      for (int q = 0; q < 6; ++q) {
        x[u][size_t(q)] += alpha[size_t(q)] * p[u][size_t(q)];
        r[u][size_t(q)] -= alpha[size_t(q)] * ap[u][size_t(q)];
        z[u][size_t(q)] = r[u][size_t(q)] * inv;
        a[size_t(q)] += double(r[u][size_t(q)]) * z[u][size_t(q)];
        a[size_t(q) + 6] += double(r[u][size_t(q)]) * r[u][size_t(q)];
      }
    });
    std::array<float, 6> beta{};
    for (int q = 0; q < 6; ++q) {
      beta[size_t(q)] = rz[size_t(q)] > 0 ? float(sums[size_t(q)] / rz[size_t(q)]) : 0.f;
      rz[size_t(q)] = sums[size_t(q)];
      rr[size_t(q)] = sums[size_t(q) + 6];
    }
    st.relative_residual = worst(rr);
    ++it;
    if (st.relative_residual <= tol) break;
    forBlocks(n, [&](size_t u) {
      for (int q = 0; q < 6; ++q)
        p[u][size_t(q)] = z[u][size_t(q)] + beta[size_t(q)] * p[u][size_t(q)];
    });
  }
  st.iterations = it;
  forBlocks(n, [&](size_t u) { values[vox[u]] = x[u]; });
  return st;
}

}  // namespace

LaplaceStats solveLaplace(const GridFrame& f, const std::vector<uint8_t>& label,
                          std::vector<Tensor6>& values, double tol, int max_it, bool cascade) {
  if (label.size() != f.size() || values.size() != f.size())
    throw Error("solveLaplace: label/values size differ from the grid");
  size_t unknowns = 0;
  for (auto l : label) unknowns += l == kUnknown;
  if (cascade && unknowns > 4000 && std::min({f.nx, f.ny, f.nz}) >= 8) {
    // Coarse problem on 2x2x2 blocks: known if any child is known (mean of the known children),
    // else unknown if any child is, else excluded. Its solution starts the fine CG.
    GridFrame c;
    c.nx = (f.nx + 1) / 2;
    c.ny = (f.ny + 1) / 2;
    c.nz = (f.nz + 1) / 2;
    c.voxel = 2 * f.voxel;
    c.origin = f.origin + Eigen::Vector3d::Constant(0.5 * f.voxel);
    std::vector<uint8_t> cl(c.size(), kExcluded);
    std::vector<Tensor6> cv(c.size(), Tensor6{});
    std::vector<int> nk(c.size(), 0);
    for (int k = 0; k < f.nz; ++k)
      for (int j = 0; j < f.ny; ++j)
        for (int i = 0; i < f.nx; ++i) {
          const size_t v = f.index(i, j, k), w = c.index(i / 2, j / 2, k / 2);
          if (label[v] == kKnown) {
            cl[w] = kKnown;
            for (int q = 0; q < 6; ++q) cv[w][size_t(q)] += values[v][size_t(q)];
            ++nk[w];
          } else if (label[v] == kUnknown && cl[w] == kExcluded) {
            cl[w] = kUnknown;
          }
        }
    for (size_t w = 0; w < c.size(); ++w)
      if (nk[w] > 1)
        for (int q = 0; q < 6; ++q) cv[w][size_t(q)] /= float(nk[w]);
    solveLaplace(c, cl, cv, tol, max_it, true);
    // Trilinear prolongation from the coarse cells in the domain (fine voxel i sits at
    // coarse coordinate (i - 0.5) / 2).
    tbb::parallel_for(0, f.nz, [&](int k) {
      int lo[3], hi[3];
      float w[3];
      auto axis = [](int i, int n, int& a, int& b, float& t) {
        const float x = std::clamp((float(i) - 0.5f) * 0.5f, 0.f, float(n - 1));
        a = int(std::floor(x));
        b = std::min(a + 1, n - 1);
        t = x - float(a);
      };
      axis(k, c.nz, lo[2], hi[2], w[2]);
      for (int j = 0; j < f.ny; ++j) {
        axis(j, c.ny, lo[1], hi[1], w[1]);
        for (int i = 0; i < f.nx; ++i) {
          const size_t v = f.index(i, j, k);
          if (label[v] != kUnknown) continue;
          axis(i, c.nx, lo[0], hi[0], w[0]);
          Tensor6 sum{};
          float ws = 0;
          for (int dz = 0; dz < 2; ++dz)
            for (int dy = 0; dy < 2; ++dy)
              for (int dx = 0; dx < 2; ++dx) {
                const size_t cidx =
                    c.index(dx ? hi[0] : lo[0], dy ? hi[1] : lo[1], dz ? hi[2] : lo[2]);
                if (cl[cidx] == kExcluded) continue;
                const float wt =
                    (dx ? w[0] : 1 - w[0]) * (dy ? w[1] : 1 - w[1]) * (dz ? w[2] : 1 - w[2]);
                for (int q = 0; q < 6; ++q) sum[size_t(q)] += wt * cv[cidx][size_t(q)];
                ws += wt;
              }
          if (ws > 1e-6f) {
            for (auto& x : sum) x /= ws;
            values[v] = sum;
          } else {
            values[v] = cv[c.index(i / 2, j / 2, k / 2)];
          }
        }
      }
    });
  } else {
    for (size_t v = 0; v < f.size(); ++v)
      if (label[v] == kUnknown) values[v] = Tensor6{};
  }
  return cgSolve(f, label, values, tol, max_it);
}

namespace {

template <class F>
void forTriangles(const TriMesh& mesh, F f) {
  for (auto fh : mesh.faces()) {
    Eigen::Vector3d p[64];
    int n = 0;
    for (auto vh : mesh.fv_range(fh)) {
      if (n == 64) break;
      const auto& q = mesh.point(vh);
      p[n++] = Eigen::Vector3d(q[0], q[1], q[2]);
    }
    for (int t = 1; t + 1 < n; ++t) f(p[0], p[t], p[t + 1]);  // fan
  }
}

}  // namespace

std::vector<Eigen::Vector3f> meshVoxelNormals(const GridFrame& f, const TriMesh& mesh) {
  std::vector<Eigen::Vector3d> sum(f.size(), Eigen::Vector3d::Zero());
  std::vector<size_t> cells;
  const double step = f.voxel / 3.0;
  forTriangles(
      mesh, [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
        Eigen::Vector3d nrm = (b - a).cross(c - a);
        if (nrm.norm() < 1e-20) return;
        nrm.normalize();
        const double edge = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
        const int n = std::max(1, int(std::ceil(edge / step)));
        cells.clear();
        for (int s = 0; s <= n; ++s)
          for (int t = 0; s + t <= n; ++t) {
            const Eigen::Vector3d p = a + (b - a) * (double(s) / n) + (c - a) * (double(t) / n);
            const Eigen::Vector3d v = f.toVoxel(p).array().round();
            const int i = int(v.x()), j = int(v.y()), k = int(v.z());
            if (f.inside(i, j, k)) cells.push_back(f.index(i, j, k));
          }
        std::sort(cells.begin(), cells.end());
        cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
        for (size_t cidx : cells) sum[cidx] += nrm;  // each crossing triangle counts once
      });
  std::vector<Eigen::Vector3f> out(f.size(), Eigen::Vector3f::Zero());
  for (size_t i = 0; i < f.size(); ++i)
    if (sum[i].norm() > 1e-9) out[i] = sum[i].normalized().cast<float>();
  return out;
}

std::vector<uint8_t> belowOpenBottom(const GridFrame& f, const TriMesh& mesh) {
  // Every column's crossings with the mesh: their count's parity and the lowest one.
  const size_t columns = size_t(f.nx) * f.nz;
  std::vector<int> crossings(columns, 0);
  std::vector<double> lowest(columns, std::numeric_limits<double>::infinity());
  const double ox = 0.0123 * f.voxel, oz = 0.0371 * f.voxel;
  forTriangles(
      mesh, [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
        const Eigen::Vector3d v[3] = {a, b, c};
        // Signed area in the x-z plane; a wall (zero area) is never crossed by a vertical line.
        const double area = (v[1].x() - v[0].x()) * (v[2].z() - v[0].z()) -
                            (v[2].x() - v[0].x()) * (v[1].z() - v[0].z());
        if (!(std::abs(area) > 1e-12)) return;
        const double lo_x = std::min({v[0].x(), v[1].x(), v[2].x()});
        const double hi_x = std::max({v[0].x(), v[1].x(), v[2].x()});
        const double lo_z = std::min({v[0].z(), v[1].z(), v[2].z()});
        const double hi_z = std::max({v[0].z(), v[1].z(), v[2].z()});
        const int i0 = std::max(0, int(std::ceil((lo_x - ox - f.origin.x()) / f.voxel)));
        const int i1 = std::min(f.nx - 1, int(std::floor((hi_x - ox - f.origin.x()) / f.voxel)));
        const int k0 = std::max(0, int(std::ceil((lo_z - oz - f.origin.z()) / f.voxel)));
        const int k1 = std::min(f.nz - 1, int(std::floor((hi_z - oz - f.origin.z()) / f.voxel)));
        for (int k = k0; k <= k1; ++k)
          for (int i = i0; i <= i1; ++i) {
            const double x = f.origin.x() + i * f.voxel + ox, z = f.origin.z() + k * f.voxel + oz;
            // Barycentric weights in the x-z plane.
            const double w1 =
                ((x - v[0].x()) * (v[2].z() - v[0].z()) - (v[2].x() - v[0].x()) * (z - v[0].z())) /
                area;
            const double w2 =
                ((v[1].x() - v[0].x()) * (z - v[0].z()) - (x - v[0].x()) * (v[1].z() - v[0].z())) /
                area;
            const double w0 = 1 - w1 - w2;
            if (w0 < 0 || w1 < 0 || w2 < 0) continue;
            const size_t col = size_t(k) * f.nx + i;
            ++crossings[col];
            lowest[col] = std::min(lowest[col], w0 * v[0].y() + w1 * v[1].y() + w2 * v[2].y());
          }
      });
  std::vector<uint8_t> below(f.size(), 0);
  for (int k = 0; k < f.nz; ++k)
    for (int i = 0; i < f.nx; ++i) {
      const size_t col = size_t(k) * f.nx + i;
      if (crossings[col] % 2 == 0) continue;  // through the mesh and out, or missing it
      const double top = (lowest[col] - f.origin.y()) / f.voxel;  // voxel units
      for (int j = 0; j < f.ny && j < top; ++j) below[f.index(i, j, k)] = 1;
    }
  return below;
}

std::vector<uint8_t> insideMesh(const GridFrame& f, const TriMesh& mesh,
                                const std::vector<uint8_t>& where, int max_escapes) {
  std::vector<uint8_t> inside(f.size(), 0);
  if (mesh.n_faces() == 0) return inside;
  std::vector<float> verts;
  std::vector<uint32_t> tris;
  Eigen::AlignedBox3d box;
  {
    // Vertices per triangle keep polygon fans simple (the head is ~50k triangles).
    forTriangles(mesh,
                 [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
                   for (const auto* p : {&a, &b, &c}) {
                     tris.push_back(uint32_t(verts.size() / 3));
                     for (int d = 0; d < 3; ++d) verts.push_back(float((*p)[d]));
                     box.extend(*p);
                   }
                 });
  }
  RTCDevice dev = rtcNewDevice(nullptr);
  if (!dev) throw Error("diffuse: cannot create an Embree device");
  RTCScene scene = rtcNewScene(dev);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  const size_t nv = verts.size() / 3, nt = tris.size() / 3;
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv + 1));
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), nt));
  std::copy(verts.begin(), verts.end(), vb);
  std::copy(tris.begin(), tris.end(), ib);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);

  // 26 directions, ordered so that the axis rays (which escape first from most outside
  // points) are tried first.
  std::vector<Eigen::Vector3f> dirs;
  for (int pass = 1; pass <= 3; ++pass)
    for (int z = -1; z <= 1; ++z)
      for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x)
          if (std::abs(x) + std::abs(y) + std::abs(z) == pass)
            // A small irrational tilt keeps rays off mesh edges and vertices on the axes,
            // where a ray could slip between two triangles.
            dirs.push_back(Eigen::Vector3f(float(x) + 0.0137f * float(y - z) + 0.0071f,
                                           float(y) + 0.0113f * float(z - x) + 0.0053f,
                                           float(z) + 0.0091f * float(x - y) + 0.0037f)
                               .normalized());
  const Eigen::AlignedBox3d grown(box.min() - Eigen::Vector3d::Constant(f.voxel),
                                  box.max() + Eigen::Vector3d::Constant(f.voxel));
  auto rayTest = [&](const Eigen::Vector3d& p, RTCIntersectContext& ctx) -> uint8_t {
    if (!grown.contains(p)) return 0;
    int escapes = 0, left = int(dirs.size());
    for (const auto& d : dirs) {
      // Inside once the rays left cannot make it more than max_escapes misses.
      if (escapes + left <= max_escapes) return 1;
      --left;
      rtcInitIntersectContext(&ctx);
      RTCRay ray;
      ray.org_x = float(p.x());
      ray.org_y = float(p.y());
      ray.org_z = float(p.z());
      ray.dir_x = d.x();
      ray.dir_y = d.y();
      ray.dir_z = d.z();
      ray.tnear = 0.f;
      ray.tfar = std::numeric_limits<float>::infinity();
      ray.time = 0.f;
      ray.mask = 0xFFFFFFFFu;
      ray.id = 0;
      ray.flags = 0;
      rtcOccluded1(scene, &ctx, &ray);
      if (ray.tfar >= 0.f && ++escapes > max_escapes) return 0;  // tfar = -inf when hit
    }
    return 1;
  };
  // Two levels: cast rays from every other voxel (even indices, and the last), then a fine
  // voxel takes the label of its 8 surrounding samples when they agree, else its own rays.
  auto coarse = [](int i, int n) { return std::min(i - (i & 1), n - 1); };
  auto next = [](int i0, int n) { return std::min(i0 + 2, n - 1); };
  std::vector<uint8_t> sample(f.size(), 2);  // 2 = not cast
  auto isSample = [&](int i, int n) { return (i & 1) == 0 || i == n - 1; };
  // With `where`, only the samples the second pass reads: those at a voxel of `where` and the
  // 8 around each of its other voxels (the rest of the head's box is never looked at; the
  // result is the same voxel for voxel).
  std::vector<uint8_t> needed;
  if (!where.empty()) {
    needed.assign(f.size(), 0);
    for (int k = 0; k < f.nz; ++k) {  // a few ms: one pass, eight byte stores per voxel
      const int k0 = coarse(k, f.nz), k1 = next(k0, f.nz);
      for (int j = 0; j < f.ny; ++j) {
        const int j0 = coarse(j, f.ny), j1 = next(j0, f.ny);
        for (int i = 0; i < f.nx; ++i) {
          if (!where[f.index(i, j, k)]) continue;
          const int i0 = coarse(i, f.nx), i1 = next(i0, f.nx);
          for (int c : {k0, k1})
            for (int b : {j0, j1})
              for (int a : {i0, i1}) needed[f.index(a, b, c)] = 1;
        }
      }
    }
  }
  tbb::parallel_for(0, f.nz, [&](int k) {
    if (!isSample(k, f.nz)) return;
    RTCIntersectContext ctx;
    for (int j = 0; j < f.ny; j++) {
      if (!isSample(j, f.ny)) continue;
      for (int i = 0; i < f.nx; i++) {
        if (!isSample(i, f.nx)) continue;
        const size_t idx = f.index(i, j, k);
        if (needed.empty() || needed[idx]) sample[idx] = rayTest(f.center(i, j, k), ctx);
      }
    }
  });
  tbb::parallel_for(0, f.nz, [&](int k) {
    RTCIntersectContext ctx;
    const int k0 = coarse(k, f.nz), k1 = next(k0, f.nz);
    for (int j = 0; j < f.ny; ++j) {
      const int j0 = coarse(j, f.ny), j1 = next(j0, f.ny);
      for (int i = 0; i < f.nx; ++i) {
        const size_t idx = f.index(i, j, k);
        if (!where.empty() && !where[idx]) continue;
        if (sample[idx] != 2) {
          inside[idx] = sample[idx];
          continue;
        }
        const int i0 = coarse(i, f.nx), i1 = next(i0, f.nx);
        int sum = 0;
        for (int c : {k0, k1})
          for (int b : {j0, j1})
            for (int a : {i0, i1}) sum += sample[f.index(a, b, c)];
        inside[idx] = sum == 0 ? 0 : sum == 8 ? 1 : rayTest(f.center(i, j, k), ctx);
      }
    }
  });
  rtcReleaseScene(scene);
  rtcReleaseDevice(dev);
  return inside;
}

Eigen::Vector3f bendTowardGravity(const Eigen::Vector3f& n, double bend_deg) {
  if (bend_deg == 0) return n;
  const Eigen::Vector3f g(0, -1, 0);
  const Eigen::Vector3f t = g - g.dot(n) * n;
  // Where the scalp is (nearly) level, "downhill" has no direction: keep the normal.
  if (t.norm() < 1e-3f) return n;
  const double b = bend_deg * M_PI / 180.0;
  return (float(std::cos(b)) * n + float(std::sin(b)) * t.normalized()).normalized();
}

Eigen::Vector3f hullNormal(const GridFrame& f, const std::vector<uint8_t>& in_hull, int x, int y,
                           int z) {
  Eigen::Vector3f n = Eigen::Vector3f::Zero();
  constexpr int r = 2;
  for (int c = z - r; c <= z + r; ++c)
    for (int b = y - r; b <= y + r; ++b)
      for (int a = x - r; a <= x + r; ++a)
        if (!f.inside(a, b, c) || !in_hull[f.index(a, b, c)])
          n += Eigen::Vector3f(float(a - x), float(b - y), float(c - z));
  return n.squaredNorm() > 1e-6f ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f::Zero();
}

namespace {

/// An observed direction with `p.flatten` of its component along the hull's normal removed
/// where it lies within `p.flatten_deg` of the surface (and near the head, `p.flatten_near`).
Eigen::Vector3f flattenOnHull(const GridFrame& f, const std::vector<uint8_t>& in_hull,
                              const std::vector<uint8_t>& inside_head,
                              const std::vector<Eigen::Vector3f>& observed, size_t i,
                              const Eigen::Vector3f& d, const DiffuseParams& p) {
  const Eigen::Vector3i ijk = f.coords(i);
  const int x = ijk.x(), y = ijk.y(), z = ijk.z();
  if (p.flatten_coherent_deg < 90) {
    // Only where the observation is coherent: the mean |cos| to the observed voxels within
    // 2 voxels (box).
    float sum = 0;
    int cnt = 0;
    for (int c = z - 2; c <= z + 2; ++c)
      for (int b = y - 2; b <= y + 2; ++b)
        for (int a = x - 2; a <= x + 2; ++a) {
          if (!f.inside(a, b, c) || (a == x && b == y && c == z)) continue;
          const size_t w = f.index(a, b, c);
          if (!in_hull[w] || observed[w].squaredNorm() == 0) continue;
          sum += std::abs(d.dot(observed[w].normalized()));
          ++cnt;
        }
    if (cnt == 0 || sum / float(cnt) < std::cos(float(p.flatten_coherent_deg * M_PI / 180.0)))
      return d;
  }
  const int r = p.flatten_near;
  bool near = r <= 0;
  for (int c = z - r; !near && c <= z + r; ++c)
    for (int b = y - r; !near && b <= y + r; ++b)
      for (int a = x - r; !near && a <= x + r; ++a)
        near = f.inside(a, b, c) && inside_head[f.index(a, b, c)];
  if (!near) return d;
  const Eigen::Vector3f n = hullNormal(f, in_hull, x, y, z);
  if (n.y() < -std::sin(float(p.flatten_down_deg * M_PI / 180.0))) return d;
  const float dn = d.dot(n);
  // The direction as trace walks it (root to tip, downward): where it enters the hull, it is
  // left as observed (flattening it would hold strands in the hull's shell, outside the hair).
  const float leaving = d.y() > 0 ? -dn : dn;
  if (p.flatten_leaving && !(leaving > 0)) return d;
  if (n.squaredNorm() == 0 || !(std::abs(dn) < std::sin(float(p.flatten_deg * M_PI / 180.0))))
    return d;
  const Eigen::Vector3f e = d - float(p.flatten) * dn * n;
  return e.squaredNorm() > 1e-6f ? Eigen::Vector3f(e.normalized()) : d;
}

}  // namespace

DiffuseResult diffuseOrientation(const GridFrame& f, const std::vector<float>& hull,
                                 const std::vector<Eigen::Vector3f>& orientation,
                                 const TriMesh& growth, const TriMesh& head,
                                 const DiffuseParams& p) {
  if (hull.size() != f.size() || orientation.size() != f.size())
    throw Error("diffuse: hull/orientation grids do not match the grid size");
  DiffuseResult res;
  std::vector<uint8_t> in_hull(f.size());
  for (size_t i = 0; i < f.size(); ++i) in_hull[i] = hull[i] > 0.5f;
  // The growth normals are one thread's walk over the growth mesh: beside the head test.
  std::vector<Eigen::Vector3f> gn;
  tbb::parallel_invoke(
      [&] {
        const auto t = std::chrono::steady_clock::now();
        gn = meshVoxelNormals(f, growth);
        res.below_bust = belowOpenBottom(f, head);
        res.seconds_growth = since(t);
      },
      [&] {
        const auto t = std::chrono::steady_clock::now();
        res.inside_head = insideMesh(f, head, in_hull, p.max_escapes);
        res.seconds_inside = since(t);
      });
  res.growth.assign(f.size(), 0);
  for (size_t i = 0; i < f.size(); ++i) res.growth[i] = gn[i].squaredNorm() > 0;

  // Known: oriented outer voxels (observed), then growth voxels not already observed.
  std::vector<uint8_t> label(f.size(), kExcluded);
  std::vector<Tensor6> values(f.size(), Tensor6{});
  std::vector<Eigen::Vector3f> known_dir(f.size(), Eigen::Vector3f::Zero());
  res.known.assign(f.size(), 0);
  for (size_t i = 0; i < f.size(); ++i) {
    Eigen::Vector3f d = Eigen::Vector3f::Zero();
    if (in_hull[i] && orientation[i].squaredNorm() > 0) {
      d = orientation[i].normalized();
      if (p.flatten > 0) d = flattenOnHull(f, in_hull, res.inside_head, orientation, i, d, p);
    } else if (res.growth[i])
      d = bendTowardGravity(gn[i], p.growth_bend_deg);
    if (d.squaredNorm() > 0) {
      label[i] = kKnown;
      values[i] = outerProduct(d);
      known_dir[i] = d.y() > 0 ? Eigen::Vector3f(-d) : d;
      res.known[i] = 1;
    } else if (in_hull[i] && !res.inside_head[i]) {
      label[i] = kUnknown;
    }
  }
  auto t0 = std::chrono::steady_clock::now();
  res.stats = solveLaplace(f, label, values, p.tolerance, p.max_iterations, p.cascade);
  // Hull voxels inside the head took no part (Neumann); give them the mean of their already
  // filled neighbours, layer by layer from the hair (a breadth-first fill), so that the
  // orientation is defined everywhere in the hull without the head influencing the hair.
  std::vector<uint8_t> filled(f.size(), 0);
  for (size_t i = 0; i < f.size(); ++i) filled[i] = label[i] != kExcluded;
  std::vector<size_t> front, next;
  for (size_t i = 0; i < f.size(); ++i)
    if (in_hull[i] && res.inside_head[i] && !filled[i]) front.push_back(i);
  while (!front.empty()) {
    next.clear();
    std::vector<std::pair<size_t, Tensor6>> done;
    for (size_t v : front) {
      const Eigen::Vector3i ijk = f.coords(v);
      const int i = ijk.x(), j = ijk.y(), k = ijk.z();
      Tensor6 sum{};
      int cnt = 0;
      for (const auto& d : kD6) {
        const int a = i + d[0], b = j + d[1], c = k + d[2];
        if (!f.inside(a, b, c) || !filled[f.index(a, b, c)]) continue;
        const auto& t = values[f.index(a, b, c)];
        for (int q = 0; q < 6; ++q) sum[size_t(q)] += t[size_t(q)];
        ++cnt;
      }
      if (cnt) {
        for (auto& x : sum) x /= float(cnt);
        done.emplace_back(v, sum);
      } else {
        next.push_back(v);
      }
    }
    if (done.empty()) break;  // the rest is cut off from the hair
    for (const auto& [v, t] : done) {
      values[v] = t;
      filled[v] = 1;
    }
    front.swap(next);
  }
  res.seconds_solve = since(t0);

  t0 = std::chrono::steady_clock::now();
  res.orientation.assign(f.size(), Eigen::Vector3f::Zero());
  tbb::parallel_for(size_t(0), f.size(), [&](size_t i) {
    if (res.known[i])
      res.orientation[i] = known_dir[i];
    else if (filled[i])
      res.orientation[i] = tensorOrientation(values[i], p.largest);
  });
  res.seconds_eigen = since(t0);
  return res;
}

}  // namespace hairgraph
