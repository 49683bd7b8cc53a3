// Scoring a method on fixed episodes (meta/evaluate.h).
#include "pointmaml/meta/evaluate.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include "pointmaml/data/blocks.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/eval/study.h"
#include "pointmaml/meta/baselines.h"
#include "pointmaml/meta/side_by_side.h"
#include "pointmaml/synth/generator.h"

using namespace pointmaml;

namespace {

// Six 2-way 2-shot episodes of one small synthetic area (128-point blocks).
std::vector<Task> small_episodes() {
  SynthOptions so;
  so.rooms_per_area = 2;
  so.density = 100;
  BlockOptions bo;
  bo.points = 128;
  bo.stride = 1.0;
  bo.min_points = 50;
  BlockSet blocks;
  for (const Room& r : generate_area(3, so)) append_blocks(blocks, make_blocks(r, bo));
  return cross_area_test_tasks(blocks, cross_area_protocol({1, 2}, {3}), 2, 2, 6, 5);
}

}  // namespace

// With a seed, on the CPU, the episodes run side by side, one thread each: their scores are those
// of the same episodes in turn on one thread, bit for bit, whatever the state of LibTorch's
// default generator; and the seed does reach each episode's dropout (another seed, other scores).
TEST(Evaluate, EpisodesSideBySideScoreAsInTurnOnOneThread) {
  if (!tasks_side_by_side_built()) GTEST_SKIP() << "built without libgomp: the episodes run in turn";
  const std::vector<Task> tasks = small_episodes();
  ASSERT_EQ(tasks.size(), 6u);
  PointNetOptions arch;
  arch.width = 0.125;
  arch.dropout = 0.5;
  AdaptOptions a;
  a.steps = 6;
  a.lr = 0.2;
  const Predictor scratch = scratch_predictor(arch, a, 3);
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  at::manual_seed(1);
  const EpisodeScores in_turn = evaluate_episodes("scratch", scratch, tasks, 13, at::kCPU, {"", false, 0});
  at::set_num_threads(2);
  at::manual_seed(2);
  const EpisodeScores together = evaluate_episodes("scratch", scratch, tasks, 13, at::kCPU, {"", false, 0});
  const EpisodeScores reseeded = evaluate_episodes("scratch", scratch, tasks, 13, at::kCPU, {"", false, 1});
  at::set_num_threads(threads);
  EXPECT_EQ(together.episodes, 6);
  EXPECT_EQ(in_turn.miou_fg, together.miou_fg);
  EXPECT_EQ(in_turn.miou_all, together.miou_all);
  EXPECT_EQ(in_turn.oacc, together.oacc);
  for (int g = 0; g < 14; ++g)
    for (int p = 0; p < 14; ++p) ASSERT_EQ(in_turn.by_class.at(g, p), together.by_class.at(g, p)) << g << " " << p;
  EXPECT_NE(together.miou_all, reseeded.miou_all) << "another seed should draw other dropout masks";
}
