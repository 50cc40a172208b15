// headdepth node: the posed head's depth buffer in every view, for trace's mask test. A node
// of its own because it needs neither masks nor grids: a rerun after one view's strokes
// changed keeps it cached, where trace rasterised the head into all eight views again
// (52 k triangles each, 0.70 G instructions of trace's 1.84 G).
#include <tbb/parallel_for.h>

#include <string>
#include <vector>

#include "hairgraph/camera.h"
#include "hairgraph/image.h"
#include "hairgraph/mesh.h"
#include "hairgraph/node.h"
#include "hairgraph/spec.h"
#include "head_depth.h"

namespace hairgraph {
namespace {

const NodeSpec& spec() {
  static const NodeSpec s{
      "Rasterises the posed head into every view: at each pixel the depth of its nearest "
      "surface toward the camera, which trace's mask test reads (a view's mask says nothing "
      "about points behind the head). Only the head and the views' cameras go in.",
      {
          inputPort("head", port::kMesh, "posed head (world frame)"),
          listInput("images", port::kImage,
                    "every view's photo at working size (segment.photo): the views and their "
                    "image sizes, for the nominal cameras"),
          optionalInput("cameras", port::kCameras,
                        "view cameras (default: nominal cameras); the same as trace's"),
      },
      {
          outputPort("depth", kHeadDepthPort,
                     "every view's head depth buffer with its camera (head_depth.h)", ".hgd"),
      },
      {}};
  return s;
}

void run(NodeContext& ctx) {
  const TriMesh head = readMesh(ctx.input("head"));
  if (head.n_faces() == 0) throw Error(ctx.input("head") + ": the head mesh has no faces");
  CameraSet cams;
  const bool have_cams = ctx.hasInput("cameras");
  if (have_cams) cams = readCameras(ctx.input("cameras"));
  const std::vector<InputFile>& images = ctx.inputs("images");
  std::vector<HeadDepthView> views(images.size());
  // The cameras as trace's readViewMasks makes them from the masks (of the photos' size).
  for (size_t i = 0; i < images.size(); ++i) {
    const InputFile& in = images[i];
    if (!in.view) throw Error("headdepth: image " + in.path + " has no view");
    const cv::Size size = imageSize(in.path);
    Camera& c = views[i].camera;
    c = have_cams ? cams.find(in.view->name)
                  : Camera::nominal(in.view->name, in.view->azimuth_deg, size.width, size.height);
    if (c.width != size.width || c.height != size.height)
      throw Error("headdepth: image " + in.path + " is " + std::to_string(size.width) + "x" +
                  std::to_string(size.height) + " but camera " + c.view + " is " +
                  std::to_string(c.width) + "x" + std::to_string(c.height));
  }
  ctx.progress(0.2, "rasterising the head into " + std::to_string(views.size()) + " views");
  tbb::parallel_for(size_t(0), views.size(), [&](size_t i) {
    HeadDepthView& v = views[i];
    v.depth = headDepthBuffer(v.camera, head, cv::Size(v.camera.width, v.camera.height));
  });
  writeHeadDepths(ctx.output("depth"), views);
  ctx.progress(1.0);
}

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_NODE_ENTRY {
  static const hairgraph::NodeDescriptor d{hairgraph::kAbiVersion, "headdepth", 1, &hairgraph::spec,
                                           &hairgraph::run};
  return &d;
}
