#include "pointmaml/data/augment.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/data/block_features.h"

namespace pointmaml {

const Fields<AugmentOptions>& AugmentOptions::fields() {
  using A = AugmentOptions;
  static const Fields<A> f =
      Fields<A>("augment")
          .add("on", &A::on,
               "augment the training blocks: colour (white balance, brightness, contrast, greyscale, drop), rotation "
               "about z, scale, jitter, point drop")
          .flag("")
          .add("rotate", &A::rotate, "rad: rotation about z uniform in +-rotate", Range::closed(0, 7))
          .add("scale_lo", &A::scale_lo, "isotropic scale, low end", Range::closed(0.1, 10))
          .add("scale_hi", &A::scale_hi, "isotropic scale, high end", Range::closed(0.1, 10))
          .add("jitter", &A::jitter, "m: gaussian point jitter", Range::closed(0, 1))
          .add("jitter_clip", &A::jitter_clip, "m: jitter clipped at", Range::closed(0, 1))
          .add("drop", &A::drop, "dropped fraction of points, uniform in [0, drop]", Range::closed(0, 0.95))
          .add("white_balance", &A::white_balance, "per-channel gain uniform in 1 +- white_balance",
               Range::closed(0, 1))
          .add("brightness", &A::brightness, "added to every channel, uniform in +- brightness", Range::closed(0, 1))
          .add("contrast", &A::contrast, "factor around the block's mean colour, uniform in 1 +- contrast",
               Range::closed(0, 1))
          .add("colour_noise", &A::colour_noise, "per-point gaussian colour noise (0..1 scale)", Range::closed(0, 1))
          .add("greyscale", &A::greyscale, "probability of greyscale", Range::closed(0, 1))
          .add("colour_drop", &A::colour_drop, "probability of rgb 0 (a scan without colour)", Range::closed(0, 1))
          .rule([](const A& a, const std::string& where) {
            PM_CHECK(a.scale_lo <= a.scale_hi, where, ": expected scale_lo <= scale_hi, got ", a.scale_lo, " and ",
                     a.scale_hi);
          });
  return f;
}

namespace {

float clamp01(double v) { return static_cast<float>(std::clamp(v, 0.0, 1.0)); }

// Rotation about z (around the block's xy centre), isotropic scale and clipped jitter of the
// xyz channels; kBlockNormalized / kXyzRgb then re-derive their block-local (and normalised) channels.
void move_points(float* x, int points, FeatureMode mode, const AugmentOptions& o, Rng& rng) {
  const bool local = mode != FeatureMode::kPointNet;
  const double angle = rng.uniform(-o.rotate, o.rotate), scale = rng.uniform(o.scale_lo, o.scale_hi);
  const double c = std::cos(angle) * scale, s = std::sin(angle) * scale;
  double cx = 0, cy = 0;
  if (local) {
    // Block-local xy start at the block's minimum: turn about the middle of its points' span.
    double lo[2] = {1e30, 1e30}, hi[2] = {-1e30, -1e30};
    for (int p = 0; p < points; ++p)
      for (int a = 0; a < 2; ++a) {
        lo[a] = std::min(lo[a], static_cast<double>(x[p * kFeatureDim + a]));
        hi[a] = std::max(hi[a], static_cast<double>(x[p * kFeatureDim + a]));
      }
    cx = (lo[0] + hi[0]) / 2;
    cy = (lo[1] + hi[1]) / 2;
  }
  auto jit = [&] { return o.jitter > 0 ? std::clamp(rng.normal(0, o.jitter), -o.jitter_clip, o.jitter_clip) : 0.0; };
  for (int p = 0; p < points; ++p) {
    float* q = x + p * kFeatureDim;
    const double dx = q[0] - cx, dy = q[1] - cy;
    q[0] = static_cast<float>(cx + c * dx - s * dy + jit());
    q[1] = static_cast<float>(cy + s * dx + c * dy + jit());
    // kPointNet's z is the height above the room's floor: jitter only, no scale.
    q[2] = static_cast<float>((local ? scale * q[2] : q[2]) + jit());
  }
  rederive_block_local(x, points, mode);
}

// Each dropped point becomes a copy of a kept one (labels travel with the caller's copy map).
void drop_points(float* x, int points, double fraction, std::vector<int>& source, Rng& rng) {
  source.resize(static_cast<size_t>(points));
  for (int p = 0; p < points; ++p) source[static_cast<size_t>(p)] = p;
  const int drop = std::min(points - 1, static_cast<int>(fraction * points));
  if (drop <= 0) return;
  std::vector<int> order(static_cast<size_t>(points));
  for (int p = 0; p < points; ++p) order[static_cast<size_t>(p)] = p;
  rng.shuffle(order);
  const int kept = points - drop;
  for (int k = kept; k < points; ++k) {
    const int to = order[static_cast<size_t>(k)];
    const int from = order[static_cast<size_t>(rng.uniform_int(kept))];
    std::copy(x + from * kFeatureDim, x + (from + 1) * kFeatureDim, x + to * kFeatureDim);
    source[static_cast<size_t>(to)] = from;
  }
}

void recolour(float* x, int points, const AugmentOptions& o, Rng& rng) {
  if (rng.bernoulli(o.colour_drop)) {
    for (int p = 0; p < points; ++p) std::fill(x + p * kFeatureDim + 3, x + p * kFeatureDim + 6, 0.0f);
    return;
  }
  double gain[3];
  for (double& g : gain) g = rng.uniform(1 - o.white_balance, 1 + o.white_balance);
  const double shift = rng.uniform(-o.brightness, o.brightness);
  const double contrast = rng.uniform(1 - o.contrast, 1 + o.contrast);
  const bool grey = rng.bernoulli(o.greyscale);
  double mean[3] = {0, 0, 0};
  for (int p = 0; p < points; ++p)
    for (int a = 0; a < 3; ++a) mean[a] += x[p * kFeatureDim + 3 + a];
  for (double& m : mean) m /= std::max(1, points);
  for (int p = 0; p < points; ++p) {
    float* rgb = x + p * kFeatureDim + 3;
    double v[3];
    for (int a = 0; a < 3; ++a)
      v[a] = ((rgb[a] - mean[a]) * contrast + mean[a] + shift) * gain[a] +
             (o.colour_noise > 0 ? rng.normal(0, o.colour_noise) : 0.0);
    if (grey) v[0] = v[1] = v[2] = 0.299 * v[0] + 0.587 * v[1] + 0.114 * v[2];
    for (int a = 0; a < 3; ++a) rgb[a] = clamp01(v[a]);
  }
}

}  // namespace

void augment_blocks(float* x, int64_t* y, int64_t blocks, int points, FeatureMode mode, const AugmentOptions& o,
                    Rng& rng) {
  std::vector<int> source;
  std::vector<int64_t> moved(static_cast<size_t>(points));
  for (int64_t b = 0; b < blocks; ++b) {
    float* xb = x + b * points * kFeatureDim;
    drop_points(xb, points, rng.uniform(0, o.drop), source, rng);
    if (y != nullptr) {
      int64_t* yb = y + b * points;
      for (int p = 0; p < points; ++p) moved[static_cast<size_t>(p)] = yb[source[static_cast<size_t>(p)]];
      std::copy(moved.begin(), moved.end(), yb);
    }
    move_points(xb, points, mode, o, rng);
    recolour(xb, points, o, rng);
  }
}

void augment_batch(BlockBatch& batch, FeatureMode mode, const AugmentOptions& o, Rng& rng) {
  const int P = batch.points;
  PM_CHECK(batch.x.size() == static_cast<size_t>(batch.blocks) * P * kFeatureDim, "augment: expected ", batch.blocks,
           " blocks of ", P, " points x ", kFeatureDim, " features, got ", batch.x.size(), " values");
  const bool labelled = batch.y.size() == static_cast<size_t>(batch.blocks) * P;
  augment_blocks(batch.x.data(), labelled ? batch.y.data() : nullptr, batch.blocks, P, mode, o, rng);
}

}  // namespace pointmaml
