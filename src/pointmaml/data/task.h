#pragma once
// One few-shot task: support and query blocks with labels remapped to 0 (background) .. n.
#include <cstdint>
#include <vector>

namespace pointmaml {

/// Task label of a point that is neither trained on nor scored (padding, COSeg's held-out classes
/// in training queries): cross-entropy's ignore_index.
constexpr int64_t kIgnoreLabel = -100;

struct BlockBatch {
  int64_t blocks = 0;
  int points = 0;
  std::vector<float> x;            // [blocks, points, 9]
  std::vector<int64_t> y;          // [blocks, points] task labels 0..n, or kIgnoreLabel
  std::vector<int64_t> block_ids;  // [blocks] index into the BlockSet they came from
};

struct Task {
  // With background (the episodic protocols): task label i+1 is original class classes[i] and
  // label 0 is everything else. Without (site adaptation, full label space): label i is classes[i].
  std::vector<int> classes;
  bool background = true;
  BlockBatch support;
  BlockBatch query;
  int ways() const { return static_cast<int>(classes.size()); }
  int num_labels() const { return ways() + (background ? 1 : 0); }
  int label_of_class(int c) const;  // task label for original class c (0 / background if absent)
};

}  // namespace pointmaml
