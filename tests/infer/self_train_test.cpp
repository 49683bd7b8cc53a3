// Self-training on the unlabelled scan: pseudo-labels come only from confident predictions, never
// from points marked as skipped (the support's own), and a round adapts again on support + them.
#include "pointmaml/infer/self_train.h"

#include <gtest/gtest.h>

#include "infer/two_class_room.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/infer/site_adapt.h"

using namespace pointmaml;

namespace {

// 4 m × 2 m of ceiling (class 0) and floor (class 1).
Room named_room(uint64_t seed) {
  Room r = pointmaml::testing::two_class_room(seed, 2.0, 3200);
  r.class_names = {"ceiling", "floor"};
  return r;
}

Checkpoint tiny_prior() { return pointmaml::testing::tiny_prior({"background", "way1", "way2"}); }

}  // namespace

TEST(SelfTrain, PseudoLabelsComeFromConfidentPointsAndNeverFromSkippedOnes) {
  const Room room = named_room(1);
  BlockOptions bo;
  bo.points = 64;
  bo.min_points = 10;
  bo.features = FeatureMode::kBlockNormalized;
  const BlockSet support = select_support_blocks(room, bo, 2, {}, 0, BlockPick::kRandom);
  const Checkpoint prior = tiny_prior();
  const AdaptOptions recipe{30, 0.1};
  const Checkpoint adapted = adapt_to_site(prior, support, recipe, 0, at::kCPU);
  Room scan = room;
  scan.label.clear();
  SegmentOptions seg;
  seg.points = 64;
  seg.features = FeatureMode::kBlockNormalized;
  SelfTrainOptions st;
  st.rounds = 1;
  st.confidence = 0.9;
  st.top_fraction = 0.2;
  st.max_blocks = 4;
  const SelfTrainResult r = self_train(prior, adapted, support, scan, {}, recipe, st, seg, 0, at::kCPU);
  // Only the confident part of the scan: at most the top fraction of each class or those above 0.9.
  EXPECT_GT(r.pseudo_points, 0);
  EXPECT_LT(r.pseudo_points, scan.size());
  EXPECT_GT(r.pseudo_blocks, 0);
  EXPECT_LE(r.pseudo_blocks, st.max_blocks);
  EXPECT_FALSE(r.model.params()["head.weight"].equal(adapted.params()["head.weight"])) << "a round adapts again";
  // Every point skipped: nothing to pseudo-label, the adapted model comes back as it was.
  const std::vector<uint8_t> all(static_cast<size_t>(scan.size()), 1);
  const SelfTrainResult none = self_train(prior, adapted, support, scan, all, recipe, st, seg, 0, at::kCPU);
  EXPECT_EQ(none.pseudo_points, 0);
  EXPECT_EQ(none.pseudo_blocks, 0);
  EXPECT_TRUE(none.model.params()["head.weight"].equal(adapted.params()["head.weight"]));
}

TEST(SelfTrain, RefusesOptionsOutOfRange) {
  const Room room = named_room(2);
  BlockOptions bo;
  bo.points = 64;
  bo.min_points = 10;
  const BlockSet support = select_support_blocks(room, bo, 2, {}, 0, BlockPick::kRandom);
  SelfTrainOptions st;
  st.rounds = 1;
  st.confidence = 1.5;
  const Checkpoint prior = tiny_prior();
  EXPECT_THROW(self_train(prior, prior, support, room, {}, AdaptOptions{}, st, SegmentOptions{}, 0, at::kCPU), Error);
}
