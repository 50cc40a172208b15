// hairgraph-dlibmodels OUTDIR [MODEL]: converts dlib's models once, at build time, into forms
// that load fast (see hairgraph/dlib_models.h):
//   OUTDIR/frontal_face_detector.dat  the HOG face detector, decoded, in dlib's plain form;
//   OUTDIR/<MODEL's name>.hgsp        the 68-landmark shape predictor as raw binary, written
//                                     only when it rebuilds MODEL bit for bit.
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "hairgraph/dlib_models.h"

namespace {

/// Writes `path` through a temporary name and a rename: a reader never sees half a file.
template <typename Write>
bool writeAtomically(const std::string& path, Write write) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return false;
  write(f);
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s OUTDIR [MODEL]\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  std::ostringstream det;
  dlib::serialize(dlib::get_frontal_face_detector(), det);
  const std::string det_path = out + "/frontal_face_detector.dat";
  if (!writeAtomically(
          det_path, [&](std::FILE* f) { std::fwrite(det.str().data(), 1, det.str().size(), f); })) {
    std::fprintf(stderr, "hairgraph-dlibmodels: cannot write %s\n", det_path.c_str());
    return 1;
  }
  if (argc < 3) return 0;

  const std::string model = argv[2];
  const std::string fast = hairgraph::fastShapeModelPath(model);
  std::remove(fast.c_str());  // a stale copy must never outlive a failed conversion
  hairgraph::detail::FileStamp stamp;
  std::ifstream in(model, std::ios::binary);
  if (!in || !hairgraph::detail::fileStamp(model, &stamp)) {
    std::printf("hairgraph-dlibmodels: %s not found; landmarks will need it (libdlib-data)\n",
                model.c_str());
    return 0;
  }
  const std::string original((std::istreambuf_iterator<char>(in)), {});
  try {
    std::istringstream is(original);
    const hairgraph::detail::ShapeModelParts parts = hairgraph::detail::readShapeModelParts(is);
    // The fast copy stores feature pixels, from which dlib's public constructor derives its
    // encoding again; keep it only if that gives back the very same model.
    const dlib::shape_predictor rebuilt(parts.initial_shape, parts.forests,
                                        parts.pixelCoordinates());
    std::ostringstream again;
    dlib::serialize(rebuilt, again);
    if (again.str() != original) {
      std::printf("hairgraph-dlibmodels: %s does not rebuild exactly; it will load the slow way\n",
                  model.c_str());
      return 0;
    }
    if (!writeAtomically(
            fast, [&](std::FILE* f) { hairgraph::detail::writeFastShapeModel(f, parts, stamp); })) {
      std::fprintf(stderr, "hairgraph-dlibmodels: cannot write %s\n", fast.c_str());
      return 1;
    }
  } catch (const std::exception& e) {
    std::printf("hairgraph-dlibmodels: %s: %s; it will load the slow way\n", model.c_str(),
                e.what());
  }
  return 0;
}
