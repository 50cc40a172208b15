// hairgraph: run graphs of node plugins, explain what would run, list node types, manage
// the cache.
#include <dlfcn.h>
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "extras.h"
#include "hairgraph/cache.h"
#include "hairgraph/fs.h"
#include "hairgraph/plugin.h"
#include "hairgraph/runner.h"

using namespace hairgraph;

namespace {

const char* paramTypeName(ParamType t) {
  switch (t) {
    case ParamType::Bool:
      return "bool";
    case ParamType::Int:
      return "int";
    case ParamType::Float:
      return "float";
    case ParamType::String:
      return "string";
    case ParamType::FloatList:
      return "float list";
  }
  return "?";
}

std::string firstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

int listNodes(const std::string& name) {
  PluginRegistry plugins;
  if (name.empty()) {
    auto names = plugins.available();
    if (names.empty()) {
      std::cout << "no node plugins on the search path:";
      for (const auto& d : plugins.searchPath()) std::cout << " " << d;
      std::cout << "\n";
      return 1;
    }
    size_t w = 4;
    for (const auto& n : names) w = std::max(w, n.size());
    for (const auto& n : names) {
      try {
        const Plugin* p = plugins.find(n);
        std::cout << std::left << std::setw((int)w + 2) << n << "v" << std::setw(4) << p->version()
                  << firstLine(p->spec->doc) << "\n";
      } catch (const Error& e) {
        std::cout << std::left << std::setw((int)w + 2) << n << "(cannot load) " << e.what()
                  << "\n";
      }
    }
    return 0;
  }
  const Plugin* p = nullptr;
  try {
    p = plugins.find(name);
  } catch (const Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (!p) {
    std::cerr << "error: no node type '" << name
              << "' (known: " << detail::joinNames(plugins.available()) << ")"
              << "\n";
    return 2;
  }
  const NodeSpec& s = *p->spec;
  int w = 12;
  for (const auto& i : s.inputs) w = std::max(w, (int)i.name.size() + 2);
  for (const auto& i : s.outputs) w = std::max(w, (int)i.name.size() + 2);
  for (const auto& i : s.params) w = std::max(w, (int)i.name.size() + 2);
  std::cout << p->type << " (version " << p->version() << ", " << p->path << ")\n"
            << s.doc << "\n\ninputs:\n";
  if (s.inputs.empty()) std::cout << "  (none)\n";
  for (const auto& i : s.inputs)
    std::cout << "  " << std::left << std::setw(w) << i.name << std::setw(12) << i.type
              << (i.list ? "list " : "") << (i.optional ? "optional " : "") << "- " << i.doc
              << "\n";
  std::cout << "outputs:\n";
  for (const auto& o : s.outputs)
    std::cout << "  " << std::left << std::setw(w) << o.name << std::setw(12) << o.type
              << std::setw(6) << o.extension << "- " << o.doc << "\n";
  std::cout << "params:\n";
  if (s.params.empty()) std::cout << "  (none)\n";
  for (const auto& pr : s.params) {
    std::cout << "  " << std::left << std::setw(w) << pr.name << std::setw(11)
              << paramTypeName(pr.type) << "default " << std::setw(6) << pr.default_value;
    if (pr.min > -1e299 || pr.max < 1e299)
      std::cout << " range [" << (pr.min > -1e299 ? num(pr.min) : "-inf") << ", "
                << (pr.max < 1e299 ? num(pr.max) : "inf") << "]";
    if (!pr.choices.empty()) std::cout << " one of " << detail::joinNames(pr.choices);
    std::cout << " - " << pr.doc << "\n";
  }
  return 0;
}

// A function of the extras module (extras.h), beside this program's build/lib/hairgraph/.
template <typename F>
F extra(const char* name) {
  std::error_code ec;
  auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string lib =
      (exe.parent_path().parent_path() / "lib" / "hairgraph" / "hairgraph-extras.so").string();
  void* handle = dlopen(lib.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    throw Error("cannot load " + lib + ": " + (why ? why : "unknown dlopen error"));
  }
  auto f = reinterpret_cast<F>(dlsym(handle, name));
  if (!f) throw Error(lib + " does not export " + name + "()");
  return f;
}

std::string humanBytes(unsigned long long b) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double x = (double)b;
  int u = 0;
  while (x >= 1024 && u < 4) x /= 1024, ++u;
  char buf[32];
  std::snprintf(buf, sizeof buf, u ? "%.1f %s" : "%.0f %s", x, units[u]);
  return buf;
}

/// A run allocates and frees many image- and grid-sized buffers (1-10 MB) on every thread.
/// glibc maps each one fresh (and hands its pages back when freed) once its dynamic mmap
/// threshold is below that size, and trims freed heap tops: every such buffer is page-faulted
/// in again (80 k minor faults, 0.2 s of kernel time in samples/bob's one-view rerun). Keeping
/// buffers under 32 MB on the heap and freed memory in the process up to 512 MB halves that.
/// Only speed: no result depends on it. Not for the studio, a long-lived process.
void keepFreedBuffers() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hairgraph: 3D guide hair strands from eight photos of a head, as a graph of node plugins"};
  app.require_subcommand(1);

