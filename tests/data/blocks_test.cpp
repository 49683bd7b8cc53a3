#include "pointmaml/data/blocks.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <set>

#include "data/data_fixtures.h"
#include "pointmaml/core/check.h"

using namespace pointmaml;
using pointmaml::fixtures::random_room;

namespace {

// The blocker's contract written as plain loops over every block and every point.
struct Reference {
  double lo[3], ext[3];
  int64_t nx = 0, ny = 0;
  std::vector<int64_t> kept;                  // grid indices (i·ny + j) of the kept blocks
  std::vector<std::vector<int64_t>> members;  // per kept block: rows inside it, ascending
};

Reference brute_force(const Room& room, const BlockOptions& o) {
  Reference r;
  for (int a = 0; a < 3; ++a) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int64_t p = 0; p < room.size(); ++p) {
      lo = std::min(lo, double(room.xyz[3 * p + a]));
      hi = std::max(hi, double(room.xyz[3 * p + a]));
    }
    r.lo[a] = lo;
    r.ext[a] = hi - lo;
  }
  if (room.size() == 0) return r;
  auto count = [&](double ext) {
    int64_t n = 1;
    while (double(n - 1) * o.stride + o.block_size < ext) ++n;
    return n;
  };
  r.nx = count(r.ext[0]);
  r.ny = count(r.ext[1]);
  for (int64_t i = 0; i < r.nx; ++i) {
    for (int64_t j = 0; j < r.ny; ++j) {
      const double x0 = double(i) * o.stride, y0 = double(j) * o.stride;
      std::vector<int64_t> in;
      for (int64_t p = 0; p < room.size(); ++p) {
        const double sx = double(room.xyz[3 * p]) - r.lo[0], sy = double(room.xyz[3 * p + 1]) - r.lo[1];
        if (sx >= x0 && sx <= x0 + o.block_size && sy >= y0 && sy <= y0 + o.block_size) in.push_back(p);
      }
      if (!in.empty() && int64_t(in.size()) >= o.min_points) {
        r.kept.push_back(i * r.ny + j);
        r.members.push_back(in);
      }
    }
  }
  return r;
}

// Compares every block of `b` with the reference: rows, sampling, labels, features.
void expect_matches_reference(const Room& room, const BlockOptions& o, const BlockSet& b, int* with_repl = nullptr) {
  const Reference r = brute_force(room, o);
  ASSERT_EQ(b.size(), int64_t(r.kept.size()));
  ASSERT_EQ(b.points, o.points);
  ASSERT_EQ(b.data.size(), size_t(b.size()) * o.points * kFeatureDim);
  ASSERT_EQ(b.point_index.size(), size_t(b.size()) * o.points);
  ASSERT_EQ(b.room_names, std::vector<std::string>{room.name});
  for (int64_t k = 0; k < b.size(); ++k) {
    const auto& in = r.members[size_t(k)];
    const std::set<int64_t> in_set(in.begin(), in.end());
    const int64_t* rows = b.point_index.data() + k * o.points;
    std::set<int64_t> drawn(rows, rows + o.points);
    for (int q = 0; q < o.points; ++q) ASSERT_TRUE(in_set.count(rows[q])) << "block " << k << " row " << rows[q];
    const bool repl = int64_t(in.size()) < o.points;
    EXPECT_EQ(b.with_replacement[size_t(k)], repl ? 1 : 0);
    if (repl) {
      EXPECT_EQ(drawn, in_set) << "a block with fewer than P points keeps all of them";
      if (with_repl) ++*with_repl;
    } else {
      EXPECT_EQ(drawn.size(), size_t(o.points)) << "without replacement: no row twice";
    }
    EXPECT_EQ(b.room[size_t(k)], 0);
    const int64_t g = r.kept[size_t(k)];
    const double x0 = double(g / r.ny) * o.stride, y0 = double(g % r.ny) * o.stride;
    double bmin[3] = {1e300, 1e300, 1e300}, bmax[3] = {-1e300, -1e300, -1e300};
    for (int q = 0; q < o.points; ++q) {
      for (int a = 0; a < 3; ++a) {
        const double s = double(room.xyz[3 * rows[q] + a]) - r.lo[a];
        bmin[a] = std::min(bmin[a], s);
        bmax[a] = std::max(bmax[a], s);
      }
    }
    for (int q = 0; q < o.points; ++q) {
      const int64_t row = rows[q];
      const float* f = b.block_data(k) + q * kFeatureDim;
      double s[3];
      for (int a = 0; a < 3; ++a) s[a] = double(room.xyz[3 * row + a]) - r.lo[a];
      double want[9];
      if (o.features == FeatureMode::kPointNet) {
        want[0] = s[0] - (x0 + o.block_size / 2);
        want[1] = s[1] - (y0 + o.block_size / 2);
        want[2] = s[2];
        for (int a = 0; a < 3; ++a) want[6 + a] = r.ext[a] > 0 ? s[a] / r.ext[a] : 0;
      } else {
        for (int a = 0; a < 3; ++a) {
          want[a] = s[a] - bmin[a];
          want[6 + a] = bmax[a] > bmin[a] ? (s[a] - bmin[a]) / (bmax[a] - bmin[a]) : 0;
        }
      }
      for (int a = 0; a < 3; ++a) want[3 + a] = room.has_rgb() ? room.rgb[size_t(3 * row + a)] / 255.0 : 0.0;
      for (int d = 0; d < 9; ++d)
        ASSERT_NEAR(f[d], want[d], 2e-5) << "block " << k << " point " << q << " feature " << d;
      const int want_label = room.has_label() ? room.label[size_t(row)] : int(kUnlabeled);
      ASSERT_EQ(b.block_label(k)[q], want_label);
    }
  }
}

