// Growth mesh: scalp selection on the ICT head, then an even resampling (boundary loop +
// farthest-point sampling), Delaunay triangulation in a stereographic plane and Laplacian
// relaxation of the samples on the head surface.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#pragma GCC diagnostic pop

#include "growth_mesh.h"

#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "hairgraph/node.h"

namespace hairgraph {

namespace {
using Eigen::Vector3d;

Vector3d toE(const OpenMesh::Vec3d& v) { return {v[0], v[1], v[2]}; }
OpenMesh::Vec3d toO(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5), with
/// barycentric weights (u, v, w) of a, b, c.
Vector3d closestOnTriangle(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                           const Vector3d& c, Vector3d& bary) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    bary = Vector3d(1, 0, 0);
    return a;
  }
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    bary = Vector3d(0, 1, 0);
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    bary = Vector3d(1 - v, v, 0);
    return a + v * ab;
  }
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    bary = Vector3d(0, 0, 1);
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    bary = Vector3d(1 - w, 0, w);
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    bary = Vector3d(0, 1 - w, w);
    return b + w * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  bary = Vector3d(1 - v - w, v, w);
  return a + ab * v + ac * w;
}

Vector3d closestOnSegment(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

/// The longest boundary loop of a mesh, as points in walking order.
std::vector<Vector3d> boundaryLoop(const TriMesh& m) {
  std::vector<Vector3d> best;
  std::vector<bool> seen(m.n_halfedges(), false);
  for (auto h0 : m.halfedges()) {
    if (!m.is_boundary(h0) || seen[size_t(h0.idx())]) continue;
    std::vector<Vector3d> loop;
    auto h = h0;
    do {
      seen[size_t(h.idx())] = true;
      loop.push_back(toE(m.point(m.from_vertex_handle(h))));
      h = m.next_halfedge_handle(h);
    } while (h != h0 && loop.size() <= m.n_halfedges());
    if (loop.size() > best.size()) best = loop;
  }
  return best;
}

/// n points at equal arc-length spacing along a closed polyline.
std::vector<Vector3d> resampleLoop(const std::vector<Vector3d>& loop, int n) {
  std::vector<double> cum{0};
  for (size_t i = 0; i < loop.size(); ++i)
    cum.push_back(cum.back() + (loop[(i + 1) % loop.size()] - loop[i]).norm());
  std::vector<Vector3d> out;
  size_t seg = 0;
  for (int k = 0; k < n; ++k) {
    const double s = cum.back() * k / n;
    while (seg + 1 < loop.size() && cum[seg + 1] < s) ++seg;
    const double len = cum[seg + 1] - cum[seg];
    const double t = len > 0 ? (s - cum[seg]) / len : 0;
    out.push_back((1 - t) * loop[seg] + t * loop[(seg + 1) % loop.size()]);
  }
  return out;
}

}  // namespace

SurfaceProjector::SurfaceProjector(const TriMesh& s) {
  for (auto f : s.faces()) {
    std::vector<TriMesh::VertexHandle> vs(s.cfv_begin(f), s.cfv_end(f));
    if (vs.size() != 3) continue;
    a_.push_back(toE(s.point(vs[0])));
    b_.push_back(toE(s.point(vs[1])));
    c_.push_back(toE(s.point(vs[2])));
    na_.push_back(toE(s.normal(vs[0])));
    nb_.push_back(toE(s.normal(vs[1])));
    nc_.push_back(toE(s.normal(vs[2])));
  }
  for (auto e : s.edges())
    if (s.is_boundary(e)) {
      const auto h = s.halfedge_handle(e, 0);
      e0_.push_back(toE(s.point(s.from_vertex_handle(h))));
      e1_.push_back(toE(s.point(s.to_vertex_handle(h))));
    }
}

Vector3d SurfaceProjector::closest(const Vector3d& p, Vector3d* normal) const {
  double best = std::numeric_limits<double>::max();
  Vector3d q = p, bq(1, 0, 0);
  size_t bi = 0;
  Vector3d bary;
  for (size_t i = 0; i < a_.size(); ++i) {
    const Vector3d c = closestOnTriangle(p, a_[i], b_[i], c_[i], bary);
    const double d = (c - p).squaredNorm();
    if (d < best) {
      best = d;
      q = c;
      bq = bary;
      bi = i;
    }
  }
  if (normal && !a_.empty()) {
    *normal = (bq.x() * na_[bi] + bq.y() * nb_[bi] + bq.z() * nc_[bi]).normalized();
  }
  return q;
}

Vector3d SurfaceProjector::closestOnBoundary(const Vector3d& p) const {
  double best = std::numeric_limits<double>::max();
  Vector3d q = p;
  for (size_t i = 0; i < e0_.size(); ++i) {
    const Vector3d c = closestOnSegment(p, e0_[i], e1_[i]);
    const double d = (c - p).squaredNorm();
    if (d < best) {
      best = d;
      q = c;
    }
  }
  return q;
}

