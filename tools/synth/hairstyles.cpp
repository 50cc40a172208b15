// Procedural hairstyles: guide strands grown on the scalp under gravity with collisions
// against the head's signed distance, then many strands interpolated from them with
// clumping, waves/curls and per-strand variation.
#include "hairstyles.h"

#include <hairgraph/node.h>

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace hairgraph {

namespace {

constexpr int kIctLastHeadVertex = 11247;  // face [0, 9408] + head and neck [9409, 11247]
constexpr int kIctEyeBegin = 21451, kIctEyeEnd = 24590, kIctEyeVertices = 1570;  // left, right

float smoothstep(float e0, float e1, float x) {
  float t = std::clamp((x - e0) / (e1 - e0), 0.f, 1.f);
  return t * t * (3.f - 2.f * t);
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3f closestOnTriangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                  const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const float denom = 1.f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

float detail::Rng::normal() {
  float u1 = std::max(uniform(), 1e-7f), u2 = uniform();
  return std::sqrt(-2.f * std::log(u1)) * std::cos(6.2831853f * u2);
}

bool detail::onScalp(const Eigen::Vector3f& p) {
  // Azimuth about the vertical through the skull: 0 = front, 180 = back.
  const float phi = std::abs(std::atan2(p.x(), p.z() + 0.5f)) * 180.f / float(M_PI);
  // Hairline height by azimuth: forehead, temples, above the ears, behind them, nape.
  static const float kPhi[] = {0, 25, 45, 65, 85, 105, 125, 150, 180};
  static const float kY[] = {10.6f, 10.3f, 9.0f, 6.8f, 5.2f, 4.6f, 1.0f, -3.5f, -5.0f};
  float h = kY[8];
  for (int i = 0; i < 8; ++i)
    if (phi <= kPhi[i + 1]) {
      const float t = (phi - kPhi[i]) / (kPhi[i + 1] - kPhi[i]);
      h = kY[i] + t * (kY[i + 1] - kY[i]);
      break;
    }
  if (p.y() < h) return false;
  // Ears stick out beyond the skull below their top.
  if (std::abs(p.x()) > 8.3f && p.y() < 5.5f) return false;
  return true;
}

Eigen::Vector3f SynthHead::boundsMin() const {
  Eigen::Vector3f m = Eigen::Vector3f::Constant(1e30f);
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) m = m.cwiseMin(vertices[t[k]]);
  return m;
}
Eigen::Vector3f SynthHead::boundsMax() const {
  Eigen::Vector3f m = Eigen::Vector3f::Constant(-1e30f);
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) m = m.cwiseMax(vertices[t[k]]);
  return m;
}

SynthHead loadSynthHead(const std::string& obj_path, const std::string& landmarks_path,
                        bool ict_ranges) {
  std::ifstream in(obj_path);
  if (!in) throw Error("cannot open head mesh " + obj_path);
  SynthHead head;
  head.source = obj_path;
  std::vector<std::vector<int>> polys;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.size() < 2) continue;
    if (line[0] == 'v' && line[1] == ' ') {
      std::istringstream ss(line.substr(2));
      Eigen::Vector3f v;
      if (!(ss >> v.x() >> v.y() >> v.z()))
        throw Error(obj_path + ":" + std::to_string(line_no) + ": bad vertex");
      head.vertices.push_back(v);
    } else if (line[0] == 'f' && line[1] == ' ') {
      std::istringstream ss(line.substr(2));
      std::string tok;
      std::vector<int> poly;
      while (ss >> tok) {
        int idx = std::atoi(tok.c_str());
        if (idx < 0) idx = int(head.vertices.size()) + idx + 1;
        if (idx < 1 || idx > int(head.vertices.size()))
          throw Error(obj_path + ":" + std::to_string(line_no) + ": bad face index");
        poly.push_back(idx - 1);
      }
      if (poly.size() >= 3) polys.push_back(std::move(poly));
    }
  }
  if (head.vertices.empty() || polys.empty()) throw Error(obj_path + ": no mesh in file");
  const bool ict = ict_ranges && head.vertices.size() > size_t(kIctLastHeadVertex);
  for (const auto& poly : polys) {
    if (ict && *std::max_element(poly.begin(), poly.end()) > kIctLastHeadVertex) continue;
    for (size_t k = 1; k + 1 < poly.size(); ++k)
      head.triangles.emplace_back(poly[0], poly[k], poly[k + 1]);
  }
  if (ict && head.vertices.size() > size_t(kIctEyeEnd)) {
    // The eyeballs, so the face has eyes (ICT-FaceKit's vertex ranges).
    head.eye_begin = head.triangles.size();
    for (const auto& poly : polys) {
      const int lo = *std::min_element(poly.begin(), poly.end());
      const int hi = *std::max_element(poly.begin(), poly.end());
      if (lo < kIctEyeBegin || hi > kIctEyeEnd) continue;
      for (size_t k = 1; k + 1 < poly.size(); ++k)
        head.triangles.emplace_back(poly[0], poly[k], poly[k + 1]);
    }
    head.eye_end = head.triangles.size();
    for (int e = 0; e < 2; ++e) {
      Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
      for (int v = kIctEyeBegin + e * kIctEyeVertices; v < kIctEyeBegin + (e + 1) * kIctEyeVertices;
           ++v)
        lo = lo.cwiseMin(head.vertices[v]), hi = hi.cwiseMax(head.vertices[v]);
      // The cornea bulges forward: the centre of the ball is its x/y middle, z of the back.
      const float r = 0.5f * (hi.x() - lo.x());
      head.eye_centres.emplace_back(0.5f * (lo.x() + hi.x()), 0.5f * (lo.y() + hi.y()), lo.z() + r);
    }
  }
  // Area-weighted vertex normals.
  head.normals.assign(head.vertices.size(), Eigen::Vector3f::Zero());
  for (const auto& t : head.triangles) {
    const Eigen::Vector3f n = (head.vertices[t[1]] - head.vertices[t[0]])
                                  .cross(head.vertices[t[2]] - head.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) head.normals[t[k]] += n;
  }
  for (auto& n : head.normals)
    if (n.norm() > 0) n.normalize();
  const size_t scalp_candidates =
      head.eye_end > head.eye_begin ? head.eye_begin : head.triangles.size();
  for (size_t i = 0; i < scalp_candidates; ++i) {
    const auto& t = head.triangles[i];
    if (ict && std::min({t[0], t[1], t[2]}) < 9409) {
      // The face range holds the forehead and temples; only its temple part grows hair.
      const Eigen::Vector3f c =
          (head.vertices[t[0]] + head.vertices[t[1]] + head.vertices[t[2]]) / 3;
      if (c.z() > 4.5f && c.y() < 11.f) continue;
    }
    bool all = true;
    for (int k = 0; k < 3; ++k) all = all && detail::onScalp(head.vertices[t[k]]);
    if (all) head.scalp_triangles.push_back(int(i));
  }
  head.cloth_begin = head.triangles.size();
  if (!landmarks_path.empty()) {
    std::ifstream lm(landmarks_path);
    if (!lm) throw Error("cannot open landmark indices " + landmarks_path);
    int idx;
    while (lm >> idx) {
      if (idx < 0 || idx >= int(head.vertices.size()))
        throw Error(landmarks_path + ": landmark vertex " + std::to_string(idx) + " out of range");
      head.landmark_vertices.push_back(idx);
    }
    if (head.landmark_vertices.size() != 68)
      throw Error(landmarks_path + ": expected 68 vertex indices, got " +
                  std::to_string(head.landmark_vertices.size()));
  }
  return head;
}