const double kOrigin[3] = {10.3, -4.2, 1.1};

}  // namespace

struct BlockCase {
  double block_size, stride;
  int points, min_points;
  FeatureMode features;
};

class BlocksVsBruteForce : public ::testing::TestWithParam<BlockCase> {};

TEST_P(BlocksVsBruteForce, EveryBlockMatchesTheLoops) {
  const BlockCase c = GetParam();
  const double ext[3] = {3.7, 2.3, 2.9};
  const Room room = random_room("Area_1_office_1", 3000, ext, kOrigin, 13, 11);
  BlockOptions o;
  o.block_size = c.block_size;
  o.stride = c.stride;
  o.points = c.points;
  o.min_points = c.min_points;
  o.features = c.features;
  o.seed = 5;
  const BlockSet b = make_blocks(room, o);
  EXPECT_GT(b.size(), 0);
  int with_repl = 0;
  expect_matches_reference(room, o, b, &with_repl);
  EXPECT_EQ(b.features, c.features);
  EXPECT_EQ(b.block_size, c.block_size);
  EXPECT_EQ(b.stride, c.stride);
}

INSTANTIATE_TEST_SUITE_P(
    Grids, BlocksVsBruteForce,
    ::testing::Values(BlockCase{1.0, 0.5, 300, 100, FeatureMode::kPointNet},  // PointNet train: mixed sampling
                      BlockCase{1.0, 1.0, 256, 100, FeatureMode::kPointNet},  // PointNet test
                      BlockCase{1.0, 0.5, 4000, 1, FeatureMode::kPointNet},   // all points kept: full membership
                      BlockCase{0.7, 0.3, 150, 20, FeatureMode::kBlockNormalized},
                      BlockCase{1.0, 0.5, 300, 0, FeatureMode::kBlockNormalized}));

TEST(Blocks, PointsOnGridLinesBelongToEveryBlockTheyTouch) {
  Room room;
  room.name = "grid";
  for (double x : {0.0, 0.5, 1.0, 1.5, 2.0}) {
    for (double y : {0.0, 0.5, 1.0}) {
      room.xyz.insert(room.xyz.end(), {float(x), float(y), float(x * y)});
      room.label.push_back(1);
    }
  }
  BlockOptions o;
  o.points = 64;
  o.min_points = 1;
  const BlockSet b = make_blocks(room, o);
  expect_matches_reference(room, o, b);
  // x in [0,2] at stride 0.5 → origins 0, 0.5, 1.0; y in [0,1] → one row. x = 1.0 lies in all
  // three.
  ASSERT_EQ(b.size(), 3);
  for (int64_t k = 0; k < 3; ++k) {
    const std::set<int64_t> rows(b.point_index.begin() + k * 64, b.point_index.begin() + (k + 1) * 64);
    EXPECT_TRUE(rows.count(6)) << "the point at x = 1.0 is in block " << k;
  }
}