  RunOptions opt;
  auto add_common = [&](CLI::App* c) {
    c->add_option("graph", opt.graph, "graph file (YAML)")->required()->check(CLI::ExistingFile);
    c->add_option("--capture", opt.capture, "capture folder (000.jpg ... 315.jpg)")->required();
    c->add_option("--cache", opt.cache, "cache folder")->capture_default_str();
    c->add_option("--set", opt.sets, "override a parameter: node.param=value (repeatable)");
    c->add_option("--force", opt.force, "rerun this node or instance even if cached (repeatable)");
  };
  auto* run = app.add_subcommand("run", "run a graph: everything that is not cached");
  add_common(run);
  run->add_option("--out", opt.out, "folder for the products")->capture_default_str();
  run->add_option("--report", opt.report, "write a JSON report");
  run->add_option("--only", opt.only,
                  "run only this node or instance and what it needs (repeatable)");
  run->add_option("--jobs,-j", opt.jobs, "instances run at once (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  bool plain = false;
  run->add_flag("--plain", plain, "plain progress lines even on a terminal");
  bool score = false;
  run->add_flag("--eval", score,
                "then score the products against the capture's truth/ (synthetic captures), "
                "print the figures and write OUT/eval.json");

  auto* explain =
      app.add_subcommand("explain", "say for each instance whether it would run, and why");
  add_common(explain);

  std::string node_name;
  auto* nodes = app.add_subcommand("nodes", "list node types, or print one's ports and parameters");
  nodes->add_option("name", node_name, "node type");

  studio::StudioOptions studio_opt;
  auto* studio = app.add_subcommand(
      "studio", "serve the stroke editor and capture guide over a capture folder");
  studio->add_option("--capture", studio_opt.capture, "capture folder (created if missing)")
      ->required();
  studio->add_option("--port", studio_opt.port, "port (0: any free one)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  studio
      ->add_option("--bind", studio_opt.bind,
                   "address to listen on (another than 127.0.0.1 lets a phone on the network in)")
      ->capture_default_str();
  studio->add_option("--graph", studio_opt.graph, "graph file (default: graphs/default.yaml)")
      ->check(CLI::ExistingFile);
  studio->add_option("--out", studio_opt.out, "folder for the products")->capture_default_str();
  studio->add_option("--cache", studio_opt.cache, "cache folder")->capture_default_str();
  studio->add_option("--web", studio_opt.web, "folder of the web app (default: tools/studio/web)");
  studio->add_option("--jobs,-j", studio_opt.jobs, "instances run at once (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  studio->add_flag("--https", studio_opt.https,
                   "serve https with a self-signed certificate kept in <cache>/studio-tls (a "
                   "phone's browser gives the capture guide the live camera only over https)");
  auto* tls_cert = studio
                       ->add_option("--tls-cert", studio_opt.tls_cert,
                                    "PEM certificate to serve https with (e.g. from mkcert)")
                       ->check(CLI::ExistingFile);
  auto* tls_key = studio->add_option("--tls-key", studio_opt.tls_key, "its PEM private key")
                      ->check(CLI::ExistingFile);
  tls_cert->needs(tls_key);
  tls_key->needs(tls_cert);

  std::string cache_dir = ".hairgraph/cache";
  auto* cache = app.add_subcommand("cache", "manage the cache");
  cache->require_subcommand(1);
  cache->add_option("--cache", cache_dir, "cache folder")->capture_default_str();
  auto* du = cache->add_subcommand("du", "size of the cache, per node type");
  auto* gc = cache->add_subcommand("gc", "remove entries no instance's latest run uses");
  auto* clear = cache->add_subcommand("clear", "remove every entry");
  auto* verify = cache->add_subcommand("verify", "check every entry's files against its manifest");
  for (auto* c : {du, gc, clear, verify}) c->add_option("--cache", cache_dir, "cache folder");

  CLI11_PARSE(app, argc, argv);

  try {
    if (*run) {
      if (plain) opt.progress = 0;
      keepFreedBuffers();
      RunResult r = runGraph(opt, std::cerr);
      if (r.exit_code == 0 && score)
        return extra<decltype(&hairgraph_cli_eval)>("hairgraph_cli_eval")(&opt);
      return r.exit_code;
    }
    if (*explain) return explainGraph(opt, std::cout);
    if (*studio) return extra<decltype(&hairgraph_cli_studio)>("hairgraph_cli_studio")(&studio_opt);
    if (*nodes) return listNodes(node_name);
    if (*cache) {
      Cache c(cache_dir);
      if (*du) {
        CacheUsage u = c.usage();
        std::cout << c.dir() << ": " << humanBytes(u.bytes) << " in " << u.entries << " entries";
        if (u.temporary) std::cout << " (+" << u.temporary << " unfinished)";
        std::cout << "\n";
        for (const auto& [type, t] : u.by_type)
          std::cout << "  " << std::left << std::setw(16) << type << std::right << std::setw(6)
                    << t.first << " entries " << std::setw(10) << humanBytes(t.second) << "\n";
      } else if (*gc) {
        std::cout << "freed " << humanBytes(c.gc()) << "\n";
      } else if (*clear) {
        c.clear();
        std::cout << "cleared " << c.dir() << "\n";
      } else if (*verify) {
        auto problems = c.verify();
        for (const auto& p : problems) std::cout << p << "\n";
        std::cout << (problems.empty() ? "cache is healthy\n" : "cache has problems\n");
        return problems.empty() ? 0 : 1;
      }
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
