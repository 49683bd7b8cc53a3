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

AdaptOptions adapt_from_json(const Json& j, AdaptOptions d) {
  d.steps = json_value(j, "steps", d.steps);
  d.lr = json_value(j, "lr", d.lr);
  if (j.contains("optimizer")) d.optimizer = parse_adapt_optimizer(j["optimizer"].get<std::string>());
  d.head_only = json_value(j, "head_only", d.head_only);
  return d;
}

Json adapt_to_json(const AdaptOptions& a) {
  return Json{{"steps", a.steps}, {"lr", a.lr}, {"optimizer", a.optimizer == AdaptOptimizer::kSgd ? "sgd" : "adam"},
              {"head_only", a.head_only}};
}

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

// A cached run is reused only when the whole config that trained it is the one asked for now; a
// run trained otherwise is set aside (never deleted) and trained again, with the keys that differ.
void set_aside_if_stale(const std::string& dir, const Json& want) {
  if (!fs::exists(dir + "/last.ckpt")) return;
  Json have;
  try {
    have = load_checkpoint(dir + "/last.ckpt").config;
  } catch (const Error&) {
    return;  // unreadable: training starts afresh anyway
  }
  const std::vector<std::string> diff = json_differences(want, have);
  if (diff.empty()) return;
  std::string keys;
  for (size_t i = 0; i < diff.size() && i < 8; ++i) keys += (i ? ", " : "") + diff[i];
  if (diff.size() > 8) keys += fmt::format(" and {} more", diff.size() - 8);
  std::string aside;
  for (int k = 1;; ++k) {
    aside = dir + ".stale-" + std::to_string(k);
    if (!fs::exists(aside)) break;
  }
  fs::rename(dir, aside);
  log::warn("{}: the cached run was trained with another config ({}); kept as {} and trained again", dir, keys, aside);
}

}  // namespace

Preset Preset::from_json(const Json& j) {
  Preset p;
  p.source = j;
  if (j.contains("arch")) {
    Json a = arch_to_json(p.arch);
    merge_json(a, j["arch"]);
    p.arch = arch_from_json(a);
  }
  if (j.contains("meta_train")) p.meta = MetaTrainOptions::from_json(j["meta_train"]);
  if (j.contains("train")) p.train = TrainOptions::from_json(j["train"]);
  if (j.contains("eval")) {
    const Json& e = j["eval"];
    p.eval.test_episodes = json_value(e, "test_episodes", p.eval.test_episodes);
    p.eval.episodes_per_combination = json_value(e, "episodes_per_combination", p.eval.episodes_per_combination);
    if (e.contains("maml")) p.eval.maml = adapt_from_json(e["maml"], p.eval.maml);
    if (e.contains("scratch")) p.eval.scratch = adapt_from_json(e["scratch"], p.eval.scratch);
    if (e.contains("finetune")) p.eval.finetune = adapt_from_json(e["finetune"], p.eval.finetune);
  }
  p.seed = json_value(j, "seed", p.seed);
  p.device = json_value(j, "device", p.device);
  p.meta.seed = p.train.seed = p.seed;
  p.meta.device = p.train.device = p.device;
  p.meta.eval = p.eval.maml;
  p.meta.validate();
  p.train.validate();
  return p;
}

Json Preset::to_json() const {
  return Json{{"arch", arch_to_json(arch)}, {"meta_train", meta.to_json()}, {"train", train.to_json()},
              {"eval", {{"test_episodes", eval.test_episodes}, {"episodes_per_combination", eval.episodes_per_combination},
                        {"maml", adapt_to_json(eval.maml)}, {"scratch", adapt_to_json(eval.scratch)},
                        {"finetune", adapt_to_json(eval.finetune)}}},
              {"seed", seed}, {"device", device}};
}

Preset load_preset(const std::string& path) {
  const Json j = load_json(path);
  try {
    return Preset::from_json(j);
  } catch (const Json::exception& e) {
    fail(cat(path, ": expected a pointmaml preset (arch, meta_train, train, eval), got a wrong field (", e.what(), ")"));
  }
}

ClassIndexOptions class_index_options(int points) {
  ClassIndexOptions o;
  o.min_points = std::max(1, std::min(o.min_points, static_cast<int>(std::lround(points * 100.0 / 2048.0))));
  return o;
}

ClassIndex class_index_for(const BlockSet& blocks) {
  return build_class_index(blocks, kS3disNumClasses, class_index_options(blocks.points));
}