void addTorso(SynthHead& head, float below_y, float depth) {
  // Boundary edges (used by one triangle), kept in their triangle's direction.
  std::map<std::pair<int, int>, int> count;
  for (size_t i = 0; i < head.cloth_begin; ++i)
    for (int k = 0; k < 3; ++k) {
      const int a = head.triangles[i][k], b = head.triangles[i][(k + 1) % 3];
      ++count[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<std::pair<int, int>> edges;
  for (size_t i = 0; i < head.cloth_begin; ++i)
    for (int k = 0; k < 3; ++k) {
      const int a = head.triangles[i][k], b = head.triangles[i][(k + 1) % 3];
      if (count[{std::min(a, b), std::max(a, b)}] == 1 && head.vertices[a].y() < below_y &&
          head.vertices[b].y() < below_y)
        edges.emplace_back(a, b);
    }
  if (edges.empty()) return;
  float ymin = 1e30f;
  for (const auto& e : edges)
    ymin = std::min({ymin, head.vertices[e.first].y(), head.vertices[e.second].y()});
  std::map<int, int> copy;
  auto lower = [&](int v) {
    auto it = copy.find(v);
    if (it != copy.end()) return it->second;
    const Eigen::Vector3f p = head.vertices[v];
    head.vertices.emplace_back(p.x(), ymin - depth, p.z());
    head.normals.push_back(head.normals[v]);
    return copy[v] = int(head.vertices.size()) - 1;
  };
  for (const auto& [a, b] : edges) {
    const int a2 = lower(a), b2 = lower(b);
    head.triangles.emplace_back(b, a, a2);
    head.triangles.emplace_back(b, a2, b2);
  }
  // Normals of the new vertices from the new faces.
  for (const auto& [v, c] : copy) head.normals[c] = Eigen::Vector3f::Zero();
  for (size_t i = head.cloth_begin; i < head.triangles.size(); ++i) {
    const auto& t = head.triangles[i];
    const Eigen::Vector3f n = (head.vertices[t[1]] - head.vertices[t[0]])
                                  .cross(head.vertices[t[2]] - head.vertices[t[0]]);
    for (int k = 0; k < 3; ++k)
      if (t[k] >= int(head.vertices.size()) - int(copy.size())) head.normals[t[k]] += n;
  }
  for (const auto& [v, c] : copy)
    if (head.normals[c].norm() > 0) head.normals[c].normalize();
}

// ---------------------------------------------------------------------------------------
// Signed distance grid.

struct HeadDistance::Impl {
  Eigen::Vector3f origin;
  float voxel = 0.25f, band = 4.f;
  int nx = 0, ny = 0, nz = 0;
  std::vector<float> d;
  float at(int i, int j, int k) const {
    i = std::clamp(i, 0, nx - 1), j = std::clamp(j, 0, ny - 1), k = std::clamp(k, 0, nz - 1);
    return d[(size_t(k) * ny + j) * nx + i];
  }
};

namespace {
struct ClosestQuery {
  const SynthHead* head;
  Eigen::Vector3f p;
  float best2;
  float sign;
};

bool closestCallback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<ClosestQuery*>(args->userPtr);
  const auto& t = q->head->triangles[args->primID];
  const auto& a = q->head->vertices[t[0]];
  const auto& b = q->head->vertices[t[1]];
  const auto& c = q->head->vertices[t[2]];
  const Eigen::Vector3f x = closestOnTriangle(q->p, a, b, c);
  const float d2 = (x - q->p).squaredNorm();
  if (d2 < q->best2) {
    q->best2 = d2;
    const Eigen::Vector3f n = (b - a).cross(c - a);
    q->sign = (q->p - x).dot(n) >= 0 ? 1.f : -1.f;
    args->query->radius = std::sqrt(d2);
    return true;
  }
  return false;
}
}  // namespace

HeadDistance::HeadDistance(const SynthHead& head, float voxel, float band)
    : impl_(std::make_unique<Impl>()) {
  Impl& g = *impl_;
  g.voxel = voxel;
  g.band = band;
  const Eigen::Vector3f lo = head.boundsMin() - Eigen::Vector3f::Constant(band);
  const Eigen::Vector3f hi = head.boundsMax() + Eigen::Vector3f::Constant(band);
  g.origin = lo;
  g.nx = int(std::ceil((hi.x() - lo.x()) / voxel)) + 1;
  g.ny = int(std::ceil((hi.y() - lo.y()) / voxel)) + 1;
  g.nz = int(std::ceil((hi.z() - lo.z()) / voxel)) + 1;
  g.d.assign(size_t(g.nx) * g.ny * g.nz, band);

  RTCDevice dev = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(dev);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), head.vertices.size()));
  for (size_t i = 0; i < head.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = head.vertices[i][k];
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                            RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                            head.triangles.size()));
  for (size_t i = 0; i < head.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = unsigned(head.triangles[i][k]);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);

  tbb::parallel_for(0, g.nz, [&](int k) {
    RTCPointQueryContext ctx;
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        ClosestQuery q{&head, g.origin + voxel * Eigen::Vector3f(float(i), float(j), float(k)),
                       band * band, 1.f};
        RTCPointQuery pq;
        pq.x = q.p.x(), pq.y = q.p.y(), pq.z = q.p.z();
        pq.radius = band;
        pq.time = 0.f;
        rtcInitPointQueryContext(&ctx);
        rtcPointQuery(scene, &pq, &ctx, closestCallback, &q);
        g.d[(size_t(k) * g.ny + j) * g.nx + i] = q.sign * std::min(std::sqrt(q.best2), band);
      }
  });
  rtcReleaseScene(scene);
  rtcReleaseDevice(dev);
}

