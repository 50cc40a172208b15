// The capture guide's template head, projected from the ICT mesh the pipeline fits, so the
// outline a user lines the subject up with is the head the pose node will place.
#include "guide.h"

#include <Eigen/Core>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "hairgraph/mesh.h"
#include "hairgraph/node.h"

namespace hairgraph::studio {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Eigen::Vector3d> readLandmarks(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read landmarks " + path);
  std::vector<Eigen::Vector3d> pts;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    Eigen::Vector3d p;
    if (!(s >> p.x() >> p.y() >> p.z()))
      throw Error(path + ": line '" + line.substr(0, 60) + "' is not 'x y z'");
    pts.push_back(p);
  }
  if (pts.size() != 68)
    throw Error(path + ": " + std::to_string(pts.size()) + " landmarks, expected 68 (dlib order)");
  return pts;
}

}  // namespace

Guide projectGuide(const std::string& head_obj, const std::string& landmarks_txt,
                   double cm_per_pixel) {
  TriMesh mesh = readMesh(head_obj);
  std::vector<Eigen::Vector3d> lm = readLandmarks(landmarks_txt);
  if (mesh.n_faces() == 0) throw Error(head_obj + ": no triangles");
  double top = -1e30, low = 1e30, radius = 0.0;
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    top = std::max(top, p[1]);
    low = std::min(low, p[1]);
    radius = std::max(radius, std::hypot(p[0], p[2]));
  }
  Guide g;
  g.chin = top - lm[8][1];  // dlib landmark 8: the chin
  g.bottom = top - low;
  // Mask pixels: u in [-radius, radius], v in [0, bottom], with a margin for the contour.
  const double px = 1.0 / cm_per_pixel;
  const int margin = 4, shift = 4;  // fillConvexPoly's fractional bits
  const int w = (int)std::ceil(2 * radius * px) + 2 * margin;
  const int h = (int)std::ceil(g.bottom * px) + 2 * margin;
  auto toPixel = [&](double u, double v) {
    return cv::Point((int)std::lround((u + radius) * px * (1 << shift)) + (margin << shift),
                     (int)std::lround(v * px * (1 << shift)) + (margin << shift));
  };
  auto toCm = [&](double x, double y) {
    return std::pair<double, double>{(x - margin) / px - radius, (y - margin) / px};
  };
  for (int az = 0; az < 360; az += 45) {
    const double a = az * kPi / 180, c = std::cos(a), s = std::sin(a);
    // camera.h: right = (cos a, 0, -sin a), up = Y, toward the camera = (sin a, 0, cos a).
    auto project = [&](double x, double y, double z) {
      return std::pair<double, double>{x * c - z * s, top - y};
    };
    cv::Mat mask(h, w, CV_8UC1, cv::Scalar(0));
    for (auto f : mesh.faces()) {
      cv::Point tri[3];
      int k = 0;
      for (auto v : mesh.fv_range(f)) {
        const auto& p = mesh.point(v);
        auto [u, vv] = project(p[0], p[1], p[2]);
        if (k < 3) tri[k++] = toPixel(u, vv);
      }
      cv::fillConvexPoly(mask, tri, 3, cv::Scalar(255), cv::LINE_8, shift);
    }
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    if (contours.empty()) throw Error(head_obj + ": the head projects to nothing");
    size_t best = 0;
    for (size_t i = 1; i < contours.size(); ++i)
      if (cv::contourArea(contours[i]) > cv::contourArea(contours[best])) best = i;
    std::vector<cv::Point> simple;
    cv::approxPolyDP(contours[best], simple, 1.0, true);
    GuideView gv;
    gv.azimuth = az;
    // Contour pixels are the mask's boundary pixels; their centres are half a pixel in.
    for (const auto& p : simple) gv.outline.push_back(toCm(p.x + 0.5, p.y + 0.5));
    // Face features only where the face is turned toward the camera (0, 45 and 315).
    if (c > 0.5) {
      const int groups[][3] = {// first, last, closed
                               {17, 21, 0}, {22, 26, 0}, {27, 30, 0}, {31, 35, 0},
                               {36, 41, 1}, {42, 47, 1}, {48, 59, 1}};
      for (const auto& gr : groups) {
        Polyline line;
        for (int i = gr[0]; i <= gr[1]; ++i)
          line.push_back(project(lm[i].x(), lm[i].y(), lm[i].z()));
        if (gr[2]) line.push_back(line.front());
        gv.features.push_back(std::move(line));
      }
    }
    g.views.push_back(std::move(gv));
  }
  return g;
}

std::string guideJson(const Guide& g) {
  using nlohmann::json;
  auto r = [](double x) { return std::round(x * 100) / 100; };
  auto flat = [&](const Polyline& l) {
    json a = json::array();
    for (const auto& [u, v] : l) a.push_back(r(u)), a.push_back(r(v));
    return a;
  };
  json views = json::array();
  for (const auto& v : g.views) {
    json features = json::array();
    for (const auto& f : v.features) features.push_back(flat(f));
    views.push_back({{"azimuth", v.azimuth}, {"outline", flat(v.outline)}, {"features", features}});
  }
  return json{{"units", "cm"}, {"chin", r(g.chin)}, {"bottom", r(g.bottom)}, {"views", views}}
      .dump();
}

}  // namespace hairgraph::studio
