// Graph files: parse (keeping every Mark), validate against the plugins' specs, expand
// per-view nodes into instances. Nothing here runs a node.
#include "hairgraph/graph.h"
#include "hairgraph/paths.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "hairgraph/plugin.h"

namespace fs = std::filesystem;

namespace hairgraph {

std::string SourceLoc::str() const {
  if (line <= 0) return file;
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

GraphError::GraphError(SourceLoc loc, const std::string& message)
    : Error(loc.str() + ": error: " + message), loc_(std::move(loc)), message_(message) {}

std::string assetDir() {
  if (const char* env = std::getenv("HAIRGRAPH_ASSETS"))
    if (*env) return env;
#ifdef HAIRGRAPH_SOURCE_DIR
  return std::string(HAIRGRAPH_SOURCE_DIR) + "/assets";
#else
  return "assets";
#endif
}

namespace detail {

std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
      size_t diag = row[0];
      row[0] = i;
      for (size_t j = 1; j <= b.size(); ++j) {
        size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                           diag + (std::tolower(a[i - 1]) == std::tolower(b[j - 1]) ? 0 : 1)});
        diag = up;
      }
    }
    return row[b.size()];
  };
  std::string best;
  size_t best_d = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    size_t d = distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  return best;
}

std::string joinNames(const std::vector<std::string>& names) {
  if (names.empty()) return "(none)";
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s;
}

}  // namespace detail

namespace {

using detail::closest;
using detail::joinNames;

std::string suggest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string c = closest(word, candidates);
  return c.empty() ? "" : "; did you mean '" + c + "'?";
}

struct Parser {
  std::string file;
  std::string dir;

