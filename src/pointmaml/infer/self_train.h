#pragma once
// Transductive self-training on the unlabelled scan (DODA's recipe, ECCV 2022): adapt on the
// support, segment the whole scan, keep the points the adapted model is confident about (its
// confidence above a threshold, or in the top fraction of the points of its predicted class),
// cut them into blocks labelled with the predictions, and adapt the starting model again on the
// support plus those blocks. The scan's labels are never read.
#include <cstdint>
#include <vector>

#include "pointmaml/data/block_set.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/io/room.h"
#include "pointmaml/meta/adapt.h"
#include "pointmaml/model/checkpoint.h"

namespace pointmaml {

struct SelfTrainOptions {
  int rounds = 0;             // 0: off; each round re-labels the scan with the last model
  double confidence = 0.7;    // a point is kept when its confidence exceeds this ...
  double top_fraction = 0.3;  // ... or it is in this top fraction of its predicted class
  int max_blocks = 10;        // pseudo-labelled blocks added to the support per round
};

struct SelfTrainResult {
  Checkpoint model;           // adapted on the support and the pseudo-labelled blocks
  int64_t pseudo_points = 0;  // confident points of the last round
  int64_t pseudo_blocks = 0;  // blocks of them added to the support
};

/// The points of a segmentation kept as pseudo-labels (DODA's rule): its confidence reaches
/// `confidence`, or it is in the top `top_fraction` of the points of its predicted class (of
/// `classes`); never a point whose `skip` is set (empty: none).
std::vector<uint8_t> confident_mask(const Segmentation& s, int classes, const std::vector<uint8_t>& skip,
                                    double confidence, double top_fraction);

/// `start`: the model the adaptation starts from (the prior, or scratch weights); `adapted`: it
/// adapted on `support` with `recipe`. `skip` (empty or one flag per scan point): points never
/// pseudo-labelled (the support's own points when it was cut from this scan).
SelfTrainResult self_train(const Checkpoint& start, const Checkpoint& adapted, const BlockSet& support,
                           const Room& scan, const std::vector<uint8_t>& skip, const AdaptOptions& recipe,
                           const SelfTrainOptions& options, const SegmentOptions& segment, uint64_t seed,
                           const at::Device& device);

}  // namespace pointmaml
