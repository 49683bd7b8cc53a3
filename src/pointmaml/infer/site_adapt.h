#pragma once
// Few-shot adaptation to a new site: k labelled blocks of the site → an adapted checkpoint that
// predicts the classes of the support (the construction-robot use case).
#include <vector>

#include "pointmaml/data/block_set.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/io/room.h"
#include "pointmaml/meta/adapt.h"
#include "pointmaml/model/checkpoint.h"

namespace pointmaml {

/// k random blocks (non-overlapping grid, at least min_points points) of a labelled room; or the
/// given block ids of that grid. Error when the room has no labels or too few blocks.
BlockSet select_support_blocks(const Room& room, const BlockOptions& blocks, int k_shot, const std::vector<int64_t>& ids,
                               uint64_t seed);

/// Adapts `model` on the support blocks. A model whose head covers the 13 S3DIS classes keeps
/// its head (labels = class index); an episodic model (n-way + background head) gets a new head
/// over the classes present in the support. The result has kind "adapted" and no running stats.
Checkpoint adapt_to_site(const Checkpoint& model, const BlockSet& support, const AdaptOptions& opts, uint64_t seed,
                         const at::Device& device);

/// The S3DIS class index of each head output (by name), or the head index when not an S3DIS name.
std::vector<int32_t> head_to_class_ids(const std::vector<std::string>& class_names);

}  // namespace pointmaml
