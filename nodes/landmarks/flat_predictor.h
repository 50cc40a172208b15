/// @file flat_predictor.h
/// @brief dlib's shape predictor evaluated from flat arrays, with the leaves prefetched: the
/// same sums in the same order as dlib::shape_predictor, so the same points bit for bit.
///
/// dlib keeps each of the 68-point model's 120 000 leaves (136 floats) in its own heap block
/// and walks tree after tree, so nearly all its time is spent waiting for leaves to arrive
/// from memory (the model is 99 MB; a call touches 7 500 leaves, 4 MB). Within one cascade the
/// trees depend only on that cascade's feature pixels, so all leaves can be found first and
/// then added in dlib's order while the next ones are prefetched.
#pragma once

#include <dlib/image_processing.h>
#include <dlib/opencv/cv_image.h>

#include <cstdint>
#include <vector>

#include "hairgraph/dlib_models.h"

namespace hairgraph {
namespace detail {

class FlatShapePredictor {
 public:
  /// Takes the parts as dlib's predictor holds them (loadShapeModelParts). Throws Error if a
  /// tree is not complete or its indices leave the feature or shape range.
  explicit FlatShapePredictor(const ShapeModelParts& parts);

  unsigned long num_parts() const { return (unsigned long)(initial_shape_.size() / 2); }

  /// What dlib::shape_predictor::operator()(img, rect) returns, bit for bit.
  dlib::full_object_detection operator()(const dlib::cv_image<unsigned char>& img,
                                         const dlib::rectangle& rect) const;

 private:
  struct Split {
    uint32_t idx1, idx2;
    float thresh;
  };
  struct Cascade {
    std::vector<unsigned long> anchor_idx;
    std::vector<dlib::vector<float, 2>> deltas;
    std::vector<uint32_t> split_begin;  ///< per tree, into splits; one past the last at the end
    std::vector<uint32_t> leaf_begin;   ///< per tree, first leaf index into leaves (x dim)
    std::vector<Split> splits;
    std::vector<float> leaves;  ///< every leaf's dim values, tree after tree
  };
  dlib::matrix<float, 0, 1> initial_shape_;
  std::vector<Cascade> cascades_;
  size_t dim_ = 0;
};

}  // namespace detail
}  // namespace hairgraph
