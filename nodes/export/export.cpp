#include "export.h"

#include "fbx.h"
#include "tfx.h"
#include "usda.h"

#include <hairgraph/fs.h>
#include <hairgraph/image.h>
#include <hairgraph/node.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <opencv2/imgproc.hpp>

namespace hairgraph {

int tfxVertexCount(int m) {
  for (int c : kTfxVertexCounts)
    if (c >= m) return c;
  return kTfxVertexCounts.back();
}

Strands resampleStrands(const Strands& s, int m) {
  Strands out;
  out.points.reserve(s.count() * size_t(std::max(m, 0)));
  for (size_t i = 0; i < s.count(); ++i)
    out.add(resamplePolyline(s.strand(i), s.size(i), m, Eigen::Vector3f(0, -1, 0), 0.1f));
  return out;
}

GrowthFaces growthFaces(const TriMesh& growth) {
  GrowthFaces g;
  const bool has_uv = growth.has_vertex_texcoords2D();
  g.vertex_uvs.resize(growth.n_vertices(), Eigen::Vector2f::Zero());
  if (has_uv)
    for (auto v : growth.vertices()) {
      const auto& t = growth.texcoord2D(v);
      g.vertex_uvs[size_t(v.idx())] = Eigen::Vector2f(t[0], t[1]);
    }
  g.triangles.reserve(growth.n_faces());
  for (auto f : growth.faces()) {
    std::array<uint32_t, 3> tri{};
    int k = 0;
    for (auto v : growth.fv_range(f)) {
      if (k < 3) tri[size_t(k)] = uint32_t(v.idx());
      ++k;
    }
    if (k != 3) throw Error("growth mesh: face " + std::to_string(f.idx()) + " is not a triangle");
    g.triangles.push_back(tri);
    for (uint32_t vi : tri) g.corner_uvs.push_back(g.vertex_uvs[vi]);
  }
  return g;
}

Guides prepareGuides(const Strands& world, const Pose& pose, const TriMesh& growth, int m,
                     float stub_length) {
  if (m < 2) throw Error("export: vertices must be at least 2 (got " + std::to_string(m) + ")");
  if (world.count() != growth.n_vertices())
    throw Error("export: " + std::to_string(world.count()) + " strands for a growth mesh of " +
                std::to_string(growth.n_vertices()) +
                " vertices (HairWorks needs exactly one strand per growth-mesh vertex)");
  if (!(std::abs(pose.scale) > 0) || !pose.rotation.allFinite() || !pose.translation.allFinite())
    throw Error(
        "export: the pose is degenerate (zero or non-finite scale, rotation or translation)");
  Guides g;
  g.vertices = m;
  g.strands.points.reserve(world.count() * size_t(m));
  std::vector<Eigen::Vector3f> tmpl;
  for (size_t i = 0; i < world.count(); ++i) {
    const auto vh = growth.vertex_handle(int(i));
    const auto& p = growth.point(vh);
    const Eigen::Vector3f root{float(p[0]), float(p[1]), float(p[2])};
    Eigen::Vector3f normal(0, -1, 0);
    if (growth.has_vertex_normals()) {
      const auto& nv = growth.normal(vh);
      const Eigen::Vector3f n{float(nv[0]), float(nv[1]), float(nv[2])};
      if (n.norm() > 0.5f) normal = n.normalized();
    }
    tmpl.clear();
    const Eigen::Vector3f* w = world.strand(i);
    for (size_t k = 0; k < world.size(i); ++k) {
      if (!w[k].allFinite()) {  // keep the finite part before a damaged point
        ++g.truncated;
        break;
      }
      tmpl.push_back(pose.applyInverse(w[k].cast<double>()).cast<float>());
    }
    if (tmpl.empty()) {
      tmpl.push_back(root);
    } else {
      g.max_root_offset = std::max(g.max_root_offset, double((tmpl.front() - root).norm()));
      tmpl.front() =
          root;  // the root is the growth vertex, exactly (HairWorks binds guide i to it)
    }
    double len = 0;
    for (size_t k = 1; k < tmpl.size(); ++k) len += (tmpl[k] - tmpl[k - 1]).norm();
    if (!(len > 1e-6)) ++g.stubs;
    g.strands.add(resamplePolyline(tmpl.data(), tmpl.size(), m, normal, stub_length));
  }
  return g;
}

std::string strandsObjText(const Strands& s) {
  std::string out;
  out.reserve(s.points.size() * 40 + s.count() * 16 + 64);
  out += "# hairgraph guide strands: one polyline per strand, root first, cm, Y up\n";
  char buf[128];
  for (const auto& p : s.points) {
    std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", double(p.x()), double(p.y()),
                  double(p.z()));
    out += buf;
  }
  // One two-vertex `l` per edge (what Blender's own OBJ exporter writes): Blender 3.4's
  // importer keeps only the first segment of a longer `l` polyline.
  for (size_t i = 0; i < s.count(); ++i)
    for (uint32_t k = s.offsets[i] + 1; k < s.offsets[i + 1]; ++k) {
      std::snprintf(buf, sizeof buf, "l %u %u\n", k, k + 1);
      out += buf;
    }
  return out;
}

void writeStrandsObj(const std::string& path, const Strands& s) {
  writeFileAtomic(path, strandsObjText(s));
}

