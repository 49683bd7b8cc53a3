#pragma once
// The one definition of where blocks lie and of a block's 9 input features, shared by the blocker
// (data/blocks), the episodes built from its blocks and the whole-scan segmenter (infer/): the
// network sees at inference exactly the inputs it learned on.
//
// Grid: block origins at (i·stride, j·stride) from the room's minimum corner, i < nx, j < ny,
// with nx the smallest count ≥ 1 whose last block reaches the room's maximum x (same for y).
// A block spans [x0, x0 + size] × [y0, y0 + size], both ends inclusive (as PointNet), whole height.
//
// Features, with room coordinates s = xyz − room min (so the room spans [0, extent]):
//   kPointNet:        s.x − (x0 + size/2), s.y − (y0 + size/2), s.z,
//                     r/255, g/255, b/255, s.x/extent.x, s.y/extent.y, s.z/extent.z.
//   kBlockNormalized: attMPTI's xyzrgbXYZ: with m/M the per-axis min/max over the block's sampled
//                     points (those passed in): s − m, rgb/255, (s − m)/(M − m).
//   kXyzRgb:          COSeg's 6-d input: s − m, rgb/255, and 0, 0, 0 (a model with in_dim 6 reads
//                     the first six).
//   kGeometry:        s − m, rgb/255, and the point's local geometry in the room (linearity,
//                     planarity, |n_z|: data/local_geometry.h), which no block-local change moves.
// A zero extent gives 0 for that normalised feature; a room without colour gives rgb 0.
#include <cstdint>
#include <vector>

#include "pointmaml/data/block_set.h"
#include "pointmaml/io/room.h"

namespace pointmaml {

/// The room's frame: minimum corner and extent (computed in double from the float coordinates).
struct RoomFrame {
  double lo[3] = {0, 0, 0};
  double extent[3] = {0, 0, 0};
};
/// Error naming the point when a coordinate is NaN/Inf.
RoomFrame room_frame(const Room& room);

/// Block origins along one axis of length `extent` (see the grid rule above).
int64_t block_count(double extent, double block_size, double stride);

/// Blocks [lo, hi] of `n` along one axis whose closed span holds room coordinate `s` (lo > hi:
/// none; never the case for 0 ≤ s ≤ extent on a grid from block_count).
void blocks_holding(double s, double block_size, double stride, int64_t n, int64_t& lo, int64_t& hi);

/// After the points of a block changed (moved, or a subset taken): re-derives the features that
/// depend on the block's points, from its xyz channels: block-local xyz from their minimum and, for
/// kBlockNormalized, xyz normalised by their extent (kXyzRgb: 0; kGeometry: kept). kPointNet's
/// features do not depend on them.
void rederive_block_local(float* x, int64_t points, FeatureMode mode);

/// Features of the `count` points `rows` of `room` in block (bx, by): out [count, 9] float32.
/// `geometry`: the room's local_geometry() for kGeometry (Error when null), unread otherwise.
void block_features(const Room& room, const RoomFrame& frame, FeatureMode mode, double block_size, double stride,
                    int64_t bx, int64_t by, const int64_t* rows, int64_t count, const float* geometry, float* out);

/// The room's local geometry as block_features reads it when `mode` does (kGeometry), else null.
/// `cache`: kept by a caller that cuts or segments the same room several times: computed into it
/// when empty, reused when not (its size is checked); null: computed into `storage`.
const float* geometry_for(const Room& room, FeatureMode mode, std::vector<float>* cache, std::vector<float>& storage);

}  // namespace pointmaml
