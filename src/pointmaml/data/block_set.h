#pragma once
// Blocks of a room or an area in PointNet's h5 layout, plus where each point came from.
#include <cstdint>
#include <string>
#include <vector>

namespace pointmaml {

constexpr int kFeatureDim = 9;

/// Label of points whose room had no labels (never a class: the class index ignores it).
constexpr uint8_t kUnlabeled = 255;
/// Label of a repeated point that stands for no point (Padding::kIgnored): never counted, trained
/// on or scored; its features are those of a real point of the block, so the max-pool is unchanged.
constexpr uint8_t kPadLabel = 254;

/// How the 9 per-point features of a block are computed (see data/block_features.h for the formulas).
enum class FeatureMode { kPointNet, kBlockNormalized, kXyzRgb, kGeometry };
/// "pointnet" / "normalized" / "xyzrgb" / "geometry" (the CLI's and the h5 attribute's spelling).
const char* feature_mode_name(FeatureMode mode);
/// Parses "pointnet", "normalized", "xyzrgb" or "geometry"; Error listing the choices otherwise.
FeatureMode parse_feature_mode(const std::string& name);

/// How a block with fewer points than P is filled: PointNet repeats random points of the block
/// (the repeats keep their labels and count); COSeg has no padding, which fixed-size blocks
/// express as repeats labelled kPadLabel.
enum class Padding { kRepeat, kIgnored };
/// "repeat" / "ignored".
const char* padding_name(Padding padding);
/// Parses "repeat" or "ignored"; Error listing the choices otherwise.
Padding parse_padding(const std::string& name);

struct BlockSet {
  int points = 0;              // P, points per block
  std::vector<float> data;     // [B, P, 9] PointNet features
  std::vector<uint8_t> label;  // [B, P] class index
  std::vector<int32_t> room;   // [B] index into room_names; -1 when unknown (PointNet h5)
  std::vector<std::string> room_names;
  std::vector<std::string>
      class_names;                   // names of the label values (from the room); empty: S3DIS's 13 (not stored in h5)
  std::vector<int64_t> point_index;  // [B, P] row of the point in its room file; empty if unknown
  std::vector<uint8_t> with_replacement;  // [B] 1 when the block had fewer than P points
  // How the blocks were made; block_size/stride 0 when unknown (PointNet's own h5 files).
  FeatureMode features = FeatureMode::kPointNet;
  double block_size = 0.0;
  double stride = 0.0;
  double voxel = 0.0;  // m: one point per voxel of this side was kept before sampling (0: none)
  Padding padding = Padding::kRepeat;

  int64_t size() const { return points == 0 ? 0 : static_cast<int64_t>(label.size()) / points; }
  const float* block_data(int64_t b) const { return data.data() + b * points * kFeatureDim; }
  const uint8_t* block_label(int64_t b) const { return label.data() + b * points; }
};

/// Appends `more` to `all` (same P, same feature mode), remapping room indices. Block geometry
/// that differs between the two becomes unknown (0).
void append_blocks(BlockSet& all, const BlockSet& more);

/// How blocks are to be cut, as a preset states it (`blocks` of a preset JSON; 0: not stated).
struct BlocksPreset {
  int points = 0;
  double block_size = 0, stride = 0;
  double voxel = 0;      // m (0: none)
  std::string features;  // "" : any
  std::string padding;   // "" : any
};
/// Error when `blocks` were cut otherwise than `want` says (points, block size or stride), with
/// the `pointmaml blocks` flags that cut them as wanted.
void check_blocks_match(const BlocksPreset& want, const BlockSet& blocks, const std::string& where);

/// The blocks `ids` of `blocks`, in that order (room names kept whole so room indices stay valid).
BlockSet subset_blocks(const BlockSet& blocks, const std::vector<int64_t>& ids);

}  // namespace pointmaml