HeadDistance::~HeadDistance() = default;

float HeadDistance::distance(const Eigen::Vector3f& p) const {
  const Impl& g = *impl_;
  const Eigen::Vector3f u = (p - g.origin) / g.voxel;
  if (u.x() < 0 || u.y() < 0 || u.z() < 0 || u.x() > g.nx - 1 || u.y() > g.ny - 1 ||
      u.z() > g.nz - 1)
    return g.band;
  const int i = int(u.x()), j = int(u.y()), k = int(u.z());
  const float fx = u.x() - i, fy = u.y() - j, fz = u.z() - k;
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float c00 = lerp(g.at(i, j, k), g.at(i + 1, j, k), fx);
  const float c10 = lerp(g.at(i, j + 1, k), g.at(i + 1, j + 1, k), fx);
  const float c01 = lerp(g.at(i, j, k + 1), g.at(i + 1, j, k + 1), fx);
  const float c11 = lerp(g.at(i, j + 1, k + 1), g.at(i + 1, j + 1, k + 1), fx);
  return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
}

Eigen::Vector3f HeadDistance::gradient(const Eigen::Vector3f& p) const {
  const float h = impl_->voxel * 0.5f;
  Eigen::Vector3f g(
      distance(p + Eigen::Vector3f(h, 0, 0)) - distance(p - Eigen::Vector3f(h, 0, 0)),
      distance(p + Eigen::Vector3f(0, h, 0)) - distance(p - Eigen::Vector3f(0, h, 0)),
      distance(p + Eigen::Vector3f(0, 0, h)) - distance(p - Eigen::Vector3f(0, 0, h)));
  const float n = g.norm();
  if (n < 1e-6f) {
    Eigen::Vector3f r = p - Eigen::Vector3f(0, 3, 0);
    return r.norm() > 0 ? Eigen::Vector3f(r.normalized()) : Eigen::Vector3f(0, 1, 0);
  }
  return g / n;
}

