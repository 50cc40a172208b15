// Capture folders. Only photo headers are read here (size, orientation); decoding is the
// nodes' business. The header reader (OpenImageIO) lives in hairgraph_core, loaded only when
// a photo's size is not known yet: the runtime itself stays free of the image libraries.
#include "hairgraph/capture.h"

#include <dlfcn.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>

namespace fs = std::filesystem;

namespace hairgraph {

const std::vector<CaptureKind>& captureKinds() {
  static const std::vector<CaptureKind> kinds = {
      {"image", port::kImage, true}, {"strokes", port::kStrokes, true},
      {"mask", port::kMask, true},   {"landmarks", port::kLandmarks, true},
      {"pose", port::kPose, false},  {"cameras", port::kCameras, false}};
  return kinds;
}

const std::string& CaptureView::file(const std::string& kind) const {
  if (kind == "image") return image;
  if (kind == "strokes") return strokes;
  if (kind == "mask") return mask;
  if (kind == "landmarks") return landmarks;
  throw Error("unknown capture file kind '" + kind + "'");
}

const CaptureView* Capture::find(const std::string& name) const {
  for (const auto& v : views)
    if (v.view.name == name) return &v;
  return nullptr;
}

std::vector<View> Capture::viewList() const {
  std::vector<View> out;
  for (const auto& v : views) out.push_back(v.view);
  return out;
}

namespace {

bool isPhotoExtension(std::string ext) {
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  static const char* known[] = {".jpg", ".jpeg", ".png", ".tif", ".tiff", ".exr", ".bmp",
                                ".tga", ".webp", ".hdr", ".jp2", ".heic", ".dpx", ".ppm"};
  for (const char* k : known)
    if (ext == k) return true;
  return false;
}

std::string optionalFile(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  fs::path p = dir / name;
  return fs::is_regular_file(p, ec) ? p.string() : std::string();
}

std::string yamlString(const YAML::Node& n, const std::string& file, const char* what) {
  if (!n.IsScalar())
    throw Error(file + ":" + std::to_string(n.Mark().line + 1) + ":" +
                std::to_string(n.Mark().column + 1) + ": " + what + " must be a string");
  return n.as<std::string>();
}

void loadFromYaml(Capture& c, const fs::path& dir, const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::Exception& e) {
    throw Error(yaml_path + ":" + std::to_string(e.mark.line + 1) + ":" +
                std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  auto at = [&](const YAML::Node& n) {
    return yaml_path + ":" + std::to_string(n.Mark().line + 1) + ":" +
           std::to_string(n.Mark().column + 1) + ": ";
  };
  const YAML::Node views = root["views"];
  if (!views || !views.IsSequence() || views.size() == 0)
    throw Error(yaml_path + ": needs a non-empty 'views:' list");
  auto need = [&](const YAML::Node& v, const std::string& file, const std::string& kind) {
    std::error_code ec;
    fs::path p = dir / file;
    if (!fs::is_regular_file(p, ec))
      throw Error(at(v) + kind + " file " + p.string() + " does not exist");
    return p.string();
  };
  for (const YAML::Node& v : views) {
    if (!v.IsMap()) throw Error(at(v) + "each view must be a map with name and image");
    CaptureView cv;
    if (!v["image"]) throw Error(at(v) + "view without 'image'");
    std::string image = yamlString(v["image"], yaml_path, "image");
    cv.image = need(v["image"], image, "image");
    cv.view.name =
        v["name"] ? yamlString(v["name"], yaml_path, "name") : fs::path(image).stem().string();
    if (v["azimuth"]) {
      try {
        cv.view.azimuth_deg = v["azimuth"].as<double>();
      } catch (const YAML::Exception&) {
        throw Error(at(v["azimuth"]) + "azimuth must be a number of degrees");
      }
    } else {
      char* end = nullptr;
      cv.view.azimuth_deg = std::strtod(cv.view.name.c_str(), &end);
      if (end == cv.view.name.c_str() || *end)
        throw Error(at(v) + "view '" + cv.view.name + "' needs an 'azimuth:'");
    }
    for (const char* kind : {"strokes", "mask", "landmarks"})
      if (v[kind]) {
        std::string f = yamlString(v[kind], yaml_path, kind);
        std::string path = need(v[kind], f, kind);
        if (std::string(kind) == "strokes") cv.strokes = path;
        if (std::string(kind) == "mask") cv.mask = path;
        if (std::string(kind) == "landmarks") cv.landmarks = path;
      }
    for (const auto& other : c.views) {
      if (other.view.name == cv.view.name)
        throw Error(at(v) + "duplicate view '" + cv.view.name + "'");
      if (std::fabs(other.view.azimuth_deg - cv.view.azimuth_deg) < 1e-9)
        throw Error(at(v) + "views '" + other.view.name + "' and '" + cv.view.name +
                    "' have the same azimuth");
    }
    c.views.push_back(cv);
  }
  for (const char* kind : {"pose", "cameras"})
    if (root[kind]) {
      std::string f = yamlString(root[kind], yaml_path, kind);
      std::string path = need(root[kind], f, kind);
      (std::string(kind) == "pose" ? c.pose : c.cameras) = path;
    }
}

void scanFolder(Capture& c, const fs::path& dir) {
  static const std::regex photo_re("^([0-9]{3})(\\.[A-Za-z0-9]+)$");
  static const std::regex extra_re(
      "^([0-9]{3})\\.(strokes|mask)\\.png$|^([0-9]{3})\\.landmarks\\.yaml$");
  std::map<std::string, CaptureView> by_name;
  std::vector<std::pair<std::string, std::string>> extras;  // view, file name
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const auto& p : entries) {
    std::string name = p.filename().string();
    std::smatch m;
    if (std::regex_match(name, m, photo_re) && isPhotoExtension(m[2].str())) {
      auto it = by_name.find(m[1].str());
      if (it != by_name.end())
        throw Error("capture " + dir.string() + ": duplicate view " + m[1].str() + " (" +
                    fs::path(it->second.image).filename().string() + " and " + name + ")");
      CaptureView cv;
      cv.view.name = m[1].str();
      cv.view.azimuth_deg = std::stod(cv.view.name);
      cv.image = p.string();
      by_name[cv.view.name] = cv;
    } else if (std::regex_match(name, m, extra_re)) {
      extras.emplace_back(m[1].matched ? m[1].str() : m[3].str(), name);
    }
  }
  for (const auto& [view, name] : extras) {
    auto it = by_name.find(view);
    if (it == by_name.end())
      throw Error("capture " + dir.string() + ": " + name + " belongs to view " + view +
                  ", which has no photo (" + view + ".jpg)");
    std::string path = (dir / name).string();
    if (name.find(".strokes.") != std::string::npos)
      it->second.strokes = path;
    else if (name.find(".mask.") != std::string::npos)
      it->second.mask = path;
    else
      it->second.landmarks = path;
  }
  for (auto& [name, cv] : by_name) {
    if (cv.view.azimuth_deg >= 360.0)
      throw Error("capture " + dir.string() + ": view " + name + " is not an azimuth in [0, 360)");
    c.views.push_back(cv);
  }
  c.pose = optionalFile(dir, "pose.yaml");
  c.cameras = optionalFile(dir, "cameras.yaml");
}

}  // namespace

std::pair<int, int> readPhotoSize(const std::string& path) {
  using Reader = int (*)(const char*, int*, int*, char*, size_t);
  static Reader reader = [] {
    // hairgraph_core sits next to this library (build/lib, or the install's lib folder).
    Dl_info self{};
    std::string dir = ".";
    if (dladdr(reinterpret_cast<void*>(&readPhotoSize), &self) && self.dli_fname)
      dir = fs::path(self.dli_fname).parent_path().string();
    const std::string lib = dir + "/libhairgraph_core.so";
    void* handle = dlopen(lib.c_str(), RTLD_LAZY | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      throw Error("cannot load " + lib + " to read photo headers: " + (why ? why : "?"));
    }
    auto r = reinterpret_cast<Reader>(dlsym(handle, "hairgraph_photo_size"));
    if (!r) throw Error(lib + " does not export hairgraph_photo_size()");
    return r;
  }();
  int w = 0, h = 0;
  char why[512] = "";
  if (!reader(path.c_str(), &w, &h, why, sizeof why)) throw Error(why);
  return {w, h};
}

Capture Capture::load(const std::string& dir_in, const PhotoSizeReader& photo_size) {
  std::error_code ec;
  fs::path dir = fs::absolute(dir_in, ec);
  if (!fs::is_directory(dir, ec)) throw Error("capture folder " + dir_in + " does not exist");
  dir = fs::canonical(dir);
  Capture c;
  c.dir = dir.string();
  std::string yaml = optionalFile(dir, "capture.yaml");
  if (!yaml.empty())
    loadFromYaml(c, dir, yaml);
  else
    scanFolder(c, dir);
  if (c.views.empty())
    throw Error("capture " + c.dir +
                " has no views: expected photos named by azimuth "
                "(000.jpg, 045.jpg, ...) or a capture.yaml");
  std::sort(c.views.begin(), c.views.end(), [](const CaptureView& a, const CaptureView& b) {
    return a.view.azimuth_deg < b.view.azimuth_deg;
  });
  std::string first;
  for (const auto& v : c.views) {
    auto [w, h] = photo_size(v.image);
    if (first.empty()) {
      c.width = w, c.height = h, first = v.image;
    } else if (w != c.width || h != c.height) {
      throw Error("capture " + c.dir + ": photo " + v.image + " is " + std::to_string(w) + "x" +
                  std::to_string(h) + " but " + first + " is " + std::to_string(c.width) + "x" +
                  std::to_string(c.height) + ": all views must have one size");
    }
  }
  return c;
}

}  // namespace hairgraph
