/// @file node.h
/// @brief The plugin ABI: what a node type declares and what it gets when it runs.
///
/// A node type is a shared library exporting one C function, `hairgraph_node_descriptor`,
/// that returns a NodeDescriptor. Nodes exchange data only through files: every input port
/// is a file (or a list of files) written by another node or taken from the capture, and
/// every output port is a file the node writes into its (temporary) cache entry. The file
/// forms are the versioned ones in the other core headers (image.h, orient_map.h, ...).
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hairgraph {

/// Bumped whenever NodeDescriptor, NodeSpec or NodeContext change layout or meaning.
constexpr int kAbiVersion = 1;

/// Port types. A graph may only connect an output to an input of the same type.
/// The string is what `hairgraph nodes NAME` prints and graph errors name.
namespace port {
constexpr const char* kImage = "image";           ///< colour or grey image (PNG/EXR/JPEG), image.h
constexpr const char* kMask = "mask";             ///< 8-bit single channel PNG, 255 = hair
constexpr const char* kStrokes = "strokes";       ///< user strokes image (segment/README.md)
constexpr const char* kOrientMap = "orient_map";  ///< 2D orientation + confidence EXR, orient_map.h
constexpr const char* kLandmarks = "landmarks";   ///< 68 2D points YAML, landmarks.h
constexpr const char* kPose = "pose";             ///< similarity transform YAML, pose.h
constexpr const char* kCameras = "cameras";       ///< per-view orthographic cameras YAML, camera.h
constexpr const char* kGrid = "grid";             ///< OpenVDB file (hull / orientation), grid.h
constexpr const char* kMesh = "mesh";             ///< OBJ/PLY triangle mesh, mesh.h
constexpr const char* kStrands = "strands";       ///< strands binary (.hgs), strands.h
constexpr const char* kFile = "file";             ///< any file (exports, reports)
}  // namespace port

/// Parameter value types.
enum class ParamType { Bool, Int, Float, String, FloatList };

/// One parameter of a node type, with the paper's default.
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::Float;
  std::string default_value;  ///< as written in YAML ("45", "true", "[1, 2]", "bob")
  double min = -1e300;        ///< inclusive range for Int/Float (and each FloatList element)
  double max = 1e300;
  std::string doc;                   ///< one line
  std::vector<std::string> choices;  ///< for String: allowed values (empty = any)
};

/// One input or output port.
struct PortSpec {
  std::string name;
  std::string type;       ///< one of port::k*
  std::string doc;        ///< one line
  bool optional = false;  ///< inputs only: may be left unconnected
  bool list = false;      ///< inputs only: gathers every view's instance of a per-view output
  std::string extension;  ///< outputs only: file extension written (".png", ".exr", ".vdb" ...)
};

/// What a node type declares.
struct NodeSpec {
  std::string doc;  ///< one paragraph for `hairgraph nodes NAME`
  std::vector<PortSpec> inputs;
  std::vector<PortSpec> outputs;
  std::vector<ParamSpec> params;
};

/// A capture view: its name in the capture folder ("045") and its azimuth in degrees.
struct View {
  std::string name;
  double azimuth_deg = 0.0;
};

/// One file arriving at an input port; `view` is set when it came from a per-view instance.
struct InputFile {
  std::string path;
  std::optional<View> view;
};

/// Thrown by nodes (and the runtime) for bad input: the runtime prints the message with the
/// node instance and exits non-zero. Say which file and what is wrong.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parameter values of one instance, already validated against the ParamSpec list.
class Params {
 public:
  Params() = default;
  explicit Params(std::map<std::string, std::string> values) : values_(std::move(values)) {}
  bool getBool(const std::string& name) const;
  long long getInt(const std::string& name) const;
  double getFloat(const std::string& name) const;
  std::string getString(const std::string& name) const;
  std::vector<double> getFloatList(const std::string& name) const;
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  /// Canonical "name=value" text of every parameter, sorted: part of the cache key.
  const std::map<std::string, std::string>& values() const { return values_; }

 private:
  const std::string& raw(const std::string& name) const;
  std::map<std::string, std::string> values_;
};

/// Everything a running node sees. Owned by the runtime; valid during run() only.
class NodeContext {
 public:
  virtual ~NodeContext() = default;
  /// Instance id, e.g. "orient2d[045]".
  virtual const std::string& id() const = 0;
  virtual const Params& params() const = 0;
  /// The view of a per-view instance (foreach: views); empty otherwise.
  virtual const std::optional<View>& view() const = 0;
  /// All views of the capture, in azimuth order.
  virtual const std::vector<View>& views() const = 0;
  /// Files at an input port: one for a plain port, one per view for a list port,
  /// none for an unconnected optional port.
  virtual const std::vector<InputFile>& inputs(const std::string& port) const = 0;
  /// The single file at a plain input port; throws Error if the port is empty.
  std::string input(const std::string& port) const;
  bool hasInput(const std::string& port) const { return !inputs(port).empty(); }
  /// Path the node must write for an output port (inside the temporary cache entry).
  virtual std::string output(const std::string& port) const = 0;
  /// Folder for pictures meant for people (PNG); copied to out/pictures/.
  virtual std::string pictureDir() const = 0;
  /// Progress of this instance in [0, 1], with an optional short message.
  virtual void progress(double fraction, const std::string& message = "") const = 0;
  /// A warning shown to the user and recorded in the run report.
  virtual void warn(const std::string& message) const = 0;
};

using RunFunction = void (*)(NodeContext& ctx);
using SpecFunction = const NodeSpec& (*)();

/// Returned by the plugin's entry point.
struct NodeDescriptor {
  int abi_version;        ///< must equal kAbiVersion of the host
  const char* type_name;  ///< "orient2d"
  int node_version;       ///< bump when the output for the same inputs changes
  SpecFunction spec;
  RunFunction run;
};

}  // namespace hairgraph

/// The one exported symbol of a node plugin.
#define HAIRGRAPH_ENTRY_NAME "hairgraph_node_descriptor"
#define HAIRGRAPH_NODE_ENTRY                                                           \
  extern "C" __attribute__((visibility("default"))) const ::hairgraph::NodeDescriptor* \
  hairgraph_node_descriptor()
