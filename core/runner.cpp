// Running plans. Each instance becomes a task once all its producers are done; its key is
// computed from the producers' output hashes, so identical upstream bytes mean a cache hit
// downstream (early cutoff) even when the upstream node itself reran.
#include "hairgraph/runner.h"

#include <sys/ioctl.h>
#include <unistd.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "hairgraph/fs.h"
#include "hairgraph/plugin.h"

namespace fs = std::filesystem;

namespace hairgraph {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string fmtSeconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", s);
  return buf;
}

/// Progress output. On a terminal, one status line rewritten in place below the finished
/// instances' lines; otherwise plain lines only.
class Progress {
 public:
  using Observer = decltype(RunOptions::on_progress);
  Progress(std::ostream& out, bool tty, size_t total, Observer observer)
      : out_(out), tty_(tty), total_(total), observer_(std::move(observer)) {}

  void start(const std::string& id) {
    if (observer_) observer_(id, "running", 0.0, "");
    std::lock_guard<std::mutex> l(m_);
    active_[id] = {0.0, ""};
    if (!tty_) out_ << "start  " << id << "\n" << std::flush;
    redraw();
  }
  void update(const std::string& id, double f, const std::string& msg) {
    if (observer_) observer_(id, "running", f, msg);
    std::lock_guard<std::mutex> l(m_);
    auto it = active_.find(id);
    if (it == active_.end()) return;
    int old_decile = (int)(it->second.first * 10), new_decile = (int)(f * 10);
    bool changed = msg != it->second.second || new_decile != old_decile;
    it->second = {f, msg};
    if (!changed) return;
    if (!tty_)
      out_ << "       " << id << " " << (int)(f * 100) << "%" << (msg.empty() ? "" : " " + msg)
           << "\n"
           << std::flush;
    else
      redraw();
  }
  void line(const std::string& text) {
    std::lock_guard<std::mutex> l(m_);
    out_ << (tty_ ? "\r\033[K" : "") + text + "\n";  // one write on an unbuffered stream
    redraw();
  }
  void finish(const std::string& id, const std::string& state, const std::string& message,
              const std::string& text) {
    if (observer_) observer_(id, state, 1.0, message);
    std::lock_guard<std::mutex> l(m_);
    active_.erase(id);
    ++done_;
    out_ << (tty_ ? "\r\033[K" : "") + text + "\n";
    redraw();
  }
  void close() {
    std::lock_guard<std::mutex> l(m_);
    if (tty_) out_ << "\r\033[K" << std::flush;
  }

 private:
  void redraw() {
    if (!tty_) return;
    std::ostringstream s;
    s << "[" << done_ << "/" << total_ << "]";
    for (const auto& [id, p] : active_) {
      s << " " << id << " " << (int)(p.first * 100) << "%";
      if (!p.second.empty()) s << " (" << p.second << ")";
    }
    std::string text = s.str();
    winsize w{};
    size_t cols = ioctl(STDERR_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 0 ? w.ws_col : 100;
    if (text.size() >= cols) text = text.substr(0, cols - 1);
    out_ << "\r\033[K" << text << std::flush;
  }
  std::ostream& out_;
  bool tty_;
  size_t total_, done_ = 0;
  Observer observer_;
  std::mutex m_;
  std::map<std::string, std::pair<double, std::string>> active_;
};

class Context : public NodeContext {
 public:
  Context(const Instance& inst, const std::vector<View>& views, const std::string& entry,
          std::map<std::string, std::vector<InputFile>> inputs, Progress& progress)
      : inst_(inst),
        views_(views),
        entry_(entry),
        inputs_(std::move(inputs)),
        progress_(progress) {}
  const std::string& id() const override { return inst_.id; }
  const Params& params() const override { return inst_.params; }
  const std::optional<View>& view() const override { return inst_.view; }
  const std::vector<View>& views() const override { return views_; }
  const std::vector<InputFile>& inputs(const std::string& port) const override {
    auto it = inputs_.find(port);
    if (it == inputs_.end())
      throw Error(inst_.id + ": node asked for input '" + port +
                  "', which its spec does not declare");
    return it->second;
  }
  std::string output(const std::string& port) const override {
    for (const auto& o : inst_.plugin->spec->outputs)
      if (o.name == port) return entry_ + "/outputs/" + port + o.extension;
    throw Error(inst_.id + ": node asked for output '" + port +
                "', which its spec does not declare");
  }
  std::string pictureDir() const override { return entry_ + "/pictures"; }
  void progress(double f, const std::string& msg) const override {
    progress_.update(inst_.id, std::clamp(f, 0.0, 1.0), msg);
  }
  void warn(const std::string& msg) const override {
    {
      std::lock_guard<std::mutex> l(m_);
      warnings_.push_back(msg);
    }
    progress_.line("warning: " + inst_.id + " (" + inst_.type + "): " + msg);
  }
  std::vector<std::string> warnings() const {
    std::lock_guard<std::mutex> l(m_);
    return warnings_;
  }

