// The cache. Correctness under kills and concurrency rests on three facts: an entry
// folder appears by one rename(2) of a fully written temporary folder; one process at a
// time holds a key's flock while it decides to reuse or write that key; gc and clear
// exclude runs through the cache-wide flock.
#include "hairgraph/cache.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "hairgraph/capture.h"
#include "hairgraph/fs.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace hairgraph {

namespace {

// Length-prefixed so that no value can forge another field.
std::string field(const std::string& s) { return std::to_string(s.size()) + ":" + s; }

std::string formatAzimuth(double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", a);
  return buf;
}

std::string sanitize(const std::string& id) {
  std::string s = id;
  for (char& c : s)
    if (!(std::isalnum((unsigned char)c) || c == '-' || c == '_' || c == '.')) c = '_';
  return s + "-" + hashBytes(id).substr(0, 8);
}

std::string nowIso() {
  std::time_t t = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&t, &utc);  // instances finish side by side: std::gmtime's buffer is shared
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buf;
}

unsigned long long dirSize(const fs::path& p) {
  unsigned long long total = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file(ec)) total += it->file_size(ec);
  return total;
}

}  // namespace

std::string KeyIngredients::text() const {
  std::ostringstream o;
  o << "hairgraph-cache-key 1\n";
  o << "type " << field(type) << "\nversion " << version << "\n";
  o << "view " << field(view) << " " << (view.empty() ? "" : formatAzimuth(azimuth_deg)) << "\n";
  o << "views";
  for (const auto& v : views) o << " " << field(v.name) << "@" << formatAzimuth(v.azimuth_deg);
  o << "\n";
  for (const auto& [k, v] : params) o << "param " << field(k) << " " << field(v) << "\n";
  for (const auto& [port, items] : inputs) {
    o << "input " << field(port) << " " << items.size() << "\n";
    for (const auto& it : items) o << " " << it.hash << " " << field(it.view) << "\n";
  }
  return o.str();
}

std::string KeyIngredients::key() const { return hashBytes(text()); }

std::vector<std::string> KeyIngredients::differences(const KeyIngredients& old) const {
  std::vector<std::string> d;
  if (type != old.type) d.push_back("node type " + old.type + " -> " + type);
  if (version != old.version)
    d.push_back("node version " + std::to_string(old.version) + " -> " + std::to_string(version));
  if (view != old.view || (!view.empty() && azimuth_deg != old.azimuth_deg))
    d.push_back("view " + old.view + " -> " + view);
  auto names = [](const std::vector<View>& vs) {
    std::string s;
    for (const auto& v : vs)
      s += (s.empty() ? "" : ",") + v.name + "@" + formatAzimuth(v.azimuth_deg);
    return s;
  };
  if (names(views) != names(old.views))
    d.push_back("capture views " + names(old.views) + " -> " + names(views));
  std::set<std::string> pnames;
  for (const auto& p : params) pnames.insert(p.first);
  for (const auto& p : old.params) pnames.insert(p.first);
  for (const auto& n : pnames) {
    auto a = old.params.find(n), b = params.find(n);
    std::string av = a == old.params.end() ? "(none)" : a->second;
    std::string bv = b == params.end() ? "(none)" : b->second;
    if (av != bv) d.push_back("parameter " + n + ": " + av + " -> " + bv);
  }
  std::map<std::string, std::vector<Item>> before(old.inputs.begin(), old.inputs.end());
  for (const auto& [port, items] : inputs) {
    auto it = before.find(port);
    std::vector<Item> prev = it == before.end() ? std::vector<Item>() : it->second;
    if (prev.size() != items.size()) {
      d.push_back("input " + port + ": " + std::to_string(prev.size()) + " -> " +
                  std::to_string(items.size()) + " files");
      continue;
    }
    for (size_t i = 0; i < items.size(); ++i)
      if (items[i].hash != prev[i].hash || items[i].view != prev[i].view)
        d.push_back("input " + port + ": content of " + items[i].source + " changed");
  }
  return d;
}

