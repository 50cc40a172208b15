// Pose estimation: orthographic landmark triangulation + Umeyama. See pose.h.
#include "pose.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "hairgraph/fs.h"
#include "hairgraph/node.h"

namespace hairgraph {
namespace detail {

Eigen::Vector3d rightOf(double azimuth_deg) {
  const double a = azimuth_deg * M_PI / 180.0;
  return Eigen::Vector3d(std::cos(a), 0.0, -std::sin(a));
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t n = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + n, v.end());
  return v[n];
}

std::string viewList(const std::vector<ViewLandmarks>& views) {
  std::string s;
  for (const auto& v : views) s += (s.empty() ? "" : ", ") + v.view;
  return s;
}

}  // namespace detail

using namespace detail;

Eigen::Vector2d projectOrtho(const Camera& cam, const Eigen::Vector3d& p) {
  return Eigen::Vector2d(cam.cx + cam.scale * rightOf(cam.azimuth_deg).dot(p),
                         cam.cy - cam.scale * p.y());
}

LandmarkTriangulation triangulateLandmarks(const std::vector<ViewLandmarks>& views,
                                           const PoseOptions& options) {
  const size_t V = views.size();
  if (V < 2)
    throw Error("pose: landmarks of at least two views are needed (front and front-side), got " +
                std::to_string(V) + (V ? " (" + viewList(views) + ")" : std::string()));
  const size_t N = views[0].points.size();
  for (const auto& v : views)
    if (v.points.size() != N || N == 0)
      throw Error("pose: view " + v.view + " has " + std::to_string(v.points.size()) +
                  " landmarks, view " + views[0].view + " has " + std::to_string(N));
  bool distinct = false;
  for (size_t i = 0; i < V; ++i)
    for (size_t j = i + 1; j < V; ++j)
      distinct |=
          std::abs(std::sin((views[i].azimuth_deg - views[j].azimuth_deg) * M_PI / 180)) > 0.2;
  if (!distinct)
    throw Error("pose: the landmark views (" + viewList(views) +
                ") look along (nearly) one direction; depth cannot be found");

  LandmarkTriangulation T;
  T.used.assign(N, true);
  if (!options.use_jaw && N == 68)
    for (int i = 0; i <= 16; ++i) T.used[i] = false;
  // Gauge view: the one nearest the front.
  size_t g = 0;
  for (size_t v = 0; v < V; ++v)
    if (std::cos(views[v].azimuth_deg * M_PI / 180) > std::cos(views[g].azimuth_deg * M_PI / 180))
      g = v;
  T.cameras.resize(V);
  std::vector<Eigen::Vector3d> R(V);
  for (size_t v = 0; v < V; ++v) {
    Camera& c = T.cameras[v];
    c.view = views[v].view;
    c.azimuth_deg = views[v].azimuth_deg;
    c.width = views[v].width;
    c.height = views[v].height;
    c.scale = 1.0;
    c.cx = 0.5 * views[v].width;
    c.cy = 0.5 * views[v].height;
    R[v] = rightOf(views[v].azimuth_deg);
  }
  // Observation weights: the view's weight times a robust (Huber) factor per observation.
  std::vector<double> w(V * N * 2, 1.0);
  T.points.assign(N, Eigen::Vector3d::Zero());
  double prev_rms = 1e300;
  auto residuals = [&](std::vector<double>* out) {
    double ss = 0, ws = 0;
    if (out) out->clear();
    for (size_t v = 0; v < V; ++v)
      for (size_t i = 0; i < N; ++i) {
        if (!T.used[i]) continue;
        const Eigen::Vector2d d = projectOrtho(T.cameras[v], T.points[i]) - views[v].points[i];
        ss += d.squaredNorm();
        ws += 2;
        if (out) out->push_back(std::abs(d.x())), out->push_back(std::abs(d.y()));
      }
    return std::sqrt(ss / std::max(1.0, ws));
  };
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    // (a) 3D points given the cameras: a 3x3 normal system per point.
    for (size_t i = 0; i < N; ++i) {
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      for (size_t v = 0; v < V; ++v) {
        const Camera& c = T.cameras[v];
        const double wv = views[v].weight;
        const double wc = wv * w[(v * N + i) * 2], wr = wv * w[(v * N + i) * 2 + 1];
        const Eigen::Vector3d jc = c.scale * R[v];
        const Eigen::Vector3d jr(0, -c.scale, 0);
        A += wc * jc * jc.transpose() + wr * jr * jr.transpose();
        b += wc * jc * (views[v].points[i].x() - c.cx) + wr * jr * (views[v].points[i].y() - c.cy);
      }
      T.points[i] = A.ldlt().solve(b);
    }
    // (b) each non-gauge view's scale and offset given the points: 3 unknowns (s, cx, cy).
    for (size_t v = 0; v < V; ++v) {
      if (v == g) continue;
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      Eigen::Vector3d b = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < N; ++i) {
        if (!T.used[i]) continue;
        const double wc = w[(v * N + i) * 2], wr = w[(v * N + i) * 2 + 1];
        const Eigen::Vector3d jc(R[v].dot(T.points[i]), 1, 0);
        const Eigen::Vector3d jr(-T.points[i].y(), 0, 1);
        A += wc * jc * jc.transpose() + wr * jr * jr.transpose();
        b += wc * jc * views[v].points[i].x() + wr * jr * views[v].points[i].y();
      }
      const Eigen::Vector3d x = A.ldlt().solve(b);
      if (!(x[0] > 0.05) || !std::isfinite(x[0]))
        throw Error("pose: view " + views[v].view +
                    "'s landmarks do not fit an orthographic view of the others (scale " +
                    std::to_string(x[0]) + "); check its azimuth and landmarks");
      T.cameras[v].scale = x[0];
      T.cameras[v].cx = x[1];
      T.cameras[v].cy = x[2];
    }
    std::vector<double> res;
    const double rms = residuals(options.robust ? &res : nullptr);
    if (options.robust && it % 10 == 9) {
      // Huber weights from a robust scale (MAD) of the residuals; >= 0.5 px against noise-free
      // data.
      const double k = std::max(0.5, 1.5 * 1.4826 * median(res));
      for (size_t v = 0; v < V; ++v)
        for (size_t i = 0; i < N; ++i) {
          if (!T.used[i]) continue;
          const Eigen::Vector2d d = projectOrtho(T.cameras[v], T.points[i]) - views[v].points[i];
          w[(v * N + i) * 2] = std::abs(d.x()) <= k ? 1.0 : k / std::abs(d.x());
          w[(v * N + i) * 2 + 1] = std::abs(d.y()) <= k ? 1.0 : k / std::abs(d.y());
        }
    }
    if (it > 20 && std::abs(prev_rms - rms) <= 1e-12 * std::max(1.0, rms)) break;
    prev_rms = rms;
  }
  T.iterations = it;
  // Depth gauge: X.z += d moves view v's centre by s_v sin(a_v) d; keep centres near nominal.
  double num = 0, den = 0;
  for (size_t v = 0; v < V; ++v) {
    const double k = T.cameras[v].scale * std::sin(views[v].azimuth_deg * M_PI / 180);
    num += k * (T.cameras[v].cx - 0.5 * views[v].width);
    den += k * k;
  }
  if (den > 0) {
    const double d = -num / den;
    for (auto& p : T.points) p.z() += d;
    for (size_t v = 0; v < V; ++v)
      T.cameras[v].cx += T.cameras[v].scale * std::sin(views[v].azimuth_deg * M_PI / 180) * d;
  }
  T.rms = residuals(nullptr);
  return T;
}

