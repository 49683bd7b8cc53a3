#include "pointmaml/data/episodes.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "data/data_fixtures.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"

using namespace pointmaml;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

bool in_index(const ClassIndex& index, int c, int64_t b) {
  const auto& d = index.blocks_of(c);
  return std::binary_search(d.begin(), d.end(), b);
}

// Everything Algorithm 1 promises about one task.
void expect_valid_task(const BlockSet& blocks, const ClassIndex& index, const Task& t, int n, int k, int q,
                       const std::vector<int>& pool) {
  ASSERT_EQ(t.ways(), n);
  EXPECT_TRUE(t.background);
  ASSERT_EQ(t.support.blocks, n * k);
  ASSERT_EQ(t.query.blocks, n * q);
  std::set<int64_t> all;
  for (int64_t b : t.support.block_ids) all.insert(b);
  for (int64_t b : t.query.block_ids) all.insert(b);
  EXPECT_EQ(all.size(), size_t(n * (k + q))) << "no block twice, S ∩ Q = ∅";
  std::set<int> distinct(t.classes.begin(), t.classes.end());
  EXPECT_EQ(distinct.size(), size_t(n));
  for (int i = 0; i < n; ++i) {
    const int c = t.classes[size_t(i)];
    EXPECT_NE(std::find(pool.begin(), pool.end(), c), pool.end());
    for (int j = 0; j < k; ++j) EXPECT_TRUE(in_index(index, c, t.support.block_ids[size_t(i * k + j)]));
    for (int j = 0; j < q; ++j) EXPECT_TRUE(in_index(index, c, t.query.block_ids[size_t(i * q + j)]));
  }
  for (const BlockBatch* batch : {&t.support, &t.query}) {
    ASSERT_EQ(batch->points, blocks.points);
    for (int64_t s = 0; s < batch->blocks; ++s) {
      const int64_t b = batch->block_ids[size_t(s)];
      for (int p = 0; p < blocks.points; ++p) {
        const int orig = blocks.block_label(b)[p];
        const auto it = std::find(t.classes.begin(), t.classes.end(), orig);
        const int64_t want = it == t.classes.end() ? 0 : (it - t.classes.begin()) + 1;
        ASSERT_EQ(batch->y[size_t(s * blocks.points + p)], want);
        ASSERT_EQ(t.label_of_class(orig), want);
      }
      ASSERT_TRUE(std::equal(blocks.block_data(b), blocks.block_data(b) + blocks.points * kFeatureDim,
                             batch->x.begin() + s * blocks.points * kFeatureDim));
    }
  }
}

std::vector<std::vector<int64_t>> ids_of(const std::vector<Task>& tasks) {
  std::vector<std::vector<int64_t>> out;
  for (const Task& t : tasks) {
    std::vector<int64_t> v(t.classes.begin(), t.classes.end());
    v.insert(v.end(), t.support.block_ids.begin(), t.support.block_ids.end());
    v.insert(v.end(), t.query.block_ids.begin(), t.query.block_ids.end());
    out.push_back(v);
  }
  return out;
}

// A block set of whole-class blocks: counts[c] blocks entirely of class c.
BlockSet pure_blocks(const std::vector<int>& counts, int points = 8) {
  BlockSet b;
  b.points = points;
  for (size_t c = 0; c < counts.size(); ++c) {
    for (int i = 0; i < counts[c]; ++i) {
      b.label.insert(b.label.end(), size_t(points), uint8_t(c));
      b.data.insert(b.data.end(), size_t(points) * kFeatureDim, float(c));
      b.room.push_back(-1);
    }
  }
  return b;
}

class Episodes : public ::testing::Test {
 protected:
  Episodes() : blocks_(fixtures::synthetic_blocks(600, 32, 13, 7)), index_(build_class_index(blocks_, 13, {0.2, 2})) {}
  BlockSet blocks_;
  ClassIndex index_;
};

}  // namespace

TEST_F(Episodes, TasksFollowAlgorithmOne) {
  for (const auto& [n, k, t] : std::vector<std::tuple<int, int, int>>{{2, 1, 1}, {3, 2, 2}, {5, 3, 1}}) {
    EpisodeOptions o;
    o.n_way = n;
    o.k_shot = k;
    o.t_query = t;
    const EpisodeSampler sampler(blocks_, index_, o);
    EXPECT_EQ(sampler.queries_per_class(), t * k);
    Rng rng(1);
    for (const Task& task : sampler.sample_batch(30, rng)) {
      expect_valid_task(blocks_, index_, task, n, k, t * k, sampler.pool());
    }
  }
  EpisodeOptions o;
  o.n_way = 2;
  o.k_shot = 5;
  o.queries_per_class = 1;  // attMPTI's test episodes
  const EpisodeSampler sampler(blocks_, index_, o);
  Rng rng(2);
  expect_valid_task(blocks_, index_, sampler.sample(rng), 2, 5, 1, sampler.pool());
}