TriMesh makeGrowthMesh(const TriMesh& head_in, const GrowthMeshParams& prm) {
  if (int(head_in.n_vertices()) <= prm.last_vertex)
    throw Error("growth mesh: the head has " + std::to_string(head_in.n_vertices()) +
                " vertices, fewer than the scalp range needs (" +
                std::to_string(prm.last_vertex + 1) + "): not the ICT topology");
  if (prm.roots < 8) throw Error("growth mesh: --roots must be at least 8");
  TriMesh head = head_in;
  head.request_face_normals();
  head.request_vertex_normals();
  head.update_normals();

  // 1. The scalp: faces of the head-and-neck range whose corners all lie above the cut.
  auto keepVertex = [&](TriMesh::VertexHandle v) {
    const int i = v.idx();
    if (i < prm.first_vertex || i > prm.last_vertex) return false;
    const auto& p = head.point(v);
    return p[1] >= prm.cut_y0 + prm.cut_slope * p[2];
  };
  std::vector<TriMesh::FaceHandle> faces;
  for (auto f : head.faces()) {
    bool ok = true;
    for (auto v : head.fv_range(f)) ok = ok && keepVertex(v);
    if (ok) faces.push_back(f);
  }
  if (faces.empty()) throw Error("growth mesh: the scalp cut selects no face");

  // Largest face-connected component only (drops crumbs along the cut).
  std::map<int, int> comp;
  {
    std::map<int, bool> selected;
    for (auto f : faces) selected[f.idx()] = true;
    int next = 0;
    for (auto f : faces) {
      if (comp.count(f.idx())) continue;
      std::vector<TriMesh::FaceHandle> stack{f};
      comp[f.idx()] = next;
      while (!stack.empty()) {
        auto g = stack.back();
        stack.pop_back();
        for (auto h : head.ff_range(g))
          if (selected.count(h.idx()) && !comp.count(h.idx())) {
            comp[h.idx()] = next;
            stack.push_back(h);
          }
      }
      ++next;
    }
  }
  std::map<int, size_t> comp_size;
  for (auto& kv : comp) ++comp_size[kv.second];
  const int biggest = std::max_element(comp_size.begin(), comp_size.end(), [](auto& a, auto& b) {
                        return a.second < b.second;
                      })->first;

  TriMesh scalp;
  scalp.request_face_normals();
  scalp.request_vertex_normals();
  std::map<int, TriMesh::VertexHandle> vmap;
  for (auto f : faces) {
    if (comp[f.idx()] != biggest) continue;
    std::vector<TriMesh::VertexHandle> vs;
    for (auto v : head.fv_range(f)) {
      auto it = vmap.find(v.idx());
      if (it == vmap.end()) {
        auto nv = scalp.add_vertex(head.point(v));
        scalp.set_normal(nv, head.normal(v));  // the whole head's normals: no seam effects
        it = vmap.emplace(v.idx(), nv).first;
      }
      vs.push_back(it->second);
    }
    scalp.add_face(vs);
  }
  // Outward normals: the head's winding should give them; make sure.
  Vector3d centre = Vector3d::Zero();
  for (auto v : scalp.vertices()) centre += toE(scalp.point(v));
  centre /= double(scalp.n_vertices());
  centre.y() -= 6.0;  // well below the scalp's centroid, inside the skull
  double outward = 0;
  for (auto v : scalp.vertices()) outward += toE(scalp.normal(v)).dot(toE(scalp.point(v)) - centre);
  if (outward < 0) throw Error("growth mesh: the head's normals point inward");
  if (int(scalp.n_vertices()) < prm.roots)
    throw Error("growth mesh: the scalp has only " + std::to_string(scalp.n_vertices()) +
                " vertices, fewer than --roots");
  const SurfaceProjector surface(scalp);

  // 2. Even samples: the boundary loop resampled at spacing h, the interior by farthest-point
  // sampling of a dense set of surface points; h is chosen so that the triangulation of
  // `roots` points covers the scalp's area with near-equilateral triangles.
  double area = 0;
  for (auto f : scalp.faces()) area += scalp.calc_face_area(f);
  std::vector<Vector3d> loop = boundaryLoop(scalp);
  double perimeter = 0;
  for (size_t i = 0; i < loop.size(); ++i)
    perimeter += (loop[(i + 1) % loop.size()] - loop[i]).norm();
  const double tri = std::sqrt(3.0) / 4.0;
  double h = std::sqrt(area / (tri * 2.0 * prm.roots));
  int nb = 0;
  for (int it = 0; it < 5; ++it) {
    nb = std::max(3, int(std::lround(perimeter / h)));
    h = std::sqrt(area / (tri * std::max(1, 2 * prm.roots - nb - 2)));
  }
  nb = std::min(nb, prm.roots - 3);
  std::vector<Vector3d> pts = resampleLoop(loop, nb);
  std::vector<Vector3d> dense;
  for (auto v : scalp.vertices()) dense.push_back(toE(scalp.point(v)));
  for (auto f : scalp.faces()) {
    std::vector<Vector3d> c;
    for (auto v : scalp.fv_range(f)) c.push_back(toE(scalp.point(v)));
    dense.push_back((c[0] + c[1] + c[2]) / 3.0);
    for (int k = 0; k < 3; ++k) dense.push_back(0.5 * (c[k] + c[(k + 1) % 3]));
  }
  {
    std::vector<double> dmin(dense.size(), std::numeric_limits<double>::max());
    auto update = [&](const Vector3d& q) {
      for (size_t i = 0; i < dense.size(); ++i)
        dmin[i] = std::min(dmin[i], (dense[i] - q).squaredNorm());
    };
    for (const auto& q : pts) update(q);
    while (int(pts.size()) < prm.roots) {
      const size_t far = size_t(std::max_element(dmin.begin(), dmin.end()) - dmin.begin());
      pts.push_back(dense[far]);
      update(dense[far]);
    }
  }

  // 3. Delaunay triangulation in the stereographic plane, Laplacian relaxation of the
  // interior samples on the surface, re-triangulated every round.
  auto toPlane = [&](const Vector3d& p) -> Eigen::Vector2d {
    const Vector3d d = (p - centre).normalized();
    return Eigen::Vector2d(d.x(), -d.z()) / (1.0 + d.y());
  };
  std::vector<Eigen::Vector2d> plane_of_scalp;  // for the inside test of triangles
  std::vector<std::array<int, 3>> scalp_tris;
  {
    for (auto v : scalp.vertices()) plane_of_scalp.push_back(toPlane(toE(scalp.point(v))));
    for (auto f : scalp.faces()) {
      std::array<int, 3> t{};
      int k = 0;
      for (auto v : scalp.fv_range(f)) t[size_t(k++)] = v.idx();
      scalp_tris.push_back(t);
    }
  }
  auto insideScalp = [&](const Eigen::Vector2d& q) {
    for (const auto& t : scalp_tris) {
      const Eigen::Vector2d a = plane_of_scalp[size_t(t[0])], b = plane_of_scalp[size_t(t[1])],
                            c = plane_of_scalp[size_t(t[2])];
      auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
        return u.x() * v.y() - u.y() * v.x();
      };
      const double d1 = cross(b - a, q - a), d2 = cross(c - b, q - b), d3 = cross(a - c, q - c);
      if ((d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0)) return true;
    }
    return false;
  };
  std::vector<std::array<int, 3>> tris;
  auto triangulate = [&]() {
    std::vector<Eigen::Vector2d> q(pts.size());
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (size_t i = 0; i < pts.size(); ++i) {
      q[i] = toPlane(pts[i]);
      lo = lo.cwiseMin(q[i]);
      hi = hi.cwiseMax(q[i]);
    }
    const double scale = 1000.0 / std::max(hi.x() - lo.x(), hi.y() - lo.y());
    cv::Subdiv2D sub(cv::Rect(-10, -10, 1020, 1020));
    std::map<std::pair<float, float>, int> id;
    for (size_t i = 0; i < q.size(); ++i) {
      const cv::Point2f c(float((q[i].x() - lo.x()) * scale), float((q[i].y() - lo.y()) * scale));
      sub.insert(c);
      id[{c.x, c.y}] = int(i);
    }
    std::vector<cv::Vec6f> list;
    sub.getTriangleList(list);
    tris.clear();
    for (const auto& t : list) {
      std::array<int, 3> f{};
      bool ok = true;
      for (int k = 0; k < 3; ++k) {
        auto it = id.find({t[2 * k], t[2 * k + 1]});
        if (it == id.end())
          ok = false;
        else
          f[size_t(k)] = it->second;
      }
      if (!ok) continue;
      const Eigen::Vector2d c = (q[size_t(f[0])] + q[size_t(f[1])] + q[size_t(f[2])]) / 3.0;
      if (!insideScalp(c)) continue;  // Delaunay fills concavities of the outline
      tris.push_back(f);
    }
  };
  for (int it = 0; it <= prm.relax_iterations; ++it) {
    triangulate();
    if (it == prm.relax_iterations) break;
    std::vector<Vector3d> sum(pts.size(), Vector3d::Zero());
    std::vector<int> count(pts.size(), 0);
    for (const auto& t : tris)
      for (int k = 0; k < 3; ++k)
        for (int l = 1; l < 3; ++l) {
          sum[size_t(t[size_t(k)])] += pts[size_t(t[size_t((k + l) % 3)])];
          ++count[size_t(t[size_t(k)])];
        }
    for (size_t i = size_t(nb); i < pts.size(); ++i)  // boundary samples stay on the outline
      if (count[i] > 0) pts[i] = surface.closest(0.5 * pts[i] + 0.5 * sum[i] / count[i]);
  }

  // Slivers spanning three consecutive outline samples add nothing: drop them when every
  // corner keeps another triangle.
  {
    std::vector<int> faces_of(pts.size(), 0);
    for (const auto& t : tris)
      for (int k : t) ++faces_of[size_t(k)];
    std::vector<std::array<int, 3>> kept;
    for (const auto& t : tris) {
      const bool outline = t[0] < nb && t[1] < nb && t[2] < nb;
      double mn = 180;
      for (int k = 0; k < 3; ++k) {
        const Vector3d a = pts[size_t(t[size_t((k + 1) % 3)])] - pts[size_t(t[size_t(k)])];
        const Vector3d b = pts[size_t(t[size_t((k + 2) % 3)])] - pts[size_t(t[size_t(k)])];
        mn = std::min(mn, std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / M_PI);
      }
      const bool spare =
          faces_of[size_t(t[0])] > 1 && faces_of[size_t(t[1])] > 1 && faces_of[size_t(t[2])] > 1;
      if (outline && mn < 15 && spare) {
        for (int k : t) --faces_of[size_t(k)];
        continue;
      }
      kept.push_back(t);
    }
    tris.swap(kept);
  }

  TriMesh m;
  std::vector<TriMesh::VertexHandle> vh;
  for (const auto& p : pts) vh.push_back(m.add_vertex(toO(p)));
  for (const auto& t : tris) {
    // Wind each face so that its normal agrees with the head's outward normal.
    const Vector3d a = pts[size_t(t[0])], b = pts[size_t(t[1])], c = pts[size_t(t[2])];
    Vector3d n;
    surface.closest((a + b + c) / 3.0, &n);
    if ((b - a).cross(c - a).dot(n) >= 0)
      m.add_face(vh[size_t(t[0])], vh[size_t(t[1])], vh[size_t(t[2])]);
    else
      m.add_face(vh[size_t(t[0])], vh[size_t(t[2])], vh[size_t(t[1])]);
  }
  m.request_face_normals();
  m.request_vertex_normals();

  // 4. Normals from the head at each root; stereographic UVs from below the crown.
  m.request_vertex_texcoords2D();
  double rmax = 0;
  std::vector<Eigen::Vector2d> uv(m.n_vertices());
  for (auto v : m.vertices()) {
    Vector3d n;
    const Vector3d p = surface.closest(toE(m.point(v)), &n);
    m.set_point(v, toO(p));
    m.set_normal(v, toO(n));
    const Vector3d d = (p - centre).normalized();
    uv[v.idx()] = Eigen::Vector2d(d.x(), -d.z()) / (1.0 + d.y());
    rmax = std::max(rmax, uv[v.idx()].norm());
  }
  for (auto v : m.vertices()) {
    const Eigen::Vector2d t = Eigen::Vector2d(0.5, 0.5) + 0.49 * uv[v.idx()] / rmax;
    m.set_texcoord2D(v, TriMesh::TexCoord2D(float(t.x()), float(t.y())));
  }
  m.update_face_normals();
  return m;
}