Pose fitSimilarity(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& y,
                   const std::vector<bool>& used) {
  std::vector<int> idx;
  for (size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (used.empty() || used[i]) idx.push_back(int(i));
  if (idx.size() < 3) throw Error("pose: fewer than 3 landmarks to match");
  Eigen::Matrix3Xd src(3, idx.size()), dst(3, idx.size());
  for (size_t k = 0; k < idx.size(); ++k) src.col(k) = x[idx[k]], dst.col(k) = y[idx[k]];
  const Eigen::Matrix4d M = Eigen::umeyama(src, dst, true);
  Pose p;
  const Eigen::Matrix3d sR = M.topLeftCorner<3, 3>();
  p.scale = std::cbrt(sR.determinant());
  p.rotation = sR / p.scale;
  p.translation = M.topRightCorner<3, 1>();
  double ss = 0;
  for (size_t k = 0; k < idx.size(); ++k) ss += (p.apply(src.col(k)) - dst.col(k)).squaredNorm();
  p.residual = std::sqrt(ss / idx.size());
  return p;
}

double rotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::AngleAxisd aa(a.transpose() * b);
  return std::abs(aa.angle()) * 180.0 / M_PI;
}

PoseEstimate estimatePose(const std::vector<ViewLandmarks>& views,
                          const std::vector<Eigen::Vector3d>& template_landmarks,
                          const PoseOptions& options) {
  PoseEstimate e;
  e.triangulation = triangulateLandmarks(views, options);
  // Every view sees the head from about the same distance, so one whose face comes out at a
  // very different scale shows something else (sintel's 315: a false face on the chin, half
  // the size); the Huber weights cannot catch a whole view. Left out while two views remain.
  // The rest are then matched without the jaw: dlib's jaw follows each view's visible
  // contour, a bias that cancels between mirrored side views (045/315) but not without one.
  std::vector<ViewLandmarks> kept = views;
  PoseOptions fewer = options;
  fewer.use_jaw = false;
  while (options.max_view_scale > 1 && kept.size() > 2) {
    std::vector<double> ls;
    for (const auto& c : e.triangulation.cameras) ls.push_back(std::log(c.scale));
    const double m = median(ls);
    size_t worst = 0;
    for (size_t v = 1; v < ls.size(); ++v)
      if (std::abs(ls[v] - m) > std::abs(ls[worst] - m)) worst = v;
    if (std::abs(ls[worst] - m) <= std::log(options.max_view_scale)) break;
    std::vector<ViewLandmarks> rest = kept;
    rest.erase(rest.begin() + long(worst));
    try {
      LandmarkTriangulation t = triangulateLandmarks(rest, fewer);
      e.dropped.push_back(kept[worst].view);
      kept = rest;
      e.triangulation = t;
    } catch (const Error&) {
      break;  // the rest look along one direction: keep every view, the checks below judge
    }
  }
  if (template_landmarks.size() != e.triangulation.points.size())
    throw Error("pose: " + std::to_string(template_landmarks.size()) + " template landmarks but " +
                std::to_string(e.triangulation.points.size()) + " image landmarks");
  e.pose = fitSimilarity(template_landmarks, e.triangulation.points, e.triangulation.used);
  if (options.robust) {
    // Points far off the matched template (> 2.5 x the median misfit) are left out of a
    // second match: at most a fifth of them, so that a bad fit still shows as one.
    std::vector<double> r;
    std::vector<std::pair<double, size_t>> order;
    for (size_t i = 0; i < template_landmarks.size(); ++i)
      if (e.triangulation.used[i]) {
        const double d = (e.pose.apply(template_landmarks[i]) - e.triangulation.points[i]).norm();
        r.push_back(d);
        order.emplace_back(d, i);
      }
    const double limit = 2.5 * median(r);
    std::sort(order.rbegin(), order.rend());
    std::vector<bool> keep = e.triangulation.used;
    for (size_t k = 0; k < order.size() / 5 && order[k].first > limit; ++k)
      keep[order[k].second] = false;
    if (keep != e.triangulation.used)
      e.pose = fitSimilarity(template_landmarks, e.triangulation.points, keep);
  }
  // Face size: RMS radius of the used 3D landmarks about their centroid.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t i = 0; i < e.triangulation.points.size(); ++i)
    if (e.triangulation.used[i]) c += e.triangulation.points[i], ++n;
  c /= n;
  double rr = 0;
  for (size_t i = 0; i < e.triangulation.points.size(); ++i)
    if (e.triangulation.used[i]) rr += (e.triangulation.points[i] - c).squaredNorm();
  const double radius = std::sqrt(rr / n);
  e.relative_residual = e.pose.residual / std::max(1e-9, radius);
  e.turn_deg = rotationAngleDeg(Eigen::Matrix3d::Identity(), e.pose.rotation);
  const double reproj = e.triangulation.rms / std::max(1e-9, radius);
  auto num = [](double x) {
    std::ostringstream s;
    s.precision(3);
    s << x;
    return s.str();
  };
  if (!std::isfinite(e.pose.scale) || e.pose.scale <= 0)
    throw Error("pose: the landmark fit failed (scale " + num(e.pose.scale) + ") for views " +
                viewList(kept));
  if (e.relative_residual > options.max_residual || reproj > options.max_residual)
    throw Error("pose: the landmarks of views " + viewList(kept) +
                " do not fit the template head (3D residual " + num(100 * e.relative_residual) +
                " % of the face size, reprojection " + num(100 * reproj) + " %, limit " +
                num(100 * options.max_residual) +
                " %); check the landmark pictures, give landmarks by hand, or give a pose.yaml");
  if (e.turn_deg > options.max_rotation_deg)
    throw Error("pose: the fitted head is turned " + num(e.turn_deg) +
                " degrees from upright facing the front view (limit " +
                num(options.max_rotation_deg) + "); check the views' azimuths and landmarks (" +
                viewList(kept) + ") or give a pose.yaml");
  return e;
}

