// hairgraph-facedetector OUT: decodes dlib's built-in HOG frontal face detector and writes it
// in dlib's plain serialised form, which the segment and landmarks nodes load in ~10 ms
// instead of decoding it (~0.75 s) in every process (see hairgraph/face_detector.h).
#include <dlib/image_processing/frontal_face_detector.h>

#include <cstdio>
#include <fstream>
#include <string>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1], tmp = out + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    dlib::serialize(dlib::get_frontal_face_detector(), f);
    if (!f.flush()) {
      std::fprintf(stderr, "hairgraph-facedetector: cannot write %s\n", tmp.c_str());
      return 1;
    }
  }
  // Written under a temporary name, then renamed: a reader never sees half a file.
  if (std::rename(tmp.c_str(), out.c_str()) != 0) {
    std::fprintf(stderr, "hairgraph-facedetector: cannot rename %s to %s\n", tmp.c_str(),
                 out.c_str());
    return 1;
  }
  return 0;
}
