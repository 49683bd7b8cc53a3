#pragma once
// Augmentation of training blocks (meta-training and pre-training), so that a prior learned on
// clean synthetic rooms does not lean on what differs on a real scan: its colour (white balance,
// exposure, greyscale or no colour at all), its orientation and scale, its noise and density.
//
// Works on a block's 9 features as data/block_features makes them. Geometry (rotation about z,
// scaling, jitter) moves the block's xyz channels; in kBlockNormalized mode the block-local and
// normalised channels are then recomputed from the moved points (min/max over the block; kXyzRgb
// and kGeometry: the block-local xyz only, kGeometry's local geometry stays: it does not move), in
// kPointNet mode the room-normalised channels stay (they place the block in its room). Dropped
// points are replaced by copies of kept ones (blocks keep their point count).
#include <cstdint>

#include "pointmaml/core/config.h"
#include "pointmaml/core/fields.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/task.h"

namespace pointmaml {

struct AugmentOptions {
  bool on = false;
  double rotate = 3.14159265358979;           // rad: angle about z uniform in ±rotate
  double scale_lo = 0.85, scale_hi = 1.15;    // isotropic scale
  double jitter = 0.005, jitter_clip = 0.02;  // m: gaussian point jitter, clipped
  double drop = 0.3;                          // dropped fraction uniform in [0, drop]
  double white_balance = 0.15;                // per-channel gain uniform in 1 ± white_balance
  double brightness = 0.15;                   // added to every channel, uniform in ± brightness
  double contrast = 0.25;                     // around the block's mean colour, factor uniform in 1 ± contrast
  double colour_noise = 0.02;                 // per-point gaussian noise on each channel (0..1 scale)
  double greyscale = 0.2;                     // probability of greyscale
  double colour_drop = 0.2;                   // probability of rgb 0 (as a scan without colour)

  static const Fields<AugmentOptions>& fields();  // each field once: JSON, flags, ranges
  void validate() const { fields().validate(*this); }
  Json to_json() const { return fields().to_json(*this); }
  static AugmentOptions from_json(const Json& j) { return fields().from_json(j); }  // missing: defaults
};

/// Augments each of `blocks` blocks in place, independently: x [blocks, points, 9], y [blocks,
/// points] labels that follow their points (may be null).
void augment_blocks(float* x, int64_t* y, int64_t blocks, int points, FeatureMode mode, const AugmentOptions& options,
                    Rng& rng);
/// The same for a task's blocks (their labels follow too).
void augment_batch(BlockBatch& batch, FeatureMode mode, const AugmentOptions& options, Rng& rng);

}  // namespace pointmaml
