// The face detector's answers by image (see face_memo.h).
#include "hairgraph/face_memo.h"

#include <xxhash.h>

#include <deque>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "hairgraph/node.h"

namespace hairgraph {

namespace {

std::mutex memo_mutex;
std::deque<std::pair<uint64_t, std::vector<FaceHit>>> memo;
constexpr size_t kKept = 64;  // a run searches at most 16 images (8 views, 1x and 2x)

}  // namespace

uint64_t faceSearchKey(const cv::Mat& grey) {
  if (grey.type() != CV_8UC1) throw Error("face search: the image must be 8-bit grey");
  XXH3_state_t* st = XXH3_createState();
  if (!st) throw std::bad_alloc();
  XXH3_64bits_reset(st);
  const int32_t size[2] = {grey.cols, grey.rows};
  XXH3_64bits_update(st, size, sizeof size);
  for (int y = 0; y < grey.rows; ++y) XXH3_64bits_update(st, grey.ptr(y), size_t(grey.cols));
  const uint64_t h = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  return h;
}

bool findFaceHits(uint64_t key, std::vector<FaceHit>* hits) {
  std::lock_guard<std::mutex> lock(memo_mutex);
  for (const auto& [k, v] : memo)
    if (k == key) {
      *hits = v;
      return true;
    }
  return false;
}

void storeFaceHits(uint64_t key, const std::vector<FaceHit>& hits) {
  std::lock_guard<std::mutex> lock(memo_mutex);
  for (const auto& e : memo)
    if (e.first == key) return;
  if (memo.size() >= kKept) memo.pop_front();
  memo.emplace_back(key, hits);
}

}  // namespace hairgraph