TEST_F(Episodes, ClassesAreBalanced) {
  EpisodeOptions o;
  o.n_way = 3;
  o.background_only = {12};
  const EpisodeSampler sampler(blocks_, index_, o);
  ASSERT_EQ(sampler.pool().size(), 12u);
  std::map<int, int> count;
  Rng rng(3);
  const int episodes = 2400;
  for (int e = 0; e < episodes; ++e) {
    for (int c : sampler.sample_spec(rng).classes) ++count[c];
  }
  EXPECT_EQ(count.count(12), 0u) << "background-only class never a way";
  // Each class expected 600 times, sd ≈ 21: 5 sd.
  for (int c = 0; c < 12; ++c) EXPECT_NEAR(count[c], 600, 106) << "class " << c;
}

TEST_F(Episodes, SeededAndResumable) {
  const EpisodeSampler sampler(blocks_, index_, EpisodeOptions{});
  Rng a(42), b(42), c(43);
  const auto ta = ids_of(sampler.sample_batch(20, a));
  EXPECT_EQ(ta, ids_of(sampler.sample_batch(20, b)));
  EXPECT_NE(ta, ids_of(sampler.sample_batch(20, c)));
  // Resume: the next tasks depend on the Rng state alone.
  const std::string state = a.state();
  const auto next = ids_of(sampler.sample_batch(5, a));
  Rng resumed(0);
  resumed.set_state(state);
  EXPECT_EQ(ids_of(sampler.sample_batch(5, resumed)), next);
}

TEST(EpisodesImpossible, MessagesNameTheClassAndCounts) {
  const BlockSet b = pure_blocks({5, 1, 4});
  const ClassIndex index = build_class_index(b, 3, {0.5, 1});
  EpisodeOptions o;
  o.eligible_classes = {0, 1};
  EXPECT_THAT(
      [&] { EpisodeSampler(b, index, o); },
      ThrowsMessage<Error>(HasSubstr("class 1 has 1 blocks with at least 4 of its points, expected at least 2")));
  o.eligible_classes = {};
  o.n_way = 3;  // class 1 is present but short: left out, leaving 2 classes
  log::set_level(log::Level::kError);
  EXPECT_THAT([&] { EpisodeSampler(b, index, o); },
              ThrowsMessage<Error>(HasSubstr("expected at least n_way = 3 classes")));
  o.n_way = 4;
  EXPECT_THAT([&] { EpisodeSampler(b, index, o); }, ThrowsMessage<Error>(HasSubstr("class 2: 4")));
  o.n_way = 2;
  o.eligible_classes = {0, 1, 2};
  o.skip_short_classes = true;
  const EpisodeSampler s(b, index, o);
  log::set_level(log::Level::kInfo);
  EXPECT_EQ(s.pool(), (std::vector<int>{0, 2}));
  Rng rng(1);
  EXPECT_THAT([&] { s.sample_spec_for({0, 1}, rng); }, ThrowsMessage<Error>(HasSubstr("not among")));
  o.background_only = {2};
  EXPECT_THAT([&] { EpisodeSampler(b, index, o); }, ThrowsMessage<Error>(HasSubstr("both eligible and background")));
  o = EpisodeOptions{};
  o.k_shot = 0;
  EXPECT_THAT([&] { EpisodeSampler(b, index, o); }, ThrowsMessage<Error>(HasSubstr("k_shot")));
}

TEST(EpisodesImpossible, ClassesSharingAllTheirBlocks) {
  // Two blocks, each half class 0 and half class 1: a 2-way 1-shot task needs 4 distinct blocks.
  BlockSet b;
  b.points = 8;
  for (int k = 0; k < 2; ++k) {
    for (int p = 0; p < 8; ++p) b.label.push_back(uint8_t(p < 4 ? 0 : 1));
    b.data.insert(b.data.end(), 8 * kFeatureDim, 0.0f);
  }
  const ClassIndex index = build_class_index(b, 2, {0.25, 1});
  EpisodeOptions o;
  o.max_attempts = 5;
  const EpisodeSampler s(b, index, o);
  Rng rng(0);
  EXPECT_THAT([&] { s.sample_spec(rng); }, ThrowsMessage<Error>(HasSubstr("share too many blocks")));
}

TEST(SiteTask, FullLabelSpace) {
  const BlockSet b = fixtures::synthetic_blocks(12, 16, 13, 5);
  std::vector<int> classes(13);
  for (int c = 0; c < 13; ++c) classes[size_t(c)] = 12 - c;  // any order: label = index in `classes`
  const Task t = make_site_task(b, {3, 7}, {0, 1, 2}, classes);
  EXPECT_FALSE(t.background);
  EXPECT_EQ(t.num_labels(), 13);
  ASSERT_EQ(t.support.blocks, 2);
  for (int p = 0; p < 16; ++p) {
    EXPECT_EQ(t.support.y[size_t(p)], 12 - b.block_label(3)[p]);
    EXPECT_EQ(t.query.y[size_t(2 * 16 + p)], 12 - b.block_label(2)[p]);
  }
  EXPECT_THAT([&] { make_site_task(b, {3}, {3, 4}, classes); }, ThrowsMessage<Error>(HasSubstr("disjoint")));
  EXPECT_THAT([&] { make_site_task(b, {3}, {99}, classes); }, ThrowsMessage<Error>(HasSubstr("[0, 12)")));
  EXPECT_THAT(
      [&] {
        make_site_task(b, {3}, {4}, {0, 1});
      },
      ThrowsMessage<Error>(HasSubstr("expected a label among the task's classes [0, 1]")));
}