 private:
  const Instance& inst_;
  const std::vector<View>& views_;
  std::string entry_;
  std::map<std::string, std::vector<InputFile>> inputs_;
  Progress& progress_;
  mutable std::mutex m_;
  mutable std::vector<std::string> warnings_;
};

struct Loaded {
  GraphFile graph;
  Capture capture;
  Plan plan;
};

// Graph + capture + plan; throws Error/GraphError. Photo sizes and plugin descriptors come
// through the cache's stat memos, so that a plan of unchanged files loads no image library
// and no plugin.
Loaded load(const RunOptions& o, PluginRegistry& plugins, Cache& cache) {
  Loaded l;
  l.graph = GraphFile::parse(o.graph);
  for (const auto& s : o.sets) l.graph.applySet(s);
  l.capture =
      Capture::load(o.capture, [&](const std::string& path) { return cache.photoSize(path); });
  plugins.useMemo(cache.dir() + "/plugins.json");
  l.plan = buildPlan(l.graph, plugins, l.capture);
  return l;
}

// Both memos are only speed: a run that cannot save them still succeeded.
void saveMemos(Cache& cache, PluginRegistry& plugins, std::ostream& log) {
  try {
    cache.saveMemo();
    plugins.saveMemo();
  } catch (const Error& e) {
    log << "warning: cannot save the stat memo: " << e.what() << "\n";
  }
}

std::string sourceName(const Plan& plan, const InputItem& it) {
  if (it.producer < 0) return it.path;
  return plan.instances[it.producer].id + "." + it.port;
}

// Key ingredients of an instance given its producers' manifests (nullptr = unknown).
std::optional<KeyIngredients> ingredientsOf(const Plan& plan, int i, Cache& cache,
                                            const std::vector<std::optional<Manifest>>& done) {
  const Instance& inst = plan.instances[i];
  KeyIngredients k;
  k.type = inst.type;
  k.version = inst.plugin->version();
  if (inst.view) k.view = inst.view->name, k.azimuth_deg = inst.view->azimuth_deg;
  k.views = plan.views;
  k.params = inst.params.values();
  for (const auto& in : inst.inputs) {
    std::vector<KeyIngredients::Item> items;
    for (const auto& it : in.items) {
      KeyIngredients::Item item;
      item.view = it.view ? it.view->name : "";
      item.source = sourceName(plan, it);
      if (it.producer >= 0) {
        const auto& m = done[it.producer];
        if (!m) return std::nullopt;
        auto o = m->outputs.find(it.port);
        if (o == m->outputs.end())
          throw Error(plan.instances[it.producer].id + " has no output " + it.port);
        item.hash = o->second.hash;
      } else {
        item.hash = cache.hashInput(it.path);
      }
      items.push_back(item);
    }
    k.inputs.emplace_back(in.port, items);
  }
  return k;
}

bool isForced(const RunOptions& o, const Instance& inst) {
  for (const auto& f : o.force)
    if (f == inst.id || f == inst.node) return true;
  return false;
}

// Products already in --out with the right bytes are left alone (a no-op rerun rewrites
// nothing). Their hashes, and those of pictures in the cache, come through the stat memo:
// unchanged files are not read again. `hash` is src's content hash, or empty for the memo's.
void copyIfDifferent(Cache& cache, const std::string& src, const std::string& dst,
                     const std::string& hash) {
  std::error_code ec;
  if (fs::is_regular_file(dst, ec) && fs::file_size(dst, ec) == fs::file_size(src, ec) &&
      cache.hashInput(fs::absolute(dst, ec).string()) ==
          (hash.empty() ? cache.hashInput(src) : hash))
    return;
  fs::create_directories(fs::path(dst).parent_path(), ec);
  writeAtomic(dst, [&](const std::string& tmp) {
    fs::copy_file(src, tmp, fs::copy_options::overwrite_existing);
  });
}

// Makes dst hold exactly the files `names` of src: copies those that differ and removes the
// others (pictures of an older result).
void syncTree(Cache& cache, const fs::path& src, const fs::path& dst,
              const std::vector<std::string>& names) {
  std::set<fs::path> keep;
  for (const auto& n : names) {
    const fs::path from = src / n, to = dst / n;
    std::error_code ec;
    if (!fs::is_regular_file(from, ec)) continue;
    keep.insert(to.lexically_normal());
    copyIfDifferent(cache, from.string(), to.string(), "");
  }
  std::error_code ec;
  std::vector<fs::path> stale;
  for (fs::recursive_directory_iterator it(dst, ec), end; !ec && it != end; it.increment(ec))
    if (!it->is_directory(ec) && !keep.count(it->path().lexically_normal()))
      stale.push_back(it->path());
  for (const auto& p : stale) fs::remove(p, ec);
}

void printSummary(const RunResult& r, std::ostream& out) {
  std::ostringstream log;  // written at once: stderr is unbuffered
  size_t w = 8;
  for (const auto& i : r.instances) w = std::max(w, i.id.size());
  log << "\n"
      << std::left << std::setw((int)w + 2) << "node" << std::setw(9) << "status"
      << "seconds\n";
  size_t ran = 0, cached = 0, failed = 0;
  for (const auto& i : r.instances) {
    if (i.status == "unneeded") continue;
    log << std::left << std::setw((int)w + 2) << i.id << std::setw(9) << i.status << std::right
        << std::setw(7) << fmtSeconds(i.seconds) << "\n";
    ran += i.status == "ran";
    cached += i.status == "cached";
    failed += i.status == "failed";
  }
  log << std::left << ran << " ran, " << cached << " cached";
  if (failed) log << ", " << failed << " failed";
  log << "; total " << fmtSeconds(r.total_seconds) << " s\n";
  out << log.str() << std::flush;
}

}  // namespace

