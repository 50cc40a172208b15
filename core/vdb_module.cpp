// libhairgraph_vdb.so: dense grids <-> OpenVDB files, behind readGrids and writeGrids
// (grid.cpp). All grids of a file share one linear transform whose index (0,0,0) is the
// centre of dense voxel (0,0,0); the dense dims are stored as metadata. A module of its own
// so that plugins without grids (segment, orient2d, landmarks, ...) do not bind OpenVDB's
// ~60 k symbols when they load (core_module.h).
#include "hairgraph/grid.h"

#include "hairgraph/fs.h"
#include "hairgraph/node.h"

#include <openvdb/openvdb.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>
#include <xxhash.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>

namespace hairgraph {

namespace {

void initVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::math::Transform::Ptr makeTransform(const GridFrame& f) {
  auto t = openvdb::math::Transform::createLinearTransform(f.voxel);
  t->postTranslate(openvdb::Vec3d(f.origin.x(), f.origin.y(), f.origin.z()));
  return t;
}

void putDims(openvdb::MetaMap& m, const GridFrame& f) {
  m.insertMeta("hairgraph:nx", openvdb::Int32Metadata(f.nx));
  m.insertMeta("hairgraph:ny", openvdb::Int32Metadata(f.ny));
  m.insertMeta("hairgraph:nz", openvdb::Int32Metadata(f.nz));
}

bool getDims(const openvdb::MetaMap& m, int& nx, int& ny, int& nz) {
  auto x = m.getMetadata<openvdb::Int32Metadata>("hairgraph:nx");
  auto y = m.getMetadata<openvdb::Int32Metadata>("hairgraph:ny");
  auto z = m.getMetadata<openvdb::Int32Metadata>("hairgraph:nz");
  if (!x || !y || !z) return false;
  nx = x->value();
  ny = y->value();
  nz = z->value();
  return true;
}

template <class GridT, class DenseT, class Conv>
void fillDense(const GridT& grid, const GridFrame& f, const openvdb::Coord& off,
               std::vector<DenseT>& out, Conv conv, const std::string& path) {
  out.assign(f.size(), conv(grid.background()));
  for (auto it = grid.cbeginValueOn(); it; ++it) {
    openvdb::CoordBBox b;
    it.getBoundingBox(b);
    const DenseT v = conv(*it);
    for (int k = b.min().z(); k <= b.max().z(); ++k)
      for (int j = b.min().y(); j <= b.max().y(); ++j)
        for (int i = b.min().x(); i <= b.max().x(); ++i) {
          if (!f.inside(i - off.x(), j - off.y(), k - off.z()))
            throw Error(path + ": grid '" + grid.getName() + "' has voxels outside its " +
                        std::to_string(f.nx) + "x" + std::to_string(f.ny) + "x" +
                        std::to_string(f.nz) + " frame");
          out[f.index(i - off.x(), j - off.y(), k - off.z())] = v;
        }
  }
}

// fillDense's inverse: the dense values in frame order as a grid whose zero voxels stay
// background (the checksum's convention).
template <class GridT, class DenseT, class Conv>
openvdb::GridBase::Ptr sparseGrid(const GridFrame& f, const openvdb::math::Transform& xform,
                                  const std::string& name, const std::vector<DenseT>& vals,
                                  Conv conv) {
  using Value = typename GridT::ValueType;
  const Value zero(0.f);
  auto g = GridT::create(zero);
  g->setName(name);
  g->setTransform(xform.copy());
  auto acc = g->getAccessor();
  for (int k = 0; k < f.nz; ++k)
    for (int j = 0; j < f.ny; ++j)
      for (int i = 0; i < f.nx; ++i) {
        const Value v = conv(vals[f.index(i, j, k)]);
        if (v != zero) acc.setValue(openvdb::Coord(i, j, k), v);
      }
  putDims(*g, f);
  return g;
}

// Content checksum of the dense arrays as a reader will see them (zeros are background,
// so -0 reads back as +0). OpenVDB does not notice every truncation of a file; the checksum
// stored in the file metadata does.
std::string checksum(const GridSet& g) {
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset(st);
  const int dims[3] = {g.frame.nx, g.frame.ny, g.frame.nz};
  XXH3_64bits_update(st, dims, sizeof dims);
  // The normalised values go through one buffer per grid: the digest of a streamed hash
  // does not depend on how its input is split, so this equals the per-value updates that
  // earlier files were checked with, at a fraction of the calls.
  std::vector<float> norm;
  for (const auto& [name, vals] : g.scalars) {
    XXH3_64bits_update(st, name.data(), name.size() + 1);
    norm.resize(vals.size());
    for (size_t i = 0; i < vals.size(); ++i) norm[i] = vals[i] == 0.f ? 0.f : vals[i];
    XXH3_64bits_update(st, norm.data(), norm.size() * sizeof(float));
  }
  for (const auto& [name, vals] : g.vectors) {
    XXH3_64bits_update(st, name.data(), name.size() + 1);
    norm.resize(3 * vals.size());
    for (size_t i = 0; i < vals.size(); ++i) {
      const Eigen::Vector3f w = vals[i].isZero(0) ? Eigen::Vector3f::Zero() : vals[i];
      norm[3 * i] = w.x();
      norm[3 * i + 1] = w.y();
      norm[3 * i + 2] = w.z();
    }
    XXH3_64bits_update(st, norm.data(), norm.size() * sizeof(float));
  }
  const uint64_t h = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// Finishes a file OpenVDB wrote with file_bytes 0: fills in its size, and replaces the
// random UUID of its header with one made from the content, so that the same grids give
// the same bytes (the cache's early cutoff compares output hashes). Layout relied on:
// file metadata is name (uint32 length + bytes), type name (likewise), value size (uint32),
// value (native byte order), and the record occurs once; the header's UUID is 36 ASCII
// characters at byte 21 (magic 8, file version 4, library version 4 + 4, offsets flag 1).
void finishVdbFile(const std::string& path) {
  std::string text = readFile(path);
  auto lenPrefixed = [](const std::string& v) {
    const uint32_t n = uint32_t(v.size());
    return std::string(reinterpret_cast<const char*>(&n), sizeof n) + v;
  };
  const uint32_t eight = sizeof(int64_t);
  const int64_t zero = 0, bytes = int64_t(text.size());
  const std::string record = lenPrefixed("hairgraph:file_bytes") + lenPrefixed("int64") +
                             std::string(reinterpret_cast<const char*>(&eight), sizeof eight) +
                             std::string(reinterpret_cast<const char*>(&zero), sizeof zero);
  const size_t at = text.find(record);
  if (at == std::string::npos || text.find(record, at + 1) != std::string::npos)
    throw Error(path + ": cannot find the file-size record OpenVDB wrote");
  const size_t value_at = at + record.size() - sizeof zero;
  text.replace(value_at, sizeof bytes, reinterpret_cast<const char*>(&bytes), sizeof bytes);
  constexpr size_t kUuidAt = 21, kUuidLen = 36;
  if (text.size() < kUuidAt + kUuidLen || text[kUuidAt + 8] != '-' || text[kUuidAt + 13] != '-' ||
      text[kUuidAt + 18] != '-' || text[kUuidAt + 23] != '-')
    throw Error(path + ": unexpected OpenVDB header (no UUID at byte 21)");
  text.replace(kUuidAt, kUuidLen, kUuidLen, '0');
  const XXH128_hash_t h = XXH3_128bits(text.data(), text.size());
  char hex[33];
  std::snprintf(hex, sizeof hex, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  const std::string x(hex);
  const std::string uuid = x.substr(0, 8) + "-" + x.substr(8, 4) + "-" + x.substr(12, 4) + "-" +
                           x.substr(16, 4) + "-" + x.substr(20, 12);
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(std::streamoff(kUuidAt));
  f.write(uuid.data(), std::streamsize(uuid.size()));
  f.seekp(std::streamoff(value_at));
  f.write(reinterpret_cast<const char*>(&bytes), sizeof bytes);
  f.close();
  if (!f) throw Error(path + ": cannot finish the grid file");
}

}  // namespace

GridSet readVdb(const std::string& path) {
  initVdb();
  if (!std::ifstream(path)) throw Error(path + ": cannot open grid file");
  openvdb::GridPtrVecPtr grids;
  openvdb::MetaMap::Ptr meta;
  try {
    openvdb::io::File file(path);
    file.open(false);  // no delayed loading: damage shows up here, not later
    grids = file.getGrids();
    meta = file.getMetadata();
    file.close();
  } catch (const std::exception& e) {
    throw Error(path + ": not a readable OpenVDB file: " + e.what());
  }
  if (meta) {
    if (auto n = meta->getMetadata<openvdb::Int64Metadata>("hairgraph:file_bytes")) {
      std::error_code ec;
      const auto size = std::filesystem::file_size(path, ec);
      if (ec || int64_t(size) != n->value())
        throw Error(path + ": grid file is truncated or damaged (" + std::to_string(size) +
                    " bytes, expected " + std::to_string(n->value()) + ")");
    }
  }
  if (!grids || grids->empty()) throw Error(path + ": OpenVDB file holds no grids");
  GridSet set;
  GridFrame& f = set.frame;
  const auto& t0 = (*grids)[0]->transform();
  if (!t0.isLinear() || !t0.hasUniformScale())
    throw Error(path + ": grid transform is not a uniform linear transform");
  f.voxel = t0.voxelSize()[0];
  const openvdb::Vec3d o = t0.indexToWorld(openvdb::Vec3d(0, 0, 0));
  f.origin = Eigen::Vector3d(o.x(), o.y(), o.z());
  if (!(f.voxel > 0) || !std::isfinite(f.voxel) || !f.origin.allFinite())
    throw Error(path + ": grid transform is degenerate");
  for (const auto& g : *grids)
    if (g->transform() != t0) throw Error(path + ": grids do not share one transform");
  openvdb::Coord off(0, 0, 0);  // index of dense voxel (0,0,0)
  bool dims = meta && getDims(*meta, f.nx, f.ny, f.nz);
  if (!dims) dims = getDims(*(*grids)[0], f.nx, f.ny, f.nz);
  if (!dims) {
    // A foreign file: the frame is the union of the active voxels.
    openvdb::CoordBBox all;
    for (const auto& g : *grids) all.expand(g->evalActiveVoxelBoundingBox());
    if (all.empty()) throw Error(path + ": grids have no active voxels and no stored dims");
    const openvdb::Vec3d m = t0.indexToWorld(all.min());
    f.origin = Eigen::Vector3d(m.x(), m.y(), m.z());
    f.nx = all.dim().x();
    f.ny = all.dim().y();
    f.nz = all.dim().z();
    off = all.min();
  }
  if (f.nx <= 0 || f.ny <= 0 || f.nz <= 0 || double(f.nx) * f.ny * f.nz > 1e9)
    throw Error(path + ": bad grid dims " + std::to_string(f.nx) + "x" + std::to_string(f.ny) +
                "x" + std::to_string(f.nz));
  for (const auto& g : *grids) {
    const std::string name = g->getName();
    if (set.scalars.count(name) || set.vectors.count(name))
      throw Error(path + ": two grids named '" + name + "'");
    if (auto fg = openvdb::GridBase::grid<openvdb::FloatGrid>(g)) {
      fillDense(
          *fg, f, off, set.scalars[name], [](float v) { return v; }, path);
    } else if (auto vg = openvdb::GridBase::grid<openvdb::Vec3fGrid>(g)) {
      fillDense(
          *vg, f, off, set.vectors[name],
          [](const openvdb::Vec3f& v) { return Eigen::Vector3f(v.x(), v.y(), v.z()); }, path);
    }  // other grid types are not ours: ignored
  }
  if (meta) {
    if (auto sum = meta->getMetadata<openvdb::StringMetadata>("hairgraph:checksum"))
      if (sum->value() != checksum(set))
        throw Error(path + ": grid file is damaged or truncated (checksum mismatch)");
  }
  return set;
}

void writeVdb(const std::string& path, const GridSet& grids) {
  initVdb();
  const GridFrame& f = grids.frame;
  if (f.nx <= 0 || f.ny <= 0 || f.nz <= 0 || !(f.voxel > 0))
    throw Error(path + ": cannot write a grid set with an empty frame");
  const auto xform = makeTransform(f);
  // The sizes are checked first; then each grid is built in a task of its own beside the
  // checksum (one dense pass each; the file is written in the same order as before, so the
  // bytes do not change). hull, orient3d and diffuse write their grids at the end of their
  // run, on the serial chain of a re-segmenting rerun.
  std::vector<std::function<openvdb::GridBase::Ptr()>> build;
  for (const auto& [name, vals] : grids.scalars) {
    if (vals.size() != f.size())
      throw Error(path + ": float grid '" + name + "' has " + std::to_string(vals.size()) +
                  " values, frame needs " + std::to_string(f.size()));
    build.push_back([&f, &xform, &name = name, &vals = vals] {
      return sparseGrid<openvdb::FloatGrid>(f, *xform, name, vals, [](float v) { return v; });
    });
  }
  for (const auto& [name, vals] : grids.vectors) {
    if (vals.size() != f.size())
      throw Error(path + ": vector grid '" + name + "' has " + std::to_string(vals.size()) +
                  " values, frame needs " + std::to_string(f.size()));
    if (grids.scalars.count(name)) throw Error(path + ": grid name '" + name + "' used twice");
    build.push_back([&f, &xform, &name = name, &vals = vals] {
      return sparseGrid<openvdb::Vec3fGrid>(f, *xform, name, vals, [](const Eigen::Vector3f& v) {
        return openvdb::Vec3f(v.x(), v.y(), v.z());
      });
    });
  }
  if (build.empty()) throw Error(path + ": grid set holds no grids");
  openvdb::GridPtrVec out(build.size());
  std::string sum;
  tbb::task_group summing;
  summing.run([&] { sum = checksum(grids); });
  tbb::parallel_for(size_t(0), build.size(), [&](size_t i) { out[i] = build[i](); });
  summing.wait();
  openvdb::MetaMap meta;
  putDims(meta, f);
  meta.insertMeta("hairgraph:checksum", openvdb::StringMetadata(sum));
  writeAtomic(path, [&](const std::string& tmp) {
    // The file records its own size: OpenVDB may read a truncated tail without noticing,
    // the reader checks this instead. The size is known only once the file is written, so
    // it is written with 0 and patched in place (Int64 metadata has a fixed width) rather
    // than serialising every grid a second time.
    try {
      meta.insertMeta("hairgraph:file_bytes", openvdb::Int64Metadata(0));
      {
        openvdb::io::File file(tmp);
        // Active-mask compression only, no Blosc: OpenVDB compresses each 512-voxel leaf
        // buffer with its own Blosc/LZ4 call, twice (once to size it, once to write it), and
        // LZ4 clears its 16 kB state each time: 0.12 G instructions of orient3d's 0.29 G
        // write. The values read back are the same (Grid.WritesTheValuesItReads).
        file.setCompression(openvdb::io::COMPRESS_ACTIVE_MASK);
        file.write(out, meta);
        file.close();
      }
      finishVdbFile(tmp);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw Error(path + ": cannot write OpenVDB file: " + e.what());
    }
  });
}

}  // namespace hairgraph

// Exceptions do not cross the C entry points: the message comes back in err.
extern "C" __attribute__((visibility("default"))) bool hairgraph_vdb_read(const std::string* path,
                                                                          hairgraph::GridSet* out,
                                                                          std::string* err) {
  try {
    *out = hairgraph::readVdb(*path);
    return true;
  } catch (const std::exception& e) {
    *err = e.what();
    return false;
  }
}

extern "C" __attribute__((visibility("default"))) bool hairgraph_vdb_write(
    const std::string* path, const hairgraph::GridSet* grids, std::string* err) {
  try {
    hairgraph::writeVdb(*path, *grids);
    return true;
  } catch (const std::exception& e) {
    *err = e.what();
    return false;
  }
}
