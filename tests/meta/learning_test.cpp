// Learning tests: small synthetic areas, tiny models, a real effect asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iterator>
#include <string>

#include "pointmaml/core/check.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/eval/study.h"
#include "pointmaml/meta/baselines.h"
#include "pointmaml/meta/evaluate.h"
#include "pointmaml/meta/meta_trainer.h"
#include "pointmaml/meta/supervised.h"
#include "pointmaml/model/device.h"
#include "pointmaml/synth/generator.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

BlockSet area_blocks(int area, int points) {
  SynthOptions so;
  so.rooms_per_area = 4;
  so.density = 120;
  BlockOptions bo;
  bo.points = points;
  bo.stride = 1.0;
  bo.min_points = 50;
  BlockSet all;
  for (const Room& r : generate_area(area, so)) append_blocks(all, make_blocks(r, bo));
  return all;
}

struct Data {
  BlockSet train, test;
};

Data make_data(int points) {
  set_torch_threads(0);
  Data x;
  append_blocks(x.train, area_blocks(1, points));
  append_blocks(x.train, area_blocks(2, points));
  x.test = area_blocks(3, points);
  return x;
}

const Data& data() {
  static const Data d = make_data(256);
  return d;
}

// 128-point blocks: half the cost of a meta-step, so the meta-learning tests afford 300 of them.
const Data& small_data() {
  static const Data d = make_data(128);
  return d;
}

// Every learning test runs over these seeds (training and test tasks) and must hold for each.
constexpr uint64_t kSeeds[] = {0, 1, 2};

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pm_learn_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

}  // namespace

// Supervised PointNet on areas 1, 2, scored on area 3. The constant predictor (area 3's majority
// class, wall, for every point) scores oAcc = that class's share and mIoU = the share / the
// classes present (its IoU is the share, every other class's 0). Measured, seeds 0 / 1 / 2:
//   oAcc  0.741 / 0.752 / 0.636    constant 0.319
//   mIoU  0.229 / 0.258 / 0.202    constant 0.025 (13 classes present)
// Asserted per seed with about half the smallest gap: oAcc 0.15 and mIoU 0.1 above the constant's.
TEST(Learning, SupervisedPointNetBeatsChanceOnAnUnseenArea) {
  const Data& d = data();
  PointNetOptions arch;
  arch.width = 0.125;
  for (const uint64_t seed : kSeeds) {
    TrainOptions t;
    t.epochs = 3;
    t.steps_per_epoch = 60;
    t.batch = 8;
    t.lr = 3e-3;
    t.seed = seed;
    t.device = "cpu";
    TrainInput in;
    in.train = &d.train;
    in.class_names = s3dis_class_names();
    const std::string dir = temp_dir("sup" + std::to_string(seed));
    const TrainResult r = train_supervised(in, arch, t, dir, RunStart::kFresh);
    const Checkpoint ck = load_checkpoint(r.last_path);
    const ConfusionMatrix cm = score_blocks(predict_blocks(ck, d.test, at::kCPU), d.test, {}, 13);
    fs::remove_all(dir);
    int64_t most = 0;
    int present = 0;
    for (int c = 0; c < 13; ++c) {
      most = std::max(most, cm.gt_count(c));
      present += cm.gt_count(c) > 0 ? 1 : 0;
    }
    const double const_oacc = static_cast<double>(most) / static_cast<double>(cm.total());
    const double const_miou = const_oacc / present;
    const std::string all =
        cat("seed ", seed, ": oAcc ", cm.oacc(), " mIoU ", cm.miou(), "; constant predictor (majority class): oAcc ",
            const_oacc, " mIoU ", const_miou, "\n", metrics_table(cm, s3dis_class_names()));
    EXPECT_GT(cm.oacc(), const_oacc + 0.15) << all;
    EXPECT_GT(cm.miou(), const_miou + 0.1) << all;
    RecordProperty("seed_" + std::to_string(seed), all.substr(0, all.find('\n')));
  }
}