std::string Manifest::toJson() const {
  json j;
  j["format"] = format;
  j["key"] = key;
  j["id"] = id;
  json ing;
  ing["type"] = ingredients.type;
  ing["version"] = ingredients.version;
  ing["view"] = ingredients.view;
  ing["azimuth_deg"] = ingredients.azimuth_deg;
  ing["views"] = json::array();
  for (const auto& v : ingredients.views)
    ing["views"].push_back({{"name", v.name}, {"azimuth_deg", v.azimuth_deg}});
  ing["params"] = ingredients.params;
  ing["inputs"] = json::array();
  for (const auto& [port, items] : ingredients.inputs) {
    json arr = json::array();
    for (const auto& it : items)
      arr.push_back({{"hash", it.hash}, {"view", it.view}, {"source", it.source}});
    ing["inputs"].push_back({{"port", port}, {"items", arr}});
  }
  j["ingredients"] = ing;
  j["outputs"] = json::object();
  for (const auto& [port, o] : outputs)
    j["outputs"][port] = {{"file", o.file}, {"hash", o.hash}, {"size", o.size}};
  j["pictures"] = pictures;
  j["warnings"] = warnings;
  j["seconds"] = seconds;
  j["created"] = created;
  return j.dump(1) + "\n";
}

Manifest Manifest::fromJson(const std::string& text) {
  try {
    json j = json::parse(text);
    Manifest m;
    m.format = j.at("format").get<int>();
    if (m.format != 1) throw Error("unknown manifest format " + std::to_string(m.format));
    m.key = j.at("key").get<std::string>();
    m.id = j.at("id").get<std::string>();
    const json& ing = j.at("ingredients");
    m.ingredients.type = ing.at("type").get<std::string>();
    m.ingredients.version = ing.at("version").get<int>();
    m.ingredients.view = ing.at("view").get<std::string>();
    m.ingredients.azimuth_deg = ing.at("azimuth_deg").get<double>();
    for (const auto& v : ing.at("views"))
      m.ingredients.views.push_back(
          {v.at("name").get<std::string>(), v.at("azimuth_deg").get<double>()});
    m.ingredients.params = ing.at("params").get<std::map<std::string, std::string>>();
    for (const auto& in : ing.at("inputs")) {
      std::vector<KeyIngredients::Item> items;
      for (const auto& it : in.at("items"))
        items.push_back({it.at("hash").get<std::string>(), it.at("view").get<std::string>(),
                         it.at("source").get<std::string>()});
      m.ingredients.inputs.emplace_back(in.at("port").get<std::string>(), items);
    }
    for (const auto& [port, o] : j.at("outputs").items())
      m.outputs[port] = {o.at("file").get<std::string>(), o.at("hash").get<std::string>(),
                         o.at("size").get<unsigned long long>()};
    m.pictures = j.at("pictures").get<std::vector<std::string>>();
    m.warnings = j.at("warnings").get<std::vector<std::string>>();
    m.seconds = j.at("seconds").get<double>();
    m.created = j.at("created").get<std::string>();
    return m;
  } catch (const json::exception& e) {
    throw Error(std::string("bad manifest: ") + e.what());
  }
}

FileLock::FileLock(const std::string& path, bool exclusive) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error("cannot open lock file " + path + ": " + std::strerror(errno));
  while (::flock(fd_, exclusive ? LOCK_EX : LOCK_SH) != 0) {
    if (errno == EINTR) continue;
    int e = errno;
    ::close(fd_);
    throw Error("cannot lock " + path + ": " + std::strerror(e));
  }
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

Cache::Cache(const std::string& dir, bool create) {
  std::error_code ec;
  dir_ = fs::absolute(dir, ec).lexically_normal().string();
  if (create) createFolders();
}

