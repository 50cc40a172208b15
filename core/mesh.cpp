// Triangle meshes through OpenMesh's IO. MeshIO.hh must come before the mesh kernel so
// the readers/writers are registered for it.
#include <OpenMesh/Core/IO/MeshIO.hh>

#include "hairgraph/mesh.h"
#include "hairgraph/mesh_roots.h"

#include "hairgraph/fs.h"
#include "hairgraph/node.h"
#include "path_util.h"

#include <sys/stat.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

namespace hairgraph {

namespace {

void quietLog() {
  static const bool once = [] {
    ::omlog().disable();  // "[OBJWriter] : write file" on stdout otherwise
    return true;
  }();
  (void)once;
}

// Meshes built in code carry texcoords/normals they never set (the traits always have
// them): write texcoords only when they look set, recompute normals that are missing.
bool texcoordsLookSet(const TriMesh& m) {
  bool any = false;
  for (auto v : m.vertices()) {
    const auto& t = m.texcoord2D(v);
    if (!std::isfinite(t[0]) || !std::isfinite(t[1]) || std::abs(t[0]) > 1e3f ||
        std::abs(t[1]) > 1e3f)
      return false;
    any = any || t[0] != 0.f || t[1] != 0.f;
  }
  return any;
}

bool normalsLookSet(const TriMesh& m) {
  for (auto v : m.vertices()) {
    const auto& n = m.normal(v);
    const double l = n.norm();
    if (!std::isfinite(l) || l < 0.5 || l > 1.5) return false;
  }
  return true;
}

}  // namespace

namespace {

TriMesh readMeshFile(const std::string& path) {
  const std::string ext = detail::lowerExt(path);
  if (ext != "obj" && ext != "ply" && ext != "off" && ext != "stl" && ext != "om")
    throw Error(path + ": unknown mesh format '." + ext + "' (OBJ, PLY or OFF)");
  if (!std::ifstream(path)) throw Error(path + ": cannot open mesh");
  quietLog();
  TriMesh mesh;
  OpenMesh::IO::Options opt;
  opt += OpenMesh::IO::Options::VertexNormal;
  opt += OpenMesh::IO::Options::VertexTexCoord;
  bool ok = false;
  try {
    ok = OpenMesh::IO::read_mesh(mesh, path, opt);
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read mesh: " + e.what());
  }
  if (!ok) throw Error(path + ": cannot read mesh (damaged or not a mesh)");
  if (mesh.n_vertices() == 0 || mesh.n_faces() == 0)
    throw Error(path + ": mesh has no vertices or no faces");
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      throw Error(path + ": mesh has non-finite vertex coordinates");
  }
  // OpenMesh's TriMesh triangulates polygons as they are added.
  mesh.update_face_normals();
  if (!opt.check(OpenMesh::IO::Options::VertexNormal)) mesh.update_vertex_normals();
  return mesh;
}

/// A file as it is now: a mesh read from it is only reused while all of these stay.
struct MeshStamp {
  std::string path;
  dev_t dev = 0;
  ino_t ino = 0;
  off_t size = 0;
  int64_t mtime_ns = 0;
  bool operator==(const MeshStamp& o) const {
    return path == o.path && dev == o.dev && ino == o.ino && size == o.size &&
           mtime_ns == o.mtime_ns;
  }
};

}  // namespace

TriMesh readMesh(const std::string& path) {
  // One run reads the same meshes in several nodes (the template head and growth mesh in
  // pose and export, pose's posed meshes in diffuse and trace): each file is parsed once per
  // process and copied after that.
  static std::mutex mutex;
  static std::vector<std::pair<MeshStamp, std::shared_ptr<const TriMesh>>> memo;
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return readMeshFile(path);  // its error message
  const MeshStamp stamp{path, st.st_dev, st.st_ino, st.st_size,
                        int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
  {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& [s, m] : memo)
      if (s == stamp) return *m;
  }
  auto mesh = std::make_shared<const TriMesh>(readMeshFile(path));
  std::lock_guard<std::mutex> lock(mutex);
  constexpr size_t kKept = 8;  // a run's meshes are 4; bounds what a long studio session keeps
  if (memo.size() >= kKept) memo.erase(memo.begin());
  memo.emplace_back(stamp, mesh);
  return *mesh;
}

void writeMesh(const std::string& path, const TriMesh& mesh) {
  const std::string ext = detail::lowerExt(path);
  if (ext != "obj" && ext != "ply" && ext != "off")
    throw Error(path + ": cannot write mesh format '." + ext + "' (OBJ or PLY)");
  quietLog();
  OpenMesh::IO::Options opt;
  opt += OpenMesh::IO::Options::VertexNormal;
  if (ext != "off" && texcoordsLookSet(mesh)) opt += OpenMesh::IO::Options::VertexTexCoord;
  // PLY is written binary: the posed head (27 k vertices) reads in 0.1 s instead of the OBJ's
  // 0.65 s, in every node that needs it (as floats, like the OBJ: 1e-5 cm).
  if (ext == "ply") opt += OpenMesh::IO::Options::Binary;
  const TriMesh* out = &mesh;
  TriMesh fixed;
  if (!normalsLookSet(mesh)) {
    fixed = mesh;
    fixed.update_normals();
    out = &fixed;
  }
  writeAtomic(path, [&](const std::string& tmp) {
    bool ok = false;
    try {
      // 10 digits keep sub-micron precision on cm (and pixel) coordinates.
      ok = OpenMesh::IO::write_mesh(*out, tmp, opt, 10);
    } catch (const std::exception& e) {
      throw Error(path + ": cannot write mesh: " + e.what());
    }
    if (!ok) throw Error(path + ": cannot write mesh");
  });
}

void meshRoots(TriMesh& mesh, std::vector<Eigen::Vector3d>& roots,
               std::vector<Eigen::Vector3d>& normals) {
  bool have = mesh.has_vertex_normals();
  if (have)
    for (auto v : mesh.vertices())
      if (!(mesh.normal(v).sqrnorm() > 1e-20)) have = false;
  if (!have) {
    mesh.request_face_normals();
    mesh.request_vertex_normals();
    mesh.update_normals();
  }
  roots.clear();
  normals.clear();
  roots.reserve(mesh.n_vertices());
  normals.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    const auto& n = mesh.normal(v);
    roots.emplace_back(p[0], p[1], p[2]);
    const Eigen::Vector3d nn(n[0], n[1], n[2]);
    normals.push_back(nn.norm() > 0 ? nn.normalized() : Eigen::Vector3d(0, 1, 0));
  }
}

}  // namespace hairgraph
