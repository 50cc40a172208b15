/// @file dlib_models.h
/// @brief dlib's face detector and 68-landmark shape predictor, loaded fast.
///
/// dlib ships the HOG face detector as compressed text that takes ~0.75 s to decode, and the
/// shape predictor as a 99 MB file of portable floats that takes ~1.5 s to read: every
/// process paid both, and every node thread decoded its own detector (it is not
/// const-callable). The build (tools/dlibmodels) converts both once: the detector to dlib's
/// plain serialised form (~10 ms to load), the predictor to a raw binary form (~0.1 s) that
/// it has checked rebuilds dlib's model bit for bit. Without those files, or when the model
/// file has changed since, the models load the slow way. Header-only: include it only from
/// sources that link dlib.
#pragma once

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <sys/stat.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "hairgraph/paths.h"

namespace hairgraph {

/// Where the build stores the decoded face detector.
inline std::string faceDetectorDataPath() {
  return std::string(HAIRGRAPH_DATA_DIR) + "/frontal_face_detector.dat";
}

/// Where the build stores the fast copy of the shape predictor at `model`'s file name.
inline std::string fastShapeModelPath(const std::string& model) {
  const size_t slash = model.find_last_of('/');
  return std::string(HAIRGRAPH_DATA_DIR) + "/" +
         (slash == std::string::npos ? model : model.substr(slash + 1)) + ".hgsp";
}

namespace detail {

/// The process's prototype: from the build's file when it reads back whole, else decoded.
inline const dlib::frontal_face_detector& faceDetectorPrototype() {
  static const dlib::frontal_face_detector prototype = [] {
    dlib::frontal_face_detector d;
    std::ifstream in(faceDetectorDataPath(), std::ios::binary);
    if (in) {
      try {
        dlib::deserialize(d, in);
        // A detector without its five HOG filters is a truncated file, not a model.
        if (d.num_detectors() > 0) return d;
      } catch (const std::exception&) {
        // A damaged file costs only time: fall through to dlib's own copy.
      }
    }
    return dlib::get_frontal_face_detector();
  }();
  return prototype;
}

constexpr char kFastShapeMagic[8] = {'H', 'G', 'S', 'P', '0', '0', '1', '\n'};

/// The parts of a shape predictor, as dlib serialises them (version 1): the mean shape, the
/// cascades of regression trees, and each cascade's feature pixels relative to the shape.
struct ShapeModelParts {
  dlib::matrix<float, 0, 1> initial_shape;
  std::vector<std::vector<dlib::impl::regression_tree>> forests;
  std::vector<std::vector<unsigned long>> anchor_idx;
  std::vector<std::vector<dlib::vector<float, 2>>> deltas;

