/// @file graph.h
/// @brief Graph files (YAML): parsing, `--set` overrides, validation against the node specs,
/// and expansion into a plan of node instances (`segment[045]`) ready to run.
///
/// The syntax is in docs/architecture.md ("Graph files"). Every error carries the graph
/// file, line and column (yaml-cpp's Mark) of what is wrong.
#pragma once

#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <vector>

#include "hairgraph/capture.h"
#include "hairgraph/node.h"

namespace hairgraph {

class PluginRegistry;
struct Plugin;

/// Where something was written: file:line:column (1-based). line 0 = no position (e.g. --set).
struct SourceLoc {
  std::string file;
  int line = 0;
  int column = 0;
  std::string str() const;
};

/// A graph error: what() is "file:line:column: error: message".
class GraphError : public Error {
 public:
  GraphError(SourceLoc loc, const std::string& message);
  const SourceLoc& loc() const { return loc_; }
  const std::string& message() const { return message_; }

 private:
  SourceLoc loc_;
  std::string message_;
};

/// Where an input comes from.
struct InputRef {
  enum class Kind { Node, Capture, File };
  Kind kind = Kind::Node;
  std::string node;  ///< Node: the source node's name
  std::string port;  ///< Node: its output port; Capture: image|strokes|mask|landmarks|pose|cameras
  std::string path;  ///< File: absolute path (asset:REL or relative to the graph's folder)
  std::string text;  ///< as written
  SourceLoc loc;
};

struct ParamDecl {
  std::string name;
  YAML::Node value;  ///< scalar or sequence, as written (or as given to --set)
  SourceLoc loc;     ///< of the name
  SourceLoc value_loc;
};

struct InputDecl {
  std::string port;
  InputRef source;
  SourceLoc loc;  ///< of the port name
};

/// One entry of `nodes:`.
struct NodeDecl {
  enum class ForEach { None, AllViews, List };
  std::string name;
  std::string type;
  ForEach foreach = ForEach::None;
  std::vector<std::string> views;  ///< ForEach::List
  std::vector<std::pair<std::string, SourceLoc>> view_locs;
  std::vector<InputDecl> inputs;
  std::vector<ParamDecl> params;
  SourceLoc loc;       ///< of the name
  SourceLoc type_loc;  ///< of the type value
  bool perView() const { return foreach != ForEach::None; }
};

/// One entry of `outputs:`: a path under --out (may contain `{view}`) and the port it copies.
struct OutputDecl {
  std::string path;
  InputRef source;
  SourceLoc loc;
};

/// A parsed graph file, not yet checked against node specs.
struct GraphFile {
  std::string path;  ///< as given (used in messages)
  std::string dir;   ///< absolute folder of the file: relative input paths resolve here
  std::string description;
  std::vector<NodeDecl> nodes;
  std::vector<OutputDecl> outputs;

  /// Parses a graph file. Throws GraphError (syntax, unknown keys, malformed entries).
  static GraphFile parse(const std::string& path);
  /// Parses YAML text; `path` names it in messages, relative inputs resolve against `dir`.
  static GraphFile parseString(const std::string& text, const std::string& path,
                               const std::string& dir);
  /// Applies `node.param=value` (value parsed as YAML). Throws GraphError.
  void applySet(const std::string& assignment);
  const NodeDecl* find(const std::string& name) const;
};

/// One file arriving at an input: an output of an earlier instance or a file on disk.
struct InputItem {
  int producer = -1;  ///< index into Plan::instances, or -1 for a file on disk
  std::string port;   ///< producer's output port
  std::string path;   ///< file on disk (producer == -1)
  std::optional<View> view;
};

struct PlanInput {
  std::string port;
  std::vector<InputItem> items;
};

/// One node instance: a node of the graph, for one view if it is per-view.
struct Instance {
  std::string id;    ///< "segment[045]" or "hull"
  std::string node;  ///< graph node name
  std::string type;
  const Plugin* plugin = nullptr;
  std::optional<View> view;
  Params params;                  ///< canonical values, defaults filled in
  std::vector<PlanInput> inputs;  ///< every input port of the spec, in spec order
  std::vector<int> deps;          ///< producers, sorted, unique
  SourceLoc loc;
};

struct PlanOutput {
  std::string path;  ///< relative to --out, `{view}` substituted
  int producer = -1;
  std::string port;
};

/// A validated, expanded graph: instances in a topological order.
struct Plan {
  std::string graph_path;
  std::vector<View> views;
  std::vector<Instance> instances;
  std::vector<PlanOutput> outputs;
  int find(const std::string& id) const;  ///< -1 if absent
};

/// Validates a graph against the node types on the registry's path and the capture's
/// views, and expands it. Throws GraphError for everything wrong with the graph: unknown
/// node type, unknown/misspelt parameter, wrong value type or range, unknown port, port
/// type mismatch, cycle, missing required input, foreach over views the capture lacks.
Plan buildPlan(const GraphFile& graph, PluginRegistry& plugins, const Capture& capture);

/// Canonical text of a parameter value checked against its spec; throws Error (without
/// location) when the value has the wrong type or is out of range.
std::string canonicalParam(const ParamSpec& spec, const YAML::Node& value);

/// Folder that `asset:REL` inputs resolve against: $HAIRGRAPH_ASSETS, else <source>/assets.
std::string assetDir();

namespace detail {
/// The candidate closest to `word` by edit distance, or "" if none is close.
std::string closest(const std::string& word, const std::vector<std::string>& candidates);
std::string joinNames(const std::vector<std::string>& names);
}  // namespace detail

}  // namespace hairgraph