void Cache::createFolders() const {
  std::error_code ec;
  for (const char* sub : {"entries", "tmp", "last", "locks"}) {
    fs::path p = fs::path(dir_) / sub;
    fs::create_directories(p, ec);
    if (ec) throw Error("cannot create cache folder " + p.string() + ": " + ec.message());
  }
}

std::unique_ptr<FileLock> Cache::lockCache(bool exclusive) const {
  return std::make_unique<FileLock>(dir_ + "/lock", exclusive);
}

std::unique_ptr<FileLock> Cache::lockKey(const std::string& key) const {
  return std::make_unique<FileLock>(dir_ + "/locks/" + key, true);
}

std::string Cache::entryDir(const std::string& key) const { return dir_ + "/entries/" + key; }

std::optional<Manifest> Cache::lookup(const std::string& key) const {
  std::string dir = entryDir(key);
  std::error_code ec;
  if (!fs::is_regular_file(dir + "/manifest.json", ec)) return std::nullopt;
  try {
    Manifest m = Manifest::fromJson(readFile(dir + "/manifest.json"));
    if (m.key != key) return std::nullopt;
    for (const auto& [port, o] : m.outputs) {
      auto size = fs::file_size(dir + "/" + o.file, ec);
      if (ec || size != o.size) return std::nullopt;  // damaged by hand: recompute
    }
    return m;
  } catch (const Error&) {
    return std::nullopt;
  }
}

std::string Cache::beginEntry(const std::string& key) const {
  static std::atomic<int> counter{0};
  std::string tmp =
      dir_ + "/tmp/" + key + "." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp + "/outputs", ec);
  fs::create_directories(tmp + "/pictures", ec);
  if (ec) throw Error("cannot create " + tmp + ": " + ec.message());
  return tmp;
}

void Cache::commitEntry(const std::string& tmp, const Manifest& manifest) const {
  Manifest m = manifest;
  if (m.created.empty()) m.created = nowIso();
  writeFileAtomic(tmp + "/manifest.json", m.toJson());
  std::string dst = entryDir(m.key);
  std::error_code ec;
  if (fs::exists(dst, ec)) {
    // --force or a damaged entry: move the old one aside first (rename cannot replace a
    // non-empty folder), then drop it.
    std::string old = tmp + ".old";
    fs::rename(dst, old, ec);
    if (ec) throw Error("cannot replace cache entry " + dst + ": " + ec.message());
    fs::rename(tmp, dst, ec);
    fs::remove_all(old);
  } else {
    fs::rename(tmp, dst, ec);
  }
  if (ec) throw Error("cannot commit cache entry " + dst + ": " + ec.message());
}

void Cache::abortEntry(const std::string& tmp) const {
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

void Cache::removeStaleTemporaries() const {
  std::error_code ec;
  for (fs::directory_iterator it(dir_ + "/tmp", ec), end; !ec && it != end; it.increment(ec)) {
    // <key>.<pid>.<n>[.old]
    std::string name = it->path().filename().string();
    size_t a = name.find('.');
    if (a == std::string::npos) continue;
    long pid = std::strtol(name.c_str() + a + 1, nullptr, 10);
    if (pid <= 0) continue;
    if (::kill((pid_t)pid, 0) == 0 || errno == EPERM) continue;  // still alive
    std::error_code ec2;
    fs::remove_all(it->path(), ec2);
  }
}

void Cache::loadMemo() {
  if (memo_loaded_) return;
  memo_loaded_ = true;
  try {
    json j = json::parse(readFile(dir_ + "/hashmemo.json"));
    for (const auto& [path, m] : j.items()) {
      Memo e;
      e.size = m.at(0).get<unsigned long long>();
      e.mtime_ns = m.at(1).get<unsigned long long>();
      e.inode = m.at(2).get<unsigned long long>();
      e.hash = m.at(3).get<std::string>();
      if (m.size() >= 6) e.width = m.at(4).get<int>(), e.height = m.at(5).get<int>();
      memo_[path] = e;
    }
  } catch (const std::exception&) {
    memo_.clear();  // missing or damaged memo: rehash
  }
}

Cache::Memo Cache::memoOf(const std::string& path, bool& rememberable) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw Error("cannot read input file " + path + ": " + std::strerror(errno));
  Memo now_memo;
  now_memo.size = (unsigned long long)st.st_size;
  now_memo.mtime_ns = (unsigned long long)st.st_mtim.tv_sec * 1000000000ull + st.st_mtim.tv_nsec;
  now_memo.inode = (unsigned long long)st.st_ino;
  // A file changed within the timestamp granularity of its last write could keep its
  // mtime: only remember files that have been quiet for a while.
  auto now = std::chrono::system_clock::now().time_since_epoch();
  unsigned long long now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now).count();
  rememberable = now_ns > now_memo.mtime_ns + 2000000000ull;
  std::lock_guard<std::mutex> lock(memo_mutex_);
  loadMemo();
  auto it = memo_.find(path);
  if (it != memo_.end() && it->second.size == now_memo.size &&
      it->second.mtime_ns == now_memo.mtime_ns && it->second.inode == now_memo.inode)
    return it->second;
  return now_memo;
}

