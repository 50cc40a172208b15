/// @file helpers.h
/// @brief Test helpers: temporary folders, toy captures, running the CLI.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <OpenImageIO/imageio.h>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace hairgraph::test {

namespace fs = std::filesystem;

/// A fresh folder under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string t = (fs::temp_directory_path() / "hairgraph-test-XXXXXX").string();
    if (!mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
    path_ = t;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }

 private:
  fs::path path_;
};

inline void writeText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A grey 8-bit image; value(x, y) gives each pixel.
inline void writeGrey(const std::string& path, int w, int h,
                      const std::function<int(int, int)>& value) {
  std::vector<unsigned char> px((size_t)w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) px[(size_t)y * w + x] = (unsigned char)value(x, y);
  auto out = OIIO::ImageOutput::create(path);
  OIIO::ImageSpec spec(w, h, 1, OIIO::TypeDesc::UINT8);
  ASSERT_TRUE(out && out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data()) &&
              out->close());
}

/// View v's photo: a horizontal ramp whose brightness depends on the view.
inline int toyPixel(int view_index, int x, int /*y*/) { return (x * 16 + view_index * 20) % 256; }

/// A capture with the given views (photos 16 x 8 PNG).
inline void makeCapture(const std::string& dir,
                        const std::vector<std::string>& views = {"000", "090", "180", "270"}) {
  fs::create_directories(dir);
  for (size_t i = 0; i < views.size(); ++i)
    writeGrey(dir + "/" + views[i] + ".png", 16, 8,
              [&](int x, int y) { return toyPixel((int)i, x, y); });
}

struct CliResult {
  int code = -1;
  std::string output;
};

inline std::string toyEnv() {
  return std::string("HAIRGRAPH_PLUGIN_PATH=") + HAIRGRAPH_TOY_PLUGIN_DIR + " ";
}

/// Runs `hairgraph ARGS` with the toy plugins on the path; stdout and stderr together.
inline CliResult runCli(const std::string& args, const std::string& env = toyEnv()) {
  std::string cmd = env + HAIRGRAPH_CLI + std::string(" ") + args + " 2>&1 </dev/null";
  CliResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

/// id -> status of a --report file.
inline std::map<std::string, std::string> reportStatuses(const std::string& path) {
  std::map<std::string, std::string> s;
  auto j = nlohmann::json::parse(readText(path));
  for (const auto& n : j.at("nodes"))
    s[n.at("id").get<std::string>()] = n.at("status").get<std::string>();
  return s;
}

/// Sets a file's mtime `seconds` into the past: older than the stat memos' 2 s of quiet.
inline void ageFile(const std::string& path, int seconds = 10) {
  fs::last_write_time(path, fs::file_time_type::clock::now() - std::chrono::seconds(seconds));
}

/// Copies of the toy plugins in `dir`, aged (so the descriptor memo takes them); returns the
/// environment putting them on the plugin path.
inline std::string copyToyPlugins(const std::string& dir) {
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(HAIRGRAPH_TOY_PLUGIN_DIR)) {
    const std::string to = (fs::path(dir) / e.path().filename()).string();
    fs::copy_file(e.path(), to, fs::copy_options::overwrite_existing);
    ageFile(to);
  }
  return "HAIRGRAPH_PLUGIN_PATH=" + dir + " ";
}

/// The toy chain: per-view scale -> per-view threshold -> gathering sum.
inline const char* kToyGraph = R"(version: 1
description: toy chain for runtime tests
nodes:
  scale:
    type: toy_scale
    foreach: views
    inputs: { image: capture.image }
    params: { factor: 2 }
  threshold:
    type: toy_threshold
    foreach: views
    inputs: { image: scale.image, strokes: capture.strokes }
  sum:
    type: toy_sum
    inputs: { masks: threshold.mask }
outputs:
  total.txt: sum.total
  masks/{view}.png: threshold.mask
)";

/// The toy graph with more nodes (YAML lines indented by two) before its outputs: section.
inline std::string toyGraphWith(const std::string& nodes) {
  std::string g = kToyGraph;
  return g.insert(g.find("outputs:"), nodes);
}

}  // namespace hairgraph::test
