#include "pointmaml/data/protocols.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "data/data_fixtures.h"
#include "pointmaml/core/check.h"

using namespace pointmaml;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

TEST(Protocols, CrossClassFoldsAreAttMptiS0AndS1) {
  EXPECT_EQ(cross_class_fold(0), (std::vector<int>{0, 3, 4, 8, 10, 11}));  // ceiling beam column chair bookcase board
  EXPECT_EQ(cross_class_fold(1), (std::vector<int>{1, 2, 5, 6, 7, 9}));    // floor wall window door table sofa
  EXPECT_THROW(cross_class_fold(2), Error);
  const Protocol p = cross_class_protocol(0);
  EXPECT_EQ(p.name(), "cross-class");
  EXPECT_EQ(p.test_classes, cross_class_fold(0));
  EXPECT_EQ(p.train_classes, cross_class_fold(1));
  const EpisodeOptions train = p.episode_options(Split::kTrain, 2, 1);
  EXPECT_EQ(train.eligible_classes, cross_class_fold(1));
  EXPECT_EQ(train.background_only, (std::vector<int>{0, 3, 4, 8, 10, 11, 12}));
  EXPECT_FALSE(train.skip_short_classes);
  EXPECT_EQ(s3dis_class_id("chair"), 8);
  EXPECT_THAT([] { s3dis_class_id("stairs"); }, ThrowsMessage<Error>(HasSubstr("ceiling")));
  EXPECT_EQ(make_protocol("cross-area").train_classes.size(), 13u);
  EXPECT_TRUE(make_protocol("cross-area").episode_options(Split::kTest, 2, 1).skip_short_classes);
  EXPECT_THAT([] { make_protocol("leave-one-out"); }, ThrowsMessage<Error>(HasSubstr("cross-class")));
  EXPECT_THROW(cross_area_protocol({1, 6}, {6}), Error);
}

TEST(Protocols, CrossClassTrainingNeverShowsATestClass) {
  const BlockSet blocks = fixtures::synthetic_blocks(800, 32, 13, 11);
  const ClassIndex index = build_class_index(blocks, 13, {0.2, 2});
  for (int fold : {0, 1}) {
    const Protocol p = cross_class_protocol(fold);
    const EpisodeSampler sampler(blocks, index, p.episode_options(Split::kTrain, 3, 2));
    Rng rng(static_cast<uint64_t>(fold));
    for (int e = 0; e < 200; ++e) {
      const Task t = sampler.sample(rng);
      for (int c : t.classes) {
        EXPECT_TRUE(std::binary_search(p.train_classes.begin(), p.train_classes.end(), c)) << "class " << c;
      }
      for (const BlockBatch* batch : {&t.support, &t.query}) {
        for (int64_t s = 0; s < batch->blocks; ++s) {
          const uint8_t* l = blocks.block_label(batch->block_ids[size_t(s)]);
          for (int q = 0; q < blocks.points; ++q) {
            const bool test_or_clutter =
                l[q] == kS3disClutter || std::binary_search(p.test_classes.begin(), p.test_classes.end(), int(l[q]));
            if (test_or_clutter) {
              ASSERT_EQ(batch->y[size_t(s * blocks.points + q)], 0) << "fold " << fold;
            }
          }
        }
      }
    }
  }
}

TEST(Protocols, FixedTestEpisodes) {
  const BlockSet blocks = fixtures::synthetic_blocks(500, 16, 13, 13);
  const ClassIndex index = build_class_index(blocks, 13, {0.2, 2});
  const Protocol p = cross_class_protocol(1);
  TestEpisodeOptions o;
  o.n_way = 2;
  o.k_shot = 3;
  o.episodes_per_combination = 7;
  o.seed = 9;
  const auto specs = make_test_episode_specs(blocks, index, p.test_classes, o);
  ASSERT_EQ(specs.size(), 15u * 7u);  // C(6, 2) combinations
  std::map<std::vector<int>, int> per_combo;
  for (const auto& s : specs) {
    EXPECT_EQ(s.support.size(), 6u);
    EXPECT_EQ(s.query.size(), 2u) << "one query block per way";
    ++per_combo[s.classes];
    std::set<int64_t> ids(s.support.begin(), s.support.end());
    ids.insert(s.query.begin(), s.query.end());
    EXPECT_EQ(ids.size(), 8u);
  }
  EXPECT_EQ(per_combo.size(), 15u);
  for (const auto& [combo, n] : per_combo) {
    EXPECT_EQ(n, 7);
    EXPECT_TRUE(std::is_sorted(combo.begin(), combo.end()));
  }
  auto flat = [](const std::vector<EpisodeSpec>& v) {
    std::vector<int64_t> out;
    for (const auto& s : v) {
      out.insert(out.end(), s.support.begin(), s.support.end());
      out.insert(out.end(), s.query.begin(), s.query.end());
    }
    return out;
  };
  EXPECT_EQ(flat(make_test_episode_specs(blocks, index, p.test_classes, o)), flat(specs));
  o.seed = 10;
  EXPECT_NE(flat(make_test_episode_specs(blocks, index, p.test_classes, o)), flat(specs));
  o.seed = 9;
  o.episodes_per_combination = 2;
  const auto tasks = make_test_episodes(blocks, index, p, o);
  ASSERT_EQ(tasks.size(), 30u);
  EXPECT_EQ(tasks[0].query.blocks, 2);
  EXPECT_EQ(tasks[0].classes, (std::vector<int>{1, 2}));
}

TEST(Protocols, AreasAndSiteSplit) {
  EXPECT_EQ(area_of_room("Area_3_office_1"), 3);
  EXPECT_EQ(area_of_room("Area_12_x"), 12);
  EXPECT_EQ(area_of_room("Area_x"), -1);
  EXPECT_EQ(area_of_room("office_1"), -1);
  const BlockSet blocks = fixtures::synthetic_blocks(10, 4, 13, 1);  // rooms alternate Area_1 / Area_2
  EXPECT_EQ(blocks_in_areas(blocks, {2}), (std::vector<int64_t>{1, 3, 5, 7, 9}));
  EXPECT_EQ(blocks_in_areas(blocks, {1, 2}).size(), 10u);
  EXPECT_TRUE(blocks_in_areas(blocks, {6}).empty());
  const BlockSet two = subset_blocks(blocks, blocks_in_areas(blocks, {2}));
  ASSERT_EQ(two.size(), 5);
  EXPECT_TRUE(std::equal(two.block_label(1), two.block_label(1) + 4, blocks.block_label(3)));
  EXPECT_EQ(two.room_names[size_t(two.room[1])], blocks.room_names[size_t(blocks.room[3])]);

  Rng rng(4);
  const SiteSplit s = split_site(20, 3, rng);
  EXPECT_EQ(s.support.size(), 3u);
  EXPECT_EQ(s.query.size(), 17u);
  std::set<int64_t> all(s.support.begin(), s.support.end());
  all.insert(s.query.begin(), s.query.end());
  EXPECT_EQ(all.size(), 20u);
  EXPECT_THROW(split_site(3, 3, rng), Error);
}