namespace {

// The best constant predictor of a task: every query point gets the query's most frequent
// foreground label (an oracle: it reads the query). Its IoU is that label's share of the points
// and the other way's is 0, so its mIoU is half the share; no constant labelling scores more
// (background for every point scores 0).
Predictor best_constant() {
  return [](const TaskTensors& t) {
    const at::Tensor count = at::bincount(t.query.y.reshape({-1}), {}, t.num_labels);
    return at::full_like(t.query.y, count.narrow(0, 1, t.num_labels - 1).argmax().item<int64_t>() + 1);
  };
}

// 2-way 2-shot meta-training on areas 1, 2 (tiny PointNet) with seed s, scored on 16 fixed tasks
// of area 3 drawn with seed 7 + 100 s.
struct MetaFixture {
  Checkpoint ck;
  std::vector<Task> tasks;
  double score(const Predictor& p) const {
    return mean_interval(evaluate_episodes("m", p, tasks, 13, at::kCPU, {"", false, 0}).miou_fg).mean;
  }
};

MetaFixture meta_train_tiny(const Data& d, MetaTrainOptions m, const std::string& name, uint64_t seed) {
  PointNetOptions arch;
  arch.width = 0.125;
  arch.dropout = 0.0;
  m.seed = seed;
  const Protocol proto = cross_area_protocol({1, 2}, {3});
  const ClassIndex index = class_index_for(d.train);
  MetaTrainInput in;
  in.sample_train = episodic_sampler(d.train, index, proto.episode_options(Split::kTrain, 2, 2, 1));
  in.num_labels = 3;
  in.label_names = {"background", "way1", "way2"};
  in.class_names = s3dis_class_names();
  const std::string dir = temp_dir(name + std::to_string(seed));
  const MetaTrainResult r = meta_train(in, arch, m, dir, RunStart::kFresh);
  MetaFixture f{load_checkpoint(r.last_path), cross_area_test_tasks(d.test, proto, 2, 2, 16, 7 + 100 * seed)};
  fs::remove_all(dir);
  return f;
}

MetaTrainOptions tiny_meta_options(int steps) {
  MetaTrainOptions m;
  m.epochs = 1;
  m.steps_per_epoch = steps;
  m.meta_batch = 2;
  m.n_way = 2;
  m.k_shot = 2;
  m.meta_lr = 3e-3;
  m.val_episodes = 0;
  m.device = "cpu";
  m.checkpoint_every = 1000;
  return m;
}

}  // namespace

// Full second-order MAML (1 inner step, β = 0.3, 200 meta-steps on 128-point blocks), adapted
// with 15 SGD steps of 0.3, against what needs no meta-learning: the meta-trained θ unadapted,
// the best constant predictor, and the same 15 steps from the random init meta-training started
// from (init_pointnet with the same seed).
// Measured (mIoU of the ways, 16 tasks, 2 threads; 2026-12-25, the GEMM backward as one node):
//   seed            0      1      2      3      4
//   adapted       0.317  0.333  0.318  0.257  0.380
//   unadapted     0      0.079  0.111  0.069  0.033
//   scratch (θ0)  0.317  0.283  0.313  0.279  0.351
//   constant      0.129  0.105  0.103  0.085  0.099
// Asserted: per seed, adapted 0.15 above unadapted and 0.1 above the constant (smallest gaps
// 0.19, 0.17); on the mean of seeds 0-2, adapted no worse than scratch by more than 0.03. The
// gain over scratch at this budget is within its noise now (2026-12-25, mean of seeds 0-2:
// +0.033 with the GEMM backward as two nodes, +0.018 with it as one node, whose meta-gradient has
// the same cosine to the exact double one; +0.012 over seeds 0-4, +0.017 at 300 meta-steps;
// single seeds -0.036..+0.07), so it is not asserted here: ANIL below asserts that comparison.
// With 50 meta-steps at β = 0.05 (this test before) adapted was 0.05 / 0.12 / 0.20, no better
// than the constant (0.11 / 0.09 / 0.10).
TEST(Learning, MamlAdaptationBeatsTheUnadaptedModel) {
  MetaTrainOptions m = tiny_meta_options(200);
  m.maml.inner_lr = 0.3;
  const AdaptOptions a{15, 0.3};
  AdaptOptions none = a;
  none.steps = 0;
  double adapted_sum = 0, scratch_sum = 0;
  std::string all;
  for (const uint64_t seed : kSeeds) {
    const MetaFixture f = meta_train_tiny(small_data(), m, "maml", seed);
    const double adapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, a));
    const double unadapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, none));
    const double scratch = f.score(scratch_predictor(f.ck.arch, a, seed));  // θ0 of this meta-training
    const double constant = f.score(best_constant());
    const std::string s = cat("seed ", seed, ": adapted ", adapted, " unadapted ", unadapted, " scratch ", scratch,
                              " constant ", constant, "; ");
    EXPECT_GT(adapted, unadapted + 0.15) << s;
    EXPECT_GT(adapted, constant + 0.1) << s << "(constant: the query's most frequent way for every point)";
    adapted_sum += adapted;
    scratch_sum += scratch;
    all += s;
  }
  const double n = static_cast<double>(std::size(kSeeds));
  EXPECT_GT(adapted_sum / n, scratch_sum / n - 0.03) << "mean over seeds, adapted vs scratch: " << all;
  RecordProperty("scores", all);
}

