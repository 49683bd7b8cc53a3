// Learning tests: small synthetic areas, tiny models, a real effect asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "pointmaml/core/check.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/eval/evaluate.h"
#include "pointmaml/eval/study.h"
#include "pointmaml/meta/baselines.h"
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

// 128-point blocks: half the cost of a meta-step, so the meta-learning test affords 300 of them.
const Data& small_data() {
  static const Data d = make_data(128);
  return d;
}

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pm_learn_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

}  // namespace

TEST(Learning, SupervisedPointNetBeatsChanceOnAnUnseenArea) {
  const Data& d = data();
  PointNetOptions arch;
  arch.width = 0.125;
  TrainOptions t;
  t.epochs = 3;
  t.steps_per_epoch = 60;
  t.batch = 8;
  t.lr = 3e-3;
  t.device = "cpu";
  TrainInput in;
  in.train = &d.train;
  in.class_names = s3dis_class_names();
  const std::string dir = temp_dir("sup");
  const TrainResult r = train_supervised(in, arch, t, dir, false);
  const Checkpoint ck = load_checkpoint(r.last_path);
  const ConfusionMatrix cm = score_blocks(predict_blocks(ck, d.test, at::kCPU), d.test, {}, 13);
  // Chance: oAcc of the majority class (wall) ~0.3-0.4; mIoU ~0.03.
  int64_t most = 0;
  for (int c = 0; c < 13; ++c) most = std::max(most, cm.gt_count(c));
  const double majority = static_cast<double>(most) / static_cast<double>(cm.total());
  EXPECT_GT(cm.oacc(), majority + 0.15) << metrics_table(cm, s3dis_class_names());
  EXPECT_GT(cm.miou(), 0.2) << metrics_table(cm, s3dis_class_names());
  fs::remove_all(dir);
}

namespace {

// 2-way 2-shot meta-training on areas 1, 2 (tiny PointNet), scored on 16 fixed tasks of area 3.
struct MetaFixture {
  Checkpoint ck;
  std::vector<Task> tasks;
  double score(const Predictor& p) const {
    return mean_interval(evaluate_episodes("m", p, tasks, 13, at::kCPU, {"", false}).miou_fg).mean;
  }
};

MetaFixture meta_train_tiny(const Data& d, const MetaTrainOptions& m, const std::string& name, uint64_t task_seed = 7) {
  PointNetOptions arch;
  arch.width = 0.125;
  arch.dropout = 0.0;
  const Protocol proto = cross_area_protocol({1, 2}, {3});
  const ClassIndex index = class_index_for(d.train);
  MetaTrainInput in;
  in.sample_train = episodic_sampler(d.train, index, proto.episode_options(Split::kTrain, 2, 2, 1));
  in.num_labels = 3;
  in.label_names = {"background", "way1", "way2"};
  in.class_names = s3dis_class_names();
  const std::string dir = temp_dir(name);
  const MetaTrainResult r = meta_train(in, arch, m, dir, false);
  MetaFixture f{load_checkpoint(r.last_path), cross_area_test_tasks(d.test, proto, 2, 2, 16, task_seed)};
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

// Full second-order MAML: adapted φ' beats the meta-trained θ it starts from. Against scratch,
// at this size and budget full MAML is within noise (measured: adapted 0.50, scratch 0.56 mIoU
// at 80 steps; 0.30 / 0.43 vs 0.36 / 0.32 after 500 steps): the ANIL test below asserts that.
TEST(Learning, MamlAdaptationBeatsTheUnadaptedModel) {
  MetaTrainOptions m = tiny_meta_options(50);
  m.maml.inner_lr = 0.05;
  const MetaFixture f = meta_train_tiny(data(), m, "maml");
  AdaptOptions a{15, 0.05};
  AdaptOptions none = a;
  none.steps = 0;
  const double adapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, a));
  const double unadapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, none));
  EXPECT_GT(adapted, unadapted + 0.05) << "adapted " << adapted << " unadapted " << unadapted;
}

