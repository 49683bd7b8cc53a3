#include "pointmaml/eval/study.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/model/device.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

double run_seconds(const std::string& dir) {
  double s = 0;
  for (const Json& e : RunLog::read(dir + "/log.jsonl")) s += json_value(e, "seconds", 0.0);
  return s;
}

bool finished(const std::string& dir, int64_t total_steps) {
  if (!fs::exists(dir + "/best.ckpt") || !fs::exists(dir + "/last.ckpt")) return false;
  try {
    return json_value(load_checkpoint(dir + "/last.ckpt").state, "step", int64_t{0}) >= total_steps;
  } catch (const Error&) {
    return false;
  }
}

}  // namespace

std::string set_aside(const std::string& path) {
  std::string aside;
  for (int k = 1;; ++k) {
    aside = path + ".stale-" + std::to_string(k);
    if (!fs::exists(aside)) break;
  }
  fs::rename(path, aside);
  return aside;
}

namespace {

// A cached run is reused only when the whole config that trained it is the one asked for now; a
// run trained otherwise is set aside (never deleted) and trained again, with the keys that differ
// (or, with StaleRun::kReuse, reused with a warning). True when a stale run is kept for reuse.
bool handle_stale(const std::string& dir, const Json& want, StaleRun policy) {
  if (!fs::exists(dir + "/last.ckpt")) return false;
  Json have;
  try {
    have = as_recorded_now(load_checkpoint(dir + "/last.ckpt").config);
  } catch (const Error&) {
    return false;  // unreadable: training starts afresh anyway
  }
  const std::vector<std::string> diff = json_differences(want, have);
  if (diff.empty()) return false;
  std::string keys;
  for (size_t i = 0; i < diff.size() && i < 8; ++i) keys += (i ? ", " : "") + diff[i];
  if (diff.size() > 8) keys += fmt::format(" and {} more", diff.size() - 8);
  if (policy == StaleRun::kReuse && fs::exists(dir + "/best.ckpt")) {
    log::warn("{}: reusing a run trained with another config ({}) as --reuse-stale asks", dir, keys);
    return true;
  }
  const std::string aside = set_aside(dir);
  log::warn("{}: the cached run was trained with another config ({}); kept as {} and trained again", dir, keys, aside);
  return false;
}

}  // namespace

BlockSet load_area_blocks(const std::string& dir, const std::vector<int>& areas) {
  std::vector<std::string> paths;
  for (int a : areas) {
    const std::string p = dir + "/Area_" + std::to_string(a) + ".h5";
    PM_CHECK(fs::exists(p), p, ": expected the blocks of Area_", a, "; run `pointmaml blocks --prepared DIR --out-dir ",
             dir, "` first");
    paths.push_back(p);
  }
  return load_blocks_many(paths);
}

SelectOn parse_select_on(const std::string& name) {
  if (name == "train-classes") return SelectOn::kTrainClasses;
  if (name == "test-classes") return SelectOn::kTestClasses;
  fail(cat("--select-on: expected train-classes or test-classes, got \"", name, "\""));
}

MetaTrainInput meta_train_input(const BlockSet& train, const BlockSet* val, const Protocol& protocol,
                                const Preset& preset, SelectOn select_on) {
  const MetaTrainOptions& m = preset.meta;
  MetaTrainInput in;
  in.class_names = s3dis_class_names();
  in.features = {
      {"mode", feature_mode_name(train.features)}, {"block_size", train.block_size}, {"points", train.points}};
  in.feature_mode = train.features;
  in.protocol = {{"name", protocol.name()}, {"fold", protocol.fold}};
  const BlockSet& vb = val != nullptr ? *val : train;
  Rng vr = Rng::derive(preset.seed, 0x7661);
  if (protocol.kind == ProtocolKind::kSiteAdaptation) {
    in.sample_train = site_sampler(train, m.k_shot, m.t_query * m.k_shot, kS3disNumClasses);
    in.num_labels = kS3disNumClasses;
    in.label_names = s3dis_class_names();
    if (m.val_episodes > 0) {
      const TaskSampler vs = site_sampler(vb, m.k_shot, m.t_query * m.k_shot, kS3disNumClasses);
      for (int i = 0; i < m.val_episodes; ++i) in.val_tasks.push_back(vs(vr));
    }
    return in;
  }
  const ClassIndex index = class_index_for(train);
  in.sample_train =
      episodic_sampler(train, index, protocol.episode_options(Split::kTrain, m.n_way, m.k_shot, m.t_query));
  in.num_labels = m.n_way + 1;
  in.label_names = {"background"};
  for (int i = 1; i <= m.n_way; ++i) in.label_names.push_back(fmt::format("way{}", i));
  // Validation: episodes of the training classes (of the validation blocks, or of the training
  // blocks), never the held-out test classes unless asked for the field's selection by name.
  const bool cross_class = protocol.kind == ProtocolKind::kCrossClass;
  const Split split = cross_class && select_on == SelectOn::kTestClasses ? Split::kTest : Split::kTrain;
  in.protocol["selection"] = split == Split::kTest ? "test-classes" : "train-classes";
  if (m.val_episodes > 0) {
    const ClassIndex vindex = val != nullptr ? class_index_for(vb) : index;
    const EpisodeSampler vs(vb, vindex, protocol.episode_options(split, m.n_way, m.k_shot, m.t_query));
    in.val_tasks = vs.sample_batch(m.val_episodes, vr);
  }
  return in;
}