// ---------------------------------------------------------------------------------------
// Styles.

std::vector<std::string> hairStyleNames() { return {"short", "bob", "long", "wavy", "curly"}; }

HairStyle hairStyleByName(const std::string& name) {
  HairStyle s;
  s.name = name;
  if (name == "bob") {
    s.length = 30.f;
    s.cut_y = -6.5f;
    s.cut_slope_z = -0.12f;
    s.colour = {0.14f, 0.07f, 0.035f};
  } else if (name == "short") {
    s.length = 6.f;
    s.length_jitter = 0.2f;
    s.gravity = 0.3f;
    s.lift = 0.15f;
    s.volume = 0.6f;
    s.parting_x = 3.f;
    s.back_comb = 0.9f;
    s.clump = 0.35f;
    s.frizz = 0.04f;
    s.colour = {0.07f, 0.045f, 0.03f};
    s.step = 0.3f;
    s.strands = 45000;
  } else if (name == "long") {
    s.length = 42.f;
    s.length_jitter = 0.08f;
    s.gravity = 0.4f;
    s.parting_x = 0.f;
    s.volume = 1.4f;
    s.clump = 0.55f;
    s.colour = {0.22f, 0.13f, 0.065f};
    s.frizz = 0.02f;
    s.step = 0.5f;
    s.strands = 50000;
  } else if (name == "wavy") {
    s.length = 34.f;
    s.length_jitter = 0.1f;
    s.gravity = 0.35f;
    s.parting_x = -2.f;
    s.volume = 1.8f;
    s.wave_amp = 0.75f;
    s.wave_len = 7.f;
    s.clump = 0.7f;
    s.colour = {0.20f, 0.11f, 0.05f};
    s.step = 0.3f;
    s.strands = 36000;
  } else if (name == "curly") {
    s.length = 24.f;
    s.length_jitter = 0.15f;
    s.gravity = 0.22f;
    s.lift = 0.6f;
    s.parting_x = 1.f;
    s.volume = 2.8f;
    s.wave_amp = 0.6f;
    s.wave_len = 2.2f;
    s.helix = true;
    s.clump = 0.8f;
    s.frizz = 0.06f;
    s.colour = {0.06f, 0.035f, 0.02f};
    s.step = 0.2f;
    s.strands = 26000;
  } else {
    throw Error("unknown hairstyle '" + name + "' (short, bob, long, wavy, curly)");
  }
  return s;
}

