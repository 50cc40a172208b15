// Plugin loading. Handles are never closed: specs and run functions live in the library,
// and unloading while any pointer into it survives would be a use-after-free.
//
// Loading a plugin binds the symbols of every library it needs (OpenCV, OpenVDB, dlib, ...,
// about 250 of them): most of a no-op run's time before the descriptor memo. The memo keeps
// what a plan needs (type, version, spec) per plugin file, keyed by the file's size, mtime
// and inode and by the hairgraph libraries' own (a spec may come from code in them); the
// library is loaded when an instance first runs, and checked then against the memo.
#include "hairgraph/plugin.h"
#include "hairgraph/paths.h"

#include <dlfcn.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "hairgraph/fs.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace hairgraph {

namespace detail {

struct PluginLibrary {
  std::mutex mutex;
  const NodeDescriptor* descriptor = nullptr;  ///< set once loaded
  NodeSpec spec;                               ///< from the memo
  std::string spec_json;                       ///< what the loaded library must still say
};

std::string specToJson(const NodeSpec& s) {
  auto ports = [](const std::vector<PortSpec>& ps) {
    json a = json::array();
    for (const auto& p : ps)
      a.push_back({{"name", p.name},
                   {"type", p.type},
                   {"doc", p.doc},
                   {"optional", p.optional},
                   {"list", p.list},
                   {"extension", p.extension}});
    return a;
  };
  json j;
  j["doc"] = s.doc;
  j["inputs"] = ports(s.inputs);
  j["outputs"] = ports(s.outputs);
  j["params"] = json::array();
  for (const auto& p : s.params)
    j["params"].push_back({{"name", p.name},
                           {"type", (int)p.type},
                           {"default", p.default_value},
                           {"min", p.min},
                           {"max", p.max},
                           {"doc", p.doc},
                           {"choices", p.choices}});
  return j.dump();
}

NodeSpec specFromJson(const std::string& text) {
  try {
    json j = json::parse(text);
    auto ports = [](const json& a) {
      std::vector<PortSpec> ps;
      for (const auto& p : a)
        ps.push_back({p.at("name").get<std::string>(), p.at("type").get<std::string>(),
                      p.at("doc").get<std::string>(), p.at("optional").get<bool>(),
                      p.at("list").get<bool>(), p.at("extension").get<std::string>()});
      return ps;
    };
    NodeSpec s;
    s.doc = j.at("doc").get<std::string>();
    s.inputs = ports(j.at("inputs"));
    s.outputs = ports(j.at("outputs"));
    for (const auto& p : j.at("params"))
      s.params.push_back({p.at("name").get<std::string>(), (ParamType)p.at("type").get<int>(),
                          p.at("default").get<std::string>(), p.at("min").get<double>(),
                          p.at("max").get<double>(), p.at("doc").get<std::string>(),
                          p.at("choices").get<std::vector<std::string>>()});
    return s;
  } catch (const json::exception& e) {
    throw Error(std::string("bad plugin descriptor memo: ") + e.what());
  }
}

}  // namespace detail

namespace {

// "size mtime_ns inode" of a file, or "" if it does not exist.
std::string statText(const std::string& path, unsigned long long* mtime_ns = nullptr) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  unsigned long long m = (unsigned long long)st.st_mtim.tv_sec * 1000000000ull + st.st_mtim.tv_nsec;
  if (mtime_ns) *mtime_ns = m;
  return std::to_string(st.st_size) + " " + std::to_string(m) + " " + std::to_string(st.st_ino);
}

// The plugin ABI and the hairgraph libraries of this process: a memo entry made by another
// build of them is not trusted.
const std::string& hostFingerprint() {
  static const std::string fp = [] {
    std::string s = "abi " + std::to_string(kAbiVersion);
    Dl_info self{};
    if (dladdr(reinterpret_cast<void*>(&defaultPluginPath), &self) && self.dli_fname) {
      fs::path lib = fs::absolute(self.dli_fname);
      for (const fs::path& f : {lib, lib.parent_path() / "libhairgraph_core.so"})
        s += "; " + f.string() + " " + statText(f.string());
    }
    return s;
  }();
  return fp;
}

}  // namespace