BlockSet load_area_blocks(const std::string& dir, const std::vector<int>& areas) {
  std::vector<std::string> paths;
  for (int a : areas) {
    const std::string p = dir + "/Area_" + std::to_string(a) + ".h5";
    PM_CHECK(fs::exists(p), p, ": expected the blocks of Area_", a, "; run `pointmaml blocks --prepared DIR --out-dir ", dir, "` first");
    paths.push_back(p);
  }
  return load_blocks_many(paths);
}

TrainedModel meta_train_cached(const BlockSet& train, const Protocol& protocol, const Preset& preset,
                               const std::string& run_dir) {
  TrainedModel m;
  const int64_t total = static_cast<int64_t>(preset.meta.epochs) * preset.meta.steps_per_epoch;
  const Json features = {{"mode", feature_mode_name(train.features)}, {"block_size", train.block_size}, {"points", train.points}};
  const Json protocol_json = {{"name", protocol.name()}, {"fold", protocol.fold}};
  // What meta_train records for this run (meta/meta_trainer.cpp).
  PointNetOptions arch = preset.arch;
  arch.classes = protocol.kind == ProtocolKind::kSiteAdaptation ? kS3disNumClasses : preset.meta.n_way + 1;
  set_aside_if_stale(run_dir, {{"meta_train", preset.meta.to_json()}, {"arch", arch_to_json(arch)}, {"features", features},
                               {"protocol", protocol_json}, {"class_names", s3dis_class_names()}});
  if (!finished(run_dir, total)) {
    MetaTrainInput in;
    const ClassIndex index = class_index_for(train);
    const bool site = protocol.kind == ProtocolKind::kSiteAdaptation;
    if (site) {
      in.sample_train = site_sampler(train, preset.meta.k_shot, preset.meta.t_query * preset.meta.k_shot, kS3disNumClasses);
      in.num_labels = kS3disNumClasses;
      in.label_names = s3dis_class_names();
    } else {
      in.sample_train = episodic_sampler(train, index, protocol.episode_options(Split::kTrain, preset.meta.n_way,
                                                                                preset.meta.k_shot, preset.meta.t_query));
      in.num_labels = preset.meta.n_way + 1;
      in.label_names = {"background"};
      for (int i = 1; i <= preset.meta.n_way; ++i) in.label_names.push_back("way" + std::to_string(i));
    }
    in.class_names = s3dis_class_names();
    in.features = features;
    in.protocol = protocol_json;
    meta_train(in, preset.arch, preset.meta, run_dir, /*resume=*/true);
  } else {
    log::info("reusing the finished run {}", run_dir);
  }
  m.ckpt = load_checkpoint(run_dir + "/best.ckpt");
  m.seconds = run_seconds(run_dir);
  return m;
}

TrainedModel pretrain_cached(const BlockSet& train, const BlockSet* val, const Protocol& protocol, const Preset& preset,
                             const std::string& run_dir) {
  TrainedModel m;
  TrainInput in;
  in.train = &train;
  in.val = val;
  // Cross-class: only the training fold's classes are labelled; the rest is background.
  if (protocol.kind == ProtocolKind::kCrossClass) {
    in.label_map.assign(kS3disNumClasses, 0);
    in.class_names = {"background"};
    for (int c : protocol.train_classes) {
      in.label_map[static_cast<size_t>(c)] = static_cast<int>(in.class_names.size());
      in.class_names.push_back(s3dis_class_names()[static_cast<size_t>(c)]);
    }
  } else {
    in.class_names = s3dis_class_names();
  }
  in.features = {{"mode", feature_mode_name(train.features)}, {"block_size", train.block_size}, {"points", train.points}};
  // What train_supervised records for this run (meta/supervised.cpp).
  PointNetOptions arch = preset.arch;
  arch.classes = static_cast<int>(in.class_names.size());
  set_aside_if_stale(run_dir, {{"train", preset.train.to_json()}, {"arch", arch_to_json(arch)}, {"features", in.features},
                               {"label_map", in.label_map}});
  const int64_t per_epoch = preset.train.steps_per_epoch > 0 ? preset.train.steps_per_epoch
                                                             : std::max<int64_t>(1, train.size() / preset.train.batch);
  if (!finished(run_dir, per_epoch * preset.train.epochs)) {
    const auto r = train_supervised(in, preset.arch, preset.train, run_dir, true);
    m.seconds = r.seconds;
  }
  m.ckpt = load_checkpoint(run_dir + "/best.ckpt");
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
  fail(cat("method: expected one of maml, fomaml, anil, unadapted, scratch, finetune, finetune-head, protonet; got '", method, "'"));
}

}  // namespace pointmaml
