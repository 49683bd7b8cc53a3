// The cross-class benchmark's two protocols at the data level: COSeg's blocks (voxel filter, no
// padding, 6-d input, ignored test classes) and attMPTI's class-biased sampler.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "data/data_fixtures.h"
#include "pointmaml/core/check.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/episodes.h"
#include "pointmaml/data/protocols.h"

using namespace pointmaml;

namespace {

// n points on a lattice of `pitch` metres (every point its own cube at voxel < pitch) with `dup`
// copies each, in a 1 m × 1 m column: one block at stride 1.
Room lattice_room(int side, double pitch, int dup) {
  Room room;
  room.name = "Area_1_lattice_1";
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int d = 0; d < dup; ++d) {
        room.xyz.insert(room.xyz.end(), {float(i * pitch), float(j * pitch), float(0.5 + 0.001 * d)});
        room.rgb.insert(room.rgb.end(), {uint8_t(10 * i), uint8_t(10 * j), 7});
        room.label.push_back(i < side / 2 ? 0 : 1);
      }
  return room;
}

}  // namespace

TEST(CosegBlocks, VoxelFilterKeepsOnePointPerCubeAndPadsAreIgnored) {
  // 8 × 8 cells 10 cm apart, each holding 5 points within 4 mm: a 2 cm voxel keeps one per cell.
  const Room room = lattice_room(8, 0.1, 5);
  BlockOptions o;
  o.block_size = 1.0;
  o.stride = 1.0;
  o.points = 100;  // more than the 64 cells: the block is padded
  o.min_points = 1;
  o.voxel = 0.02;
  o.padding = Padding::kIgnored;
  o.features = FeatureMode::kXyzRgb;
  const BlockSet b = make_blocks(room, o);
  ASSERT_EQ(b.size(), 1);
  EXPECT_EQ(b.voxel, 0.02);
  EXPECT_EQ(b.padding, Padding::kIgnored);
  std::set<std::pair<int, int>> cells;
  int pads = 0;
  for (int q = 0; q < b.points; ++q) {
    const float* f = b.block_data(0) + q * kFeatureDim;
    if (b.block_label(0)[q] == kPadLabel) {
      ++pads;
      continue;
    }
    const int i = int(std::lround(f[0] / 0.1)), j = int(std::lround(f[1] / 0.1));
    EXPECT_TRUE(cells.insert({i, j}).second) << "two points of cell " << i << "," << j;
    EXPECT_EQ(int(b.block_label(0)[q]), i < 4 ? 0 : 1);
    // xyzrgb: block-local xyz, rgb/255, three zeros.
    EXPECT_NEAR(f[3], 10 * i / 255.0, 1e-6);
    EXPECT_EQ(f[6], 0.0f);
    EXPECT_EQ(f[7], 0.0f);
    EXPECT_EQ(f[8], 0.0f);
  }
  EXPECT_EQ(cells.size(), 64u);
  EXPECT_EQ(pads, 100 - 64);
  // A pad repeats a real point of the block (so a max-pool over the block is unchanged).
  for (int q = 64; q < b.points; ++q) {
    const float* f = b.block_data(0) + q * kFeatureDim;
    bool found = false;
    for (int r = 0; r < 64 && !found; ++r) found = std::equal(f, f + kFeatureDim, b.block_data(0) + r * kFeatureDim);
    EXPECT_TRUE(found) << "pad " << q;
  }
  // The class index counts real points only: 32 of 64 per class is 50%, not 32% of 100.
  ClassIndexOptions io;
  io.min_fraction = 0.45;
  io.min_points = 1;
  const ClassIndex index = build_class_index(b, 2, io);
  EXPECT_EQ(index.block_count(0), 1);
  EXPECT_EQ(index.block_count(1), 1);
  // Without the voxel filter every duplicate stays.
  o.voxel = 0;
  o.points = 320;
  const BlockSet all = make_blocks(room, o);
  EXPECT_EQ(std::count(all.label.begin(), all.label.end(), kPadLabel), 0);
}

TEST(CosegBlocks, VoxelMustBeSmallerThanTheBlock) {
  BlockOptions o;
  o.voxel = 1.5;
  EXPECT_THROW(validate(o), Error);
  o.voxel = -0.1;
  EXPECT_THROW(validate(o), Error);
}

