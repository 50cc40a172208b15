// Strands: the .hgs binary form and PLY polylines.
#include "hairgraph/strands.h"

#include "hairgraph/fs.h"
#include "hairgraph/node.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>
#include <vector>

namespace hairgraph {

namespace {

constexpr char kMagic[8] = {'H', 'G', 'S', 'T', 'R', 'N', 'D', '\0'};

template <class T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

// Bounds-checked little-endian reader over a byte string.
struct Reader {
  const std::string& data;
  const std::string& path;
  size_t pos = 0;
  template <class T>
  T get(const char* what) {
    if (data.size() - pos < sizeof(T))
      throw Error(path + ": truncated (while reading " + what + ")");
    T v;
    std::memcpy(&v, data.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
};

void checkStrands(const Strands& s, const std::string& path) {
  if (s.offsets.empty() || s.offsets.front() != 0 || s.offsets.back() != s.points.size())
    throw Error(path + ": strands offsets are inconsistent with the points");
  for (size_t i = 0; i + 1 < s.offsets.size(); ++i)
    if (s.offsets[i + 1] < s.offsets[i]) throw Error(path + ": strands offsets decrease");
}

}  // namespace

size_t firstDeepDip(const Eigen::Vector3f* p, size_t n, double depth) {
  if (n < 3) return n;
  // after[k]: the highest y from k on; before: the highest up to k.
  std::vector<float> after(n);
  after[n - 1] = p[n - 1].y();
  for (size_t k = n - 1; k-- > 0;) after[k] = std::max(after[k + 1], p[k].y());
  float before = p[0].y();
  for (size_t k = 1; k + 1 < n; ++k) {
    before = std::max(before, p[k].y());
    const double y = p[k].y();
    if (before - y > depth && after[k] - y > depth) return k;
  }
  return n;
}

Strands readStrands(const std::string& path) {
  const std::string data = readFile(path);
  Reader r{data, path};
  if (data.size() < 8 || std::memcmp(data.data(), kMagic, 8) != 0)
    throw Error(path + ": not a strands file (bad magic)");
  r.pos = 8;
  const uint32_t version = r.get<uint32_t>("version");
  if (version != 1)
    throw Error(path + ": strands file version " + std::to_string(version) + ", expected 1");
  const uint32_t ns = r.get<uint32_t>("numStrands");
  const uint32_t np = r.get<uint32_t>("numPoints");
  const uint32_t flags = r.get<uint32_t>("flags");
  if (flags & ~1u) throw Error(path + ": unknown flags in strands file");
  // Check the size before allocating anything from the header's counts.
  uint64_t expect = 24 + 4ull * ns + 12ull * np;
  if (flags & 1u) expect += 12ull * ns;
  if (data.size() != expect)
    throw Error(path + ": file size " + std::to_string(data.size()) + " does not match header (" +
                std::to_string(expect) + " bytes for " + std::to_string(ns) + " strands, " +
                std::to_string(np) + " points)");
  Strands s;
  s.offsets.reserve(size_t(ns) + 1);
  uint64_t sum = 0;
  for (uint32_t i = 0; i < ns; ++i) {
    sum += r.get<uint32_t>("counts");
    if (sum > np) throw Error(path + ": strand point counts exceed numPoints");
    s.offsets.push_back(uint32_t(sum));
  }
  if (sum != np)
    throw Error(path + ": strand point counts sum to " + std::to_string(sum) + ", header says " +
                std::to_string(np));
  s.points.resize(np);
  for (uint32_t i = 0; i < np; ++i) {
    float xyz[3];
    for (float& f : xyz) f = r.get<float>("points");
    if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
      throw Error(path + ": non-finite point " + std::to_string(i));
    s.points[i] = Eigen::Vector3f(xyz[0], xyz[1], xyz[2]);
  }
  // bit0: root face (uint32) and uv (2 float32) per strand follow; not kept in Strands.
  return s;
}

void writeStrands(const std::string& path, const Strands& s) {
  checkStrands(s, path);
  std::string out;
  out.reserve(24 + 4 * s.count() + 12 * s.points.size());
  out.append(kMagic, 8);
  put<uint32_t>(out, 1);
  put<uint32_t>(out, uint32_t(s.count()));
  put<uint32_t>(out, uint32_t(s.points.size()));
  put<uint32_t>(out, 0);
  for (size_t i = 0; i < s.count(); ++i) put<uint32_t>(out, uint32_t(s.size(i)));
  for (const auto& p : s.points) {
    put<float>(out, p.x());
    put<float>(out, p.y());
    put<float>(out, p.z());
  }
  writeFileAtomic(path, out);
}

void writeStrandsPly(const std::string& path, const Strands& s) {
  checkStrands(s, path);
  size_t ne = 0;
  for (size_t i = 0; i < s.count(); ++i) ne += s.size(i) > 0 ? s.size(i) - 1 : 0;
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment hairgraph strands, root first\n"
    << "element vertex " << s.points.size() << "\nproperty float x\nproperty float y\n"
    << "property float z\nelement edge " << ne << "\nproperty int vertex1\n"
    << "property int vertex2\nend_header\n";
  std::string out = h.str();
  for (const auto& p : s.points) {
    put<float>(out, p.x());
    put<float>(out, p.y());
    put<float>(out, p.z());
  }
  for (size_t i = 0; i < s.count(); ++i)
    for (uint32_t k = s.offsets[i] + 1; k < s.offsets[i + 1]; ++k) {
      put<int32_t>(out, int32_t(k - 1));
      put<int32_t>(out, int32_t(k));
    }
  writeFileAtomic(path, out);
}

namespace {

struct PlyProp {
  std::string name, type;
  bool list = false;
  std::string count_type;
};
struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProp> props;
};

size_t plySize(const std::string& t, const std::string& path) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  throw Error(path + ": unknown PLY property type '" + t + "'");
}

double plyBinary(Reader& r, const std::string& t) {
  if (t == "char" || t == "int8") return r.get<int8_t>("PLY data");
  if (t == "uchar" || t == "uint8") return r.get<uint8_t>("PLY data");
  if (t == "short" || t == "int16") return r.get<int16_t>("PLY data");
  if (t == "ushort" || t == "uint16") return r.get<uint16_t>("PLY data");
  if (t == "int" || t == "int32") return r.get<int32_t>("PLY data");
  if (t == "uint" || t == "uint32") return r.get<uint32_t>("PLY data");
  if (t == "float" || t == "float32") return r.get<float>("PLY data");
  return r.get<double>("PLY data");
}

}  // namespace

Strands readStrandsPly(const std::string& path) {
  const std::string data = readFile(path);
  const size_t end = data.find("end_header");
  if (data.compare(0, 3, "ply") != 0 || end == std::string::npos)
    throw Error(path + ": not a PLY file");
  size_t body = data.find('\n', end);
  if (body == std::string::npos) throw Error(path + ": truncated PLY header");
  ++body;
  std::istringstream hs(data.substr(0, end));
  std::string line, format;
  std::vector<PlyElement> elems;
  while (std::getline(hs, line)) {
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "format") {
      ls >> format;
    } else if (kw == "element") {
      PlyElement e;
      long long c = -1;
      ls >> e.name >> c;
      if (c < 0 || c > (1ll << 31)) throw Error(path + ": bad PLY element count");
      e.count = size_t(c);
      elems.push_back(e);
    } else if (kw == "property") {
      if (elems.empty()) throw Error(path + ": PLY property before any element");
      PlyProp p;
      ls >> p.type;
      if (p.type == "list") {
        p.list = true;
        ls >> p.count_type >> p.type;
      }
      ls >> p.name;
      plySize(p.type, path);
      elems.back().props.push_back(p);
    }
  }
  if (format != "ascii" && format != "binary_little_endian")
    throw Error(path + ": unsupported PLY format '" + format + "'");
  const bool ascii = format == "ascii";
  std::vector<Eigen::Vector3f> verts;
  std::vector<std::pair<int64_t, int64_t>> edges;
  Reader r{data, path};
  r.pos = body;
  std::istringstream as(ascii ? data.substr(body) : std::string());
  auto value = [&](const std::string& t) -> double {
    if (!ascii) return plyBinary(r, t);
    double v;
    if (!(as >> v)) throw Error(path + ": truncated or malformed PLY data");
    return v;
  };
  bool have_vertex = false;
  for (const auto& e : elems) {
    // Refuse absurd counts before allocating (every element takes at least one byte).
    if (!ascii && e.count > data.size())
      throw Error(path + ": PLY element count exceeds file size");
    int ix = -1, iy = -1, iz = -1, i1 = -1, i2 = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const auto& n = e.props[k].name;
      if (n == "x") ix = int(k);
      if (n == "y") iy = int(k);
      if (n == "z") iz = int(k);
      if (n == "vertex1") i1 = int(k);
      if (n == "vertex2") i2 = int(k);
    }
    if (e.name == "vertex") {
      if (ix < 0 || iy < 0 || iz < 0) throw Error(path + ": PLY vertex lacks x, y or z");
      have_vertex = true;
    }
    if (e.name == "edge" && (i1 < 0 || i2 < 0))
      throw Error(path + ": PLY edge lacks vertex1 or vertex2");
    std::vector<double> vals(e.props.size());
    for (size_t c = 0; c < e.count; ++c) {
      for (size_t k = 0; k < e.props.size(); ++k) {
        const auto& p = e.props[k];
        if (p.list) {
          const double n = value(p.count_type);
          if (n < 0 || n > 1e6) throw Error(path + ": bad PLY list length");
          for (int q = 0; q < int(n); ++q) value(p.type);
          vals[k] = 0;
        } else {
          vals[k] = value(p.type);
        }
      }
      if (e.name == "vertex") {
        verts.emplace_back(float(vals[size_t(ix)]), float(vals[size_t(iy)]),
                           float(vals[size_t(iz)]));
        if (!verts.back().allFinite()) throw Error(path + ": non-finite PLY vertex");
      } else if (e.name == "edge") {
        edges.emplace_back(int64_t(vals[size_t(i1)]), int64_t(vals[size_t(i2)]));
      }
    }
  }
  if (!have_vertex) throw Error(path + ": PLY file has no vertex element");
  // Chains of edges a -> b, root first.
  const int64_t nv = int64_t(verts.size());
  std::vector<int64_t> next(verts.size(), -1);
  std::vector<int32_t> has_prev(verts.size(), 0);
  for (const auto& [a, b] : edges) {
    if (a < 0 || b < 0 || a >= nv || b >= nv || a == b)
      throw Error(path + ": PLY edge index out of range");
    if (next[size_t(a)] >= 0 || has_prev[size_t(b)])
      throw Error(path + ": PLY edges do not form simple polylines");
    next[size_t(a)] = b;
    has_prev[size_t(b)] = 1;
  }
  Strands s;
  std::vector<int32_t> used(verts.size(), 0);
  std::vector<Eigen::Vector3f> pts;
  for (int64_t v = 0; v < nv; ++v) {
    if (has_prev[size_t(v)]) continue;
    pts.clear();
    for (int64_t w = v; w >= 0; w = next[size_t(w)]) {
      used[size_t(w)] = 1;
      pts.push_back(verts[size_t(w)]);
    }
    s.add(pts);
  }
  for (int32_t u : used)
    if (!u) throw Error(path + ": PLY edges form a cycle");
  return s;
}