TrainedModel meta_train_cached(const BlockSet& train, const Protocol& protocol, const Preset& preset,
                               const std::string& run_dir, StaleRun stale) {
  TrainedModel m;
  const int64_t total = static_cast<int64_t>(preset.meta.epochs) * preset.meta.steps_per_epoch;
  MetaTrainInput in = meta_train_input(train, nullptr, protocol, preset);
  // What meta_train records for this run (meta/meta_trainer.cpp).
  PointNetOptions arch = preset.arch;
  arch.classes = in.num_labels;
  const bool reuse = handle_stale(run_dir,
                                  {{"meta_train", preset.meta.to_json()},
                                   {"arch", arch_to_json(arch)},
                                   {"features", in.features},
                                   {"protocol", in.protocol},
                                   {"class_names", in.class_names}},
                                  stale);
  if (!reuse && !finished(run_dir, total)) {
    meta_train(in, preset.arch, preset.meta, run_dir, RunStart::kResume);
  } else {
    log::info("reusing the finished run {}", run_dir);
  }
  m.ckpt = load_checkpoint(run_dir + "/best.ckpt");
  m.seconds = run_seconds(run_dir);
  return m;
}

TrainedModel pretrain_cached(const BlockSet& train, const BlockSet* val, const Protocol& protocol, const Preset& preset,
                             const std::string& run_dir, StaleRun stale) {
  TrainedModel m;
  TrainInput in;
  in.train = &train;
  in.val = val;
  // Cross-class: only the training fold's classes are labelled; the rest is background, but for
  // COSeg's protocol the test fold's points, which are ignored.
  if (protocol.kind == ProtocolKind::kCrossClass) {
    in.label_map.assign(kS3disNumClasses, 0);
    if (protocol.benchmark == Benchmark::kCoSeg)
      for (int c : protocol.test_classes) in.label_map[static_cast<size_t>(c)] = static_cast<int>(kIgnoreLabel);
    in.class_names = {"background"};
    for (int c : protocol.train_classes) {
      in.label_map[static_cast<size_t>(c)] = static_cast<int>(in.class_names.size());
      in.class_names.push_back(s3dis_class_names()[static_cast<size_t>(c)]);
    }
  } else {
    in.class_names = s3dis_class_names();
  }
  in.features = {
      {"mode", feature_mode_name(train.features)}, {"block_size", train.block_size}, {"points", train.points}};
  // What train_supervised records for this run (meta/supervised.cpp).
  PointNetOptions arch = preset.arch;
  arch.classes = static_cast<int>(in.class_names.size());
  const bool reuse = handle_stale(run_dir,
                                  {{"train", preset.train.to_json()},
                                   {"arch", arch_to_json(arch)},
                                   {"features", in.features},
                                   {"label_map", in.label_map}},
                                  stale);
  const int64_t per_epoch = preset.train.steps_per_epoch > 0 ? preset.train.steps_per_epoch
                                                             : std::max<int64_t>(1, train.size() / preset.train.batch);
  if (!reuse && !finished(run_dir, per_epoch * preset.train.epochs)) {
    train_supervised(in, preset.arch, preset.train, run_dir, RunStart::kResume);
  } else {
    log::info("reusing the finished run {}", run_dir);
  }
  m.ckpt = load_checkpoint(run_dir + "/best.ckpt");
  m.seconds = run_seconds(run_dir);
  return m;
}

std::vector<Task> cross_area_test_tasks(const BlockSet& blocks, const Protocol& protocol, int n_way, int k_shot,
                                        int count, uint64_t seed) {
  const ClassIndex index = class_index_for(blocks);
  EpisodeOptions o = protocol.episode_options(Split::kTest, n_way, k_shot, 1);
  const EpisodeSampler sampler(blocks, index, o);
  Rng rng = Rng::derive(seed, 0x7465);
  return sampler.sample_batch(count, rng);
}

Predictor method_predictor(const std::string& method, const Preset& preset, const Checkpoint* meta,
                           const Checkpoint* pretrained) {
  auto need = [&](const Checkpoint* c, const char* what) {
    PM_CHECK(c != nullptr, "method ", method, ": expected a ", what, " model");
    return c;
  };
  const at::Device device = parse_device(preset.device);
  if (method == "maml" || method == "fomaml" || method == "anil" || method == "unadapted") {
    const Checkpoint* c = need(meta, "meta-trained");
    AdaptOptions a = preset.eval.maml;
    if (method == "unadapted") a.steps = 0;
    if (method == "anil") a.head_only = true;
    return maml_predictor(c->params().to(device), c->arch, a);
  }
  if (method == "scratch") return scratch_predictor(preset.arch, preset.eval.scratch, preset.seed);
  if (method == "finetune" || method == "finetune-head") {
    const Checkpoint* c = need(pretrained, "pre-trained");
    AdaptOptions a = preset.eval.finetune;
    a.head_only = method == "finetune-head";
    return finetune_predictor(c->params().to(device), c->arch, a, preset.seed);
  }
  if (method == "protonet") {
    const Checkpoint* c = need(pretrained, "pre-trained");
    return protonet_predictor(c->params().to(device), c->arch);
  }
  fail(cat("method: expected one of maml, fomaml, anil, unadapted, scratch, finetune, finetune-head, protonet; got '",
           method, "'"));
}

}  // namespace pointmaml