void Cache::remember(const std::string& path, const Memo& m) {
  std::lock_guard<std::mutex> lock(memo_mutex_);
  memo_[path] = m;
  memo_dirty_ = true;
}

std::string Cache::hashInput(const std::string& path) {
  bool rememberable = false;
  Memo m = memoOf(path, rememberable);
  if (!m.hash.empty()) return m.hash;
  m.hash = hashFile(path);
  if (rememberable) remember(path, m);
  return m.hash;
}

std::pair<int, int> Cache::photoSize(const std::string& path) {
  bool rememberable = false;
  Memo m = memoOf(path, rememberable);
  if (m.width > 0 && m.height > 0) return {m.width, m.height};
  std::tie(m.width, m.height) = readPhotoSize(path);
  if (rememberable) remember(path, m);
  return {m.width, m.height};
}

void Cache::saveMemo() {
  std::lock_guard<std::mutex> lock(memo_mutex_);
  if (!memo_dirty_) return;
  json j = json::object();
  try {
    j = json::parse(readFile(dir_ + "/hashmemo.json"));  // keep other runs' files
  } catch (const std::exception&) {
  }
  for (const auto& [path, m] : memo_)
    j[path] = json::array({m.size, m.mtime_ns, m.inode, m.hash, m.width, m.height});
  writeFileAtomic(dir_ + "/hashmemo.json", j.dump() + "\n");
  memo_dirty_ = false;
}

void Cache::recordLast(const std::string& id, const std::string& key) const {
  const std::string path = dir_ + "/last/" + sanitize(id) + ".key", text = key + "\n" + id + "\n";
  try {
    if (readFile(path) == text) return;  // a rerun of the same key: nothing to write
  } catch (const Error&) {
  }
  writeFileAtomic(path, text);
}

std::optional<std::string> Cache::lastKey(const std::string& id) const {
  try {
    std::string t = readFile(dir_ + "/last/" + sanitize(id) + ".key");
    return t.substr(0, t.find('\n'));
  } catch (const Error&) {
    return std::nullopt;
  }
}

CacheUsage Cache::usage() const {
  CacheUsage u;
  std::error_code ec;
  for (fs::directory_iterator it(dir_ + "/entries", ec), end; !ec && it != end; it.increment(ec)) {
    unsigned long long b = dirSize(it->path());
    u.bytes += b;
    ++u.entries;
    std::string type = "(damaged)";
    if (auto m = lookup(it->path().filename().string())) type = m->ingredients.type;
    auto& t = u.by_type[type];
    ++t.first;
    t.second += b;
  }
  for (fs::directory_iterator it(dir_ + "/tmp", ec), end; !ec && it != end; it.increment(ec)) {
    ++u.temporary;
    u.bytes += dirSize(it->path());
  }
  return u;
}

