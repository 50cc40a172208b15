// Masks + cameras of every view for the gathering nodes; decoded in parallel because a
// one-view rerun decodes all eight again in each of them.
#include "hairgraph/views.h"

#include <tbb/parallel_for.h>

#include "hairgraph/image.h"

namespace hairgraph {

std::vector<ViewMask> readViewMasks(const std::vector<InputFile>& masks, const CameraSet* cameras,
                                    const std::string& who) {
  for (const auto& in : masks)
    if (!in.view) throw Error(who + ": mask " + in.path + " has no view");
  std::vector<ViewMask> out(masks.size());
  tbb::parallel_for(size_t(0), masks.size(), [&](size_t i) {
    const InputFile& in = masks[i];
    ViewMask& v = out[i];
    v.view = *in.view;
    v.path = in.path;
    v.mask = readMask(in.path);
    v.camera = cameras ? cameras->find(v.view.name)
                       : Camera::nominal(v.view.name, v.view.azimuth_deg, v.mask.cols, v.mask.rows);
    if (v.camera.width != v.mask.cols || v.camera.height != v.mask.rows)
      throw Error(who + ": mask " + in.path + " is " + std::to_string(v.mask.cols) + "x" +
                  std::to_string(v.mask.rows) + " but camera " + v.camera.view + " is " +
                  std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height));
  });
  return out;
}

std::vector<ViewMask> readViewMasks(const NodeContext& ctx, const std::string& who,
                                    const std::string& masks_port,
                                    const std::string& cameras_port) {
  CameraSet cams;
  const bool have_cams = ctx.hasInput(cameras_port);
  if (have_cams) cams = readCameras(ctx.input(cameras_port));
  return readViewMasks(ctx.inputs(masks_port), have_cams ? &cams : nullptr, who);
}

}  // namespace hairgraph
