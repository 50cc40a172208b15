// Dense grid sets; their files (OpenVDB) are read and written by libhairgraph_vdb.so
// (vdb_module.cpp), loaded on the first grid file a process touches.
#include "hairgraph/grid.h"

#include "core_module.h"
#include "hairgraph/node.h"

namespace hairgraph {

namespace {

struct VdbModule {
  bool (*read)(const std::string*, GridSet*, std::string*) = nullptr;
  bool (*write)(const std::string*, const GridSet*, std::string*) = nullptr;
};

const VdbModule& vdbModule() {
  static const VdbModule m = [] {
    const std::string file = "libhairgraph_vdb.so";
    void* h = detail::coreModule(file, "OpenVDB, for grid files");
    VdbModule r;
    r.read =
        reinterpret_cast<decltype(r.read)>(detail::coreModuleSymbol(h, file, "hairgraph_vdb_read"));
    r.write = reinterpret_cast<decltype(r.write)>(
        detail::coreModuleSymbol(h, file, "hairgraph_vdb_write"));
    return r;
  }();
  return m;
}

}  // namespace

const std::vector<float>& GridSet::scalar(const std::string& name) const {
  auto it = scalars.find(name);
  if (it == scalars.end()) throw Error("grid set has no float grid '" + name + "'");
  return it->second;
}

const std::vector<Eigen::Vector3f>& GridSet::vector(const std::string& name) const {
  auto it = vectors.find(name);
  if (it == vectors.end()) throw Error("grid set has no vector grid '" + name + "'");
  return it->second;
}

GridSet readGrids(const std::string& path) {
  GridSet g;
  std::string err;
  if (!vdbModule().read(&path, &g, &err)) throw Error(err);
  return g;
}

void writeGrids(const std::string& path, const GridSet& grids) {
  std::string err;
  if (!vdbModule().write(&path, &grids, &err)) throw Error(err);
}

}  // namespace hairgraph