  /// The feature pixels in the mean shape's frame, from which dlib's public constructor
  /// derives anchor_idx and deltas again.
  std::vector<std::vector<dlib::vector<float, 2>>> pixelCoordinates() const {
    std::vector<std::vector<dlib::vector<float, 2>>> px(deltas.size());
    for (size_t c = 0; c < deltas.size(); ++c) {
      px[c].resize(deltas[c].size());
      for (size_t i = 0; i < deltas[c].size(); ++i) {
        const unsigned long a = anchor_idx[c][i];
        px[c][i] =
            dlib::vector<float, 2>(initial_shape(2 * a), initial_shape(2 * a + 1)) + deltas[c][i];
      }
    }
    return px;
  }
};

/// Reads a dlib shape predictor file into its parts with dlib's own deserialisers (the same
/// calls, in the same order, as dlib's deserialize(shape_predictor&)).
inline ShapeModelParts readShapeModelParts(std::istream& in) {
  ShapeModelParts p;
  int version = 0;
  dlib::deserialize(version, in);
  if (version != 1) throw dlib::serialization_error("unexpected shape_predictor version");
  dlib::deserialize(p.initial_shape, in);
  dlib::deserialize(p.forests, in);
  dlib::deserialize(p.anchor_idx, in);
  dlib::deserialize(p.deltas, in);
  return p;
}

/// A file's size and modification time: a fast copy is only used for the file it was made of.
struct FileStamp {
  uint64_t size = 0;
  int64_t mtime_ns = 0;
  bool operator==(const FileStamp& o) const { return size == o.size && mtime_ns == o.mtime_ns; }
};

inline bool fileStamp(const std::string& path, FileStamp* s) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return false;
  s->size = uint64_t(st.st_size);
  s->mtime_ns = int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  return true;
}

/// Raw little-endian binary: magic, the source's stamp, the mean shape, then per cascade its
/// feature pixels and its trees (splits, then leaves), and an end mark.
inline void writeFastShapeModel(std::FILE* f, const ShapeModelParts& p, const FileStamp& source) {
  auto u32 = [&](uint32_t v) { std::fwrite(&v, 4, 1, f); };
  auto floats = [&](const float* v, size_t n) { std::fwrite(v, 4, n, f); };
  std::fwrite(kFastShapeMagic, 1, 8, f);
  std::fwrite(&source.size, 8, 1, f);
  std::fwrite(&source.mtime_ns, 8, 1, f);
  u32(uint32_t(p.initial_shape.size()));
  floats(&p.initial_shape(0), size_t(p.initial_shape.size()));
  const auto px = p.pixelCoordinates();
  u32(uint32_t(p.forests.size()));
  for (size_t c = 0; c < p.forests.size(); ++c) {
    u32(uint32_t(px[c].size()));
    for (const auto& v : px[c]) {
      const float xy[2] = {v.x(), v.y()};
      floats(xy, 2);
    }
    u32(uint32_t(p.forests[c].size()));
    for (const auto& tree : p.forests[c]) {
      u32(uint32_t(tree.splits.size()));
      for (const auto& s : tree.splits) {
        u32(uint32_t(s.idx1));
        u32(uint32_t(s.idx2));
        floats(&s.thresh, 1);
      }
      u32(uint32_t(tree.leaf_values.size()));
      const uint32_t dim = tree.leaf_values.empty() ? 0 : uint32_t(tree.leaf_values[0].size());
      u32(dim);
      for (const auto& leaf : tree.leaf_values) floats(&leaf(0), dim);
    }
  }
  std::fwrite("END!", 1, 4, f);
}

/// What the fast copy holds: the mean shape, the trees, and each cascade's feature pixels
/// (the arguments of dlib's public shape_predictor constructor).
struct FastShapeModel {
  dlib::matrix<float, 0, 1> initial_shape;
  std::vector<std::vector<dlib::impl::regression_tree>> forests;
  std::vector<std::vector<dlib::vector<float, 2>>> pixels;
};

/// Reads the fast copy at `fast` when it is whole and was made of `model` as it is now;
/// false otherwise.
inline bool readFastShapeModelContents(const std::string& fast, const std::string& model,
                                       FastShapeModel* out) {
  FileStamp now;
  if (!fileStamp(model, &now)) return false;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(fast.c_str(), "rb"), &std::fclose);
  if (!f) return false;
  bool ok = true;
  auto read = [&](void* dst, size_t bytes) {
    if (ok && std::fread(dst, 1, bytes, f.get()) != bytes) ok = false;
    return ok;
  };
  auto u32 = [&]() {
    uint32_t v = 0;
    read(&v, 4);
    return v;
  };
  char magic[8];
  FileStamp made;
  if (!read(magic, 8) || std::memcmp(magic, kFastShapeMagic, 8) != 0) return false;
  read(&made.size, 8);
  read(&made.mtime_ns, 8);
  if (!ok || !(made == now)) return false;
  // Counts bound what a damaged file can make us allocate (the 68-point model: 15 x 500
  // trees of depth 5, 136 values per leaf).
  constexpr uint32_t kMax = 1u << 16;
  dlib::matrix<float, 0, 1> initial_shape;
  const uint32_t n_shape = u32();
  if (!ok || n_shape == 0 || n_shape > kMax) return false;
  initial_shape.set_size(n_shape);
  read(&initial_shape(0), 4 * size_t(n_shape));
  const uint32_t n_cascades = u32();
  if (!ok || n_cascades > kMax) return false;
  std::vector<std::vector<dlib::impl::regression_tree>> forests(n_cascades);
  std::vector<std::vector<dlib::vector<float, 2>>> pixels(n_cascades);
  std::vector<float> xy;
  for (uint32_t c = 0; c < n_cascades && ok; ++c) {
    const uint32_t n_px = u32();
    if (!ok || n_px > kMax) return false;
    xy.resize(2 * size_t(n_px));
    read(xy.data(), 4 * xy.size());
    pixels[c].resize(n_px);
    for (uint32_t i = 0; i < n_px; ++i)
      pixels[c][i] = dlib::vector<float, 2>(xy[2 * i], xy[2 * i + 1]);
    const uint32_t n_trees = u32();
    if (!ok || n_trees > kMax) return false;
    forests[c].resize(n_trees);
    for (auto& tree : forests[c]) {
      const uint32_t n_splits = u32();
      if (!ok || n_splits > kMax) return false;
      tree.splits.resize(n_splits);
      for (auto& s : tree.splits) {
        s.idx1 = u32();
        s.idx2 = u32();
        read(&s.thresh, 4);
        if (s.idx1 >= n_px || s.idx2 >= n_px) ok = false;
      }
      const uint32_t n_leaves = u32(), dim = u32();
      if (!ok || n_leaves != n_splits + 1 || dim != n_shape) return false;
      tree.leaf_values.resize(n_leaves);
      for (auto& leaf : tree.leaf_values) {
        leaf.set_size(dim);
        if (!read(&leaf(0), 4 * size_t(dim))) return false;
      }
    }
  }
  char end[4];
  if (!read(end, 4) || std::memcmp(end, "END!", 4) != 0) return false;
  out->initial_shape = std::move(initial_shape);
  out->forests = std::move(forests);
  out->pixels = std::move(pixels);
  return true;
}

