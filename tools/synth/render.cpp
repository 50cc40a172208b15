// Embree ray casting of head triangles and round linear hair curves, with per-pixel
// supersampling; the truth (mask, orientation) comes from the same primary rays.
#include "render.h"

#include <hairgraph/node.h>

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>

namespace hairgraph {

namespace {

constexpr unsigned kHeadGeom = 0, kHairGeom = 1;
constexpr int kMaxShadowCount = 24;

uint64_t hash64(uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ull;
  x ^= x >> 33;
  return x;
}
float hashUniform(uint64_t a, uint64_t b, uint64_t c) {
  return float(hash64(a * 0x9E3779B97F4A7C15ull ^ hash64(b + 0x632BE59BD9B4E019ull) ^
                      hash64(c * 31 + 7)) >>
               40) *
         (1.0f / 16777216.0f);
}

// Smooth value noise for the textured wall.
float valueNoise(float x, float y, uint64_t seed) {
  const int xi = int(std::floor(x)), yi = int(std::floor(y));
  const float fx = x - xi, fy = y - yi;
  auto h = [&](int i, int j) {
    return hashUniform(uint64_t(uint32_t(i)), uint64_t(uint32_t(j)), seed);
  };
  const float sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
  const float a = h(xi, yi) + (h(xi + 1, yi) - h(xi, yi)) * sx;
  const float b = h(xi, yi + 1) + (h(xi + 1, yi + 1) - h(xi, yi + 1)) * sx;
  return a + (b - a) * sy;
}

float toSrgb(float v) {
  v = std::max(0.f, v);
  // A gentle filmic shoulder so highlights do not clip hard.
  v = v / (1.f + 0.15f * v);
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
}

struct ShadowContext {
  RTCIntersectContext ctx;  // must be first: Embree hands us this pointer back
  int count = 0;
};

void countHairFilter(const RTCFilterFunctionNArguments* args) {
  auto* sc = reinterpret_cast<ShadowContext*>(args->context);
  if (RTCHitN_geomID(args->hit, args->N, 0) != kHairGeom) return;  // the head blocks
  if (sc->count < kMaxShadowCount) {
    ++sc->count;
    args->valid[0] = 0;  // keep going: count the next crossing
  }
}

}  // namespace

Eigen::Vector2d ViewGeometry::project(const Eigen::Vector3d& p) const {
  if (perspective_distance <= 0) return camera.project(p);
  const double D = perspective_distance;
  const double depth = D - p.dot(camera.towardCamera());
  const double f = D / std::max(depth, 1e-6);
  return {camera.cx + camera.scale * f * p.dot(camera.right()),
          camera.cy - camera.scale * f * p.dot(camera.up())};
}

void ViewGeometry::ray(double col, double row, Eigen::Vector3d& origin,
                       Eigen::Vector3d& dir) const {
  const Eigen::Vector3d r = camera.right(), u = camera.up(), f = camera.towardCamera();
  const Eigen::Vector3d q =
      ((col - camera.cx) / camera.scale) * r + ((camera.cy - row) / camera.scale) * u;
  if (perspective_distance <= 0) {
    origin = q + 4000.0 * f;  // near enough for float precision at the hit
    dir = -f;
  } else {
    origin = perspective_distance * f;
    dir = (q - origin).normalized();
  }
}

double ViewGeometry::orientation(const Eigen::Vector3d& p, const Eigen::Vector3d& t) const {
  const Eigen::Vector2d a = project(p), b = project(p + 1e-3 * t.normalized());
  const Eigen::Vector2d d = b - a;
  double th = std::atan2(-d.y(), d.x());
  if (th < 0) th += M_PI;
  if (th >= M_PI) th -= M_PI;
  return th;
}

struct HairRenderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Eigen::Vector3f> head_v, head_n;
  std::vector<Eigen::Vector3i> head_t;
  std::vector<Eigen::Vector4f> hair_v;   // x y z radius
  std::vector<uint32_t> seg_strand;      // segment -> strand
  std::vector<uint32_t> seg_first;       // segment -> first vertex
  std::vector<float> seg_t;              // segment -> position along its strand (0 root, 1 tip)
  std::vector<Eigen::Vector3f> colours;  // per strand
  Eigen::Vector3f centre;
  size_t cloth_begin = 0;
  size_t eye_begin = 0, eye_end = 0;
  std::vector<Eigen::Vector3f> eye_centres;
  Eigen::Vector3f gaze{0, 0, 1};
  std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> marks;
  float mark_radius = 0;
  Eigen::Vector3f mark_colour = Eigen::Vector3f::Zero();
  Eigen::Vector3f mark_lo, mark_hi;
};

