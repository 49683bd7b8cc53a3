#pragma once
// Room → fixed-size blocks: PointNet's room2blocks_plus_normalized (indoor3d_util.py), made fast.
//
// Grid: block origins at (i·stride, j·stride) from the room's minimum corner, i < nx, j < ny,
// with nx the smallest count ≥ 1 whose last block reaches the room's maximum x (same for y).
// A block spans [x0, x0 + block_size] × [y0, y0 + block_size] (both ends inclusive, as PointNet)
// over the whole height. Blocks are numbered x-major (i·ny + j), as PointNet's loops.
//
// Features, with room coordinates s = xyz − room min (so the room spans [0, extent]):
//   kPointNet:        s.x − (x0 + block_size/2), s.y − (y0 + block_size/2), s.z,
//                     r/255, g/255, b/255, s.x/extent.x, s.y/extent.y, s.z/extent.z.
//                     (PointNet centres on min(sampled x) + block_size/2; we use the grid block's
//                     centre, which does not depend on the sampled points.)
//   kBlockNormalized: attMPTI's xyzrgbXYZ: with m/M the per-axis min/max over the block's P
//                     sampled points: s − m, rgb/255, (s − m)/(M − m).
// A zero extent (a flat room, a block of one point) gives 0 for that normalised feature.
// A room without colour gives rgb features 0; a room without labels gives label kUnlabeled.
#include <cstdint>
#include <string>

#include "pointmaml/data/block_set.h"
#include "pointmaml/io/room.h"

namespace pointmaml {

/// Label of points whose room had no labels (never a class: the class index ignores it).
constexpr uint8_t kUnlabeled = 255;

struct BlockOptions {
  double block_size = 1.0;  // metres in x and y (PointNet: 1.0)
  double stride = 0.5;      // metres between block origins (PointNet: 0.5 train, 1.0 test)
  int points = 4096;        // P, points per block
  int min_points = 100;     // blocks with fewer points are dropped
  FeatureMode features = FeatureMode::kPointNet;
  uint64_t seed = 0;  // sampling stream per room: Rng::derive(seed, room_stream(room.name))
};

/// Error naming the field when an option is out of range (stride must be ≤ block_size).
void validate(const BlockOptions& options);

/// Block origins along one axis of length `extent` (see the grid rule above).
int64_t block_count(double extent, double block_size, double stride);

/// Blocks of one room: data [B,P,9] float32, label [B,P] uint8, point_index [B,P] = row in `room`.
/// Exactly P points per block: drawn without replacement when the block has ≥ P points, else all
/// of them plus uniform random repeats (with_replacement = 1). O(N·overlap + B·P) time and memory.
BlockSet make_blocks(const Room& room, const BlockOptions& options);

/// Stable 64-bit hash of a room name (FNV-1a): the room's random stream index.
uint64_t room_stream(const std::string& room_name);

}  // namespace pointmaml