unsigned long long Cache::gc() {
  auto lock = lockCache(true);
  std::set<std::string> keep;
  std::error_code ec;
  for (fs::directory_iterator it(dir_ + "/last", ec), end; !ec && it != end; it.increment(ec)) {
    try {
      std::string t = readFile(it->path().string());
      keep.insert(t.substr(0, t.find('\n')));
    } catch (const Error&) {
    }
  }
  unsigned long long freed = 0;
  for (const char* sub : {"entries", "tmp", "locks"}) {
    std::vector<fs::path> victims;
    for (fs::directory_iterator it(dir_ + "/" + sub, ec), end; !ec && it != end; it.increment(ec))
      if (std::string(sub) != "entries" || !keep.count(it->path().filename().string()) ||
          !lookup(it->path().filename().string()))
        victims.push_back(it->path());
    for (const auto& v : victims) {
      freed += dirSize(v) + (fs::is_regular_file(v, ec) ? fs::file_size(v, ec) : 0);
      fs::remove_all(v, ec);
    }
  }
  // The stat memo forgets files that are gone (pictures of removed entries, old products),
  // so that it does not grow with every run.
  try {
    json j = json::parse(readFile(dir_ + "/hashmemo.json"));
    json kept = json::object();
    for (const auto& [path, m] : j.items())
      if (fs::exists(path, ec)) kept[path] = m;
    if (kept.size() != j.size()) writeFileAtomic(dir_ + "/hashmemo.json", kept.dump() + "\n");
    std::lock_guard<std::mutex> l(memo_mutex_);
    memo_loaded_ = false;
    memo_.clear();
    memo_dirty_ = false;
  } catch (const std::exception&) {
    // no memo, or a damaged one: the next run rewrites it
  }
  // Temporaries of atomic writes killed half way (last/, hashmemo.json).
  for (const auto& d : {dir_, dir_ + "/last"})
    for (fs::directory_iterator it(d, ec), end; !ec && it != end; it.increment(ec))
      if (it->path().filename().string().find(".tmp") != std::string::npos &&
          it->is_regular_file(ec)) {
        freed += it->file_size(ec);
        fs::remove(it->path(), ec);
      }
  return freed;
}

void Cache::clear() {
  auto lock = lockCache(true);
  std::error_code ec;
  for (const char* sub : {"entries", "tmp", "last", "locks"}) {
    fs::remove_all(dir_ + "/" + sub, ec);
    fs::create_directories(dir_ + "/" + sub, ec);
  }
  fs::remove(dir_ + "/hashmemo.json", ec);
  std::lock_guard<std::mutex> l(memo_mutex_);
  memo_.clear();
  memo_dirty_ = false;
}

std::vector<std::string> Cache::verify() const {
  std::vector<std::string> problems;
  std::error_code ec;
  for (fs::directory_iterator it(dir_ + "/entries", ec), end; !ec && it != end; it.increment(ec)) {
    std::string key = it->path().filename().string();
    std::string mpath = it->path().string() + "/manifest.json";
    try {
      Manifest m = Manifest::fromJson(readFile(mpath));
      if (m.key != key) problems.push_back(key + ": manifest names key " + m.key);
      if (m.ingredients.key() != key)
        problems.push_back(key + ": ingredients hash to " + m.ingredients.key());
      for (const auto& [port, o] : m.outputs) {
        std::string f = it->path().string() + "/" + o.file;
        if (!fs::is_regular_file(f, ec))
          problems.push_back(key + ": output " + port + " missing");
        else if (hashFile(f) != o.hash)
          problems.push_back(key + ": output " + port + " has other bytes");
      }
    } catch (const Error& e) {
      problems.push_back(key + ": " + e.what());
    }
  }
  return problems;
}

}  // namespace hairgraph