void HairRenderer::setSkinMarks(
    const std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>>& segments, float radius,
    const Eigen::Vector3f& colour) {
  Impl& m = *impl_;
  m.marks = segments;
  m.mark_radius = radius;
  m.mark_colour = colour;
  m.mark_lo = Eigen::Vector3f::Constant(1e30f), m.mark_hi = -m.mark_lo;
  for (const auto& [a, b] : segments) {
    m.mark_lo = m.mark_lo.cwiseMin(a).cwiseMin(b);
    m.mark_hi = m.mark_hi.cwiseMax(a).cwiseMax(b);
  }
  m.mark_lo -= Eigen::Vector3f::Constant(radius);
  m.mark_hi += Eigen::Vector3f::Constant(radius);
}

void HairRenderer::setEyes(size_t begin, size_t end, const std::vector<Eigen::Vector3f>& centres,
                           const Eigen::Vector3f& gaze) {
  impl_->eye_begin = begin;
  impl_->eye_end = end;
  impl_->eye_centres = centres;
  impl_->gaze = gaze.normalized();
}

HairRenderer::HairRenderer(const std::vector<Eigen::Vector3f>& hv,
                           const std::vector<Eigen::Vector3i>& ht, const Strands& strands,
                           const std::vector<Eigen::Vector3f>& colours, float radius,
                           const Eigen::Vector3f& centre, size_t cloth_begin)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.cloth_begin = std::min(cloth_begin, ht.size());
  m.centre = centre;
  m.head_v = hv;
  m.head_t = ht;
  m.head_n.assign(hv.size(), Eigen::Vector3f::Zero());
  for (const auto& t : ht) {
    const Eigen::Vector3f n = (hv[t[1]] - hv[t[0]]).cross(hv[t[2]] - hv[t[0]]);
    for (int k = 0; k < 3; ++k) m.head_n[t[k]] += n;
  }
  for (auto& n : m.head_n)
    if (n.norm() > 0) n.normalize();
  m.colours = colours;
  if (m.colours.size() != strands.count())
    m.colours.assign(strands.count(), Eigen::Vector3f(0.14f, 0.07f, 0.035f));

  m.device = rtcNewDevice(nullptr);
  if (!m.device) throw Error("Embree: cannot create a device");
  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_MEDIUM);

  // Head triangles.
  if (!ht.empty()) {
    RTCGeometry g = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), hv.size()));
    for (size_t i = 0; i < hv.size(); ++i)
      for (int k = 0; k < 3; ++k) vb[3 * i + k] = hv[i][k];
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), ht.size()));
    for (size_t i = 0; i < ht.size(); ++i)
      for (int k = 0; k < 3; ++k) ib[3 * i + k] = unsigned(ht[i][k]);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(m.scene, g, kHeadGeom);
    rtcReleaseGeometry(g);
  }

  // Hair: round linear curves, thinning toward the tip.
  for (size_t s = 0; s < strands.count(); ++s) {
    const size_t n = strands.size(s);
    if (n < 2) continue;
    const Eigen::Vector3f* p = strands.strand(s);
    const uint32_t first = uint32_t(m.hair_v.size());
    for (size_t j = 0; j < n; ++j) {
      const float t = float(j) / float(n - 1);
      m.hair_v.emplace_back(p[j].x(), p[j].y(), p[j].z(), radius * (1.f - 0.6f * t * t));
    }
    for (size_t j = 0; j + 1 < n; ++j) {
      m.seg_first.push_back(first + uint32_t(j));
      m.seg_strand.push_back(uint32_t(s));
      m.seg_t.push_back(float(j) / float(n - 1));
    }
  }
  if (!m.seg_first.empty()) {
    RTCGeometry c = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE);
    rtcSetSharedGeometryBuffer(c, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, m.hair_v.data(), 0,
                               sizeof(Eigen::Vector4f), m.hair_v.size());
    rtcSetSharedGeometryBuffer(c, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, m.seg_first.data(), 0,
                               sizeof(uint32_t), m.seg_first.size());
    rtcCommitGeometry(c);
    rtcAttachGeometryByID(m.scene, c, kHairGeom);
    rtcReleaseGeometry(c);
  }
  rtcCommitScene(m.scene);
}