TEST(CosegEpisodes, TrainingQueriesIgnoreTheTestClassesAndPadding) {
  const Protocol coseg = cross_class_protocol(0, Benchmark::kCoSeg);
  const EpisodeOptions eo = coseg.episode_options(Split::kTrain, 2, 1);
  EXPECT_EQ(eo.query_ignored, coseg.test_classes);
  EXPECT_EQ(eo.background_only, std::vector<int>{kS3disClutter});
  const EpisodeOptions att = cross_class_protocol(0).episode_options(Split::kTrain, 2, 1);
  EXPECT_TRUE(att.query_ignored.empty());
  EXPECT_EQ(att.background_only.size(), coseg.test_classes.size() + 1);
  // Test episodes score every point of the test classes' blocks.
  EXPECT_TRUE(coseg.episode_options(Split::kTest, 2, 1).query_ignored.empty());

  BlockSet blocks = fixtures::synthetic_blocks(120, 64, 13, 3);
  for (int64_t b = 0; b < blocks.size(); b += 5) blocks.label[size_t(b * 64 + 63)] = kPadLabel;
  const ClassIndex index = build_class_index(blocks, 13, {0.05, 4});
  const EpisodeSampler sampler(blocks, index, eo);
  Rng rng(1);
  int ignored_query = 0, ignored_support = 0, pads_seen = 0;
  for (int t = 0; t < 20; ++t) {
    const EpisodeSpec spec = sampler.sample_spec(rng);
    const Task task = make_task(blocks, spec);
    auto count = [&](const BlockBatch& batch, int& ignored, bool query) {
      for (size_t i = 0; i < batch.y.size(); ++i) {
        const uint8_t l = blocks.block_label(batch.block_ids[i / 64])[i % 64];
        const bool test_class = std::count(coseg.test_classes.begin(), coseg.test_classes.end(), int(l)) > 0;
        const bool expect_ignored = l == kPadLabel || (query && test_class);
        EXPECT_EQ(batch.y[i] == kIgnoreLabel, expect_ignored) << "label " << int(l);
        ignored += batch.y[i] == kIgnoreLabel && l != kPadLabel;
        pads_seen += l == kPadLabel;
      }
    };
    count(task.support, ignored_support, false);
    count(task.query, ignored_query, true);
  }
  EXPECT_GT(ignored_query, 0);
  EXPECT_EQ(ignored_support, 0);
  EXPECT_GT(pads_seen, 0);
}

TEST(AttMptiSampler, TheEpisodeClassIsDenserThanInTheBlock) {
  // Blocks of 400 points, 20% class 1 in every block, the rest class 0: a block drawn for class 1
  // takes ⌊0.2·M⌋ class-1 points, then M − that uniformly (20% class 1 again), so 36% of its points.
  BlockSet blocks;
  blocks.points = 400;
  blocks.features = FeatureMode::kBlockNormalized;
  Rng fill(5);
  for (int b = 0; b < 40; ++b) {
    blocks.room.push_back(0);
    for (int q = 0; q < 400; ++q) {
      blocks.label.push_back(q % 5 == 0 ? 1 : 0);
      const float x = float(fill.uniform(0.3, 1.3)), y = float(fill.uniform(0.2, 1.2)), z = float(fill.uniform(0, 3));
      blocks.data.insert(blocks.data.end(), {x, y, z, 0.5f, 0.5f, 0.5f, 0.0f, 0.0f, 0.0f});
    }
  }
  blocks.room_names = {"Area_1_room_1"};
  const ClassIndex index = build_class_index(blocks, 2, {0.05, 1});
  EpisodeSpec spec;
  spec.classes = {1};
  for (int b = 0; b < 20; ++b) spec.support.push_back(b);
  for (int b = 20; b < 40; ++b) spec.query.push_back(b);
  Rng rng(2);
  const int m = 100;
  const Task biased = make_task(blocks, spec, PointSampling{m, true}, &rng);
  const Task uniform = make_task(blocks, spec, PointSampling{m, false}, &rng);
  ASSERT_EQ(biased.query.points, m);
  auto share = [](const BlockBatch& b) {
    return double(std::count(b.y.begin(), b.y.end(), int64_t{1})) / double(b.y.size());
  };
  EXPECT_NEAR(share(biased.support), 0.2 + 0.8 * 0.2, 0.04);
  EXPECT_NEAR(share(biased.query), 0.2 + 0.8 * 0.2, 0.04);
  EXPECT_NEAR(share(uniform.query), 0.2, 0.04);
  // Features re-derived over the sampled points: block-local xyz from 0, normalised in [0, 1].
  for (int64_t b = 0; b < biased.query.blocks; ++b)
    for (int a = 0; a < 3; ++a) {
      float lo = 1e9f, hi = -1e9f, nlo = 1e9f, nhi = -1e9f;
      for (int q = 0; q < m; ++q) {
        const float* f = biased.query.x.data() + (b * m + q) * kFeatureDim;
        lo = std::min(lo, f[a]);
        hi = std::max(hi, f[a]);
        nlo = std::min(nlo, f[6 + a]);
        nhi = std::max(nhi, f[6 + a]);
      }
      EXPECT_EQ(lo, 0.0f);
      EXPECT_GT(hi, 0.5f);
      EXPECT_EQ(nlo, 0.0f);
      EXPECT_FLOAT_EQ(nhi, 1.0f);
    }
  // The sampler refuses more points than the blocks hold.
  EpisodeOptions eo;
  eo.n_way = 1;
  eo.sampling.points = 401;
  EXPECT_THROW(EpisodeSampler(blocks, index, eo), Error);
}

TEST(AttMptiSampler, FixedTestTasksComeBackTheSame) {
  BlockSet blocks = fixtures::synthetic_blocks(200, 64, 13, 9);
  const ClassIndex index = build_class_index(blocks, 13, {0.05, 4});
  const Protocol p = cross_class_protocol(1, Benchmark::kAttMpti, PointSampling{32, true});
  TestEpisodeOptions te;
  te.episodes_per_combination = 2;
  te.seed = 4;
  const std::vector<Task> a = make_test_episodes(blocks, index, p, te);
  const std::vector<EpisodeSpec> specs = make_test_episode_specs(blocks, index, p.test_classes, te);
  ASSERT_EQ(a.size(), specs.size());
  for (size_t e = 0; e < specs.size(); ++e) {
    const Task b = make_test_task(blocks, specs[e], p, te.seed, e);
    EXPECT_EQ(a[e].query.points, 32);
    EXPECT_EQ(a[e].query.x, b.query.x);
    EXPECT_EQ(a[e].support.y, b.support.y);
  }
}