std::vector<Eigen::Vector3f> resamplePolyline(const Eigen::Vector3f* pts, size_t n, int m,
                                              const Eigen::Vector3f& stub_dir, float stub_length) {
  std::vector<Eigen::Vector3f> out;
  if (n == 0 || m < 2) return out;
  out.reserve(size_t(m));
  // Cumulative arc length in double: long strands of many short steps stay exact.
  std::vector<double> cum(n, 0.0);
  for (size_t i = 1; i < n; ++i) cum[i] = cum[i - 1] + double((pts[i] - pts[i - 1]).norm());
  const double total = cum.back();
  if (!(total > 1e-6)) {
    Eigen::Vector3f d = stub_dir.norm() > 0 ? stub_dir.normalized() : Eigen::Vector3f(0, -1, 0);
    for (int k = 0; k < m; ++k) out.push_back(pts[0] + d * (stub_length * float(k) / float(m - 1)));
    return out;
  }
  out.push_back(pts[0]);
  size_t seg = 1;
  for (int k = 1; k < m - 1; ++k) {
    const double target = total * double(k) / double(m - 1);
    while (seg < n - 1 && cum[seg] < target) ++seg;
    const double len = cum[seg] - cum[seg - 1];
    const double t = len > 0 ? (target - cum[seg - 1]) / len : 0.0;
    out.push_back(
        (pts[seg - 1].cast<double>() + t * (pts[seg] - pts[seg - 1]).cast<double>()).cast<float>());
  }
  out.push_back(pts[n - 1]);
  return out;
}

}  // namespace hairgraph