std::string reportJson(const RunResult& r) {
  nlohmann::json j;
  j["total_seconds"] = r.total_seconds;
  j["nodes"] = nlohmann::json::array();
  for (const auto& i : r.instances) {
    // Never started, or left out by --only: not part of the report's statuses.
    if (i.status == "skipped" || i.status == "unneeded") continue;
    nlohmann::json n = {{"id", i.id},
                        {"type", i.type},
                        {"status", i.status},
                        {"seconds", i.seconds},
                        {"start_seconds", i.start_seconds},
                        {"key", i.key}};
    n["view"] = i.view.empty() ? nlohmann::json(nullptr) : nlohmann::json(i.view);
    j["nodes"].push_back(n);
  }
  return j.dump(2) + "\n";
}

RunResult runGraph(const RunOptions& o, std::ostream& log) {
  auto t0 = Clock::now();
  RunResult result;
  PluginRegistry plugins;
  Loaded l;
  std::unique_ptr<Cache> cache;
  try {
    cache = std::make_unique<Cache>(o.cache, false);
    l = load(o, plugins, *cache);
    for (const auto& [flag, names] : {std::pair{"--force", &o.force}, std::pair{"--only", &o.only}})
      for (const auto& f : *names) {
        bool known = std::any_of(l.plan.instances.begin(), l.plan.instances.end(),
                                 [&](const Instance& i) { return i.id == f || i.node == f; });
        if (!known)
          throw Error(std::string(flag) + " " + f + ": no such node or instance in " + o.graph);
      }
    cache->createFolders();
  } catch (const Error& e) {
    log << (dynamic_cast<const GraphError*>(&e) ? "" : "error: ") << e.what() << "\n";
    result.exit_code = 2;
    return result;
  }
  const Plan& plan = l.plan;
  const size_t n = plan.instances.size();
  auto cache_lock = cache->lockCache(false);
  cache->removeStaleTemporaries();

  bool tty = o.progress < 0 ? ::isatty(STDERR_FILENO) && &log == &std::cerr : o.progress == 1;
  // --only: the named instances and, through their producers, everything they need. Plans are
  // in topological order, so one backward sweep closes the set.
  std::vector<char> needed(n, o.only.empty());
  for (size_t i = n; i-- > 0;) {
    const Instance& inst = plan.instances[i];
    if (std::find(o.only.begin(), o.only.end(), inst.id) != o.only.end() ||
        std::find(o.only.begin(), o.only.end(), inst.node) != o.only.end())
      needed[i] = 1;
    if (needed[i])
      for (int d : inst.deps) needed[d] = 1;
  }
  const size_t n_needed = (size_t)std::count(needed.begin(), needed.end(), 1);
  Progress progress(log, tty, n_needed, o.on_progress);
  std::vector<std::optional<Manifest>> done(n);
  result.instances.resize(n);
  std::vector<std::vector<int>> dependents(n);
  std::vector<std::atomic<int>> pending(n);
  for (size_t i = 0; i < n; ++i) {
    const Instance& inst = plan.instances[i];
    result.instances[i] = {inst.id,
                           inst.type,
                           inst.view ? inst.view->name : "",
                           needed[i] ? "skipped" : "unneeded",
                           0.0,
                           "",
                           "",
                           {}};
    pending[i] = (int)inst.deps.size();
    if (needed[i])
      for (int d : inst.deps) dependents[d].push_back((int)i);
  }
  std::atomic<bool> failed{false};

  // Loading a plugin binds its libraries' symbols (OpenVDB's alone take ~0.1 s), and a run
  // whose chain is serial (one view's strokes changed: segment -> orient2d -> hull -> ... ->
  // export) would pay for each in turn on its critical path. Once the first instance runs,
  // one thread loads the plugins of everything downstream of it, in plan order, on the core
  // the chain leaves idle. Only speed: a plugin that fails to load here fails in its run.
  std::once_flag prefetch_once;
  std::thread prefetcher;
  auto prefetch = [&](int first) {
    std::call_once(prefetch_once, [&] {
      std::vector<char> downstream(n, 0);
      downstream[size_t(first)] = 1;
      std::vector<const Plugin*> order;
      for (size_t i = size_t(first); i < n; ++i) {
        if (!downstream[i]) continue;
        const Plugin* p = plan.instances[i].plugin;
        if (!p->loaded() && std::find(order.begin(), order.end(), p) == order.end())
          order.push_back(p);
        for (int d : dependents[i]) downstream[size_t(d)] = 1;
      }
      if (order.empty()) return;
      prefetcher = std::thread([order] {
        for (const Plugin* p : order) try {
            p->run();
          } catch (const std::exception&) {
          }
      });
    });
  };

  auto process = [&](int i) {
    const Instance& inst = plan.instances[i];
    InstanceResult& res = result.instances[i];
    auto t = Clock::now();
    res.start_seconds = std::chrono::duration<double>(t - t0).count();
    std::string tmp;
    try {
      auto ing = ingredientsOf(plan, i, *cache, done);
      if (!ing) throw Error("internal: producer of " + inst.id + " has no result");
      res.key = ing->key();
      auto key_lock = cache->lockKey(res.key);
      std::optional<Manifest> hit = isForced(o, inst) ? std::nullopt : cache->lookup(res.key);
      if (hit) {
        done[i] = hit;
        res.status = "cached";
        res.warnings = hit->warnings;
        for (const auto& w : hit->warnings)
          progress.line("warning: " + inst.id + " (" + inst.type + "): " + w + " (cached)");
      } else {
        progress.start(inst.id);
        tmp = cache->beginEntry(res.key);
        std::map<std::string, std::vector<InputFile>> inputs;
        for (const auto& in : inst.inputs) {
          auto& files = inputs[in.port];
          for (const auto& it : in.items) {
            std::string path = it.path;
            if (it.producer >= 0) {
              const Manifest& m = *done[it.producer];
              path = cache->entryDir(m.key) + "/" + m.outputs.at(it.port).file;
            }
            files.push_back({path, it.view});
          }
        }
        Context ctx(inst, plan.views, tmp, std::move(inputs), progress);
        const RunFunction run = inst.plugin->run();
        prefetch(i);
        run(ctx);
        Manifest m;
        m.key = res.key;
        m.id = inst.id;
        m.ingredients = *ing;
        for (const auto& op : inst.plugin->spec->outputs) {
          std::string rel = "outputs/" + op.name + op.extension;
          std::error_code ec;
          if (!fs::is_regular_file(tmp + "/" + rel, ec))
            throw Error("the node did not write its output '" + op.name + "' (" + op.name +
                        op.extension + ")");
          m.outputs[op.name] = {rel, hashFile(tmp + "/" + rel),
                                (unsigned long long)fs::file_size(tmp + "/" + rel)};
        }
        std::error_code ec;
        for (fs::recursive_directory_iterator it(tmp + "/pictures", ec), end; !ec && it != end;
             it.increment(ec))
          if (it->is_regular_file())
            m.pictures.push_back(fs::relative(it->path(), tmp + "/pictures").string());
        std::sort(m.pictures.begin(), m.pictures.end());
        m.warnings = ctx.warnings();
        m.seconds = since(t);
        cache->commitEntry(tmp, m);
        tmp.clear();
        done[i] = m;
        res.status = "ran";
        res.warnings = m.warnings;
      }
      cache->recordLast(inst.id, res.key);
      res.seconds = since(t);
      progress.finish(inst.id, res.status, "",
                      std::string(res.status == "ran" ? "ran    " : "cached ") + inst.id + "  " +
                          fmtSeconds(res.seconds) + " s");
    } catch (const std::exception& e) {
      if (!tmp.empty()) cache->abortEntry(tmp);
      res.status = "failed";
      res.error = e.what();
      res.seconds = since(t);
      failed = true;
      progress.finish(inst.id, "failed", e.what(),
                      "error: " + inst.id + " (" + inst.type + "): " + e.what());
      return false;
    }
    return true;
  };

  int jobs = o.jobs > 0 ? o.jobs : (int)std::max(1u, std::thread::hardware_concurrency());
  tbb::task_arena arena(jobs);
  arena.execute([&] {
    tbb::task_group tg;
    std::function<void(int)> launch = [&](int i) {
      tg.run([&, i] {
        // After an error, independent instances go on (their entries help the next run);
        // the failed instance's dependents never start.
        if (!process(i)) return;
        for (int d : dependents[i])
          if (--pending[d] == 0) launch(d);
      });
    };
    // Collect the roots first: once tasks run, other counters reach zero too.
    std::vector<int> roots;
    for (size_t i = 0; i < n; ++i)
      if (pending[i] == 0 && needed[i]) roots.push_back((int)i);
    for (int i : roots) launch(i);
    tg.wait();
  });
  if (prefetcher.joinable()) prefetcher.join();
  progress.close();

  if (!failed) {
    try {
      // Each product and each instance's picture folder is a task of its own, on every core
      // of the run (they write different files): the copies end every run.
      std::vector<std::function<void()>> copies;
      for (const auto& po : plan.outputs) {
        if (!done[po.producer]) continue;  // left out by --only
        const Manifest& m = *done[po.producer];
        const OutputRecord& rec = m.outputs.at(po.port);
        copies.push_back([&, src = cache->entryDir(m.key) + "/" + rec.file,
                          dst = (fs::path(o.out) / po.path).string(),
                          hash = rec.hash] { copyIfDifferent(*cache, src, dst, hash); });
      }
      for (size_t i = 0; i < n; ++i)
        if (done[i] && !done[i]->pictures.empty())
          copies.push_back([&, i] {
            syncTree(*cache, cache->entryDir(done[i]->key) + "/pictures",
                     fs::path(o.out) / "pictures" / plan.instances[i].id, done[i]->pictures);
          });
      arena.execute(
          [&] { tbb::parallel_for(size_t(0), copies.size(), [&](size_t k) { copies[k](); }); });
    } catch (const std::exception& e) {
      log << "error: cannot write the products into " << o.out << ": " << e.what() << "\n";
      result.exit_code = 1;
    }
  }
  saveMemos(*cache, plugins, log);
  result.total_seconds = since(t0);
  if (failed) result.exit_code = 1;
  printSummary(result, log);
  if (!o.report.empty()) {
    try {
      std::error_code ec;
      fs::path rp(o.report);
      if (rp.has_parent_path()) fs::create_directories(rp.parent_path(), ec);
      writeFileAtomic(o.report, reportJson(result));
    } catch (const Error& e) {
      log << "error: cannot write the report: " << e.what() << "\n";
      result.exit_code = result.exit_code ? result.exit_code : 1;
    }
  }
  return result;
}