TEST(Blocks, OddSizesAndEmptyRooms) {
  const double ext[3] = {0.6, 0.4, 0.5};
  for (int n : {3, 7}) {
    const Room room = random_room("tiny", n, ext, kOrigin, 13, n);
    BlockOptions o;
    o.points = 16;
    EXPECT_EQ(make_blocks(room, o).size(), 0) << "fewer than min_points: dropped";
    o.min_points = 0;
    const BlockSet b = make_blocks(room, o);
    ASSERT_EQ(b.size(), 1);
    EXPECT_EQ(b.with_replacement[0], 1);
    expect_matches_reference(room, o, b);
    for (int64_t r : b.point_index) EXPECT_TRUE(r >= 0 && r < n) << "repeats map back to valid rows";
  }
  Room empty;
  empty.name = "empty";
  const BlockSet e = make_blocks(empty, BlockOptions{});
  EXPECT_EQ(e.size(), 0);
  EXPECT_TRUE(e.data.empty());

  // Smaller than a block: one block holding every point.
  const Room small = random_room("small", 500, ext, kOrigin, 13, 3);
  BlockOptions o;
  o.points = 1000;
  const BlockSet s = make_blocks(small, o);
  ASSERT_EQ(s.size(), 1);
  const std::set<int64_t> rows(s.point_index.begin(), s.point_index.end());
  EXPECT_EQ(rows.size(), 500u);
}

TEST(Blocks, NoColourNoLabelsFlatRoom) {
  const double ext[3] = {2.2, 1.4, 0.0};
  const Room room = random_room("flat", 400, ext, kOrigin, 13, 2, /*rgb=*/false, /*labels=*/false);
  BlockOptions o;
  o.points = 64;
  o.min_points = 10;
  const BlockSet b = make_blocks(room, o);
  ASSERT_GT(b.size(), 0);
  expect_matches_reference(room, o, b);
  for (int64_t k = 0; k < b.size(); ++k) {
    for (int q = 0; q < o.points; ++q) {
      const float* f = b.block_data(k) + q * kFeatureDim;
      EXPECT_EQ(f[3], 0.0f);
      EXPECT_EQ(f[8], 0.0f) << "zero z extent → normalised z 0";
      EXPECT_EQ(b.block_label(k)[q], kUnlabeled);
    }
  }
}

TEST(Blocks, SeededPerRoom) {
  const double ext[3] = {2.5, 2.5, 2.5};
  const Room room = random_room("Area_2_office_3", 2000, ext, kOrigin, 13, 9);
  BlockOptions o;
  o.points = 128;
  o.seed = 1;
  const BlockSet a = make_blocks(room, o);
  const BlockSet again = make_blocks(room, o);
  EXPECT_EQ(a.point_index, again.point_index);
  EXPECT_EQ(a.data, again.data);
  o.seed = 2;
  EXPECT_NE(make_blocks(room, o).point_index, a.point_index);
  Room renamed = room;
  renamed.name = "Area_2_office_4";
  o.seed = 1;
  EXPECT_NE(make_blocks(renamed, o).point_index, a.point_index) << "each room has its own stream";
  EXPECT_NE(room_stream("Area_1_office_1"), room_stream("Area_1_office_2"));
}

