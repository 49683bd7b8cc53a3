#pragma once
// Which blocks contain which class, with attMPTI's rule against blocks holding only a few points
// of a class: block b counts for class c when it has ≥ max(min_fraction·P, min_points) points of c
// (P: the block's points; those labelled kPadLabel are not points and do not count).
// (attMPTI: count > max(int(N·min_ratio), min_pts) over a block's N points; same for fractional
// thresholds.)
#include <cstdint>
#include <vector>

#include "pointmaml/data/block_set.h"

namespace pointmaml {

struct ClassIndexOptions {
  double min_fraction = 0.05;  // of the block's P points
  int min_points = 100;
};

struct ClassIndex {
  int num_classes = 0;
  double threshold = 0;                      // points of a class a block needs to count for it
  std::vector<std::vector<int64_t>> blocks;  // [C] ids of the blocks counting for class c, ascending
  std::vector<int64_t> point_counts;         // [C] points of class c over all blocks (any count)

  const std::vector<int64_t>& blocks_of(int c) const;
  int64_t block_count(int c) const { return static_cast<int64_t>(blocks_of(c).size()); }
  /// Classes with at least `min_blocks` blocks (ascending).
  std::vector<int> classes_with(int64_t min_blocks = 1) const;
};

/// labels must be < num_classes (kUnlabeled and kPadLabel points are ignored); Error naming the block otherwise,
/// and when the threshold exceeds P (no block could ever qualify).
ClassIndex build_class_index(const BlockSet& blocks, int num_classes, const ClassIndexOptions& options = {});

/// attMPTI's class-index rule, max(5% of the block, 100 points), is made for 2048-point blocks;
/// the 100-point floor scales with the block size (P/20.48, at most 100) for the smaller CPU presets.
ClassIndexOptions class_index_options(int points);
ClassIndex class_index_for(const BlockSet& blocks);

}  // namespace pointmaml
