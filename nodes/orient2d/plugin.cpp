// orient2d plugin: reads the segmented grey image and the mask, writes the orientation EXR and a
// picture like the paper's Figure 5.
#include "orient2d.h"

#include <hairgraph/image.h>
#include <hairgraph/node.h>
#include <hairgraph/orient_map.h>
#include <hairgraph/spec.h>

#include <opencv2/imgproc.hpp>

namespace {

using namespace hairgraph;

const NodeSpec& spec() {
  static const NodeSpec s = [] {
    NodeSpec n;
    n.doc =
        "2D hair orientation and confidence per view from a bank of Gabor filters (paper 3.2.1, "
        "eq. 2-3), refined by filtering the confidence map again. Angle convention of "
        "orient_map.h.";
    n.inputs = {
        inputPort("image", port::kImage, "segmented grey photo (segment.grey), 0 outside the hair"),
        inputPort("mask", port::kMask, "hair mask (segment.mask); confidence is 0 outside it")};
    n.outputs = {outputPort("orient", port::kOrientMap,
                            "orientation (radians in [0, pi)) and confidence", ".exr")};
    n.params = {
        paramSpec("kernel", ParamType::Int, "9", 3, 31, "Gabor kernel size in pixels (odd)"),
        paramSpec("sigma_u", ParamType::Float, "1.8", 0.1, 20,
                  "Gaussian sigma across the line, pixels"),
        paramSpec("sigma_v", ParamType::Float, "2.4", 0.1, 20,
                  "Gaussian sigma along the line, pixels"),
        paramSpec("lambda", ParamType::Float, "4", 0.5, 50, "cosine wavelength, pixels"),
        paramSpec("orientations", ParamType::Int, "32", 2, 180, "filter orientations over [0, pi)"),
        paramSpec("supersample", ParamType::Int, "10", 1, 64,
                  "each kernel pixel averaged over n x n samples"),
        paramSpec("refine", ParamType::Int, "3", 0, 20,
                  "refinement passes filtering the confidence map"),
        paramSpec(
            "basis_tolerance", ParamType::Float, "1e-4", 0, 0.1,
            "relative error of the SVD basis of the bank (speed); 0 filters with every kernel"),
        paramSpec("smooth", ParamType::Float, "2", 0, 20,
                  "not in the paper: sigma (px) of a confidence-weighted doubled-angle average; 0 "
                  "= off")};
    return n;
  }();
  return s;
}

void run(NodeContext& ctx) {
  const Params& pr = ctx.params();
  Orient2dParams p;
  p.kernel = int(pr.getInt("kernel"));
  if (p.kernel % 2 == 0) throw Error(ctx.id() + ": parameter kernel must be odd");
  p.sigma_u = pr.getFloat("sigma_u");
  p.sigma_v = pr.getFloat("sigma_v");
  p.lambda = pr.getFloat("lambda");
  p.orientations = int(pr.getInt("orientations"));
  p.supersample = int(pr.getInt("supersample"));
  p.refine = int(pr.getInt("refine"));
  p.basis_tolerance = pr.getFloat("basis_tolerance");
  p.smooth = pr.getFloat("smooth");

  const std::string image_path = ctx.input("image"), mask_path = ctx.input("mask");
  cv::Mat img = readImage(image_path);
  cv::Mat grey;
  if (img.channels() == 3)
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  else if (img.channels() == 4)
    cv::cvtColor(img, grey, cv::COLOR_BGRA2GRAY);
  else if (img.channels() == 1)
    grey = img;
  else
    throw Error(image_path + ": expected a grey or colour image, got " +
                std::to_string(img.channels()) + " channels");
  if (grey.depth() != CV_8U && grey.depth() != CV_32F) grey.convertTo(grey, CV_32F);
  const cv::Mat mask = readMask(mask_path);
  if (mask.size() != grey.size())
    throw Error(mask_path + ": mask is " + std::to_string(mask.cols) + "x" +
                std::to_string(mask.rows) + " but the image " + image_path + " is " +
                std::to_string(grey.cols) + "x" + std::to_string(grey.rows));

  ctx.progress(0.0, "filtering");
  OrientationFilter filter(p);
  const OrientMap map = filter.compute(grey, mask);
  writeOrientMap(ctx.output("orient"), map);
  const std::string name = ctx.view() ? "orient2d_" + ctx.view()->name + ".png" : "orient2d.png";
  writeOrientPicture(ctx.pictureDir() + "/" + name, map);
  ctx.progress(1.0);
}

}  // namespace

HAIRGRAPH_NODE_ENTRY {
  static const hairgraph::NodeDescriptor d{hairgraph::kAbiVersion, "orient2d", 2, &spec, &run};
  return &d;
}