HairRenderer::~HairRenderer() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

bool HairRenderer::visible(const ViewGeometry& view, const Eigen::Vector3d& p,
                           double tolerance) const {
  const Eigen::Vector2d px = view.project(p);
  Eigen::Vector3d o, d;
  view.ray(px.x(), px.y(), o, d);
  const double t_point = (p - o).dot(d);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh{};
  rh.ray.org_x = float(o.x()), rh.ray.org_y = float(o.y()), rh.ray.org_z = float(o.z());
  rh.ray.dir_x = float(d.x()), rh.ray.dir_y = float(d.y()), rh.ray.dir_z = float(d.z());
  rh.ray.tnear = 0.f;
  rh.ray.tfar = float(t_point + 10 * tolerance);
  rh.ray.mask = 0xFFFFFFFF;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return true;
  return rh.ray.tfar >= t_point - tolerance;
}

RenderResult HairRenderer::render(const ViewGeometry& view, const RenderSettings& st,
                                  const std::function<void(int, int)>& progress) const {
  const Impl& m = *impl_;
  const int W = view.camera.width, H = view.camera.height;
  if (W <= 0 || H <= 0) throw Error("render: camera " + view.camera.view + " has no image size");
  RenderResult res;
  res.image.create(H, W, CV_8UC3);
  res.mask.create(H, W, CV_8UC1);
  res.angle.create(H, W, CV_32F);
  res.coverage.create(H, W, CV_32F);

  const Eigen::Vector3f R = view.camera.right().cast<float>(), U = view.camera.up().cast<float>(),
                        F = view.camera.towardCamera().cast<float>();
  // Key light above-left of the camera, a softer fill from the other side, ambient sky.
  const Eigen::Vector3f L = (0.45f * R + 0.75f * U + 0.75f * F).normalized();
  const Eigen::Vector3f L2 = (-0.7f * R + 0.1f * U + 0.7f * F).normalized();
  const int ss = std::max(1, st.supersample);
  const float inv_n = 1.f / float(ss * ss);
  std::atomic<int> rows_done{0};

  auto shadow = [&](const Eigen::Vector3f& p, const Eigen::Vector3f& dir, float bias) {
    ShadowContext sc;
    rtcInitIntersectContext(&sc.ctx);
    sc.ctx.filter = countHairFilter;
    RTCRay ray{};
    ray.org_x = p.x() + dir.x() * bias, ray.org_y = p.y() + dir.y() * bias,
    ray.org_z = p.z() + dir.z() * bias;
    ray.dir_x = dir.x(), ray.dir_y = dir.y(), ray.dir_z = dir.z();
    ray.tnear = 0.f;
    ray.tfar = 1e7f;
    ray.mask = 0xFFFFFFFF;
    ray.flags = 0;
    rtcOccluded1(m.scene, &sc.ctx, &ray);
    const bool blocked = ray.tfar < 0;
    if (blocked && sc.count < kMaxShadowCount) return 0.f;  // the head
    return std::exp(-0.2f * float(sc.count));
  };

  tbb::parallel_for(0, H, [&](int row) {
    RTCIntersectContext ctx;
    for (int col = 0; col < W; ++col) {
      Eigen::Vector3f acc = Eigen::Vector3f::Zero();
      int hair = 0;
      double c2 = 0, s2 = 0;
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          const uint64_t pix = uint64_t(row) * uint64_t(W) + uint64_t(col);
          const uint64_t sid = uint64_t(sy * ss + sx);
          const double jx = (sx + hashUniform(pix, sid, st.seed)) / ss;
          const double jy = (sy + hashUniform(pix, sid + 101, st.seed)) / ss;
          Eigen::Vector3d o, d;
          view.ray(col + jx, row + jy, o, d);
          rtcInitIntersectContext(&ctx);
          RTCRayHit rh{};
          rh.ray.org_x = float(o.x()), rh.ray.org_y = float(o.y()), rh.ray.org_z = float(o.z());
          rh.ray.dir_x = float(d.x()), rh.ray.dir_y = float(d.y()), rh.ray.dir_z = float(d.z());
          rh.ray.tnear = 0.f;
          rh.ray.tfar = 1e8f;
          rh.ray.mask = 0xFFFFFFFF;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(m.scene, &ctx, &rh);
          const Eigen::Vector3f dir = d.cast<float>();
          const Eigen::Vector3f V = -dir;
          if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
            // Wall: a soft vertical gradient and vignette, optionally mottled.
            const float fy = float(row + jy) / float(H), fx = float(col + jx) / float(W);
            float k = 1.05f - 0.25f * fy -
                      0.35f * ((fx - 0.5f) * (fx - 0.5f) + (fy - 0.45f) * (fy - 0.45f));
            Eigen::Vector3f c = st.background * k;
            if (st.textured_background) {
              const float n1 = valueNoise(fx * 9.f, fy * 12.f, st.seed + 11);
              const float n2 = valueNoise(fx * 40.f, fy * 53.f, st.seed + 12);
              c = c.cwiseProduct(
                      Eigen::Vector3f(0.75f + 0.5f * n1, 0.78f + 0.45f * n1, 0.85f + 0.3f * n1)) *
                  (0.9f + 0.2f * n2);
            }
            acc += c;
            continue;
          }
          const Eigen::Vector3f P = o.cast<float>() + rh.ray.tfar * dir;
          if (rh.hit.geomID == kHairGeom) {
            const uint32_t seg = rh.hit.primID;
            const Eigen::Vector4f& a = m.hair_v[m.seg_first[seg]];
            const Eigen::Vector4f& b = m.hair_v[m.seg_first[seg] + 1];
            Eigen::Vector3f T = (b.head<3>() - a.head<3>());
            if (T.norm() < 1e-9f) T = U;
            T.normalize();
            const uint32_t strand = m.seg_strand[seg];
            const float along = m.seg_t[seg];
            ++hair;
            const double th = view.orientation(P.cast<double>(), T.cast<double>());
            c2 += std::cos(2 * th), s2 += std::sin(2 * th);

            // Kajiya-Kay with two highlights shifted along the outward normal (Marschner's
            // R and TRT lobes, as in Scheuermann's hair shader).
            Eigen::Vector3f N = (P - m.centre);
            N = (N - N.dot(T) * T);
            N = N.norm() > 1e-6f ? Eigen::Vector3f(N.normalized()) : V;
            const Eigen::Vector3f Hh = (L + V).normalized();
            const Eigen::Vector3f T1 = (T + 0.10f * N).normalized(),
                                  T2 = (T - 0.18f * N).normalized();
            auto kk = [](const Eigen::Vector3f& t, const Eigen::Vector3f& h, float e) {
              const float c = t.dot(h);
              return std::pow(std::sqrt(std::max(0.f, 1.f - c * c)), e);
            };
            const float tl = T.dot(L);
            const float diff = std::sqrt(std::max(0.f, 1.f - tl * tl));
            const float diff2 = std::sqrt(std::max(0.f, 1.f - T.dot(L2) * T.dot(L2)));
            const Eigen::Vector3f base = m.colours[strand] * (0.75f + 0.35f * along);
            const float sh = st.shadows ? shadow(P, L, 0.05f) : 1.f;
            const float facing = std::max(0.f, N.dot(L)) * 0.6f + 0.4f;
            Eigen::Vector3f c = base * (1.1f * diff * facing * sh + 0.2f * diff2 + 0.1f) +
                                Eigen::Vector3f::Constant(0.2f * kk(T1, Hh, 90.f) * sh) +
                                base.cwiseSqrt() * 0.25f * kk(T2, Hh, 22.f) * sh;
            acc += c;
          } else {
            const auto& t = m.head_t[rh.hit.primID];
            const float u = rh.hit.u, v = rh.hit.v;
            Eigen::Vector3f N =
                (1 - u - v) * m.head_n[t[0]] + u * m.head_n[t[1]] + v * m.head_n[t[2]];
            N = N.norm() > 0 ? Eigen::Vector3f(N.normalized()) : V;
            if (rh.hit.primID >= m.eye_begin && rh.hit.primID < m.eye_end &&
                !m.eye_centres.empty()) {
              Eigen::Vector3f c = m.eye_centres[0];
              for (const auto& e : m.eye_centres)
                if ((e - P).squaredNorm() < (c - P).squaredNorm()) c = e;
              const Eigen::Vector3f d = (P - c).normalized();
              const float cg = d.dot(m.gaze);
              Eigen::Vector3f alb(0.62f, 0.58f, 0.54f);  // sclera
              if (cg > 0.975f)
                alb = Eigen::Vector3f(0.01f, 0.01f, 0.01f);  // pupil
              else if (cg > 0.87f)
                alb = Eigen::Vector3f(0.10f, 0.055f, 0.03f);  // iris
              const Eigen::Vector3f Hs = (L + V).normalized();
              const float nl = std::max(0.f, N.dot(L));
              const float wet = 0.6f * std::pow(std::max(0.f, N.dot(Hs)), 300.f);
              acc += alb * (0.9f * nl + 0.25f) + Eigen::Vector3f::Constant(wet);
              continue;
            }
            bool cloth = rh.hit.primID >= m.cloth_begin;
            if (N.dot(V) < 0) {
              // The inside of the open bust (or an eye socket): shade it as dark clothing.
              N = -N;
              cloth = true;
            }
            Eigen::Vector3f albedo = cloth ? st.cloth : st.skin;
            if (!cloth && !m.marks.empty() && (P.array() >= m.mark_lo.array()).all() &&
                (P.array() <= m.mark_hi.array()).all()) {
              float dmin = 1e30f;
              for (const auto& [a, b] : m.marks) {
                const Eigen::Vector3f ab = b - a;
                const float t =
                    std::clamp((P - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12f), 0.f, 1.f);
                dmin = std::min(dmin, (P - (a + t * ab)).norm());
              }
              // Soft-edged and not fully opaque, like real brows over skin.
              const float x = std::clamp(1.f - dmin / m.mark_radius, 0.f, 1.f);
              const float w = 0.6f * x * x * (3.f - 2.f * x);
              albedo = albedo * (1 - w) + m.mark_colour * w;
            }
            const float sh = st.shadows ? shadow(P, L, 0.02f) : 1.f;
            const float nl = std::max(0.f, N.dot(L));
            const float nl2 = std::max(0.f, N.dot(L2));
            const Eigen::Vector3f Hs = (L + V).normalized();
            const float spec =
                (cloth ? 0.01f : 0.05f) * std::pow(std::max(0.f, N.dot(Hs)), 30.f) * sh;
            acc += albedo * (1.3f * nl * sh + 0.3f * nl2 + 0.18f) + Eigen::Vector3f::Constant(spec);
          }
        }
      acc *= inv_n * st.exposure;
      const uint64_t pix = uint64_t(row) * uint64_t(W) + uint64_t(col);
      cv::Vec3b& out = res.image.at<cv::Vec3b>(row, col);
      for (int ch = 0; ch < 3; ++ch) {
        float v = 255.f * toSrgb(acc[ch]);
        if (st.noise > 0) {
          const float u1 = std::max(1e-7f, hashUniform(pix, 1000 + ch, st.seed + 77));
          const float u2 = hashUniform(pix, 2000 + ch, st.seed + 77);
          v += st.noise * std::sqrt(-2.f * std::log(u1)) * std::cos(6.2831853f * u2);
        }
        out[2 - ch] = cv::saturate_cast<uint8_t>(v);
      }
      const float cov = float(hair) * inv_n;
      res.coverage.at<float>(row, col) = cov;
      const bool on = 2 * hair >= ss * ss && hair > 0;
      res.mask.at<uint8_t>(row, col) = on ? 255 : 0;
      double th = 0;
      if (on) {
        th = 0.5 * std::atan2(s2, c2);
        if (th < 0) th += M_PI;
        if (th >= M_PI) th -= M_PI;
      }
      res.angle.at<float>(row, col) = float(th);
    }
    const int done = ++rows_done;
    if (progress && (done % 24 == 0 || done == H)) progress(done, H);
  });
  return res;
}

}  // namespace hairgraph
