/// @file node_test_context.h
/// @brief A NodeContext for unit tests of one node plugin, without a graph or a cache.
///
/// Parameters start at the spec's defaults, every output port is DIR/<port><extension of
/// the spec>, pictures go to DIR/pictures. Tests (ours and plugin authors') fill the inputs,
/// call the descriptor's run(), then read the outputs and look at warnings().
#pragma once

#include "hairgraph/node.h"

#include <dlfcn.h>

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace hairgraph {

class TestNodeContext : public NodeContext {
 public:
  /// `view` makes it a per-view instance (and the only view of the capture).
  TestNodeContext(const NodeSpec& spec, const std::filesystem::path& dir, std::string id,
                  std::optional<View> view = std::nullopt)
      : spec_(spec), dir_(dir), id_(std::move(id)), view_(std::move(view)) {
    for (const auto& p : spec.params) values_[p.name] = p.default_value;
    params_ = Params(values_);
    if (view_) views_ = {*view_};
    std::filesystem::create_directories(dir_ / "pictures");
  }

  /// The file(s) at an input port (replacing what was there).
  void setInput(const std::string& port, const std::string& path,
                std::optional<View> view = std::nullopt) {
    inputs_[port] = {InputFile{path, std::move(view)}};
  }
  /// One more file at a list port.
  void addInput(const std::string& port, const std::string& path,
                std::optional<View> view = std::nullopt) {
    inputs_[port].push_back(InputFile{path, std::move(view)});
  }
  /// A parameter as written in a graph file ("16", "true", "[1, 2]").
  void setParam(const std::string& name, const std::string& value) {
    values_[name] = value;
    params_ = Params(values_);
  }
  void setViews(std::vector<View> views) { views_ = std::move(views); }

  const std::vector<std::string>& warnings() const { return warnings_; }
  /// The last progress message (empty before any).
  const std::string& lastMessage() const { return last_; }

  const std::string& id() const override { return id_; }
  const Params& params() const override { return params_; }
  const std::optional<View>& view() const override { return view_; }
  const std::vector<View>& views() const override { return views_; }
  const std::vector<InputFile>& inputs(const std::string& port) const override {
    static const std::vector<InputFile> none;
    auto it = inputs_.find(port);
    return it == inputs_.end() ? none : it->second;
  }
  std::string output(const std::string& port) const override {
    for (const auto& o : spec_.outputs)
      if (o.name == port) return (dir_ / (port + o.extension)).string();
    throw Error(id_ + ": no output port '" + port + "'");
  }
  std::string pictureDir() const override { return (dir_ / "pictures").string(); }
  void progress(double, const std::string& m) const override {
    if (!m.empty()) last_ = m;
  }
  void warn(const std::string& m) const override { warnings_.push_back(m); }

 private:
  const NodeSpec& spec_;
  std::filesystem::path dir_;
  std::string id_;
  std::optional<View> view_;
  std::vector<View> views_;
  std::map<std::string, std::string> values_;
  Params params_;
  std::map<std::string, std::vector<InputFile>> inputs_;
  mutable std::string last_;
  mutable std::vector<std::string> warnings_;
};

/// The descriptor of the plugin library at `path` (left loaded), or nullptr; dlerror() says
/// why. For tests that go through the built .so as the runtime does.
inline const NodeDescriptor* loadNodeDescriptor(const std::string& path) {
  void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!lib) return nullptr;
  auto entry = reinterpret_cast<const NodeDescriptor* (*)()>(dlsym(lib, HAIRGRAPH_ENTRY_NAME));
  return entry ? entry() : nullptr;
}

}  // namespace hairgraph
