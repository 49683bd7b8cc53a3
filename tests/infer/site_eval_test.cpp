// Site evaluation when the support is cut from the scored scan itself (square 0, or --support-scan
// naming the scan): every point is segmented, the chosen blocks' points are not scored (issue 17,
// item 7, as segment --support does), and the per-class table says what each class scored.
#include "pointmaml/infer/site_eval.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "infer/two_class_room.h"
#include "pointmaml/core/check.h"

using namespace pointmaml;

namespace {

Checkpoint tiny_prior() { return pointmaml::testing::tiny_prior({"ceiling", "floor"}); }

SiteEvalOptions options() {
  SiteEvalOptions o;
  o.shots = 2;
  o.draws = 2;
  o.square = 0;
  o.recipe.steps = 5;
  o.recipe.lr = 0.05;
  o.label_shift = false;
  o.block_size = 1.0;
  o.segment.progress = false;
  return o;
}

}  // namespace

TEST(SiteEval, SupportFromTheScoredScanLeavesItsBlocksUnscored) {
  Room room = pointmaml::testing::two_class_room(5, 1.0, 2400);  // 4 blocks of 1 m
  room.class_names = {"ceiling", "floor"};
  const SiteEvalOptions o = options();
  const SiteEvalResult r = evaluate_site(tiny_prior(), room, nullptr, o, at::Device(at::kCPU));
  // The same picks again (per draw, its seed's suggested blocks and a random pick): their points.
  BlockOptions bo;
  bo.points = 64;
  bo.block_size = 1.0;
  bo.features = FeatureMode::kBlockNormalized;
  bo.min_points = std::min(bo.min_points, 10);
  int64_t expected = 0;
  for (int d = 0; d < o.draws; ++d)
    for (BlockPick pick : {BlockPick::kSuggest, BlockPick::kRandom}) {
      const std::vector<uint8_t> mask =
          support_point_mask(room, select_support_blocks(room, bo, o.shots, {}, o.seed + d, pick, kTypeCoverageWeight));
      expected += std::count(mask.begin(), mask.end(), uint8_t{1});
    }
  EXPECT_GT(expected, room.size());  // 2 of 4 blocks per pick, 4 picks
  EXPECT_EQ(r.unscored_points, expected);
  EXPECT_EQ(r.scored_points, room.size());  // the whole scan is segmented
  EXPECT_NE(site_eval_table(r, "t").find("segmented but not scored"), std::string::npos);
  // Per class, per draw: both classes are in every scored part of the scan.
  ASSERT_EQ(r.class_names, (std::vector<std::string>{"ceiling", "floor"}));
  for (const auto& row : r.rows) {
    ASSERT_EQ(row.class_iou.size(), row.miou.size());
    for (size_t d = 0; d < row.miou.size(); ++d) {
      ASSERT_EQ(row.class_iou[d].size(), 2u);
      EXPECT_NEAR((row.class_iou[d][0] + row.class_iou[d][1]) / 2, row.miou[d], 1e-9);
      EXPECT_EQ(row.support_classes[d], 2);
    }
  }
  SiteEvalOptions bad = o;
  bad.square = -1;
  EXPECT_THROW(evaluate_site(tiny_prior(), room, nullptr, bad, at::Device(at::kCPU)), Error);
}