namespace {

struct Root {
  Eigen::Vector3f p, n;
};

std::vector<Root> sampleRoots(const SynthHead& head, int count, detail::Rng& rng) {
  std::vector<double> cdf;
  double total = 0;
  for (int ti : head.scalp_triangles) {
    const auto& t = head.triangles[ti];
    total += 0.5 * (head.vertices[t[1]] - head.vertices[t[0]])
                       .cross(head.vertices[t[2]] - head.vertices[t[0]])
                       .norm();
    cdf.push_back(total);
  }
  if (cdf.empty()) throw Error("the head " + head.source + " has no scalp triangles");
  std::vector<Root> roots(count);
  for (auto& r : roots) {
    const double x = rng.uniform() * total;
    const size_t k =
        std::min(size_t(std::lower_bound(cdf.begin(), cdf.end(), x) - cdf.begin()), cdf.size() - 1);
    const auto& t = head.triangles[head.scalp_triangles[k]];
    float a = rng.uniform(), b = rng.uniform();
    if (a + b > 1) a = 1 - a, b = 1 - b;
    r.p = head.vertices[t[0]] * (1 - a - b) + head.vertices[t[1]] * a + head.vertices[t[2]] * b;
    r.n = (head.normals[t[0]] * (1 - a - b) + head.normals[t[1]] * a + head.normals[t[2]] * b)
              .normalized();
  }
  return roots;
}

constexpr float kBrim = 7.0f, kCheek = 7.7f;  // the face box (template cm)

// Keeps a hair point outside the head (by `offset`) and outside the face's column.
void collide(const HeadDistance& sdf, Eigen::Vector3f& p, Eigen::Vector3f* dir, float offset,
             bool keep_face_clear) {
  const float d = sdf.distance(p);
  if (d < offset) {
    const Eigen::Vector3f g = sdf.gradient(p);
    p += (offset - d) * g;
    if (dir) {
      const float dn = dir->dot(g);
      if (dn < 0) *dir = (*dir - dn * g).normalized();
    }
  }
  if (keep_face_clear && p.z() > 1.5f && p.y() < kBrim && p.y() > -15.f &&
      std::abs(p.x()) < kCheek) {
    // Below the brows hair falls beside the cheeks, never over the face.
    const float sx = p.x() >= 0 ? 1.f : -1.f;
    p.x() = sx * kCheek;
    if (dir && dir->x() * sx < 0) {
      dir->x() = 0;
      if (dir->norm() < 1e-4f) *dir = Eigen::Vector3f(0, -1, 0);
      dir->normalize();
    }
  }
}

float cutHeight(const HairStyle& s, const Eigen::Vector3f& p) {
  return s.cut_y + s.cut_slope_z * p.z();
}

// Grows one guide from its root; returns points spaced `step`.
std::vector<Eigen::Vector3f> growGuide(const HairStyle& s, const HeadDistance& sdf,
                                       const Root& root, float length, float max_offset) {
  // The combing direction: away from the parting on the top, back from the forehead,
  // down everywhere.
  const Eigen::Vector3f& p0 = root.p;
  const float side = p0.x() >= s.parting_x ? 1.f : -1.f;
  const float top = smoothstep(6.f, 11.f, p0.y()) * smoothstep(-7.f, -1.f, p0.z());
  const float front = smoothstep(4.f, 8.f, p0.z());  // the hairline: combed back, not across
  Eigen::Vector3f flow = Eigen::Vector3f(side, 0, 0) * (0.4f + 1.2f * top) * (1.f - 0.6f * front) +
                         Eigen::Vector3f(0, -1, 0) * 0.5f +
                         Eigen::Vector3f(0, 0, -1) * s.back_comb * smoothstep(1.f, 7.f, p0.z());
  flow -= flow.dot(root.n) * root.n;
  if (flow.norm() < 1e-4f) flow = Eigen::Vector3f(0, -1, 0) - root.n * (-root.n.y());
  flow.normalize();
  Eigen::Vector3f dir = (s.lift * root.n + flow).normalized();
  std::vector<Eigen::Vector3f> pts{p0};
  Eigen::Vector3f p = p0;
  const float h = s.step;
  const bool face_clear = s.face_clear;
  for (float arc = h; arc <= length + 1e-4f; arc += h) {
    const float g = s.gravity * h * smoothstep(0.f, 5.f, arc) + 0.02f * h;
    dir = (dir + Eigen::Vector3f(0, -g, 0)).normalized();
    Eigen::Vector3f q = p + dir * h;
    collide(sdf, q, &dir, std::min(max_offset, 0.05f + 0.2f * arc), face_clear);
    // Keep the segment length after collision corrections.
    Eigen::Vector3f seg = q - p;
    if (seg.norm() > 1e-5f) q = p + seg.normalized() * h;
    if (q.y() < cutHeight(s, q)) {
      // End exactly on the cut.
      const float py = p.y() - cutHeight(s, p), qy = q.y() - cutHeight(s, q);
      const float t = py / std::max(py - qy, 1e-5f);
      pts.push_back(p + (q - p) * std::clamp(t, 0.f, 1.f));
      break;
    }
    dir = (q - p).normalized();
    p = q;
    pts.push_back(p);
  }
  return pts;
}

}  // namespace