// Meta-learning must pay off on an unseen area: the meta-trained θ, adapted on a task's support,
// beats θ itself and a PointNet trained from scratch on the same support with the same 15-step
// budget (scratch both with MAML's own SGD rate and with the methods experiment's Adam 1e-3).
// ANIL (inner loop on the head, as `experiment methods`' anil): at this size and budget full
// second-order MAML is not yet better than scratch (0.30 / 0.43 vs 0.36 / 0.32 after 500 steps).
// Measured (meta-train seed s, test tasks seed 7 + 100 s; 16 tasks, 2-way 2-shot, mIoU of the ways):
//   seed            0      1      2      3      4
//   adapted       0.510  0.441  0.464  0.410  0.492
//   unadapted     0.131  0.146  0.092  0.098  0.074
//   scratch SGD   0.358  0.322  0.288  0.251  0.355
//   scratch Adam  0.339  0.280  0.288  0.248  0.313
// Smallest gaps: 0.30 over unadapted, 0.12 over the better scratch; asserted with about half.
// (Scratch given 100 steps, 6.7x the budget, still loses in all five: 0.43/0.41/0.43/0.32/0.49.)
TEST(Learning, AnilAdaptationBeatsTheUnadaptedModelAndScratch) {
  MetaTrainOptions m = tiny_meta_options(300);
  m.maml.anil = true;
  m.maml.inner_steps = 3;
  m.maml.inner_lr = 0.5;
  const MetaFixture f = meta_train_tiny(small_data(), m, "anil");
  AdaptOptions a{15, 0.5};
  a.head_only = true;
  AdaptOptions none = a;
  none.steps = 0;
  const double adapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, a));
  const double unadapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, none));
  const double scratch_sgd = f.score(scratch_predictor(f.ck.arch, AdaptOptions{15, 0.5}, 3));
  const double scratch_adam = f.score(scratch_predictor(f.ck.arch, AdaptOptions{15, 1e-3, AdaptOptimizer::kAdam}, 3));
  const std::string all = cat("adapted ", adapted, " unadapted ", unadapted, " scratch sgd ", scratch_sgd,
                              " scratch adam ", scratch_adam);
  EXPECT_GT(adapted, unadapted + 0.15) << all;
  EXPECT_GT(adapted, std::max(scratch_sgd, scratch_adam) + 0.06) << all;
  RecordProperty("scores", all);
}

#include <chrono>
#include <ATen/Parallel.h>
namespace {
double envd(const char* k, double dflt) { const char* v = std::getenv(k); return v ? std::atof(v) : dflt; }
Predictor oracle_constant() {
  return [](const TaskTensors& t) {
    const at::Tensor c = at::bincount(t.query.y.reshape({-1}), {}, t.num_labels);
    const int64_t best = c.narrow(0, 1, t.num_labels - 1).argmax().item<int64_t>() + 1;
    return at::full_like(t.query.y, best);
  };
}
}
TEST(Learning, DISABLED_Explore) {
  const int steps = static_cast<int>(envd("EXP_STEPS", 50));
  const bool anil = envd("EXP_ANIL", 0) != 0;
  const int seeds = static_cast<int>(envd("EXP_SEEDS", 5));
  (void)small_data(); (void)data();
  if (envd("EXP_THREADS", 0) > 0) at::set_num_threads(static_cast<int>(envd("EXP_THREADS", 0)));
  const int first = static_cast<int>(envd("EXP_FIRST", 0));
  for (int s = first; s < first + seeds; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    MetaTrainOptions m = tiny_meta_options(steps);
    m.seed = static_cast<uint64_t>(s);
    m.maml.anil = anil;
    m.maml.inner_steps = static_cast<int>(envd("EXP_INNER_STEPS", 1));
    m.maml.inner_lr = envd("EXP_INNER_LR", 0.05);
    m.maml.first_order = envd("EXP_FO", 0) != 0;
    m.meta_lr = envd("EXP_META_LR", 3e-3);
    const MetaFixture f = meta_train_tiny(envd("EXP_SMALL", 0) != 0 ? small_data() : data(), m, "x", 7 + 100 * s);
    const double t1 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    AdaptOptions a{static_cast<int>(envd("EXP_ADAPT_STEPS", 15)), envd("EXP_ADAPT_LR", 0.05)};
    a.head_only = anil;
    AdaptOptions none = a;
    none.steps = 0;
    const double adapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, a));
    const double unadapted = f.score(maml_predictor(f.ck.params(), f.ck.arch, none));
    AdaptOptions sc = a; sc.head_only = false;
    const double scratch = f.score(scratch_predictor(f.ck.arch, sc, 3));
    const double scratch_adam = f.score(scratch_predictor(f.ck.arch, AdaptOptions{a.steps, 1e-3, AdaptOptimizer::kAdam}, 3));
    const double oracle = f.score(oracle_constant());
    const double t2 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("seed %d adapted %.3f unadapted %.3f scratch %.3f scratch_adam %.3f const %.3f  (train %.1fs total %.1fs)\n",
                s, adapted, unadapted, scratch, scratch_adam, oracle, t1, t2);
    std::fflush(stdout);
  }
}
