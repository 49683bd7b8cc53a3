// Local geometry (linearity, planarity, |n_z|) on shapes whose answer is known, and the geometry
// block features that carry it.
#include "pointmaml/data/local_geometry.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/augment.h"
#include "pointmaml/data/block_features.h"
#include "pointmaml/data/blocks.h"

namespace pointmaml {
namespace {

// Coordinates on a 1/1024 m grid: exact in float, and after a shift by 0.5 m too.
float grid(double v) { return static_cast<float>(std::round(v * 1024) / 1024); }

void add(Room& room, double x, double y, double z) {
  room.xyz.insert(room.xyz.end(), {grid(x), grid(y), grid(z)});
  room.label.push_back(0);
}

// A 1 m floor (z = 0) and a 1 m wall (x = 2) of 10,000 random points each with millimetre noise, a
// 2 m vertical pole (x = y = 4) of 200, a sparse horizontal cable (one point per 0.3 m along x at
// y = 6, z = 3), and one isolated point far from everything.
Room shapes() {
  Room room;
  room.name = "shapes";
  Rng rng(5);
  auto noise = [&] { return rng.uniform(-0.001, 0.001); };
  for (int i = 0; i < 10000; ++i) add(room, rng.uniform(0, 1), rng.uniform(0, 1), noise());
  for (int i = 0; i < 10000; ++i) add(room, 2 + noise(), rng.uniform(0, 1), rng.uniform(0, 1));
  for (int k = 0; k < 200; ++k) add(room, 4 + noise(), 4 + noise(), rng.uniform(0, 2));
  for (int i = 0; i < 20; ++i) add(room, i * 0.3, 6, 3);
  add(room, 20, 20, 20);
  return room;
}

struct Means {
  double linearity = 0, planarity = 0, nz = 0;
};

// Mean of each descriptor over points [from, to) of `room` at least 0.15 m from their shape's rim
// (two of x, y, z inside [0.15, 0.85]; a plane's rim has half a neighbourhood).
Means mean_over(const Room& room, const std::vector<float>& g, int64_t from, int64_t to) {
  Means m;
  double n = 0;
  for (int64_t i = from; i < to; ++i) {
    int inside = 0;
    for (int a = 0; a < 3; ++a) {
      const float v = room.xyz[static_cast<size_t>(3 * i + a)];
      inside += v >= 0.15f && v <= 0.85f;
    }
    if (to - from > 1000 && inside < 2) continue;
    m.linearity += g[static_cast<size_t>(3 * i)];
    m.planarity += g[static_cast<size_t>(3 * i + 1)];
    m.nz += g[static_cast<size_t>(3 * i + 2)];
    ++n;
  }
  m.linearity /= n;
  m.planarity /= n;
  m.nz /= n;
  return m;
}

TEST(LocalGeometry, FloorWallPoleAndCableAreToldApart) {
  const Room room = shapes();
  const std::vector<float> g = local_geometry(room);
  ASSERT_EQ(g.size(), static_cast<size_t>(3 * room.size()));
  const Means floor = mean_over(room, g, 0, 10000), wall = mean_over(room, g, 10000, 20000),
              pole = mean_over(room, g, 20000, 20200), cable = mean_over(room, g, 20200, 20220);
  EXPECT_GT(floor.planarity, 0.8);
  EXPECT_GT(floor.nz, 0.98) << "a floor's normal is vertical";
  EXPECT_LT(floor.linearity, 0.2);
  EXPECT_GT(wall.planarity, 0.8);
  EXPECT_LT(wall.nz, 0.05) << "a wall's normal is horizontal";
  EXPECT_GT(pole.linearity, 0.9);
  EXPECT_LT(pole.planarity, 0.1);
  // Sparse points take their nearest neighbours (within max_radius) instead of the empty radius.
  EXPECT_GT(cable.linearity, 0.9);
  // The isolated point has no neighbourhood: zeros, not NaN.
  for (int a = 0; a < 3; ++a) EXPECT_EQ(g[static_cast<size_t>(3 * (room.size() - 1) + a)], 0.0f);
}

TEST(LocalGeometry, TranslationAndPointOrderDoNotChangeIt) {
  const Room room = shapes();
  Room moved = room;
  for (int64_t i = 0; i < moved.size(); ++i) moved.xyz[static_cast<size_t>(3 * i)] += 0.5f;
  Room reversed = room;
  for (int64_t i = 0; i < room.size(); ++i)
    for (int a = 0; a < 3; ++a)
      reversed.xyz[static_cast<size_t>(3 * i + a)] = room.xyz[static_cast<size_t>(3 * (room.size() - 1 - i) + a)];
  const std::vector<float> g = local_geometry(room), gm = local_geometry(moved), gr = local_geometry(reversed);
  // (The voxels are fixed from the minimum corner: where float rounding of a shift moves a point
  // across a voxel face, its voxel's neighbours change a little; the grid above rounds nothing.)
  for (int64_t i = 0; i < room.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(gm[static_cast<size_t>(3 * i + a)], g[static_cast<size_t>(3 * i + a)], 1e-4) << "point " << i;
      EXPECT_NEAR(gr[static_cast<size_t>(3 * (room.size() - 1 - i) + a)], g[static_cast<size_t>(3 * i + a)], 1e-4)
          << "point " << i;
    }
}

TEST(LocalGeometry, GeometryBlocksCarryItAndAugmentationKeepsIt) {
  const Room room = shapes();
  const std::vector<float> g = local_geometry(room);
  BlockOptions o;
  o.block_size = 1.5;
  o.stride = 1.5;
  o.points = 256;
  o.min_points = 10;
  o.features = FeatureMode::kGeometry;
  const BlockSet blocks = make_blocks(room, o);
  ASSERT_GT(blocks.size(), 2);
  BlockBatch batch;
  batch.blocks = 1;
  batch.points = o.points;
  for (int64_t k = 0; k < blocks.size(); ++k) {
    double zmin = 1e9;
    for (int p = 0; p < o.points; ++p) {
      const int64_t row = blocks.point_index[static_cast<size_t>(k * o.points + p)];
      const float* x = &blocks.data[static_cast<size_t>((k * o.points + p) * kFeatureDim)];
      for (int a = 0; a < 3; ++a) EXPECT_EQ(x[6 + a], g[static_cast<size_t>(3 * row + a)]);
      zmin = std::min(zmin, static_cast<double>(x[2]));
    }
    EXPECT_EQ(zmin, 0.0) << "xyz from the block's own minimum";
  }
  batch.x.assign(blocks.data.begin(), blocks.data.begin() + o.points * kFeatureDim);
  batch.y.assign(o.points, 0);
  for (int p = 0; p < o.points; ++p) batch.y[static_cast<size_t>(p)] = p;
  const BlockBatch before = batch;
  AugmentOptions a;
  a.on = true;
  a.rotate = 3.1;
  a.scale_lo = 0.8;
  a.scale_hi = 1.2;
  a.jitter = 0.01;
  a.drop = 0;
  Rng rng(2);
  augment_batch(batch, FeatureMode::kGeometry, a, rng);
  double moved = 0;
  for (int p = 0; p < o.points; ++p) {
    const float* x = &batch.x[static_cast<size_t>(p * kFeatureDim)];
    const float* y = &before.x[static_cast<size_t>(p * kFeatureDim)];
    moved += std::abs(x[0] - y[0]);
    for (int c = 6; c < 9; ++c) EXPECT_EQ(x[c], y[c]) << "point " << p << " channel " << c;
  }
  EXPECT_GT(moved, 1.0) << "the augmentation must move the points";
}

TEST(LocalGeometry, GeometryFeaturesWithoutTheRoomsGeometryAreAnError) {
  const Room room = shapes();
  const RoomFrame frame = room_frame(room);
  const int64_t rows[1] = {0};
  float out[kFeatureDim];
  EXPECT_THROW(block_features(room, frame, FeatureMode::kGeometry, 1.0, 1.0, 0, 0, rows, 1, nullptr, out), Error);
  EXPECT_EQ(parse_feature_mode("geometry"), FeatureMode::kGeometry);
}

}  // namespace
}  // namespace pointmaml
