/// @file plugin.h
/// @brief Finding and loading node plugins (shared libraries) on the plugin search path.
///
/// A plan only needs each node type's descriptor (name, version, spec); the library itself
/// is needed only when an instance runs. With a descriptor memo (useMemo), a type whose
/// plugin file is unchanged since it was last loaded (same size, mtime, inode, and the same
/// hairgraph libraries) is described from the memo and loaded on the first run() only, so a
/// run where everything is cached loads no plugin at all.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hairgraph/node.h"

namespace hairgraph {

namespace detail {
struct PluginLibrary;
}

/// One node type. Once loaded, the library stays loaded for the lifetime of the process.
struct Plugin {
  std::string path;  ///< the shared library file
  std::string type;  ///< descriptor's type_name (equal to the file name)
  int node_version = 0;
  const NodeSpec* spec = nullptr;
  int version() const { return node_version; }
  /// The run function, loading the library first if the descriptor came from the memo.
  /// Throws Error if the library cannot be loaded, or no longer has the descriptor the plan
  /// was built from (rebuilt since: the cache keys would be wrong).
  RunFunction run() const;
  /// Whether the library is loaded (tests).
  bool loaded() const;

  std::shared_ptr<detail::PluginLibrary> library;  ///< the memo'd spec and the load state
};

/// The node types reachable on the search path. A type `T` is the file `T.so` in the first
/// folder of the path that holds one.
class PluginRegistry {
 public:
  /// Search path: the build's plugin folder (HAIRGRAPH_PLUGIN_DIR), then every folder of
  /// the colon-separated HAIRGRAPH_PLUGIN_PATH.
  PluginRegistry();
  /// An explicit search path (tests).
  explicit PluginRegistry(std::vector<std::string> dirs);
  ~PluginRegistry();
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;

  const std::vector<std::string>& searchPath() const { return dirs_; }
  /// Describe plugins from (and record them in) this descriptor memo file, e.g. the cache's
  /// plugins.json. Call before find().
  void useMemo(const std::string& path);
  /// Writes the descriptor memo if find() loaded a plugin it did not know (atomic, merged
  /// with what is on disk). Throws Error if it cannot be written.
  void saveMemo();
  /// The plugin for a node type, described on first use; nullptr if no file provides it.
  /// Throws Error if the file exists but cannot be loaded or has the wrong ABI.
  const Plugin* find(const std::string& type);
  /// Every node type name found on the search path (file names), sorted, without loading.
  std::vector<std::string> available() const;

  /// Loads one plugin file and checks its ABI version and entry point. Throws Error naming
  /// the file (and both versions on an ABI mismatch). The handle is kept open forever.
  static Plugin loadFile(const std::string& path);

 private:
  std::vector<std::string> dirs_;
  std::map<std::string, std::unique_ptr<Plugin>> loaded_;
  std::string memo_path_;
  std::map<std::string, std::string> memo_;  ///< plugin path -> its memo entry (JSON text)
  bool memo_dirty_ = false;
};

/// The default search path (see PluginRegistry()).
std::vector<std::string> defaultPluginPath();

namespace detail {
/// JSON text of a spec, and back (the descriptor memo). specFromJson throws Error.
std::string specToJson(const NodeSpec& spec);
NodeSpec specFromJson(const std::string& text);
}  // namespace detail

}  // namespace hairgraph
