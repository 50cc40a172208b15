// Readers and writers of other tools' hair files.
#include "hairgraph/hairio.h"

#include "hairgraph/fs.h"
#include "hairgraph/node.h"
#include "path_util.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

namespace hairgraph {

namespace {

// Bounds-checked little-endian reads from a byte string.
struct Bytes {
  const std::string& data;
  const std::string& path;
  size_t pos = 0;
  size_t left() const { return data.size() - pos; }
  void need(uint64_t n, const char* what) const {
    if (n > left())
      throw Error(path + ": truncated (" + what + " needs " + std::to_string(n) + " bytes, " +
                  std::to_string(left()) + " left)");
  }
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, data.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  Eigen::Vector3f point(const char* what) {
    need(12, what);
    float f[3];
    std::memcpy(f, data.data() + pos, 12);
    pos += 12;
    if (!std::isfinite(f[0]) || !std::isfinite(f[1]) || !std::isfinite(f[2]))
      throw Error(path + ": non-finite " + what);
    return {f[0], f[1], f[2]};
  }
};

template <class T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

void putPoint(std::string& out, const Eigen::Vector3f& p) {
  put<float>(out, p.x());
  put<float>(out, p.y());
  put<float>(out, p.z());
}

}  // namespace

// ---------------------------------------------------------------- USC-HairSalon .data

Strands readUscData(const std::string& path) {
  const std::string data = readFile(path);
  Bytes b{data, path};
  const int32_t ns = b.get<int32_t>("numStrands");
  if (ns < 0) throw Error(path + ": negative strand count");
  // Each strand takes at least its 4-byte count: refuse counts the file cannot hold.
  b.need(4ull * uint64_t(ns), "strand counts");
  Strands s;
  s.offsets.reserve(size_t(ns) + 1);
  s.points.reserve(b.left() / 12);
  for (int32_t i = 0; i < ns; ++i) {
    const int32_t nv = b.get<int32_t>("numVertices");
    if (nv < 0)
      throw Error(path + ": strand " + std::to_string(i) + " has a negative vertex count");
    b.need(12ull * uint64_t(nv), "strand vertices");
    for (int32_t k = 0; k < nv; ++k) s.points.push_back(b.point("vertex"));
    s.offsets.push_back(uint32_t(s.points.size()));
  }
  if (b.left() != 0)
    throw Error(path + ": " + std::to_string(b.left()) +
                " bytes after the last strand (not a .data file?)");
  return s;
}

void writeUscData(const std::string& path, const Strands& s) {
  std::string out;
  out.reserve(4 + 4 * s.count() + 12 * s.points.size());
  put<int32_t>(out, int32_t(s.count()));
  for (size_t i = 0; i < s.count(); ++i) {
    put<int32_t>(out, int32_t(s.size(i)));
    for (size_t k = 0; k < s.size(i); ++k) putPoint(out, s.strand(i)[k]);
  }
  writeFileAtomic(path, out);
}

// ---------------------------------------------------------------- Cem Yuksel .hair

CyHair readCyHair(const std::string& path) {
  const std::string data = readFile(path);
  if (data.size() < 128 || std::memcmp(data.data(), "HAIR", 4) != 0)
    throw Error(path + ": not a .hair file (no HAIR header)");
  Bytes b{data, path, 4};
  const uint32_t ns = b.get<uint32_t>("numStrands");
  const uint32_t np = b.get<uint32_t>("numPoints");
  const uint32_t flags = b.get<uint32_t>("flags");
  const uint32_t dseg = b.get<uint32_t>("defaultSegments");
  CyHair h;
  h.default_thickness = b.get<float>("defaultThickness");
  h.default_transparency = b.get<float>("defaultTransparency");
  for (int c = 0; c < 3; ++c) h.default_color[c] = b.get<float>("defaultColor");
  h.info.assign(data.data() + 40, 88);
  h.info.resize(std::strlen(h.info.c_str()));
  b.pos = 128;
  if (flags & ~0x1Fu) throw Error(path + ": unknown flags in .hair header");
  if (!(flags & 2u)) throw Error(path + ": .hair file has no point array");
  // Size check first: every array's length is fixed by the header.
  uint64_t expect = 128 + 12ull * np;
  if (flags & 1u) expect += 2ull * ns;
  if (flags & 4u) expect += 4ull * np;
  if (flags & 8u) expect += 4ull * np;
  if (flags & 16u) expect += 12ull * np;
  if (data.size() != expect)
    throw Error(path + ": file size " + std::to_string(data.size()) +
                " does not match the header (" + std::to_string(expect) + " bytes)");
  h.strands.offsets.reserve(size_t(ns) + 1);
  uint64_t sum = 0;
  for (uint32_t i = 0; i < ns; ++i) {
    const uint64_t seg = (flags & 1u) ? b.get<uint16_t>("segments") : dseg;
    sum += seg + 1;
    if (sum > np)
      throw Error(path + ": strand segments need more than the " + std::to_string(np) + " points");
    h.strands.offsets.push_back(uint32_t(sum));
  }
  if (sum != np)
    throw Error(path + ": strands use " + std::to_string(sum) + " points, header says " +
                std::to_string(np));
  h.strands.points.reserve(np);
  for (uint32_t i = 0; i < np; ++i) h.strands.points.push_back(b.point("point"));
  auto floats = [&](std::vector<float>& v, const char* what) {
    v.resize(np);
    for (auto& x : v) {
      x = b.get<float>(what);
      if (!std::isfinite(x)) throw Error(path + ": non-finite " + what);
    }
  };
  if (flags & 4u) floats(h.thickness, "thickness");
  if (flags & 8u) floats(h.transparency, "transparency");
  if (flags & 16u) {
    h.colors.reserve(np);
    for (uint32_t i = 0; i < np; ++i) h.colors.push_back(b.point("colour"));
  }
  return h;
}

void writeCyHair(const std::string& path, const CyHair& h) {
  const Strands& s = h.strands;
  const size_t np = s.points.size();
  bool same = true;
  for (size_t i = 0; i < s.count(); ++i) {
    if (s.size(i) < 1 || s.size(i) > 65536)
      throw Error(path + ": strand " + std::to_string(i) + " has " + std::to_string(s.size(i)) +
                  " points (.hair needs 1..65536)");
    if (s.size(i) != s.size(0)) same = false;
  }
  auto check = [&](size_t n, const char* what) {
    if (n != 0 && n != np) throw Error(path + ": " + what + " must hold one value per point");
  };
  check(h.thickness.size(), "thickness");
  check(h.transparency.size(), "transparency");
  check(h.colors.size(), "colours");
  uint32_t flags = 2u;
  if (!same) flags |= 1u;
  if (!h.thickness.empty()) flags |= 4u;
  if (!h.transparency.empty()) flags |= 8u;
  if (!h.colors.empty()) flags |= 16u;
  std::string out = "HAIR";
  put<uint32_t>(out, uint32_t(s.count()));
  put<uint32_t>(out, uint32_t(np));
  put<uint32_t>(out, flags);
  put<uint32_t>(out, s.count() ? uint32_t(s.size(0) - 1) : 0u);
  put<float>(out, h.default_thickness);
  put<float>(out, h.default_transparency);
  putPoint(out, h.default_color);
  std::string info = h.info.substr(0, 87);
  info.resize(88, '\0');
  out += info;
  if (!same)
    for (size_t i = 0; i < s.count(); ++i) put<uint16_t>(out, uint16_t(s.size(i) - 1));
  for (const auto& p : s.points) putPoint(out, p);
  for (float x : h.thickness) put<float>(out, x);
  for (float x : h.transparency) put<float>(out, x);
  for (const auto& c : h.colors) putPoint(out, c);
  writeFileAtomic(path, out);
}

// ---------------------------------------------------------------- AMD TressFX .tfx

TfxHair readTfx(const std::string& path) {
  const std::string data = readFile(path);
  if (data.size() < 160) throw Error(path + ": too short for a TressFX header (160 bytes)");
  Bytes b{data, path};
  const float version = b.get<float>("version");
  if (version != 4.0f)
    throw Error(path + ": TressFX version " + std::to_string(version) + " (expected 4)");
  const uint32_t ns = b.get<uint32_t>("numHairStrands");
  const uint32_t nv = b.get<uint32_t>("numVerticesPerStrand");
  uint32_t off[5];
  for (auto& o : off) o = b.get<uint32_t>("offsets");
  if (nv != 4 && nv != 8 && nv != 16 && nv != 32 && nv != 64)
    throw Error(path + ": numVerticesPerStrand " + std::to_string(nv) +
                " (TressFX accepts 4, 8, 16, 32 or 64)");
  if (ns == 0) throw Error(path + ": TressFX file has no strands");
  const uint64_t nvert = uint64_t(ns) * nv;
  auto range = [&](uint32_t o, uint64_t bytes, const char* what) {
    if (o < 160 || uint64_t(o) + bytes > data.size())
      throw Error(path + ": " + what + " (offset " + std::to_string(o) + ", " +
                  std::to_string(bytes) + " bytes) lies outside the " +
                  std::to_string(data.size()) + "-byte file");
  };
  if (off[0] == 0) throw Error(path + ": TressFX file has no vertex positions");
  range(off[0], 16 * nvert, "vertex positions");
  if (off[1]) range(off[1], 8ull * ns, "strand UVs");
  if (off[2]) range(off[2], 8 * nvert, "vertex UVs");
  if (off[3]) range(off[3], 4ull * ns, "strand thickness");
  for (int k = 4; k < 5; ++k)
    if (off[k] && (off[k] < 160 || off[k] > data.size()))
      throw Error(path + ": vertex colour offset lies outside the file");
  TfxHair h;
  h.vertices_per_strand = int(nv);
  h.strands.points.reserve(size_t(nvert));
  h.inverse_mass.reserve(size_t(nvert));
  h.strands.offsets.reserve(size_t(ns) + 1);
  b.pos = off[0];
  for (uint32_t i = 0; i < ns; ++i) {
    for (uint32_t k = 0; k < nv; ++k) {
      h.strands.points.push_back(b.point("vertex position"));
      const float w = b.get<float>("inverse mass");
      if (!std::isfinite(w) || w < 0) throw Error(path + ": bad inverse mass (position w)");
      h.inverse_mass.push_back(w);
    }
    h.strands.offsets.push_back(uint32_t(h.strands.points.size()));
  }
  if (off[1]) {
    b.pos = off[1];
    h.strand_uv.reserve(ns);
    for (uint32_t i = 0; i < ns; ++i) {
      const float u = b.get<float>("strand UV"), v = b.get<float>("strand UV");
      if (!std::isfinite(u) || !std::isfinite(v)) throw Error(path + ": non-finite strand UV");
      h.strand_uv.emplace_back(u, v);
    }
  }
  return h;
}

Strands readHairFile(const std::string& path) {
  const std::string e = detail::lowerExt(path);
  if (e == "data") return readUscData(path);
  if (e == "hair") return readCyHair(path).strands;
  if (e == "tfx") return readTfx(path).strands;
  if (e == "hgs") return readStrands(path);
  if (e == "ply") return readStrandsPly(path);
  throw Error(path + ": unknown hair file type '." + e + "' (.data, .hair, .tfx, .hgs, .ply)");
}

}  // namespace hairgraph
