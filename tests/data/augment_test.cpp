// Training-block augmentation: labels follow their points, geometry stays rigid, features stay
// what block_features makes, colour modes do what they say.
#include "pointmaml/data/augment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "pointmaml/core/check.h"

using namespace pointmaml;

namespace {

// One block-local block of `points` points on a 0.5 m grid pattern whose label is x's cell.
BlockBatch grid_block(int points) {
  BlockBatch b;
  b.blocks = 1;
  b.points = points;
  b.x.assign(static_cast<size_t>(points) * kFeatureDim, 0.0f);
  b.y.resize(static_cast<size_t>(points));
  Rng rng(3);
  for (int p = 0; p < points; ++p) {
    float* q = b.x.data() + p * kFeatureDim;
    q[0] = static_cast<float>(rng.uniform(0, 1));
    q[1] = static_cast<float>(rng.uniform(0, 1));
    q[2] = static_cast<float>(rng.uniform(0, 2));
    q[3] = static_cast<float>(0.2 + 0.6 * q[0]);  // colour encodes the point too
    q[4] = 0.5f;
    q[5] = static_cast<float>(0.1 + 0.4 * q[1]);
    for (int a = 0; a < 3; ++a) q[6 + a] = q[a] / (a == 2 ? 2.0f : 1.0f);
    b.y[static_cast<size_t>(p)] = p;  // each point its own label: the label says where it came from
  }
  return b;
}

AugmentOptions nothing() {
  AugmentOptions o;
  o.on = true;
  o.rotate = 0;
  o.scale_lo = o.scale_hi = 1;
  o.jitter = 0;
  o.drop = 0;
  o.white_balance = o.brightness = o.contrast = o.colour_noise = 0;
  o.greyscale = o.colour_drop = 0;
  return o;
}

double dist(const BlockBatch& b, int i, int j) {
  double s = 0;
  for (int a = 0; a < 3; ++a) {
    const double d = b.x[static_cast<size_t>(i * kFeatureDim + a)] - b.x[static_cast<size_t>(j * kFeatureDim + a)];
    s += d * d;
  }
  return std::sqrt(s);
}

}  // namespace

TEST(Augment, DroppedPointsBecomeCopiesOfKeptOnesWithTheirLabels) {
  const BlockBatch before = grid_block(400);
  BlockBatch b = before;
  AugmentOptions o = nothing();
  o.drop = 0.5;
  Rng rng(1);
  augment_batch(b, FeatureMode::kBlockNormalized, o, rng);
  std::set<int64_t> distinct(b.y.begin(), b.y.end());
  EXPECT_LT(distinct.size(), 400u) << "some points must have been dropped";
  EXPECT_GT(distinct.size(), 150u) << "at most half are dropped";
  // Every point is (up to the min/max re-derivation, unchanged here) the original point its label names.
  for (int p = 0; p < 400; ++p) {
    const int64_t src = b.y[static_cast<size_t>(p)];
    for (int a = 3; a < 6; ++a)
      EXPECT_FLOAT_EQ(b.x[static_cast<size_t>(p * kFeatureDim + a)],
                      before.x[static_cast<size_t>(src * kFeatureDim + a)])
          << "point " << p << " label " << src;
  }
}

TEST(Augment, RotationAboutZKeepsTheBlockRigidAndRederivesItsFeatures) {
  BlockBatch b = grid_block(300);
  const BlockBatch before = b;
  AugmentOptions o = nothing();
  o.rotate = 3.1;
  Rng rng(7);
  augment_batch(b, FeatureMode::kBlockNormalized, o, rng);
  double moved = 0;
  for (int i = 0; i < 300; i += 7) {
    for (int j = i + 1; j < 300; j += 11) EXPECT_NEAR(dist(b, i, j), dist(before, i, j), 1e-4);
    moved += std::abs(b.x[static_cast<size_t>(i * kFeatureDim)] - before.x[static_cast<size_t>(i * kFeatureDim)]);
  }
  EXPECT_GT(moved, 1.0) << "the block must actually turn";
  // As block_features: xyz from the block's minimum, normalised channels spanning [0, 1].
  for (int a = 0; a < 3; ++a) {
    float lo = 1e9f, hi = -1e9f, nlo = 1e9f, nhi = -1e9f;
    for (int p = 0; p < 300; ++p) {
      lo = std::min(lo, b.x[static_cast<size_t>(p * kFeatureDim + a)]);
      hi = std::max(hi, b.x[static_cast<size_t>(p * kFeatureDim + a)]);
      nlo = std::min(nlo, b.x[static_cast<size_t>(p * kFeatureDim + 6 + a)]);
      nhi = std::max(nhi, b.x[static_cast<size_t>(p * kFeatureDim + 6 + a)]);
    }
    EXPECT_NEAR(lo, 0.0f, 1e-6) << "axis " << a;
    EXPECT_NEAR(nlo, 0.0f, 1e-6) << "axis " << a;
    EXPECT_NEAR(nhi, 1.0f, 1e-6) << "axis " << a;
    EXPECT_GT(hi, 0.5f);
  }
}

