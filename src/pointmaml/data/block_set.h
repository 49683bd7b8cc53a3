#pragma once
// Blocks of a room or an area in PointNet's h5 layout, plus where each point came from.
#include <cstdint>
#include <string>
#include <vector>

namespace pointmaml {

constexpr int kFeatureDim = 9;

struct BlockSet {
  int points = 0;                      // P, points per block
  std::vector<float> data;             // [B, P, 9] PointNet features
  std::vector<uint8_t> label;          // [B, P] class index
  std::vector<int32_t> room;           // [B] index into room_names; -1 when unknown (PointNet h5)
  std::vector<std::string> room_names;
  std::vector<int64_t> point_index;    // [B, P] row of the point in its room file; empty if unknown
  std::vector<uint8_t> with_replacement;  // [B] 1 when the block had fewer than P points

  int64_t size() const { return points == 0 ? 0 : static_cast<int64_t>(label.size()) / points; }
  const float* block_data(int64_t b) const { return data.data() + b * points * kFeatureDim; }
  const uint8_t* block_label(int64_t b) const { return label.data() + b * points; }
};

/// Appends `more` to `all` (same P), remapping room indices.
void append_blocks(BlockSet& all, const BlockSet& more);

}  // namespace pointmaml