  SourceLoc at(const YAML::Mark& m) const {
    if (m.line < 0) return {file, 0, 0};
    return {file, m.line + 1, m.column + 1};
  }
  SourceLoc at(const YAML::Node& n) const { return at(n.Mark()); }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& msg) const {
    throw GraphError(at(n), msg);
  }
  std::string scalar(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be a single value");
    return n.Scalar();
  }
  void checkKeys(const YAML::Node& map, const std::vector<std::string>& allowed,
                 const std::string& where) const {
    for (auto it = map.begin(); it != map.end(); ++it) {
      std::string k = scalar(it->first, "a key");
      if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
        throw GraphError(at(it->first), "unknown key '" + k + "' in " + where + " (known: " +
                                            joinNames(allowed) + ")" + suggest(k, allowed));
    }
  }

  InputRef parseRef(const YAML::Node& n, const std::set<std::string>& node_names) const {
    InputRef r;
    r.text = scalar(n, "an input");
    r.loc = at(n);
    const std::string& t = r.text;
    auto file_ref = [&](const std::string& p) {
      r.kind = InputRef::Kind::File;
      fs::path path(p);
      r.path = (path.is_absolute() ? path : fs::path(dir) / path).lexically_normal().string();
      return r;
    };
    if (t.rfind("asset:", 0) == 0) {
      std::string rel = t.substr(6);
      if (rel.empty()) fail(n, "'asset:' needs a path under assets/");
      return file_ref((fs::path(assetDir()) / rel).string());
    }
    if (t.rfind("file:", 0) == 0) return file_ref(t.substr(5));
    size_t dot = t.find('.');
    bool dotted = dot != std::string::npos && dot > 0 && t.find('/') == std::string::npos &&
                  t.find('.', dot + 1) == std::string::npos;
    if (dotted && t.substr(0, dot) == "capture") {
      r.kind = InputRef::Kind::Capture;
      r.port = t.substr(dot + 1);
      std::vector<std::string> kinds;
      for (const auto& k : captureKinds()) kinds.push_back(k.name);
      if (std::find(kinds.begin(), kinds.end(), r.port) == kinds.end())
        fail(n, "unknown capture input 'capture." + r.port + "' (known: capture." +
                    joinNames(kinds) + ")" + suggest(r.port, kinds));
      return r;
    }
    if (dotted && node_names.count(t.substr(0, dot))) {
      r.kind = InputRef::Kind::Node;
      r.node = t.substr(0, dot);
      r.port = t.substr(dot + 1);
      return r;
    }
    std::error_code ec;
    fs::path as_file = fs::path(t).is_absolute() ? fs::path(t) : fs::path(dir) / t;
    if (!dotted || fs::exists(as_file, ec)) return file_ref(t);
    std::string src = t.substr(0, dot);
    std::vector<std::string> names(node_names.begin(), node_names.end());
    fail(n, "'" + t + "' names no node '" + src + "' and no file (nodes: " + joinNames(names) +
                ")" + suggest(src, names));
  }

  GraphFile parse(const YAML::Node& root) const {
    GraphFile g;
    g.path = file;
    g.dir = dir;
    if (!root.IsMap()) fail(root, "a graph file is a map with 'nodes:' (and 'outputs:')");
    checkKeys(root, {"version", "description", "nodes", "outputs"}, "the graph");
    if (root["version"]) {
      std::string v = scalar(root["version"], "version");
      if (v != "1")
        fail(root["version"], "unsupported graph version " + v + " (this hairgraph reads 1)");
    }
    if (root["description"]) g.description = scalar(root["description"], "description");
    const YAML::Node nodes = root["nodes"];
    if (!nodes || !nodes.IsMap() || nodes.size() == 0)
      fail(nodes ? nodes : root, "the graph needs a non-empty 'nodes:' map");
    std::set<std::string> names;
    for (auto it = nodes.begin(); it != nodes.end(); ++it) {
      std::string name = scalar(it->first, "a node name");
      if (name.empty() || name.find_first_of(".[]{}/ :") != std::string::npos || name == "capture")
        throw GraphError(at(it->first), "bad node name '" + name +
                                            "' (letters, digits, '_' and '-'; not 'capture')");
      if (!names.insert(name).second)
        throw GraphError(at(it->first), "duplicate node '" + name + "'");
    }
    for (auto it = nodes.begin(); it != nodes.end(); ++it) {
      NodeDecl d;
      d.name = it->first.Scalar();
      d.loc = at(it->first);
      const YAML::Node body = it->second;
      if (!body.IsMap())
        fail(body.IsNull() ? it->first : body, "node '" + d.name + "' needs a map with 'type:'");
      checkKeys(body, {"type", "foreach", "inputs", "params", "doc"}, "node '" + d.name + "'");
      if (!body["type"]) throw GraphError(d.loc, "node '" + d.name + "' has no 'type:'");
      d.type = scalar(body["type"], "type");
      d.type_loc = at(body["type"]);
      if (const YAML::Node fe = body["foreach"]) {
        if (fe.IsScalar() && fe.Scalar() == "views") {
          d.foreach = NodeDecl::ForEach::AllViews;
        } else if (fe.IsSequence() && fe.size() > 0) {
          d.foreach = NodeDecl::ForEach::List;
          for (const auto& v : fe) {
            std::string view = scalar(v, "a view name");
            if (std::find(d.views.begin(), d.views.end(), view) != d.views.end())
              fail(v, "view '" + view + "' is listed twice");
            d.views.push_back(view);
            d.view_locs.emplace_back(view, at(v));
          }
        } else {
          fail(fe, "foreach must be 'views' or a list of view names like [\"000\", \"045\"]");
        }
      }
      if (const YAML::Node in = body["inputs"]) {
        if (!in.IsMap()) fail(in, "inputs must be a map port: source");
        for (auto jt = in.begin(); jt != in.end(); ++jt) {
          InputDecl i;
          i.port = scalar(jt->first, "an input port");
          i.loc = at(jt->first);
          for (const auto& prev : d.inputs)
            if (prev.port == i.port) throw GraphError(i.loc, "input '" + i.port + "' given twice");
          i.source = parseRef(jt->second, names);
          d.inputs.push_back(i);
        }
      }
      if (const YAML::Node ps = body["params"]) {
        if (!ps.IsMap()) fail(ps, "params must be a map name: value");
        for (auto jt = ps.begin(); jt != ps.end(); ++jt) {
          ParamDecl p;
          p.name = scalar(jt->first, "a parameter name");
          p.loc = at(jt->first);
          p.value = jt->second;
          p.value_loc = at(jt->second);
          if (p.value_loc.line == 0) p.value_loc = p.loc;
          d.params.push_back(p);
        }
      }
      g.nodes.push_back(std::move(d));
    }
    if (const YAML::Node outs = root["outputs"]) {
      if (!outs.IsMap()) fail(outs, "outputs must be a map path: node.port");
      for (auto it = outs.begin(); it != outs.end(); ++it) {
        OutputDecl o;
        o.path = scalar(it->first, "an output path");
        o.loc = at(it->first);
        fs::path p(o.path);
        if (o.path.empty() || p.is_absolute() ||
            std::any_of(p.begin(), p.end(), [](const fs::path& c) { return c == ".."; }))
          throw GraphError(o.loc,
                           "output path '" + o.path + "' must be relative and stay inside --out");
        o.source = parseRef(it->second, names);
        if (o.source.kind != InputRef::Kind::Node)
          fail(it->second,
               "an output must name a node's port (node.port), not '" + o.source.text + "'");
        g.outputs.push_back(o);
      }
    }
    return g;
  }
};

