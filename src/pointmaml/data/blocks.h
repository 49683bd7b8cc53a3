#pragma once
// Room → fixed-size blocks: PointNet's room2blocks_plus_normalized (indoor3d_util.py), made fast.
//
// Grid, block membership and features: data/block_features.h (shared with the segmenter).
// A room without labels gives label kUnlabeled.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/data/block_features.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/io/room.h"

namespace pointmaml {

struct BlockOptions {
  double block_size = 1.0;  // metres in x and y (PointNet: 1.0)
  double stride = 0.5;      // metres between block origins (PointNet: 0.5 train, 1.0 test)
  int points = 4096;        // P, points per block
  int min_points = 100;     // blocks with fewer points are dropped
  FeatureMode features = FeatureMode::kPointNet;
  double voxel = 0.0;                  // m > 0: keep one random point per voxel of the block first (COSeg: 0.02)
  Padding padding = Padding::kRepeat;  // how blocks with fewer than P points are filled
  uint64_t seed = 0;                   // sampling stream per room: Rng::derive(seed, room_stream(room.name))
  /// false: one stream whatever the room's name (a user's scan: its blocks must not change with
  /// its file name; support_candidates).
  bool stream_by_name = true;
  /// kGeometry: the room's local geometry, kept by a caller that cuts the same room several times
  /// (filled by the first call, reused by the next); null: computed by each call.
  std::vector<float>* geometry_cache = nullptr;
};

/// Error naming the field when an option is out of range (stride must be ≤ block_size).
void validate(const BlockOptions& options);

/// Blocks of one room: data [B,P,9] float32, label [B,P] uint8, point_index [B,P] = row in `room`.
/// Exactly P points per block: drawn without replacement when the block has ≥ P points (after the
/// voxel filter), else all of them plus uniform random repeats (with_replacement = 1; labelled
/// kPadLabel with Padding::kIgnored). min_points counts the block's points before the voxel filter.
/// O(N·overlap + B·P) time and memory.
BlockSet make_blocks(const Room& room, const BlockOptions& options);

/// Stable 64-bit hash of a room name (FNV-1a): the room's random stream index.
uint64_t room_stream(const std::string& room_name);

/// The point count of each occupied side × side cell of the room's x–y grid (cells from the room's
/// minimum corner, half-open; in cell order). Empty for an empty room.
std::vector<int64_t> cell_point_counts(const Room& room, double side);

/// A block with fewer points than this has no shape for PointNet to read.
constexpr int64_t kMinMedianBlockPoints = 32;

/// The block side for `room`: `base` (the model's), doubled (up to 8×) while the median occupied
/// base-grid cell (stride = side, from the room's minimum corner) holds fewer than
/// kMinMedianBlockPoints points: a sparse street scan's 1 m cells hold a dozen points, a dense
/// room's thousands. `why` (when not null) says what was measured when the side grew, else is cleared.
double block_size_for_density(const Room& room, double base, std::string* why = nullptr);

/// The block side for a support cut from `support` and the scan it labels: the larger of
/// block_size_for_density of the two, for the adapted network and the descriptor head read the scan
/// in blocks of the support's side. A support's density alone cut Oakland's tile 2 (41 points a
/// median 1 m cell) into 1 m blocks for tile 1 (19): its head alone scored 51.8 mIoU there, at the
/// 2 m that tile 1 needs 59.3 (2026-12-25). The same room twice: block_size_for_density's.
double block_size_for_scans(const Room& support, const Room& scan, double base, std::string* why = nullptr);

}  // namespace pointmaml