GrowthMeshStats growthMeshStats(const TriMesh& m) {
  GrowthMeshStats s;
  s.vertices = m.n_vertices();
  s.faces = m.n_faces();
  for (auto v : m.vertices()) s.boundary_vertices += m.is_boundary(v) ? 1 : 0;
  s.min_angle_deg = 180;
  size_t bad = 0;
  for (auto f : m.faces()) {
    std::vector<Vector3d> p;
    for (auto v : m.fv_range(f)) p.push_back(toE(m.point(v)));
    if (p.size() != 3) continue;
    double mn = 180;
    for (int i = 0; i < 3; ++i) {
      const Vector3d a = p[(i + 1) % 3] - p[i], b = p[(i + 2) % 3] - p[i];
      const double ang = std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / M_PI;
      mn = std::min(mn, ang);
    }
    s.min_angle_deg = std::min(s.min_angle_deg, mn);
    bad += mn < 25 ? 1 : 0;
  }
  s.frac_below_25deg = s.faces ? double(bad) / double(s.faces) : 0;
  s.min_edge = std::numeric_limits<double>::max();
  double sum = 0;
  for (auto e : m.edges()) {
    const double l = m.calc_edge_length(e);
    sum += l;
    s.min_edge = std::min(s.min_edge, l);
    s.max_edge = std::max(s.max_edge, l);
  }
  s.mean_edge = m.n_edges() ? sum / double(m.n_edges()) : 0;
  return s;
}

}  // namespace hairgraph