std::vector<int> readLandmarkIndices(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read landmark vertex indices " + path);
  std::vector<int> out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream s(line);
    std::string tok;
    while (s >> tok) {
      char* end = nullptr;
      const long v = std::strtol(tok.c_str(), &end, 10);
      if (*end || v < 0)
        throw Error(path + ":" + std::to_string(line_no) + ": '" + tok + "' is not a vertex index");
      out.push_back(int(v));
    }
  }
  if (out.size() != 68)
    throw Error(path + ": " + std::to_string(out.size()) + " vertex indices, 68 are needed");
  return out;
}

std::vector<Eigen::Vector3d> readTemplateLandmarks(const std::string& path, const TriMesh& mesh) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read template landmarks " + path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream s(line);
    std::vector<double> row;
    double v;
    while (s >> v) row.push_back(v);
    if (!s.eof()) throw Error(path + ": '" + line + "' is not a row of numbers");
    if (!row.empty()) rows.push_back(row);
  }
  // 68 rows of three numbers are positions; anything else must be 68 vertex indices.
  const bool xyz = rows.size() == 68 && std::all_of(rows.begin(), rows.end(),
                                                    [](const auto& r) { return r.size() == 3; });
  if (xyz) {
    std::vector<Eigen::Vector3d> out;
    for (const auto& r : rows) out.emplace_back(r[0], r[1], r[2]);
    return out;
  }
  return landmarkVertices(mesh, readLandmarkIndices(path), path);
}