TEST(Blocks, BadInputSaysWhat) {
  const double ext[3] = {2, 2, 2};
  Room room = random_room("r", 50, ext, kOrigin, 13, 1);
  BlockOptions o;
  o.stride = 1.5;
  EXPECT_THAT([&] { make_blocks(room, o); }, ::testing::ThrowsMessage<Error>(::testing::HasSubstr("stride")));
  o = BlockOptions{};
  o.points = 0;
  EXPECT_THROW(make_blocks(room, o), Error);
  o = BlockOptions{};
  Room bad = room;
  bad.rgb.pop_back();
  EXPECT_THAT([&] { make_blocks(bad, o); }, ::testing::ThrowsMessage<Error>(::testing::HasSubstr("rgb")));
  bad = room;
  bad.label[7] = 300;
  EXPECT_THAT([&] { make_blocks(bad, o); }, ::testing::ThrowsMessage<Error>(::testing::HasSubstr("point 7")));
  bad = room;
  bad.xyz[3 * 4 + 1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THAT([&] { make_blocks(bad, o); }, ::testing::ThrowsMessage<Error>(::testing::HasSubstr("point 4")));
  bad = room;
  bad.xyz[0] = 3e7f;  // millimetres, or a stray point: refuse a grid of millions of blocks
  EXPECT_THAT([&] { make_blocks(bad, o); }, ::testing::ThrowsMessage<Error>(::testing::HasSubstr("units")));
}

TEST(Blocks, MillionPointRoomIsFast) {
  const double ext[3] = {6.0, 5.0, 3.0};  // an S3DIS office
  const Room room = random_room("Area_1_office_big", 1'000'000, ext, kOrigin, 13, 4);
  BlockOptions o;
  // CPU time, not wall time: the test machines are shared.
  const std::clock_t c0 = std::clock();
  const BlockSet b = make_blocks(room, o);
  const double s = double(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf("[ timing ] make_blocks: 1M points, %lld blocks of %d: %.3f s CPU\n", static_cast<long long>(b.size()),
              b.points, s);
  EXPECT_EQ(b.size(), 11 * 9);
  EXPECT_LT(s, 5.0) << "far slower than O(N + B·P): per-block scans of all points?";
}

TEST(Blocks, SparseScansGetLargerBlocksDenseOnesTheModels) {
  // 40 m × 40 m: 12,000 points (7.5 per m²: a street scan's density) and 40,000 (25 per m²)...
  const double extent[3] = {40, 40, 5}, origin[3] = {100, 200, 0};
  const Room sparse = fixtures::random_room("sparse", 12000, extent, origin, 3, 1);
  std::string why;
  // 1 m cells hold ~7.5 points, 2 m ~30, 4 m ~120 ≥ 32.
  EXPECT_EQ(block_size_for_density(sparse, 1.0, &why), 4.0);
  EXPECT_THAT(why, ::testing::HasSubstr("4 m blocks instead of the model's 1 m"));
  const Room denser = fixtures::random_room("denser", 80000, extent, origin, 3, 2);  // 50 per m²
  EXPECT_EQ(block_size_for_density(denser, 1.0, &why), 1.0);
  EXPECT_TRUE(why.empty());
  EXPECT_EQ(block_size_for_density(denser, 0.5, &why), 1.0) << "0.5 m cells hold ~12 points";
  // Never more than 8× the model's, and an empty room keeps it.
  const Room few = fixtures::random_room("few", 50, extent, origin, 3, 3);
  EXPECT_EQ(block_size_for_density(few, 1.0), 8.0);
  EXPECT_EQ(block_size_for_density(Room{}, 1.0), 1.0);
  EXPECT_THROW(block_size_for_density(few, 0.0), Error);
}

TEST(Blocks, ASparseScanGetsTheBlocksItNeedsFromADenseSupport) {
  // A dense support (50 per m²: 1 m blocks) labelling a sparse scan (7.5 per m²: 4 m): the scan's
  // side, and the log line says whose density set it; the other way round the same side.
  const double extent[3] = {40, 40, 5}, origin[3] = {100, 200, 0};
  const Room sparse = fixtures::random_room("sparse", 12000, extent, origin, 3, 1);
  const Room dense = fixtures::random_room("dense", 80000, extent, origin, 3, 2);
  std::string why;
  EXPECT_EQ(block_size_for_scans(dense, sparse, 1.0, &why), 4.0);
  EXPECT_THAT(why, ::testing::HasSubstr("sparse: 4 m blocks"));
  EXPECT_THAT(why, ::testing::HasSubstr("the scan the support labels"));
  EXPECT_EQ(block_size_for_scans(sparse, dense, 1.0, &why), 4.0);
  EXPECT_THAT(why, ::testing::HasSubstr("sparse: 4 m blocks"));
  EXPECT_EQ(block_size_for_scans(dense, dense, 1.0, &why), 1.0);
  EXPECT_TRUE(why.empty());
  EXPECT_THROW(block_size_for_scans(dense, sparse, 0.0), Error);
}