GraphFile parseYaml(const std::string& text, const std::string& path, const std::string& dir,
                    bool is_file) {
  Parser p{path, dir};
  YAML::Node root;
  try {
    root = is_file ? YAML::LoadFile(path) : YAML::Load(text);
  } catch (const YAML::BadFile&) {
    throw GraphError({path, 0, 0}, "cannot read the graph file");
  } catch (const YAML::Exception& e) {
    throw GraphError(p.at(e.mark), e.msg);
  }
  return p.parse(root);
}

const char* typeName(ParamType t) {
  switch (t) {
    case ParamType::Bool:
      return "a boolean (true/false)";
    case ParamType::Int:
      return "an integer";
    case ParamType::Float:
      return "a number";
    case ParamType::String:
      return "a string";
    case ParamType::FloatList:
      return "a list of numbers";
  }
  return "?";
}

std::string formatDouble(double x) {
  // Shortest text that reads back to the same double: the same on every machine.
  char buf[64];
  if (x == std::floor(x) && std::fabs(x) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", x);
    return std::string(buf) == "-0" ? "0" : buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

std::string rangeText(const ParamSpec& s) {
  auto f = [&](double x) {
    return s.type == ParamType::Int ? std::to_string((long long)x) : formatDouble(x);
  };
  if (s.min > -1e299 && s.max < 1e299) return "[" + f(s.min) + ", " + f(s.max) + "]";
  if (s.min > -1e299) return ">= " + f(s.min);
  return "<= " + f(s.max);
}

double parseNumber(const ParamSpec& s, const std::string& text) {
  const char* c = text.c_str();
  char* end = nullptr;
  double x = std::strtod(c, &end);
  if (text.empty() || end == c || *end || !std::isfinite(x))
    throw Error("must be " + std::string(typeName(s.type)) + ", not '" + text + "'");
  if (x < s.min || x > s.max) throw Error("must be in " + rangeText(s) + ", not " + text);
  return x;
}

}  // namespace

std::string canonicalParam(const ParamSpec& s, const YAML::Node& value) {
  if (s.type == ParamType::FloatList) {
    std::vector<std::string> items;
    if (value.IsSequence()) {
      for (const auto& v : value) {
        if (!v.IsScalar()) throw Error("must be a list of numbers");
        items.push_back(v.Scalar());
      }
    } else if (value.IsScalar()) {
      items.push_back(value.Scalar());
    } else if (!value.IsNull()) {
      throw Error("must be a list of numbers");
    }
    std::string out = "[";
    for (size_t i = 0; i < items.size(); ++i) {
      try {
        out += (i ? ", " : "") + formatDouble(parseNumber(s, items[i]));
      } catch (const Error& e) {
        throw Error("element " + std::to_string(i) + " " + e.what());
      }
    }
    return out + "]";
  }
  if (s.type == ParamType::String && value.IsNull()) return "";
  if (!value.IsScalar())
    throw Error("must be " + std::string(typeName(s.type)) + ", not a list or map");
  const std::string text = value.Scalar();
  switch (s.type) {
    case ParamType::Bool: {
      std::string t = text;
      std::transform(t.begin(), t.end(), t.begin(), ::tolower);
      if (t == "true" || t == "yes" || t == "on" || t == "1") return "true";
      if (t == "false" || t == "no" || t == "off" || t == "0") return "false";
      throw Error("must be " + std::string(typeName(s.type)) + ", not '" + text + "'");
    }
    case ParamType::Int: {
      const char* c = text.c_str();
      char* end = nullptr;
      long long x = std::strtoll(c, &end, 10);
      if (text.empty() || end == c || *end) throw Error("must be an integer, not '" + text + "'");
      if ((double)x < s.min || (double)x > s.max)
        throw Error("must be in " + rangeText(s) + ", not " + text);
      return std::to_string(x);
    }
    case ParamType::Float:
      return formatDouble(parseNumber(s, text));
    case ParamType::String:
      if (!s.choices.empty() &&
          std::find(s.choices.begin(), s.choices.end(), text) == s.choices.end())
        throw Error("must be one of " + joinNames(s.choices) + ", not '" + text + "'" +
                    suggest(text, s.choices));
      return text;
    case ParamType::FloatList:
      break;
  }
  return text;
}

GraphFile GraphFile::parse(const std::string& path) {
  std::error_code ec;
  fs::path abs = fs::absolute(path, ec);
  if (!fs::is_regular_file(abs, ec)) throw GraphError({path, 0, 0}, "graph file does not exist");
  return parseYaml("", path, abs.parent_path().lexically_normal().string(), true);
}

GraphFile GraphFile::parseString(const std::string& text, const std::string& path,
                                 const std::string& dir) {
  return parseYaml(text, path, dir, false);
}

const NodeDecl* GraphFile::find(const std::string& name) const {
  for (const auto& n : nodes)
    if (n.name == name) return &n;
  return nullptr;
}

void GraphFile::applySet(const std::string& a) {
  SourceLoc loc{"--set " + a, 0, 0};
  size_t eq = a.find('='), dot = a.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq)
    throw GraphError(loc, "expected --set node.param=value");
  std::string node = a.substr(0, dot), param = a.substr(dot + 1, eq - dot - 1);
  auto it =
      std::find_if(nodes.begin(), nodes.end(), [&](const NodeDecl& d) { return d.name == node; });
  if (it == nodes.end()) {
    std::vector<std::string> names;
    for (const auto& d : nodes) names.push_back(d.name);
    throw GraphError(loc, "no node '" + node + "' in " + path + " (nodes: " + joinNames(names) +
                              ")" + suggest(node, names));
  }
  YAML::Node value;
  try {
    value = YAML::Load(a.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw GraphError(loc, "cannot read the value: " + e.msg);
  }
  ParamDecl p{param, value, loc, loc};
  for (auto& existing : it->params)
    if (existing.name == param) {
      existing = p;
      return;
    }
  it->params.push_back(p);
}

int Plan::find(const std::string& id) const {
  for (size_t i = 0; i < instances.size(); ++i)
    if (instances[i].id == id) return (int)i;
  return -1;
}

namespace {

const PortSpec* findPort(const std::vector<PortSpec>& ports, const std::string& name) {
  for (const auto& p : ports)
    if (p.name == name) return &p;
  return nullptr;
}

std::vector<std::string> portNames(const std::vector<PortSpec>& ports) {
  std::vector<std::string> n;
  for (const auto& p : ports) n.push_back(p.name);
  return n;
}

bool typesConnect(const std::string& out_type, const std::string& in_type) {
  return out_type == in_type || in_type == port::kFile;
}

}  // namespace

Plan buildPlan(const GraphFile& g, PluginRegistry& plugins, const Capture& capture) {
  Plan plan;
  plan.graph_path = g.path;
  plan.views = capture.viewList();
  std::vector<std::string> view_names;
  for (const auto& v : plan.views) view_names.push_back(v.name);

  // 1. Node types.
  std::map<std::string, const Plugin*> plugin_of;
  for (const auto& d : g.nodes) {
    const Plugin* p = nullptr;
    try {
      p = plugins.find(d.type);
    } catch (const GraphError&) {
      throw;
    } catch (const Error& e) {
      throw GraphError(d.type_loc, e.what());
    }
    if (!p) {
      auto known = plugins.available();
      std::string where;
      for (const auto& dir : plugins.searchPath()) where += (where.empty() ? "" : ":") + dir;
      throw GraphError(d.type_loc, "unknown node type '" + d.type +
                                       "' (known: " + joinNames(known) + ")" +
                                       suggest(d.type, known) + " [plugin path: " + where + "]");
    }
    plugin_of[d.name] = p;
  }

  // 2. Parameters, ports, types, required inputs, views.
  std::map<std::string, Params> params_of;
  for (const auto& d : g.nodes) {
    const NodeSpec& spec = *plugin_of[d.name]->spec;
    std::map<std::string, std::string> values;
    std::vector<std::string> param_names;
    for (const auto& ps : spec.params) param_names.push_back(ps.name);
    for (const auto& pd : d.params) {
      auto it = std::find_if(spec.params.begin(), spec.params.end(),
                             [&](const ParamSpec& s) { return s.name == pd.name; });
      if (it == spec.params.end())
        throw GraphError(pd.loc, "node '" + d.name + "' (type " + d.type + ") has no parameter '" +
                                     pd.name + "' (parameters: " + joinNames(param_names) + ")" +
                                     suggest(pd.name, param_names));
      try {
        values[pd.name] = canonicalParam(*it, pd.value);
      } catch (const Error& e) {
        throw GraphError(pd.value_loc,
                         "parameter '" + pd.name + "' of node '" + d.name + "' " + e.what());
      }
    }
    for (const auto& ps : spec.params) {
      if (values.count(ps.name)) continue;
      try {
        values[ps.name] = canonicalParam(ps, YAML::Load(ps.default_value));
      } catch (const std::exception& e) {
        throw GraphError(d.type_loc, "plugin " + d.type + ": bad default of parameter '" + ps.name +
                                         "': " + e.what());
      }
    }
    params_of[d.name] = Params(values);

    for (const auto& in : d.inputs) {
      const PortSpec* ip = findPort(spec.inputs, in.port);
      if (!ip)
        throw GraphError(in.loc, "node '" + d.name + "' (type " + d.type + ") has no input '" +
                                     in.port + "' (inputs: " + joinNames(portNames(spec.inputs)) +
                                     ")" + suggest(in.port, portNames(spec.inputs)));
      const InputRef& r = in.source;
      if (r.kind == InputRef::Kind::Node) {
        const NodeDecl* src = g.find(r.node);
        const NodeSpec& sspec = *plugin_of[src->name]->spec;
        const PortSpec* op = findPort(sspec.outputs, r.port);
        if (!op)
          throw GraphError(r.loc, "node '" + r.node + "' (type " + src->type + ") has no output '" +
                                      r.port +
                                      "' (outputs: " + joinNames(portNames(sspec.outputs)) + ")" +
                                      suggest(r.port, portNames(sspec.outputs)));
        if (!typesConnect(op->type, ip->type))
          throw GraphError(r.loc, "port type mismatch: input '" + in.port + "' of node '" + d.name +
                                      "' takes " + ip->type + ", but " + r.text + " is " +
                                      op->type);
        if (src->perView() && !ip->list && !d.perView())
          throw GraphError(r.loc,
                           r.text +
                               " is per view (one file per view): connect it to a list input "
                               "or make node '" +
                               d.name + "' per view (foreach: views)");
      } else if (r.kind == InputRef::Kind::Capture) {
        const CaptureKind* k = nullptr;
        for (const auto& ck : captureKinds())
          if (r.port == ck.name) k = &ck;
        if (!typesConnect(k->port_type, ip->type))
          throw GraphError(r.loc, "port type mismatch: input '" + in.port + "' of node '" + d.name +
                                      "' takes " + ip->type + ", but " + r.text + " is " +
                                      k->port_type);
        if (k->per_view && !ip->list && !d.perView())
          throw GraphError(r.loc,
                           r.text +
                               " is per view (one file per view): connect it to a list input "
                               "or make node '" +
                               d.name + "' per view (foreach: views)");
      } else {
        std::error_code ec;
        if (!fs::is_regular_file(r.path, ec))
          throw GraphError(r.loc, "input file " + r.path + " does not exist");
      }
    }
    for (const auto& ip : spec.inputs) {
      bool given = std::any_of(d.inputs.begin(), d.inputs.end(),
                               [&](const InputDecl& i) { return i.port == ip.name; });
      if (!given && !ip.optional)
        throw GraphError(d.loc, "node '" + d.name + "' (type " + d.type + "): required input '" +
                                    ip.name + "' (" + ip.type + ") is not connected");
    }
    for (const auto& [view, loc] : d.view_locs)
      if (!capture.find(view))
        throw GraphError(loc, "node '" + d.name + "' runs on view '" + view + "', which capture " +
                                  capture.dir + " lacks (views: " + joinNames(view_names) + ")" +
                                  suggest(view, view_names));
  }
  for (const auto& o : g.outputs) {
    const NodeDecl* src = g.find(o.source.node);
    const NodeSpec& sspec = *plugin_of[src->name]->spec;
    if (!findPort(sspec.outputs, o.source.port))
      throw GraphError(o.source.loc, "node '" + src->name + "' (type " + src->type +
                                         ") has no output '" + o.source.port +
                                         "' (outputs: " + joinNames(portNames(sspec.outputs)) +
                                         ")" + suggest(o.source.port, portNames(sspec.outputs)));
    bool has_view = o.path.find("{view}") != std::string::npos;
    if (src->perView() && !has_view)
      throw GraphError(o.loc,
                       "node '" + src->name + "' is per view: the output path needs '{view}'");
    if (!src->perView() && has_view)
      throw GraphError(
          o.loc, "node '" + src->name + "' is not per view: the output path cannot use '{view}'");
  }

  // 3. Cycles (node level), and a topological order.
  std::map<std::string, int> state;  // 0 new, 1 on stack, 2 done
  std::vector<const NodeDecl*> order, stack;
  std::function<void(const NodeDecl&)> visit = [&](const NodeDecl& d) {
    int& s = state[d.name];
    if (s == 2) return;
    if (s == 1) {
      auto it = std::find(stack.begin(), stack.end(), &d);
      std::string cycle;
      for (auto jt = it; jt != stack.end(); ++jt) cycle += (*jt)->name + " -> ";
      throw GraphError(d.loc, "cycle: " + cycle + d.name);
    }
    s = 1;
    stack.push_back(&d);
    for (const auto& in : d.inputs)
      if (in.source.kind == InputRef::Kind::Node) visit(*g.find(in.source.node));
    stack.pop_back();
    state[d.name] = 2;
    order.push_back(&d);
  };
  for (const auto& d : g.nodes) visit(d);

  // 4. Expansion.
  std::map<std::string, std::vector<int>> instances_of;
  for (const NodeDecl* dp : order) {
    const NodeDecl& d = *dp;
    const Plugin* plugin = plugin_of[d.name];
    std::vector<std::optional<View>> views;
    if (d.foreach == NodeDecl::ForEach::None)
      views.push_back(std::nullopt);
    else if (d.foreach == NodeDecl::ForEach::AllViews)
      for (const auto& v : plan.views) views.push_back(v);
    else
      for (const auto& v : plan.views)
        if (std::find(d.views.begin(), d.views.end(), v.name) != d.views.end()) views.push_back(v);
    for (const auto& view : views) {
      Instance inst;
      inst.node = d.name;
      inst.type = d.type;
      inst.plugin = plugin;
      inst.view = view;
      inst.id = view ? d.name + "[" + view->name + "]" : d.name;
      inst.params = params_of[d.name];
      inst.loc = d.loc;
      for (const auto& ip : plugin->spec->inputs) {
        PlanInput pi;
        pi.port = ip.name;
        auto decl = std::find_if(d.inputs.begin(), d.inputs.end(),
                                 [&](const InputDecl& i) { return i.port == ip.name; });
        if (decl != d.inputs.end()) {
          const InputRef& r = decl->source;
          if (r.kind == InputRef::Kind::Node) {
            const NodeDecl& src = *g.find(r.node);
            for (int p : instances_of[r.node]) {
              const Instance& pinst = plan.instances[p];
              if (ip.list || !src.perView() || pinst.view->name == view->name)
                pi.items.push_back({p, r.port, "", pinst.view});
            }
          } else if (r.kind == InputRef::Kind::Capture) {
            if (r.port == "pose" || r.port == "cameras") {
              const std::string& f = r.port == "pose" ? capture.pose : capture.cameras;
              if (!f.empty()) pi.items.push_back({-1, "", f, std::nullopt});
            } else {
              for (const auto& cv : capture.views)
                if ((ip.list || cv.view.name == view->name) && !cv.file(r.port).empty())
                  pi.items.push_back({-1, "", cv.file(r.port), cv.view});
            }
          } else {
            pi.items.push_back({-1, "", r.path, std::nullopt});
          }
          if (pi.items.empty() && !ip.optional) {
            std::string what =
                r.kind == InputRef::Kind::Capture
                    ? "capture " + capture.dir + " has no " +
                          (r.port == "pose" ? std::string("pose.yaml")
                           : r.port == "cameras"
                               ? std::string("cameras.yaml")
                               : (view ? view->name + "." : std::string("NNN.")) + r.port +
                                     (r.port == "landmarks" ? ".yaml" : ".png"))
                    : "node '" + r.node + "' has no instance" +
                          (view && !ip.list ? " for view " + view->name : std::string());
            throw GraphError(
                r.loc, "required input '" + ip.name + "' of " + inst.id + " is empty: " + what);
          }
        }
        for (const auto& it : pi.items)
          if (it.producer >= 0) inst.deps.push_back(it.producer);
        inst.inputs.push_back(std::move(pi));
      }
      std::sort(inst.deps.begin(), inst.deps.end());
      inst.deps.erase(std::unique(inst.deps.begin(), inst.deps.end()), inst.deps.end());
      instances_of[d.name].push_back((int)plan.instances.size());
      plan.instances.push_back(std::move(inst));
    }
  }
  for (const auto& o : g.outputs)
    for (int p : instances_of[o.source.node]) {
      std::string path = o.path;
      const Instance& inst = plan.instances[p];
      if (inst.view)
        for (size_t pos; (pos = path.find("{view}")) != std::string::npos;)
          path.replace(pos, 6, inst.view->name);
      plan.outputs.push_back({path, p, o.source.port});
    }
  return plan;
}

}  // namespace hairgraph
