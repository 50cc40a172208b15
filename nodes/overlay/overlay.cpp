#include "overlay.h"

#include <opencv2/imgproc.hpp>
#include <vector>

namespace hairgraph {

cv::Mat drawStrandsOver(const cv::Mat& photo, const Strands& strands, const Camera& cam,
                        const OverlayStyle& style) {
  cv::Mat out;
  if (photo.channels() == 1)
    cv::cvtColor(photo, out, cv::COLOR_GRAY2BGR);
  else
    out = photo.clone();
  out.convertTo(out, CV_8UC3, style.dim);

  // Sub-pixel anti-aliased polylines: OpenCV takes fixed-point coordinates with `shift` bits.
  constexpr int kShift = 4;
  constexpr double kScale = 1 << kShift;
  std::vector<cv::Point> pts;
  for (size_t i = 0; i < strands.count(); ++i) {
    const Eigen::Vector3f* p = strands.strand(i);
    const size_t n = strands.size(i);
    pts.clear();
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d q = cam.project(p[k].cast<double>());
      pts.emplace_back(cvRound(q.x() * kScale), cvRound(q.y() * kScale));
    }
    // Golden-ratio hues: consecutive guides get well separated colours.
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(static_cast<int>(i * 0.618034 * 180) % 180, 200, 255));
    cv::Mat bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    const cv::Scalar colour(c[0], c[1], c[2]);
    if (pts.size() >= 2)
      cv::polylines(out, pts, false, colour, style.thickness, cv::LINE_AA, kShift);
    if (style.roots && !pts.empty())
      cv::circle(out, pts.front(), 2 << kShift, cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA,
                 kShift);
  }
  return out;
}

}  // namespace hairgraph
