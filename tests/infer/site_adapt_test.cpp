// Site adaptation: the recipe a checkpoint carries, leave-one-block-out scoring and step choice,
// the scratch baseline, the support mask.
#include "pointmaml/infer/site_adapt.h"

#include <gtest/gtest.h>

#include "infer/two_class_room.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/infer/label_shift.h"
#include "pointmaml/io/class_map.h"

using namespace pointmaml;

namespace {

using pointmaml::testing::two_class_room;

Checkpoint tiny_model(uint64_t seed) {
  Checkpoint c;
  c.arch.width = 0.125;
  c.arch.classes = static_cast<int>(s3dis_class_names().size());
  c.arch.dropout = 0.0;
  c.arch.norm = Norm::kGroup;
  c.class_names = s3dis_class_names();
  c.groups["params"] = init_pointnet(c.arch, seed);
  c.features = {{"mode", "pointnet"}, {"points", 64}, {"block_size", 1.0}};
  c.state = {{"kind", "maml"}};
  return c;
}

BlockSet support_of(const Room& room) {
  BlockOptions bo;
  bo.points = 64;
  bo.min_points = 10;
  return select_support_blocks(room, bo, 4, {}, 0, BlockPick::kRandom);
}

TEST(SiteAdapt, RecipeComesFromTheCheckpoint) {
  Checkpoint c = tiny_model(1);
  c.config = {{"meta_train", {{"eval_steps", 60}, {"eval_lr", 0.1}}}};
  const AdaptRecipe meta = adaptation_recipe(c);
  EXPECT_EQ(meta.options.steps, 60);
  EXPECT_DOUBLE_EQ(meta.options.lr, 0.1);
  EXPECT_EQ(meta.options.optimizer, AdaptOptimizer::kSgd);
  EXPECT_NE(meta.source.find("validated"), std::string::npos);
  c.config = Json::object();
  const AdaptRecipe plain = adaptation_recipe(c);
  EXPECT_EQ(plain.options.optimizer, AdaptOptimizer::kAdam);
  // An adapted model carries the recipe it was made with.
  AdaptOptions a;
  a.steps = 3;
  a.lr = 0.05;
  const Checkpoint adapted = adapt_to_site(c, support_of(two_class_room(2)), a, 0, at::kCPU);
  EXPECT_EQ(adaptation_recipe(adapted).options.steps, 3);
  EXPECT_DOUBLE_EQ(adaptation_recipe(adapted).options.lr, 0.05);
}

// LibTorch's generator starts from a random seed in each process: adaptation (with dropout) seeds
// it, so the same support and seed give the same weights whatever was drawn before, and another
// seed other weights.
TEST(SiteAdapt, TheSameSupportAndSeedGiveTheSameModel) {
  Checkpoint c = tiny_model(1);
  c.arch.dropout = 0.5;
  c.config = {{"meta_train", {{"eval_steps", 5}, {"eval_lr", 0.1}, {"eval_optimizer", "adam"}}}};
  AdaptOptions a = adaptation_recipe(c).options;
  EXPECT_EQ(a.optimizer, AdaptOptimizer::kAdam);  // the whole validated recipe is read back
  ASSERT_TRUE(a.dropout);
  const BlockSet support = support_of(two_class_room(2));
  const Checkpoint first = adapt_to_site(c, support, a, 7, at::kCPU);
  at::rand({1000});  // the generator moved on, as other work in the process would
  const Checkpoint again = adapt_to_site(c, support, a, 7, at::kCPU);
  const Checkpoint other = adapt_to_site(c, support, a, 8, at::kCPU);
  const auto& p1 = first.params().tensors();
  const auto& p2 = again.params().tensors();
  const auto& p3 = other.params().tensors();
  bool differs = false;
  for (size_t i = 0; i < p1.size(); ++i) {
    EXPECT_TRUE(at::equal(p1[i], p2[i])) << first.params().names()[i];
    differs = differs || !at::equal(p1[i], p3[i]);
  }
  EXPECT_TRUE(differs) << "another seed: other dropout draws, other weights";
}

// A model from random weights predicts at chance on a held-out block; adapting on the other three
// blocks must learn floor vs ceiling (a constant predictor scores 1/3 mIoU here: one class of two
// right, IoU 0.5 averaged with 0 and the wrong class's 0 over the classes present or predicted).
TEST(SiteAdapt, HeldOutBlocksScoreTheAdaptationAndChooseItsSteps) {
  const Room room = two_class_room(3);
  const BlockSet support = support_of(room);
  ASSERT_EQ(support.size(), 4);
  AdaptOptions a;
  a.optimizer = AdaptOptimizer::kAdam;
  a.lr = 0.01;
  for (uint64_t seed : {1u, 2u, 3u}) {
    const Checkpoint scratch = scratch_model(tiny_model(seed), seed);
    const HeldOutScores h = held_out_scores(scratch, support, a, {0, 40}, seed, at::kCPU);
    ASSERT_EQ(h.miou.size(), 4u);
    const std::vector<double> m = h.mean();
    EXPECT_GT(m[1], 0.8) << "seed " << seed;  // floor vs ceiling learnt
    EXPECT_GT(m[1], m[0] + 0.2) << "seed " << seed;
  }
  const StepsChoice c = choose_steps(scratch_model(tiny_model(4), 4), support, a, 4, at::kCPU);
  EXPECT_GT(c.steps, 0);
  EXPECT_NE(c.why.find("held out"), std::string::npos);
  EXPECT_THROW(held_out_scores(tiny_model(5), subset_blocks(support, {0}), a, {1}, 0, at::kCPU), Error);
}

TEST(SiteAdapt, ScratchHasTheArchitectureAndFreshWeights) {
  const Checkpoint m = tiny_model(6);
  const Checkpoint s = scratch_model(m, 7);
  EXPECT_EQ(s.arch.width, m.arch.width);
  EXPECT_EQ(s.class_names, m.class_names);
  EXPECT_FALSE(s.params()["fc1.weight"].equal(m.params()["fc1.weight"]));
  EXPECT_TRUE(scratch_model(m, 7).params()["fc1.weight"].equal(s.params()["fc1.weight"]));
}

TEST(SiteAdapt, SupportMaskCoversTheWholeOfEachSupportBlock) {
  const Room room = two_class_room(8);
  BlockOptions bo;
  bo.points = 16;  // far fewer than a block's ~400 points: the mask is the block, not the sample
  bo.min_points = 10;
  const BlockSet support = select_support_blocks(room, bo, 1, {2}, 0, BlockPick::kRandom);
  const std::vector<uint8_t> mask = support_point_mask(room, support);
  float lo = room.xyz[0];
  for (int64_t i = 0; i < room.size(); ++i) lo = std::min(lo, room.xyz[static_cast<size_t>(3 * i)]);
  int64_t masked = 0;
  for (int64_t i = 0; i < room.size(); ++i) {
    const double x = static_cast<double>(room.xyz[static_cast<size_t>(3 * i)]) - lo;
    const bool in_block = x >= 2.0 && x <= 3.0;  // block 2 of the grid from the room's minimum corner
    EXPECT_EQ(mask[static_cast<size_t>(i)], in_block ? 1 : 0) << "point " << i;
    masked += mask[static_cast<size_t>(i)];
  }
  EXPECT_GT(masked, 300);
}

}  // namespace

