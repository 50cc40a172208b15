// The head's depth buffer per view (trace's mask test) and its file form.
#include "head_depth.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "hairgraph/fs.h"
#include "hairgraph/node.h"

namespace hairgraph {

Eigen::Vector3d viewToward(const Camera& camera) {
  const Eigen::Vector2d o = camera.project(Eigen::Vector3d::Zero());
  Eigen::Vector3d r, u;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d e = camera.project(Eigen::Vector3d::Unit(i)) - o;
    r[i] = e.x() / camera.scale;
    u[i] = -e.y() / camera.scale;
  }
  return r.cross(u).normalized();
}

cv::Mat headDepthBuffer(const Camera& camera, const TriMesh& head, cv::Size size) {
  const Eigen::Vector3d toward = viewToward(camera);
  cv::Mat buffer(size, CV_32F, cv::Scalar(-std::numeric_limits<float>::infinity()));
  // Every vertex projected once (a vertex is shared by about six triangles).
  std::vector<Eigen::Vector2d> proj(head.n_vertices());
  std::vector<double> depth(head.n_vertices());
  for (auto vh : head.vertices()) {
    const auto& m = head.point(vh);
    const Eigen::Vector3d w(m[0], m[1], m[2]);
    proj[size_t(vh.idx())] = camera.project(w);
    depth[size_t(vh.idx())] = w.dot(toward);
  }
  for (auto fh : head.faces()) {
    Eigen::Vector2d q[3];
    double z[3];
    int c = 0;
    for (auto vh : head.fv_range(fh)) {
      if (c == 3) break;
      q[c] = proj[size_t(vh.idx())];
      z[c++] = depth[size_t(vh.idx())];
    }
    if (c < 3) continue;
    const double area =
        (q[1] - q[0]).x() * (q[2] - q[0]).y() - (q[1] - q[0]).y() * (q[2] - q[0]).x();
    if (std::abs(area) < 1e-12) continue;
    const int c0 = std::max(0, int(std::floor(std::min({q[0].x(), q[1].x(), q[2].x()}))));
    const int c1 =
        std::min(size.width - 1, int(std::floor(std::max({q[0].x(), q[1].x(), q[2].x()}))));
    const int r0 = std::max(0, int(std::floor(std::min({q[0].y(), q[1].y(), q[2].y()}))));
    const int r1 =
        std::min(size.height - 1, int(std::floor(std::max({q[0].y(), q[1].y(), q[2].y()}))));
    for (int row = r0; row <= r1; ++row)
      for (int col = c0; col <= c1; ++col) {
        const Eigen::Vector2d pc(col + 0.5, row + 0.5);
        auto edge = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
          return ((b - a).x() * (pc - a).y() - (b - a).y() * (pc - a).x()) / area;
        };
        const double w0 = edge(q[1], q[2]), w1 = edge(q[2], q[0]), w2 = edge(q[0], q[1]);
        if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
        float& d = buffer.at<float>(row, col);
        d = std::max(d, float(w0 * z[0] + w1 * z[1] + w2 * z[2]));
      }
  }
  return buffer;
}

bool sameCamera(const Camera& a, const Camera& b) {
  return a.view == b.view && a.azimuth_deg == b.azimuth_deg && a.elevation_deg == b.elevation_deg &&
         a.roll_deg == b.roll_deg && a.scale == b.scale && a.cx == b.cx && a.cy == b.cy &&
         a.width == b.width && a.height == b.height;
}

namespace {

constexpr char kMagic[8] = {'H', 'G', 'H', 'D', 'E', 'P', '1', '\n'};
constexpr int kMaxSide = 1 << 15;

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

struct Reader {
  const std::string& bytes;
  const std::string& path;
  size_t at = 0;
  void need(size_t n, const char* what) const {
    if (bytes.size() - at < n)
      throw Error(path + ": head depth file ends inside " + std::string(what) + " (at byte " +
                  std::to_string(at) + " of " + std::to_string(bytes.size()) + ")");
  }
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, bytes.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
};

}  // namespace

