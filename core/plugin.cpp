// Plugin loading. Handles are never closed: specs and run functions live in the library,
// and unloading while any pointer into it survives would be a use-after-free.
#include "hairgraph/plugin.h"
#include "hairgraph/paths.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace hairgraph {

std::vector<std::string> defaultPluginPath() {
  std::vector<std::string> dirs;
#ifdef HAIRGRAPH_PLUGIN_DIR
  dirs.push_back(HAIRGRAPH_PLUGIN_DIR);
#endif
  if (const char* env = std::getenv("HAIRGRAPH_PLUGIN_PATH")) {
    std::stringstream in(env);
    std::string d;
    while (std::getline(in, d, ':'))
      if (!d.empty()) dirs.push_back(d);
  }
  return dirs;
}

PluginRegistry::PluginRegistry() : dirs_(defaultPluginPath()) {}
PluginRegistry::PluginRegistry(std::vector<std::string> dirs) : dirs_(std::move(dirs)) {}
PluginRegistry::~PluginRegistry() = default;

Plugin PluginRegistry::loadFile(const std::string& path) {
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    throw Error("cannot load plugin " + path + ": " + (why ? why : "unknown dlopen error"));
  }
  using Entry = const NodeDescriptor* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, HAIRGRAPH_ENTRY_NAME));
  if (!entry) {
    dlclose(handle);
    throw Error("plugin " + path + " does not export " HAIRGRAPH_ENTRY_NAME "()");
  }
  const NodeDescriptor* d = entry();
  if (!d) throw Error("plugin " + path + ": " HAIRGRAPH_ENTRY_NAME "() returned null");
  // abi_version is the first member in every ABI version, so it is safe to read here.
  if (d->abi_version != kAbiVersion)
    throw Error("plugin " + path + " was built for plugin ABI version " +
                std::to_string(d->abi_version) + ", but this hairgraph uses ABI version " +
                std::to_string(kAbiVersion) + ": rebuild the plugin");
  if (!d->type_name || !*d->type_name || !d->spec || !d->run)
    throw Error("plugin " + path + ": incomplete descriptor (name, spec and run are required)");
  Plugin p;
  p.path = path;
  p.descriptor = d;
  p.spec = &d->spec();
  p.type = d->type_name;
  return p;
}

const Plugin* PluginRegistry::find(const std::string& type) {
  auto it = loaded_.find(type);
  if (it != loaded_.end()) return it->second.get();
  for (const auto& dir : dirs_) {
    fs::path f = fs::path(dir) / (type + ".so");
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) continue;
    auto p = std::make_unique<Plugin>(loadFile(f.string()));
    if (p->type != type)
      throw Error("plugin " + f.string() + " names its node type '" + p->type +
                  "', but its file name says '" + type + "'");
    return (loaded_[type] = std::move(p)).get();
  }
  return nullptr;
}

std::vector<std::string> PluginRegistry::available() const {
  std::set<std::string> names;
  for (const auto& dir : dirs_) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const fs::path& p = it->path();
      if (p.extension() == ".so" && it->is_regular_file(ec)) names.insert(p.stem().string());
    }
  }
  return {names.begin(), names.end()};
}

}  // namespace hairgraph