// Meta-learning must pay off on an unseen area: the meta-trained θ, adapted on a task's support,
// beats θ itself, the best constant predictor and a PointNet trained from scratch on the same
// support with the same 15-step budget (scratch both with MAML's own SGD rate and with the
// methods experiment's Adam 1e-3). ANIL (inner loop on the head, as `experiment methods`' anil).
// Measured (mIoU of the ways, 16 tasks, 2 threads):
//   seed            0      1      2
//   adapted       0.475  0.418  0.442
//   unadapted     0.126  0.166  0.090
//   scratch SGD   0.338  0.309  0.320
//   scratch Adam  0.338  0.280  0.288
//   constant      0.129  0.105  0.103
// Smallest gaps: 0.25 over unadapted, 0.11 over the better scratch, 0.31 over the constant;
// asserted per seed with about half (0.15, 0.06, 0.15). At 200 meta-steps the scratch margin
// fails on two seeds of five; an earlier measurement, seeds 0-4 before the tree's current
// state: adapted 0.51/0.44/0.46/0.41/0.49, scratch given 100 steps (6.7x the budget) still
// below in all five (0.43/0.41/0.43/0.32/0.49).
TEST(Learning, AnilAdaptationBeatsTheUnadaptedModelAndScratch) {
  MetaTrainOptions m = tiny_meta_options(300);
  m.maml.anil = true;
  m.maml.inner_steps = 3;
  m.maml.inner_lr = 0.5;
  AdaptOptions a{15, 0.5};
  a.head_only = true;
  AdaptOptions none = a;
  none.steps = 0;
  std::string report;
  for (const uint64_t seed : kSeeds) {
    const MetaFixture f = meta_train_tiny(small_data(), m, "anil", seed);
    const double adapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, a));
    const double unadapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, none));
    const double scratch_sgd = f.score(scratch_predictor(f.ck.arch, AdaptOptions{15, 0.5}, 3));
    const double scratch_adam = f.score(scratch_predictor(f.ck.arch, AdaptOptions{15, 1e-3, AdaptOptimizer::kAdam}, 3));
    const double constant = f.score(best_constant());
    const std::string all = cat("seed ", seed, ": adapted ", adapted, " unadapted ", unadapted, " scratch sgd ",
                                scratch_sgd, " scratch adam ", scratch_adam, " constant ", constant, "; ");
    EXPECT_GT(adapted, unadapted + 0.15) << all;
    EXPECT_GT(adapted, std::max(scratch_sgd, scratch_adam) + 0.06) << all;
    EXPECT_GT(adapted, constant + 0.15) << all << "(constant: the query's most frequent way for every point)";
    report += all;
  }
  RecordProperty("scores", report);
}