int explainGraph(const RunOptions& o, std::ostream& out) {
  PluginRegistry plugins;
  Loaded l;
  std::unique_ptr<Cache> cache;
  try {
    cache = std::make_unique<Cache>(o.cache);
    l = load(o, plugins, *cache);
  } catch (const Error& e) {
    out << (dynamic_cast<const GraphError*>(&e) ? "" : "error: ") << e.what() << "\n";
    return 2;
  }
  const Plan& plan = l.plan;
  auto lock = cache->lockCache(false);
  std::vector<std::optional<Manifest>> done(plan.instances.size());
  size_t would_run = 0;
  try {
    for (size_t i = 0; i < plan.instances.size(); ++i) {
      const Instance& inst = plan.instances[i];
      std::vector<std::string> upstream;
      for (int d : inst.deps)
        if (!done[d]) upstream.push_back(plan.instances[d].id);
      if (!upstream.empty()) {
        ++would_run;
        out << inst.id << ": would run unless upstream reproduces its bytes (early cutoff): "
            << detail::joinNames(upstream) << " will run\n";
        continue;
      }
      auto ing = ingredientsOf(plan, (int)i, *cache, done);
      std::string key = ing->key();
      auto hit = cache->lookup(key);
      if (hit && !isForced(o, inst)) {
        done[i] = hit;
        out << inst.id << ": cached (" << key.substr(0, 12) << ")\n";
        continue;
      }
      ++would_run;
      if (hit) {
        out << inst.id << ": would run: forced (--force)\n";
        continue;
      }
      auto last = cache->lastKey(inst.id);
      std::optional<Manifest> old = last ? cache->lookup(*last) : std::nullopt;
      if (!old) {
        out << inst.id << ": would run: no cache entry"
            << (last ? " (the last one was removed)" : "") << "\n";
        continue;
      }
      auto diffs = ing->differences(old->ingredients);
      out << inst.id << ": would run: ";
      if (diffs.empty()) out << "no entry for key " << key.substr(0, 12);
      for (size_t k = 0; k < diffs.size(); ++k) out << (k ? "; " : "") << diffs[k];
      out << "\n";
    }
  } catch (const Error& e) {
    out << "error: " << e.what() << "\n";
    return 2;
  }
  saveMemos(*cache, plugins, out);
  out << would_run << " of " << plan.instances.size() << " instances would run\n";
  return 0;
}

}  // namespace hairgraph
