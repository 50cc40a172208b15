// hairgraph-growthmesh: builds the growth mesh asset from the ICT template head.
//   hairgraph-growthmesh --head assets/ict/head.obj --roots 200 --out assets/ict/growth_mesh.obj
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "growth_mesh.h"
#include "hairgraph/node.h"

using namespace hairgraph;

namespace {
void usage() {
  std::fprintf(stderr,
               "usage: hairgraph-growthmesh --head HEAD.obj --out GROWTH.obj [--roots N]\n"
               "         [--cut-y0 CM] [--cut-slope S] [--relax N] [--picture PNG]\n"
               "Cuts the scalp (ICT vertex range 9409-11247, above y = cut_y0 + cut_slope z)\n"
               "out of the template head and remeshes it to about N roots (default 200).\n");
}
/// Wireframe views (side from +X, back, top) of the growth mesh over the head's points.
void writePicture(const std::string& path, const TriMesh& head, const TriMesh& g) {
  const int s = 400;
  cv::Mat img(s, 3 * s, CV_8UC3, cv::Scalar(255, 255, 255));
  auto proj = [&](int view, const OpenMesh::Vec3d& p) {
    double h = 0, v = 0;
    if (view == 0)
      h = -p[2], v = p[1];  // side, from the subject's left
    else if (view == 1)
      h = -p[0], v = p[1];  // back
    else
      h = p[0], v = -p[2];  // top, face down the picture
    return cv::Point(int(view * s + s / 2 + h * 14), int(s / 2 - (v - (view == 2 ? 0 : 2)) * 14));
  };
  for (int view = 0; view < 3; ++view) {
    for (auto v : head.vertices())
      if (v.idx() % 3 == 0)
        cv::circle(img, proj(view, head.point(v)), 0, cv::Scalar(200, 200, 200));
    for (auto e : g.edges()) {
      auto h = g.halfedge_handle(e, 0);
      cv::line(img, proj(view, g.point(g.from_vertex_handle(h))),
               proj(view, g.point(g.to_vertex_handle(h))),
               g.is_boundary(e) ? cv::Scalar(0, 0, 255) : cv::Scalar(120, 60, 0), 1, cv::LINE_AA);
    }
  }
  cv::imwrite(path, img);
}
}  // namespace

int main(int argc, char** argv) {
  std::string head_path, out_path, picture;
  GrowthMeshParams prm;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        usage();
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--head")
      head_path = next();
    else if (a == "--out")
      out_path = next();
    else if (a == "--roots")
      prm.roots = std::atoi(next().c_str());
    else if (a == "--cut-y0")
      prm.cut_y0 = std::atof(next().c_str());
    else if (a == "--cut-slope")
      prm.cut_slope = std::atof(next().c_str());
    else if (a == "--picture")
      picture = next();
    else if (a == "--relax")
      prm.relax_iterations = std::atoi(next().c_str());
    else {
      usage();
      return a == "--help" || a == "-h" ? 0 : 2;
    }
  }
  if (head_path.empty() || out_path.empty()) {
    usage();
    return 2;
  }
  try {
    const TriMesh head = readMesh(head_path);
    const TriMesh g = makeGrowthMesh(head, prm);
    const GrowthMeshStats s = growthMeshStats(g);
    if (!picture.empty()) writePicture(picture, head, g);
    writeMesh(out_path, g);
    std::printf("%s: %zu vertices (target %d), %zu faces, %zu on the boundary\n", out_path.c_str(),
                s.vertices, prm.roots, s.faces, s.boundary_vertices);
    std::printf(
        "edges %.2f / %.2f / %.2f cm (min/mean/max), smallest angle %.1f deg, "
        "%.1f %% of triangles with an angle below 25 deg\n",
        s.min_edge, s.mean_edge, s.max_edge, s.min_angle_deg, 100 * s.frac_below_25deg);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hairgraph-growthmesh: %s\n", e.what());
    return 1;
  }
  return 0;
}