/// Reads the fast copy at `fast` into `sp` when it is whole and was made of `model` as it is
/// now; false otherwise (then load `model` with dlib).
inline bool readFastShapeModel(const std::string& fast, const std::string& model,
                               dlib::shape_predictor* sp) {
  FastShapeModel m;
  if (!readFastShapeModelContents(fast, model, &m)) return false;
  *sp = dlib::shape_predictor(m.initial_shape, m.forests, m.pixels);
  return true;
}

}  // namespace detail

/// This thread's detector, copied from the process's prototype on first use (~0.3 ms).
inline dlib::frontal_face_detector& threadFaceDetector() {
  thread_local dlib::frontal_face_detector detector = detail::faceDetectorPrototype();
  return detector;
}

/// Loads the shape predictor at `model`: from the build's fast copy when it was made of this
/// very file, else with dlib (which throws dlib::serialization_error on a bad file).
inline void loadShapeModel(const std::string& model, dlib::shape_predictor* sp) {
  if (detail::readFastShapeModel(fastShapeModelPath(model), model, sp)) return;
  dlib::deserialize(model) >> *sp;
}

/// The parts of the shape predictor at `model`, exactly as loadShapeModel's predictor holds
/// them: from the fast copy (feature pixels encoded as dlib's constructor does), else from
/// dlib's file with dlib's deserialisers (throws dlib::serialization_error on a bad file).
inline detail::ShapeModelParts loadShapeModelParts(const std::string& model) {
  detail::ShapeModelParts p;
  detail::FastShapeModel m;
  if (detail::readFastShapeModelContents(fastShapeModelPath(model), model, &m)) {
    p.initial_shape = std::move(m.initial_shape);
    p.forests = std::move(m.forests);
    p.anchor_idx.resize(m.pixels.size());
    p.deltas.resize(m.pixels.size());
    for (size_t c = 0; c < m.pixels.size(); ++c)
      dlib::impl::create_shape_relative_encoding(p.initial_shape, m.pixels[c], p.anchor_idx[c],
                                                 p.deltas[c]);
    return p;
  }
  std::ifstream in(model, std::ios::binary);
  if (!in) throw dlib::serialization_error("cannot open " + model);
  return detail::readShapeModelParts(in);
}

}  // namespace hairgraph