Strands growHairstyle(const SynthHead& head, const HeadDistance& sdf, const HairStyle& s,
                      uint64_t seed, std::vector<Eigen::Vector3f>* per_strand_colour) {
  detail::Rng rng(seed ^ 0x5a17u);
  const std::vector<Root> groots = sampleRoots(head, s.guides, rng);
  std::vector<float> glen(groots.size()), goff(groots.size());
  for (size_t i = 0; i < groots.size(); ++i) {
    glen[i] = s.length * std::max(0.3f, 1.f + s.length_jitter * rng.normal());
    goff[i] = s.volume * rng.uniform(0.25f, 1.f);
  }
  std::vector<std::vector<Eigen::Vector3f>> guides(groots.size());
  tbb::parallel_for(size_t(0), groots.size(),
                    [&](size_t i) { guides[i] = growGuide(s, sdf, groots[i], glen[i], goff[i]); });

  const std::vector<Root> roots = sampleRoots(head, s.strands, rng);
  struct Params {
    int g[3];
    float w[3];
    float len_scale, phase, colour, clump, frizz_phase[3];
  };
  std::vector<Params> par(roots.size());
  for (size_t i = 0; i < roots.size(); ++i) {
    Params& pr = par[i];
    float best[3] = {1e30f, 1e30f, 1e30f};
    int bi[3] = {0, 0, 0};
    for (size_t j = 0; j < groots.size(); ++j) {
      const float d = (groots[j].p - roots[i].p).squaredNorm();
      if (d < best[2]) {
        int k = 2;
        while (k > 0 && d < best[k - 1]) {
          best[k] = best[k - 1], bi[k] = bi[k - 1];
          --k;
        }
        best[k] = d, bi[k] = int(j);
      }
    }
    float wsum = 0;
    for (int k = 0; k < 3; ++k) {
      pr.g[k] = bi[k];
      pr.w[k] = 1.f / (std::sqrt(best[k]) + 0.05f);
      // Guides across the parting do not blend.
      const bool same_side =
          (groots[bi[k]].p.x() >= s.parting_x) == (roots[i].p.x() >= s.parting_x);
      if (!same_side && k > 0) pr.w[k] = 0;
      wsum += pr.w[k];
    }
    for (float& w : pr.w) w /= wsum;
    pr.len_scale = std::clamp(1.f + 0.5f * s.length_jitter * rng.normal(), 0.6f, 1.2f);
    pr.phase = rng.uniform(-0.6f, 0.6f);
    pr.colour = std::max(0.3f, 1.f + 0.6f * s.colour_jitter * rng.normal());
    pr.clump = s.clump * rng.uniform(0.5f, 1.f);
    for (float& f : pr.frizz_phase) f = rng.uniform(0.f, 6.2831853f);
  }

  std::vector<std::vector<Eigen::Vector3f>> out(roots.size());
  const bool cut = s.cut_y > -1e8f;
  tbb::parallel_for(size_t(0), roots.size(), [&](size_t i) {
    const Params& pr = par[i];
    const auto& g0 = guides[pr.g[0]];
    size_t n = g0.size();
    if (!cut)
      n = std::max<size_t>(2, size_t(std::lround(float(n) * pr.len_scale)));
    else
      n = std::max<size_t>(2, n - std::min<size_t>(n - 2, size_t(3.f * std::abs(pr.phase))));
    auto guidePoint = [&](int k, size_t j) {
      const auto& g = guides[pr.g[k]];
      if (j < g.size()) return g[j];
      const Eigen::Vector3f last = g.back();
      const Eigen::Vector3f d = g.size() > 1 ? Eigen::Vector3f(g.back() - g[g.size() - 2])
                                             : Eigen::Vector3f(0, -s.step, 0);
      return Eigen::Vector3f(last + d * float(j - g.size() + 1));
    };
    std::vector<Eigen::Vector3f> pts(n);
    for (size_t j = 0; j < n; ++j) {
      Eigen::Vector3f blended = Eigen::Vector3f::Zero();
      for (int k = 0; k < 3; ++k)
        blended += pr.w[k] * (guidePoint(k, j) - groots[pr.g[k]].p + roots[i].p);
      const float t = float(j) / float(std::max<size_t>(1, n - 1));
      const float c = pr.clump * t * t;
      pts[j] = blended * (1 - c) + guidePoint(0, j) * c;
    }
    // Waves / curls and frizz, in a frame (tangent, outward, sideways) along the strand.
    // Neighbouring clumps wave nearly in phase (set by where they grow), strands a little off.
    const Eigen::Vector3f& gr = groots[pr.g[0]].p;
    const float phase0 = 0.5f * gr.y() + 0.25f * std::sin(float(pr.g[0]) * 2.399963f) +
                         (s.helix ? 1.5f : 0.25f) * pr.phase;
    std::vector<Eigen::Vector3f> base = pts;
    float arc = 0;
    // The frame starts at the scalp normal and is parallel-transported along the strand,
    // so it never flips where the distance field is flat.
    Eigen::Vector3f out_dir = roots[i].n;
    for (size_t j = 1; j < n; ++j) {
      arc += (base[j] - base[j - 1]).norm();
      const Eigen::Vector3f tan = (base[j] - base[j - 1]).normalized();
      out_dir = (out_dir - out_dir.dot(tan) * tan);
      if (out_dir.norm() < 1e-4f) out_dir = tan.unitOrthogonal();
      out_dir.normalize();
      const Eigen::Vector3f side = tan.cross(out_dir);
      const float ramp = smoothstep(0.f, 4.f, arc);
      Eigen::Vector3f disp = Eigen::Vector3f::Zero();
      if (s.wave_amp > 0) {
        const float a = s.wave_amp * ramp;
        const float ph = 6.2831853f * arc / s.wave_len + phase0;
        if (s.helix)
          disp += a * (std::cos(ph) * out_dir + std::sin(ph) * side);
        else
          disp += a * std::sin(ph) * (0.65f * side + 0.35f * out_dir);
      }
      const float fr = s.frizz * (0.3f + arc * 0.06f);
      disp += fr * (std::sin(arc * 0.9f + pr.frizz_phase[0]) * out_dir +
                    std::sin(arc * 1.3f + pr.frizz_phase[1]) * side +
                    0.3f * std::sin(arc * 3.1f + pr.frizz_phase[2]) * side);
      pts[j] = base[j] + disp;
      collide(sdf, pts[j], nullptr, 0.03f, s.face_clear);
    }
    if (cut) {
      // A blunt cut, a little uneven strand to strand.
      const float jitter = 0.25f * pr.phase;
      for (size_t j = 1; j < pts.size(); ++j) {
        const float qy = pts[j].y() - cutHeight(s, pts[j]) - jitter;
        if (qy < 0) {
          const float py = pts[j - 1].y() - cutHeight(s, pts[j - 1]) - jitter;
          const float t = py > 0 ? py / (py - qy) : 0.f;
          pts[j] = pts[j - 1] + (pts[j] - pts[j - 1]) * t;
          pts.resize(std::max<size_t>(j + 1, 2));
          break;
        }
      }
    }
    out[i] = std::move(pts);
  });

  Strands strands;
  for (auto& o : out) strands.add(o);
  if (per_strand_colour) {
    per_strand_colour->resize(roots.size());
    for (size_t i = 0; i < roots.size(); ++i) {
      // Brightness and a little warmth vary per strand.
      // Clumps share a tone (as hair that grew and was washed together), strands vary a bit.
      detail::Rng crng(uint64_t(par[i].g[0]) * 7717 + seed);
      const float b = par[i].colour * std::max(0.5f, 1.f + 0.18f * crng.normal());
      const float warm = 1.f + 0.08f * (par[i].phase);
      (*per_strand_colour)[i] =
          Eigen::Vector3f(s.colour.x() * b * warm, s.colour.y() * b, s.colour.z() * b / warm);
    }
  }
  return strands;
}

}  // namespace hairgraph