TEST(Augment, PointNetModeKeepsHeightAndRoomPosition) {
  BlockBatch b = grid_block(200);
  const BlockBatch before = b;
  AugmentOptions o = nothing();
  o.rotate = 3.1;
  o.scale_lo = 0.8;
  o.scale_hi = 1.2;
  Rng rng(2);
  augment_batch(b, FeatureMode::kPointNet, o, rng);
  for (int p = 0; p < 200; ++p) {
    EXPECT_FLOAT_EQ(b.x[static_cast<size_t>(p * kFeatureDim + 2)], before.x[static_cast<size_t>(p * kFeatureDim + 2)]);
    for (int a = 6; a < 9; ++a)
      EXPECT_FLOAT_EQ(b.x[static_cast<size_t>(p * kFeatureDim + a)],
                      before.x[static_cast<size_t>(p * kFeatureDim + a)]);
  }
  EXPECT_NE(b.x[0], before.x[0]);
}

TEST(Augment, ColourDropGreyscaleAndWhiteBalance) {
  AugmentOptions o = nothing();
  o.colour_drop = 1;
  BlockBatch b = grid_block(100);
  Rng rng(4);
  augment_batch(b, FeatureMode::kBlockNormalized, o, rng);
  for (int p = 0; p < 100; ++p)
    for (int a = 3; a < 6; ++a) EXPECT_EQ(b.x[static_cast<size_t>(p * kFeatureDim + a)], 0.0f);

  o = nothing();
  o.greyscale = 1;
  o.white_balance = 0.2;
  b = grid_block(100);
  augment_batch(b, FeatureMode::kBlockNormalized, o, rng);
  for (int p = 0; p < 100; ++p) {
    const float* q = b.x.data() + p * kFeatureDim;
    EXPECT_EQ(q[3], q[4]);
    EXPECT_EQ(q[4], q[5]);
    EXPECT_GE(q[3], 0.0f);
    EXPECT_LE(q[3], 1.0f);
  }

  // Over many blocks, white balance moves the channels' ratio both ways.
  o = nothing();
  o.white_balance = 0.15;
  int redder = 0, bluer = 0;
  for (int k = 0; k < 40; ++k) {
    b = grid_block(50);
    const BlockBatch before = b;
    augment_batch(b, FeatureMode::kBlockNormalized, o, rng);
    const double r = b.x[3] / before.x[3], g = b.x[4] / before.x[4];
    (r > g ? redder : bluer)++;
  }
  EXPECT_GT(redder, 5);
  EXPECT_GT(bluer, 5);
}

TEST(Augment, OptionsAreCheckedAndRoundTrip) {
  AugmentOptions o;
  EXPECT_FALSE(o.on) << "augmentation is asked for, never implied";
  o.on = true;
  o.drop = 0.1;
  const AugmentOptions back = AugmentOptions::from_json(o.to_json());
  EXPECT_TRUE(back.on);
  EXPECT_DOUBLE_EQ(back.drop, 0.1);
  Json bad = o.to_json();
  bad["drop"] = 1.5;
  try {
    AugmentOptions::from_json(bad);
    FAIL() << "drop 1.5 must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("augment.drop"), std::string::npos) << e.what();
  }
  bad = o.to_json();
  bad["scale_lo"] = 2.0;
  bad["scale_hi"] = 1.0;
  EXPECT_THROW(AugmentOptions::from_json(bad), Error);
}
