#include "blur.h"

#include "hairgraph/node.h"

#include <opencv2/imgproc.hpp>

namespace hairgraph {

cv::Mat blurInside(const cv::Mat& image, const cv::Mat& mask, double sigma) {
  if (!mask.empty() && mask.size() != image.size())
    throw Error("the mask is " + std::to_string(mask.cols) + " x " + std::to_string(mask.rows) +
                ", the image " + std::to_string(image.cols) + " x " + std::to_string(image.rows));
  cv::Mat out;
  cv::GaussianBlur(image, out, cv::Size(), sigma);
  if (!mask.empty()) image.copyTo(out, mask == 0);
  return out;
}

}  // namespace hairgraph
