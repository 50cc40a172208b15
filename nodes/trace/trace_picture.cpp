// Strand pictures (OpenCV) and root extraction from a growth mesh.
// OpenMesh's property containers trip GCC 12's -Wmaybe-uninitialized at -O3 (a false
// positive inside OpenMesh/Core/Utils/Property.hh); silence it for OpenMesh's headers only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic pop

#include "trace_picture.h"

#include <tbb/parallel_invoke.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <numeric>

#include "hairgraph/image.h"
#include "hairgraph/node.h"

namespace hairgraph {

namespace {
void drawView(const std::string& path, const Strands& s, const std::vector<Eigen::Vector3d>* roots,
              const Eigen::Vector3d& right, const Eigen::Vector3d& toward, int height) {
  const Eigen::Vector3d up(0, 1, 0);
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& p : s.points) {
    const Eigen::Vector2d q(p.cast<double>().dot(right), p.cast<double>().dot(up));
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  if (s.points.empty()) lo = hi = Eigen::Vector2d::Zero();
  const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-6});
  const int margin = 20;
  const double scale = (height - 2 * margin) / span;
  const int width = std::max(64, static_cast<int>((hi.x() - lo.x()) * scale) + 2 * margin);
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Eigen::Vector3d& p) {
    return cv::Point2d(margin + (p.dot(right) - lo.x()) * scale,
                       margin + (hi.y() - p.dot(up)) * scale);
  };
  // Far strands first so nearer ones overdraw them.
  std::vector<size_t> order(s.count());
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> depth(s.count(), 0);
  for (size_t i = 0; i < s.count(); ++i) {
    for (size_t k = 0; k < s.size(i); ++k) depth[i] += s.strand(i)[k].cast<double>().dot(toward);
    depth[i] /= std::max<size_t>(1, s.size(i));
  }
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return depth[a] < depth[b]; });
  constexpr int kShift = 3;  // sub-pixel line positions
  auto fix = [&](cv::Point2d q) { return cv::Point(cvRound(q.x * 8), cvRound(q.y * 8)); };
  for (size_t i : order) {
    cv::Mat hsv(1, 1, CV_8UC3,
                cv::Scalar(static_cast<int>(180.0 * i / std::max<size_t>(1, s.count())), 200, 200));
    cv::Mat bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    const Eigen::Vector3f* p = s.strand(i);
    for (size_t k = 1; k < s.size(i); ++k)
      cv::line(img, fix(px(p[k - 1].cast<double>())), fix(px(p[k].cast<double>())),
               cv::Scalar(c[0], c[1], c[2]), 1, cv::LINE_AA, kShift);
  }
  if (roots)
    for (const auto& r : *roots)
      cv::circle(img, fix(px(r)), 2 * 8, cv::Scalar(0, 0, 0), -1, cv::LINE_AA, kShift);
  // core's writer (atomic); OpenCV's imgcodecs would add ~100 shared libraries to the plugin.
  writePicture(path, img);
}
}  // namespace

void writeStrandPictures(const std::string& prefix, const Strands& strands,
                         const std::vector<Eigen::Vector3d>* roots, int height) {
  // Front: camera at azimuth 0; side: azimuth 90 (camera on +X), camera.h's axes. One on
  // each core: trace's last step, on a re-segmenting rerun's serial chain.
  tbb::parallel_invoke(
      [&] {
        drawView(prefix + "_front.png", strands, roots, {1, 0, 0}, {0, 0, 1}, height);
      },
      [&] {
        drawView(prefix + "_side.png", strands, roots, {0, 0, -1}, {1, 0, 0}, height);
      });
}

}  // namespace hairgraph
