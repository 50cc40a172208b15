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
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace hairgraph {

namespace {

// OpenMesh's readers and writers are process-wide singletons that keep the file being read
// in members (the PLY reader's element counts and options): one file at a time, or nodes
// running side by side read each other's headers.
std::mutex& openMeshIo() {
  static std::mutex m;
  return m;
}

void quietLog() {
  static const bool once = [] {
    ::omlog().disable();  // "[OBJWriter] : write file" on stdout otherwise
    // "Warning! Material file ... not found" for every OBJ with an .mtl beside it, and
    // "complex edge" on damaged faces: our own errors name the file and say what is wrong.
    ::omerr().disable();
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

// OpenMesh's PLY reader spins forever on a header cut off before "end_header", and trusts
// the header's element counts: check the header, and that the body can hold what it
// declares, before OpenMesh sees the file.
void checkPlyHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(0, std::ios::end);
  const auto file_size = static_cast<unsigned long long>(in.tellg());
  in.seekg(0);
  auto bad = [&](const std::string& what) { return Error(path + ": PLY " + what); };
  std::string line;
  auto next = [&]() {
    if (!std::getline(in, line)) return false;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  if (!next() || line != "ply") throw bad("file does not start with 'ply'");
  bool binary = false, have_format = false, have_vertex = false, ended = false;
  // Per element: its count, the fewest body bytes one of it takes, which properties are lists.
  struct Element {
    std::string name;
    unsigned long long count = 0;
    unsigned bytes = 0;
    std::vector<bool> lists;
  };
  std::vector<Element> elements;
  auto typeSize = [&](const std::string& t) -> unsigned {
    static const std::pair<const char*, unsigned> kTypes[] = {
        {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
        {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
        {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
    for (const auto& [name, size] : kTypes)
      if (t == name) return size;
    throw bad("header has an unknown property type '" + t + "'");
  };
  while (!ended && next()) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "end_header") {
      ended = true;
    } else if (key == "format") {
      std::string f;
      ls >> f;
      if (f == "binary_little_endian" || f == "binary_big_endian")
        binary = true;
      else if (f != "ascii")
        throw bad("header has an unknown format '" + f + "'");
      have_format = true;
    } else if (key == "element") {
      std::string name, count;
      ls >> name >> count;
      if (count.empty() || count.size() > 12 ||
          count.find_first_not_of("0123456789") != std::string::npos)
        throw bad("header's element '" + name + "' has no valid count");
      elements.push_back({name, std::stoull(count), 0, {}});
      have_vertex = have_vertex || name == "vertex";
    } else if (key == "property") {
      if (elements.empty()) throw bad("header has a property before any element");
      std::string type;
      ls >> type;
      unsigned size = 0;
      elements.back().lists.push_back(type == "list");
      if (type == "list") {
        std::string count_type, item_type;
        ls >> count_type >> item_type;
        size = typeSize(count_type);
        typeSize(item_type);
      } else {
        size = typeSize(type);
      }
      // An ASCII value takes at least a digit and a separator.
      elements.back().bytes += binary ? size : 2;
    } else if (key != "comment" && key != "obj_info" && !key.empty()) {
      throw bad("header has an unknown line '" + line + "'");
    }
  }
  if (!ended) throw bad("header has no end_header (the file is cut off or not a PLY)");
  if (!have_format) throw bad("header has no format line");
  if (!have_vertex) throw bad("header has no vertex element");
  const auto header = static_cast<unsigned long long>(in.tellg());
  unsigned long long need = 0;
  for (const auto& e : elements) need += e.count * e.bytes;
  if (need > file_size - header)
    throw bad("body has " + std::to_string(file_size - header) + " bytes, fewer than the " +
              std::to_string(need) + " its header's elements need (the file is cut off)");
  if (binary) return;
  // ASCII: OpenMesh takes a body cut inside its last element for a smaller mesh.
  std::string token;
  for (const auto& e : elements)
    for (unsigned long long i = 0; i < e.count; ++i)
      for (const bool list : e.lists) {
        unsigned long long items = 0;
        bool whole = bool(in >> token);
        if (whole && list) {
          items = std::strtoull(token.c_str(), nullptr, 10);
          for (unsigned long long j = 0; whole && j < items; ++j) whole = bool(in >> token);
        }
        if (!whole)
          throw bad("body has " + std::to_string(i) + " whole " + e.name + " elements of its " +
                    std::to_string(e.count) + " (the file is cut off)");
      }
}

// OpenMesh's OFF reader takes a file cut inside its face list for a smaller mesh: check
// that the (ASCII) body holds the vertices and faces its header counts.
void checkOffBody(const std::string& path) {
  std::ifstream in(path);
  auto bad = [&](const std::string& what) { return Error(path + ": OFF " + what); };
  std::string line;
  // Data lines, without comments and blank lines.
  auto next = [&](std::istringstream& ls) {
    while (std::getline(in, line)) {
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      ls.clear();
      ls.str(line);
      return true;
    }
    return false;
  };
  std::istringstream ls;
  if (!next(ls)) throw bad("file is empty");
  std::string key, rest;
  ls >> key >> rest;
  if (key.size() < 3 || key.compare(key.size() - 3, 3, "OFF") != 0)
    throw bad("file does not start with 'OFF'");
  if (rest == "BINARY") return;  // OpenMesh checks binary sizes itself
  long long nv = -1, nf = -1;
  if (!rest.empty()) {
    std::istringstream counts(line.substr(line.find(key) + key.size()));
    counts >> nv >> nf;
  } else if (next(ls)) {
    ls >> nv >> nf;
  }
  if (nv < 0 || nf < 0) throw bad("header has no vertex and face counts");
  for (long long i = 0; i < nv; ++i) {
    double x, y, z;
    if (!next(ls) || !(ls >> x >> y >> z))
      throw bad("body has " + std::to_string(i) + " of its " + std::to_string(nv) +
                " vertices (the file is cut off)");
  }
  for (long long i = 0; i < nf; ++i) {
    long long k = 0, index = 0;
    bool whole = next(ls) && (ls >> k) && k >= 0;
    for (long long j = 0; whole && j < k; ++j) whole = bool(ls >> index);
    if (!whole)
      throw bad("body has " + std::to_string(i) + " whole faces of its " + std::to_string(nf) +
                " (the file is cut off)");
  }
}

// Callers hold openMeshIo().
TriMesh readMeshFile(const std::string& path) {
  const std::string ext = detail::lowerExt(path);
  if (ext != "obj" && ext != "ply" && ext != "off" && ext != "stl" && ext != "om")
    throw Error(path + ": unknown mesh format '." + ext + "' (OBJ, PLY or OFF)");
  if (!std::ifstream(path)) throw Error(path + ": cannot open mesh");
  if (ext == "ply") checkPlyHeader(path);
  if (ext == "off") checkOffBody(path);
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
  if (::stat(path.c_str(), &st) != 0) {
    std::lock_guard<std::mutex> io(openMeshIo());
    return readMeshFile(path);  // its error message
  }
  const MeshStamp stamp{path, st.st_dev, st.st_ino, st.st_size,
                        int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
  auto find = [&]() -> std::shared_ptr<const TriMesh> {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& [s, m] : memo)
      if (s == stamp) return m;
    return nullptr;
  };
  if (auto m = find()) return *m;
  // One parse at a time; a second reader of the same file waits for the first one's mesh.
  std::lock_guard<std::mutex> io(openMeshIo());
  if (auto m = find()) return *m;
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
      std::lock_guard<std::mutex> io(openMeshIo());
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