void writeHeadDepths(const std::string& path, const std::vector<HeadDepthView>& views) {
  std::string out(kMagic, sizeof kMagic);
  put(out, uint32_t(views.size()));
  for (const HeadDepthView& v : views) {
    const Camera& c = v.camera;
    if (v.depth.type() != CV_32F || v.depth.cols != c.width || v.depth.rows != c.height)
      throw Error(path + ": view " + c.view + ": the depth buffer is not a " +
                  std::to_string(c.width) + "x" + std::to_string(c.height) + " float image");
    put(out, uint32_t(c.view.size()));
    out += c.view;
    for (double d : {c.azimuth_deg, c.elevation_deg, c.roll_deg, c.scale, c.cx, c.cy}) put(out, d);
    put(out, int32_t(c.width));
    put(out, int32_t(c.height));
    // Only the box of the head's pixels is stored (the rest is -inf).
    const cv::Rect box = cv::boundingRect(v.depth != -std::numeric_limits<float>::infinity());
    for (int k : {box.x, box.y, box.width, box.height}) put(out, int32_t(k));
    for (int r = box.y; r < box.y + box.height; ++r)
      out.append(reinterpret_cast<const char*>(v.depth.ptr<float>(r) + box.x),
                 sizeof(float) * size_t(box.width));
  }
  writeFileAtomic(path, out);
}

std::vector<HeadDepthView> readHeadDepths(const std::string& path) {
  const std::string bytes = readFile(path);
  Reader in{bytes, path};
  in.need(sizeof kMagic, "the header");
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw Error(path + ": not a head depth file (headdepth's output)");
  in.at = sizeof kMagic;
  const uint32_t n = in.get<uint32_t>("the view count");
  if (n > 4096) throw Error(path + ": head depth file claims " + std::to_string(n) + " views");
  std::vector<HeadDepthView> views(n);
  for (HeadDepthView& v : views) {
    Camera& c = v.camera;
    const uint32_t len = in.get<uint32_t>("a view name");
    if (len > 256)
      throw Error(path + ": head depth file: a view name of " + std::to_string(len) + " bytes");
    in.need(len, "a view name");
    c.view.assign(bytes.data() + in.at, len);
    in.at += len;
    for (double* d : {&c.azimuth_deg, &c.elevation_deg, &c.roll_deg, &c.scale, &c.cx, &c.cy})
      *d = in.get<double>("a camera");
    c.width = in.get<int32_t>("a camera");
    c.height = in.get<int32_t>("a camera");
    if (c.width <= 0 || c.height <= 0 || c.width > kMaxSide || c.height > kMaxSide)
      throw Error(path + ": view " + c.view + ": bad image size " + std::to_string(c.width) + "x" +
                  std::to_string(c.height));
    int32_t box[4];
    for (int32_t& k : box) k = in.get<int32_t>("a view's box");
    const cv::Rect r(box[0], box[1], box[2], box[3]);
    if (r.width < 0 || r.height < 0 || r.x < 0 || r.y < 0 || r.x > c.width - r.width ||
        r.y > c.height - r.height)
      throw Error(path + ": view " + c.view + ": the box of the head's pixels lies outside the " +
                  std::to_string(c.width) + "x" + std::to_string(c.height) + " image");
    v.depth =
        cv::Mat(c.height, c.width, CV_32F, cv::Scalar(-std::numeric_limits<float>::infinity()));
    const size_t row_bytes = sizeof(float) * size_t(r.width);
    in.need(row_bytes * size_t(r.height), "a view's depths");
    for (int y = r.y; y < r.y + r.height; ++y) {
      std::memcpy(v.depth.ptr<float>(y) + r.x, bytes.data() + in.at, row_bytes);
      in.at += row_bytes;
    }
  }
  if (in.at != bytes.size())
    throw Error(path + ": head depth file has " + std::to_string(bytes.size() - in.at) +
                " bytes after its last view");
  return views;
}

}  // namespace hairgraph