// An adapted model keeps what segmenting with it needs: the support's block size and its class
// shares (the start of the label-shift correction, infer/label_shift.h), one per head class.
TEST(SiteAdapt, TheAdaptedModelKeepsItsSupportsBlockSizeAndClassShares) {
  const Room room = two_class_room(3);
  BlockOptions bo;
  bo.points = 64;
  bo.min_points = 10;
  bo.block_size = 1.5;
  const BlockSet support = select_support_blocks(room, bo, 2, {}, 0, BlockPick::kRandom);
  AdaptOptions a;
  a.steps = 1;
  const Checkpoint adapted = adapt_to_site(tiny_model(4), support, a, 0, at::kCPU);
  EXPECT_DOUBLE_EQ(json_value(adapted.features, "block_size", 0.0), 1.5);
  const std::vector<double> shares = adapted_class_shares(adapted);
  ASSERT_EQ(static_cast<int64_t>(shares.size()), adapted.arch.classes);
  std::vector<double> want(shares.size(), 0.0);
  double total = 0;
  for (uint8_t l : support.label) {
    if (l >= s3dis_class_names().size()) continue;
    want[l] += 1;  // the tiny model keeps S3DIS's 13-class head: head index = class index
    total += 1;
  }
  for (size_t k = 0; k < want.size(); ++k) EXPECT_NEAR(shares[k], want[k] / total, 1e-12) << "class " << k;
  EXPECT_TRUE(adapted_class_shares(tiny_model(4)).empty()) << "a model not adapted has no support shares";
}