RunFunction Plugin::run() const {
  std::lock_guard<std::mutex> lock(library->mutex);
  if (!library->descriptor) {
    Plugin p = PluginRegistry::loadFile(path);
    if (p.type != type || p.node_version != node_version ||
        detail::specToJson(*p.spec) != library->spec_json)
      throw Error("plugin " + path + " changed since this run read its descriptor (node " + type +
                  " version " + std::to_string(node_version) + ", now " + p.type + " version " +
                  std::to_string(p.node_version) + "): run again");
    library->descriptor = p.library->descriptor;
  }
  return library->descriptor->run;
}

bool Plugin::loaded() const {
  std::lock_guard<std::mutex> lock(library->mutex);
  return library->descriptor != nullptr;
}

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
  p.type = d->type_name;
  p.node_version = d->node_version;
  p.spec = &d->spec();
  p.library = std::make_shared<detail::PluginLibrary>();
  p.library->descriptor = d;
  return p;
}

void PluginRegistry::useMemo(const std::string& path) {
  memo_path_ = path;
  memo_.clear();
  try {
    json j = json::parse(readFile(path));
    for (const auto& [file, e] : j.items()) memo_[file] = e.dump();
  } catch (const std::exception&) {
    // missing or damaged memo: load the plugins
  }
}

void PluginRegistry::saveMemo() {
  if (memo_path_.empty() || !memo_dirty_) return;
  json j = json::object();
  try {
    j = json::parse(readFile(memo_path_));  // keep other plugin folders' entries
  } catch (const std::exception&) {
  }
  for (const auto& [file, e] : memo_) j[file] = json::parse(e);
  writeFileAtomic(memo_path_, j.dump() + "\n");
  memo_dirty_ = false;
}

const Plugin* PluginRegistry::find(const std::string& type) {
  auto it = loaded_.find(type);
  if (it != loaded_.end()) return it->second.get();
  for (const auto& dir : dirs_) {
    fs::path f = fs::path(dir) / (type + ".so");
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) continue;
    const std::string file = f.string();
    unsigned long long mtime = 0;
    const std::string st = memo_path_.empty() ? "" : statText(file, &mtime);
    auto m = memo_.find(file);
    if (!st.empty() && m != memo_.end()) {
      try {
        json e = json::parse(m->second);
        if (e.at("stat").get<std::string>() == st &&
            e.at("host").get<std::string>() == hostFingerprint() &&
            e.at("type").get<std::string>() == type) {
          auto p = std::make_unique<Plugin>();
          p->path = file;
          p->type = type;
          p->node_version = e.at("version").get<int>();
          p->library = std::make_shared<detail::PluginLibrary>();
          p->library->spec_json = e.at("spec").get<std::string>();
          p->library->spec = detail::specFromJson(p->library->spec_json);
          p->spec = &p->library->spec;
          return (loaded_[type] = std::move(p)).get();
        }
      } catch (const std::exception&) {
        // a damaged entry: load the plugin and replace it
      }
    }
    auto p = std::make_unique<Plugin>(loadFile(file));
    if (p->type != type)
      throw Error("plugin " + file + " names its node type '" + p->type +
                  "', but its file name says '" + type + "'");
    // A file rewritten within its timestamp granularity could keep its stat: only remember
    // plugins that have been quiet for a while (as the input hash memo does).
    auto now = std::chrono::system_clock::now().time_since_epoch();
    unsigned long long now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now).count();
    if (!st.empty() && now_ns > mtime + 2000000000ull) {
      json e = {{"stat", st},
                {"host", hostFingerprint()},
                {"type", p->type},
                {"version", p->node_version},
                {"spec", detail::specToJson(*p->spec)}};
      memo_[file] = e.dump();
      memo_dirty_ = true;
    }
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
