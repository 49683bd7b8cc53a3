#include "pointmaml/eval/preset.h"

#include "pointmaml/core/check.h"

namespace pointmaml {
namespace {

const Fields<BlocksPreset>& blocks_fields() {
  using B = BlocksPreset;
  static const Fields<B> f =
      Fields<B>("blocks")
          .add("points", &B::points, "points per block (0: any)", Range::at_least(0))
          .add("block_size", &B::block_size, "m: block side (0: any)", Range::at_least(0))
          .add("stride", &B::stride, "m: block stride (0: any)", Range::at_least(0))
          .add("voxel", &B::voxel, "m: voxel filter before sampling (0: none)", Range::at_least(0))
          .add("features", &B::features, "pointnet, normalized or xyzrgb (empty: any)")
          .add("padding", &B::padding, "repeat or ignored (empty: any)")
          .rule([](const B& b, const std::string&) {
            if (!b.features.empty()) parse_feature_mode(b.features);
            if (!b.padding.empty()) parse_padding(b.padding);
          });
  return f;
}

const Fields<EvalPreset>& eval_fields() {
  using E = EvalPreset;
  static const Fields<E> f =
      Fields<E>("eval")
          .add("test_episodes", &E::test_episodes, "fixed test tasks per table cell", Range::at_least(1))
          .add("episodes_per_combination", &E::episodes_per_combination,
               "cross-class: fixed test tasks per combination of test classes", Range::at_least(1))
          .add("episodes_one_way", &E::episodes_one_way,
               "cross-class: the same for 1-way tasks (0: episodes_per_combination)", Range::at_least(0))
          .choice("protocol", &E::protocol, {{"attmpti", Benchmark::kAttMpti}, {"coseg", Benchmark::kCoSeg}},
                  "cross-class benchmark protocol")
          .add("sample_points", &E::sample_points,
               "cross-class, attmpti: points per block drawn by its class-biased sampler each episode (0: as cut)",
               Range::at_least(0))
          .rule([](const E& e, const std::string& where) {
            PM_CHECK(e.protocol != Benchmark::kCoSeg || e.sample_points == 0, where,
                     ": sample_points is attMPTI's class-biased sampler; COSeg samples uniformly when the blocks are "
                     "cut (blocks.points, blocks.voxel): expected 0, got ",
                     e.sample_points);
          })
          .group("maml", &E::maml, AdaptOptions::fields(), "eval-")  // --eval-steps, --eval-lr, ...
          .group("scratch", &E::scratch, AdaptOptions::fields(), "scratch-")
          .no_flag()
          .group("finetune", &E::finetune, AdaptOptions::fields(), "finetune-")
          .no_flag();
  return f;
}

// meta_train.seed/device/eval_* and train.seed/device come from the preset's seed, device and
// eval.maml; a preset does not carry them twice.
const std::vector<std::pair<std::string, std::vector<std::string>>> kFromPreset = {
    {"meta_train",
     {"seed", "device", "eval_steps", "eval_lr", "eval_optimizer", "eval_head_only", "eval_dropout", "eval_balance"}},
    {"train", {"seed", "device"}}};

}  // namespace

const Fields<Preset>& Preset::fields() {
  using P = Preset;
  static const Fields<P> f = Fields<P>("")
                                 .group("blocks", &P::blocks, blocks_fields(), "blocks-")
                                 .no_flag()
                                 .group("arch", &P::arch, arch_fields(), "")
                                 .group("meta_train", &P::meta, MetaTrainOptions::fields(), "")
                                 .group("train", &P::train, TrainOptions::fields(), "train-")
                                 .group("eval", &P::eval, eval_fields(), "")
                                 .add("seed", &P::seed, "seed of every random choice")
                                 .add("device", &P::device, "auto, cpu, cuda or cuda:<i>");
  return f;
}

Preset Preset::from_json(const Json& j) {
  PM_CHECK(j.is_object(), "preset: expected a JSON object, got ", j.dump());
  for (const auto& [section, keys] : kFromPreset) {
    if (!j.contains(section) || !j[section].is_object()) continue;
    for (const std::string& k : keys)
      PM_CHECK(!j[section].contains(k), "preset: unknown key '", section, ".", k, "'; it comes from the preset's ",
               k == "seed" || k == "device" ? k : std::string("eval.maml"), ": leave it out");
  }
  Preset p = fields().from_json(j);
  p.source = j;
  p.meta.seed = p.train.seed = p.seed;
  p.meta.device = p.train.device = p.device;
  p.meta.eval = p.eval.maml;
  return p;
}

Json Preset::to_json() const {
  Json j = fields().to_json(*this);
  for (const auto& [section, keys] : kFromPreset)
    for (const std::string& k : keys) j[section].erase(k);
  return j;
}

Preset load_preset(const std::string& path) {
  const Json j = load_json(path);
  try {
    return Preset::from_json(j);
  } catch (const Json::exception& e) {
    fail(
        cat(path, ": expected a pointmaml preset (arch, meta_train, train, eval), got a wrong field (", e.what(), ")"));
  } catch (const Error& e) {
    fail(cat(path, ": ", e.what()));
  }
}

}  // namespace pointmaml
