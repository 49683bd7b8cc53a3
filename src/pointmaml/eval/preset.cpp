#include "pointmaml/eval/preset.h"

#include "pointmaml/core/check.h"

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
  return Json{{"steps", a.steps},
              {"lr", a.lr},
              {"optimizer", a.optimizer == AdaptOptimizer::kSgd ? "sgd" : "adam"},
              {"head_only", a.head_only}};
}

// meta_train.seed/device/eval_* and train.seed/device are set from the preset's seed, device and
// eval.maml; the preset file does not carry them twice.
Json preset_sections(const Preset& p) {
  Json meta = p.meta.to_json(), train = p.train.to_json();
  for (const char* k : {"seed", "device", "eval_steps", "eval_lr"}) meta.erase(k);
  for (const char* k : {"seed", "device"}) train.erase(k);
  return Json{{"arch", arch_to_json(p.arch)},
              {"meta_train", meta},
              {"train", train},
              {"eval",
               {{"test_episodes", p.eval.test_episodes},
                {"episodes_per_combination", p.eval.episodes_per_combination},
                {"maml", adapt_to_json(p.eval.maml)},
                {"scratch", adapt_to_json(p.eval.scratch)},
                {"finetune", adapt_to_json(p.eval.finetune)}}},
              {"seed", p.seed},
              {"device", p.device}};
}

}  // namespace

Preset Preset::from_json(const Json& j) {
  Preset p;
  p.source = j;
  Json schema = preset_sections(p);
  schema["blocks"] = {{"points", 0}, {"block_size", 0}, {"stride", 0}};
  check_known_keys(j, schema, "preset");
  if (j.contains("blocks")) {
    const Json& b = j["blocks"];
    p.blocks.points = json_value(b, "points", 0);
    p.blocks.block_size = json_value(b, "block_size", 0.0);
    p.blocks.stride = json_value(b, "stride", 0.0);
    PM_CHECK(p.blocks.points >= 0 && p.blocks.block_size >= 0 && p.blocks.stride >= 0,
             "preset: expected blocks.points, block_size and stride >= 0, got ", b.dump());
  }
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
  PM_CHECK(p.eval.test_episodes >= 1 && p.eval.episodes_per_combination >= 1,
           "preset: expected eval.test_episodes and eval.episodes_per_combination >= 1, got ", p.eval.test_episodes,
           " and ", p.eval.episodes_per_combination);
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
  Json j = preset_sections(*this);
  if (blocks.points > 0 || blocks.block_size > 0 || blocks.stride > 0)
    j["blocks"] = {{"points", blocks.points}, {"block_size", blocks.block_size}, {"stride", blocks.stride}};
  return j;
}

Preset load_preset(const std::string& path) {
  const Json j = load_json(path);
  try {
    return Preset::from_json(j);
  } catch (const Json::exception& e) {
    fail(
        cat(path, ": expected a pointmaml preset (arch, meta_train, train, eval), got a wrong field (", e.what(), ")"));
  }
}

}  // namespace pointmaml