std::vector<Eigen::Vector3d> templateFromImages(const std::vector<ViewLandmarks>& views,
                                                const Pose& true_pose, const PoseOptions& options) {
  const LandmarkTriangulation t = triangulateLandmarks(views, options);
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : t.points) out.push_back(true_pose.applyInverse(p));
  return out;
}

void writeTemplateLandmarks(const std::string& path, const std::vector<Eigen::Vector3d>& pts,
                            const std::string& comment) {
  std::ostringstream s;
  s.precision(6);
  s << std::fixed;
  s << "# " << comment << "\n# 68 landmarks, template frame (cm), dlib/iBUG order: x y z\n";
  for (const auto& p : pts) s << p.x() << " " << p.y() << " " << p.z() << "\n";
  writeFileAtomic(path, s.str());
}

std::vector<Eigen::Vector3d> landmarkVertices(const TriMesh& mesh, const std::vector<int>& indices,
                                              const std::string& what) {
  std::vector<Eigen::Vector3d> out;
  for (int i : indices) {
    if (i < 0 || size_t(i) >= mesh.n_vertices())
      throw Error(what + ": landmark vertex " + std::to_string(i) + " is not in the head mesh (" +
                  std::to_string(mesh.n_vertices()) + " vertices)");
    const auto& p = mesh.point(TriMesh::VertexHandle(i));
    out.emplace_back(p[0], p[1], p[2]);
  }
  return out;
}

TriMesh transformMesh(const TriMesh& mesh, const Pose& pose) {
  TriMesh out = mesh;
  for (auto vh : out.vertices()) {
    const auto& p = out.point(vh);
    const Eigen::Vector3d q = pose.apply(Eigen::Vector3d(p[0], p[1], p[2]));
    out.set_point(vh, TriMesh::Point(q.x(), q.y(), q.z()));
    if (out.has_vertex_normals()) {
      const auto& n = out.normal(vh);
      const Eigen::Vector3d m = pose.applyDirection(Eigen::Vector3d(n[0], n[1], n[2]));
      out.set_normal(vh, TriMesh::Normal(m.x(), m.y(), m.z()));
    }
  }
  if (out.has_face_normals())
    for (auto fh : out.faces()) {
      const auto& n = out.normal(fh);
      const Eigen::Vector3d m = pose.applyDirection(Eigen::Vector3d(n[0], n[1], n[2]));
      out.set_normal(fh, TriMesh::Normal(m.x(), m.y(), m.z()));
    }
  return out;
}

}  // namespace hairgraph