ExportReport exportHair(const Strands& world, const Pose& pose, const TriMesh& growth,
                        const TriMesh* head, const ExportOptions& opt, const ExportPaths& paths) {
  ExportReport r;
  r.guides = prepareGuides(world, pose, growth, opt.vertices);
  const Strands& g = r.guides.strands;
  if (r.guides.truncated)
    r.warnings.push_back(std::to_string(r.guides.truncated) +
                         " strands had a non-finite point and were cut before it");
  if (r.guides.stubs)
    r.warnings.push_back(
        std::to_string(r.guides.stubs) +
        " strands had no length and were exported as 0.1 cm stubs along the normal");
  const GrowthFaces faces = growthFaces(growth);
  // (MeshTraits always carry texcoords: a mesh read without UVs has them all zero)
  if (std::all_of(faces.vertex_uvs.begin(), faces.vertex_uvs.end(),
                  [](const Eigen::Vector2f& uv) { return uv.isZero(); }))
    r.warnings.push_back(
        "the growth mesh has no UVs: faceUVs and TressFX strand UVs are written as 0");

  if (!paths.apx.empty()) {
    ApxAsset a;
    a.guides = g;
    a.faces = faces.triangles;
    a.face_uvs = faces.corner_uvs;
    a.materials.assign(4, opt.material);
    a.source_path = "hairgraph";
    writeApx(paths.apx, a);
  }
  if (!paths.fbx.empty()) writeExportFbx(paths.fbx, growth, head, opt);
  r.tfx_vertices = opt.vertices;
  if (!paths.tfx.empty()) {
    const int tv = tfxVertexCount(opt.vertices);
    if (tv != opt.vertices) {
      if (opt.tfx_policy == TfxCountPolicy::Error || opt.vertices > kTfxVertexCounts.back())
        throw Error("export: TressFX needs 4, 8, 16, 32 or 64 vertices per strand, vertices is " +
                    std::to_string(opt.vertices));
      r.warnings.push_back(
          "TressFX needs 4/8/16/32/64 vertices per strand: hair.tfx is resampled to " +
          std::to_string(tv) + " (the other files keep " + std::to_string(opt.vertices) + ")");
    }
    r.tfx_vertices = tv;
    // Resampling the m-point guides keeps their shape (they are already equal-arc-length).
    const Strands t = tv == opt.vertices ? g : resampleStrands(g, tv);
    writeTfx(paths.tfx, t, faces.vertex_uvs);
  }
  const float w_cm = opt.material.width * opt.material.width_root_scale / 10.0f;  // mm -> cm
  if (!paths.usda.empty()) writeUsda(paths.usda, g, w_cm, w_cm * opt.material.width_tip_scale);
  if (!paths.ply.empty()) writeStrandsPly(paths.ply, g);
  if (!paths.obj.empty()) writeStrandsObj(paths.obj, g);
  if (!paths.strands.empty()) writeStrands(paths.strands, g);
  if (!paths.picture.empty()) writePicture(paths.picture, guidesPicture(g, growth));
  return r;
}

void writeExportFbx(const std::string& path, const TriMesh& growth, const TriMesh* head,
                    const ExportOptions& opt) {
  std::vector<FbxMesh> meshes{fbxMeshFrom(growth, "growth_mesh")};
  if (head && opt.include_head) meshes.push_back(fbxMeshFrom(*head, "head"));
  writeFbx(path, meshes);
}

cv::Mat guidesPicture(const Strands& guides, const TriMesh& growth, int view_size) {
  const int S = std::max(64, view_size);
  cv::Mat img(S, 2 * S, CV_8UC3, cv::Scalar(255, 255, 255));
  Eigen::Vector3f lo(1e30f, 1e30f, 1e30f), hi = -lo;
  for (const auto& p : guides.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  for (auto v : growth.vertices()) {
    const auto& p = growth.point(v);
    const Eigen::Vector3f q{float(p[0]), float(p[1]), float(p[2])};
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  if (!(hi.x() >= lo.x())) return img;
  const float extent = std::max({hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z(), 1e-3f});
  const float scale = 0.9f * float(S) / extent;
  const Eigen::Vector3f c = 0.5f * (lo + hi);
  // view 0: front (x right, y up); view 1: side from the subject's left (-z right, y up)
  auto px = [&](const Eigen::Vector3f& p, int view) {
    const float u = view == 0 ? p.x() - c.x() : -(p.z() - c.z());
    return cv::Point(int(std::lround(view * S + S / 2 + scale * u)),
                     int(std::lround(S / 2 - scale * (p.y() - c.y()))));
  };
  for (int view = 0; view < 2; ++view) {
    for (auto v : growth.vertices()) {
      const auto& p = growth.point(v);
      cv::circle(img, px(Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2])), view), 2,
                 cv::Scalar(180, 180, 180), -1, cv::LINE_AA);
    }
    for (size_t i = 0; i < guides.count(); ++i) {
      const Eigen::Vector3f* s = guides.strand(i);
      // colour by strand index so that neighbouring guides are told apart
      const double h = std::fmod(double(i) * 0.618033988749895, 1.0);
      const cv::Scalar col(60 + 150 * h, 80 + 100 * (1 - h), 200 - 150 * h);
      for (size_t k = 1; k < guides.size(i); ++k)
        cv::line(img, px(s[k - 1], view), px(s[k], view), col, 1, cv::LINE_AA);
      if (guides.size(i)) cv::circle(img, px(s[0], view), 2, cv::Scalar(0, 0, 0), -1, cv::LINE_AA);
    }
  }
  cv::line(img, cv::Point(S, 0), cv::Point(S, S - 1), cv::Scalar(0, 0, 0), 1);
  cv::putText(img, "front", cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "side (subject's left)", cv::Point(S + 8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return img;
}

}  // namespace hairgraph
