/// @file cache.h
/// @brief The content-addressed cache of node outputs.
///
/// Layout of a cache folder:
/// ```
/// entries/<key>/manifest.json   complete entries only (a folder renamed into place)
/// entries/<key>/outputs/<port><ext>
/// entries/<key>/pictures/...
/// tmp/<key>.<pid>.<n>/          entries being written; a killed run leaves these, never
///                               half entries
/// last/<instance>.key           the key an instance had in the latest run (for explain, gc)
/// locks/<key>                   flock: one writer per key, concurrent runs wait and reuse
/// lock                          flock: shared by runs, exclusive for gc and clear
/// hashmemo.json                 stat memo of input files: content hash, photo size
/// plugins.json                  stat memo of node plugins' descriptors (plugin.h)
/// ```
/// The key hashes the node type, node version, canonical parameter values, the view(s)
/// and the content hashes of every input (upstream outputs' hashes: early cutoff).
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hairgraph/node.h"

namespace hairgraph {

/// What goes into a cache key, kept in the manifest so `explain` can say what differs.
struct KeyIngredients {
  struct Item {
    std::string hash;    ///< content hash of the file
    std::string view;    ///< view name when the file belongs to a view
    std::string source;  ///< producer "node[view].port" or the file path (not in the key)
  };
  std::string type;
  int version = 0;
  std::string view;  ///< the instance's view ("" if not per view)
  double azimuth_deg = 0.0;
  std::vector<View> views;  ///< all capture views (nodes may read them)
  std::map<std::string, std::string> params;
  std::vector<std::pair<std::string, std::vector<Item>>> inputs;  ///< port -> files

  /// The canonical text that is hashed; independent of paths, machines and time.
  std::string text() const;
  /// hashBytes(text()).
  std::string key() const;
  /// Human-readable differences from an older set ("parameter factor: 2 -> 3", ...).
  std::vector<std::string> differences(const KeyIngredients& old) const;
};

struct OutputRecord {
  std::string file;  ///< relative to the entry folder ("outputs/mask.png")
  std::string hash;
  unsigned long long size = 0;
};

/// manifest.json of an entry.
struct Manifest {
  int format = 1;
  std::string key;
  std::string id;  ///< instance that made it
  KeyIngredients ingredients;
  std::map<std::string, OutputRecord> outputs;  ///< port -> file
  std::vector<std::string> pictures;            ///< relative to entry/pictures
  std::vector<std::string> warnings;
  double seconds = 0.0;
  std::string created;  ///< UTC ISO time

  std::string toJson() const;
  static Manifest fromJson(const std::string& text);  ///< throws Error
};

/// An flock held until destruction.
class FileLock {
 public:
  FileLock(const std::string& path, bool exclusive);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
};

struct CacheUsage {
  unsigned long long bytes = 0;
  size_t entries = 0;
  size_t temporary = 0;  ///< leftover temporary entries
  std::map<std::string, std::pair<size_t, unsigned long long>> by_type;  ///< entries, bytes
};

class Cache {
 public:
  /// Opens a cache folder, creating it unless `create` is false (a run reads the memos
  /// before it knows that the graph is valid; it creates the folder then).
  explicit Cache(const std::string& dir, bool create = true);
  /// Creates the folder and its subfolders. Throws Error.
  void createFolders() const;
  const std::string& dir() const { return dir_; }

  /// Shared for runs, exclusive for gc/clear.
  std::unique_ptr<FileLock> lockCache(bool exclusive) const;
  /// Exclusive per-key lock: the holder writes or reuses the entry.
  std::unique_ptr<FileLock> lockKey(const std::string& key) const;

  std::string entryDir(const std::string& key) const;
  /// The manifest of a complete entry whose files are all there, or nothing.
  std::optional<Manifest> lookup(const std::string& key) const;

  /// A new temporary entry folder (with outputs/ and pictures/).
  std::string beginEntry(const std::string& key) const;
  /// Writes the manifest into the temporary entry and renames it into place (replacing an
  /// older entry of the same key, for --force). Call with the key lock held.
  void commitEntry(const std::string& tmp, const Manifest& m) const;
  /// Removes a temporary entry (failed node).
  void abortEntry(const std::string& tmp) const;
  /// Removes temporary entries left by dead processes.
  void removeStaleTemporaries() const;

  /// Content hash of an input file, through the stat memo.
  std::string hashInput(const std::string& path);
  /// A photo's displayed size (readPhotoSize), through the same stat memo.
  std::pair<int, int> photoSize(const std::string& path);
  /// Writes the stat memo (merged with what is on disk).
  void saveMemo();

  void recordLast(const std::string& instance_id, const std::string& key) const;
  std::optional<std::string> lastKey(const std::string& instance_id) const;

  CacheUsage usage() const;
  /// Removes entries no instance points at (last/), temporaries and lock files. Returns
  /// bytes freed. Takes the exclusive lock.
  unsigned long long gc();
  /// Removes everything. Takes the exclusive lock.
  void clear();
  /// Checks every entry: manifest readable, output files present with their hashes.
  /// Returns the problems found (empty = healthy).
  std::vector<std::string> verify() const;

 private:
  /// What is known of one file's content while its stat stays the same.
  struct Memo {
    unsigned long long size = 0, mtime_ns = 0, inode = 0;
    std::string hash;           ///< empty: not hashed yet
    int width = 0, height = 0;  ///< 0: photo size not read yet
  };
  std::string dir_;
  std::mutex memo_mutex_;
  std::map<std::string, Memo> memo_;
  bool memo_loaded_ = false, memo_dirty_ = false;
  void loadMemo();
  /// The memo of `path` if its stat still matches, else a fresh one (not yet stored), and
  /// whether the file has been quiet long enough to be remembered.
  Memo memoOf(const std::string& path, bool& rememberable);
  void remember(const std::string& path, const Memo& m);
};

}  // namespace hairgraph
