#include "pointmaml/cli/model_flags.h"

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/model/device.h"

namespace pointmaml::cli {

void PresetFlags::add(CLI::App& app, unsigned parts) {
  app.add_option("--config", config, "preset JSON (e.g. configs/demo-cpu.json); flags override it");
  flags = std::make_unique<JsonFlags>(app);
  const PointNetOptions a;
  const MetaTrainOptions m;
  const TrainOptions t;
  const EvalPreset e;
  auto& f = *flags;
  if (parts & kArchPart) {
    f.add("--width", "arch.width", a.width, "PointNet channel width multiplier");
    f.add("--dropout", "arch.dropout", a.dropout, "dropout before the last layer");
    f.add("--norm", "arch.norm", std::string("batch"), "normalisation: batch, group, layer or none");
    f.add_switch("--tnet", "arch.tnet", "use the T-Net input and feature transforms");
  }
  if (parts & kMetaTrainPart) {
    f.add("--epochs", "meta_train.epochs", m.epochs, "meta-training epochs");
    f.add("--steps-per-epoch", "meta_train.steps_per_epoch", m.steps_per_epoch, "meta-steps per epoch");
    f.add("--meta-batch", "meta_train.meta_batch", m.meta_batch, "tasks per meta-step");
    f.add("--meta-lr", "meta_train.meta_lr", m.meta_lr, "meta learning rate alpha (Adam)");
    f.add_switch("--cosine", "meta_train.cosine", "cosine annealing of alpha");
    f.add("--n-way", "meta_train.n_way", m.n_way, "classes per task");
    f.add("--k-shot", "meta_train.k_shot", m.k_shot, "support blocks per class");
    f.add("--t-query", "meta_train.t_query", m.t_query, "query blocks per class = t * k");
    f.add("--inner-steps", "meta_train.maml.inner_steps", m.maml.inner_steps, "inner SGD steps s in meta-training");
    f.add("--inner-lr", "meta_train.maml.inner_lr", m.maml.inner_lr, "inner learning rate beta");
    f.add_switch("--first-order", "meta_train.maml.first_order", "first-order MAML");
    f.add("--second-order-steps", "meta_train.maml.second_order_steps", m.maml.second_order_steps,
          "differentiate only the last k inner steps to second order (memory budget; 0: all)");
    f.add("--first-order-epochs", "meta_train.maml.first_order_epochs", m.maml.first_order_epochs,
          "first order for the first epochs, then second order");
    f.add_switch("--multi-step-loss", "meta_train.maml.multi_step_loss", "MAML++ multi-step query loss");
    f.add_switch("--lslr", "meta_train.maml.learn_inner_lr", "learn per-layer per-step inner rates (MAML++ LSLR)");
    f.add_switch("--anil", "meta_train.maml.anil", "adapt only the head in the inner loop (ANIL)");
    f.add("--clip-grad", "meta_train.maml.clip_grad", m.maml.clip_grad, "max meta-gradient norm (0: off)");
    f.add_switch(
        "--bf16", "meta_train.maml.bf16",
        "mixed precision: the segmentation head's GEMMs in bfloat16 (1.2-1.3x per meta-step on AVX-512 BF16 CPUs)");
    f.add_switch(
        "--augment", "meta_train.augment.on",
        "augment training tasks: colour (white balance, brightness, contrast, greyscale, drop), rotation about z, "
        "scale, jitter, point drop (the preset's meta_train.augment sets each amount)");
    f.add("--val-episodes", "meta_train.val_episodes", m.val_episodes,
          "validation tasks per epoch (they choose best.ckpt)");
    f.add("--checkpoint-every", "meta_train.checkpoint_every", m.checkpoint_every, "meta-steps between checkpoints");
  }
  if (parts & kTrainPart) {
    // Beside meta-training the supervised flags carry a train- prefix; alone they need none.
    const std::string pre = (parts & kMetaTrainPart) ? "--train-" : "--";
    f.add(pre + "epochs", "train.epochs", t.epochs, "supervised epochs");
    f.add(pre + "batch", "train.batch", t.batch, "supervised batch (blocks)");
    f.add(pre + "lr", "train.lr", t.lr, "supervised learning rate (Adam)");
    f.add(pre + "steps-per-epoch", "train.steps_per_epoch", t.steps_per_epoch,
          "supervised steps per epoch (0: one pass)");
    f.add(pre + "decay-epochs", "train.decay_epochs", t.decay_epochs, "epochs between learning-rate decays");
    f.add_switch(pre + "augment", "train.augment.on", "augment training batches (as --augment of meta-training)");
    f.add(pre + "checkpoint-every", "train.checkpoint_every", t.checkpoint_every,
          "supervised steps between checkpoints");
  }
  if (parts & kEvalTablesPart) {
    f.add("--test-episodes", "eval.test_episodes", e.test_episodes, "fixed test tasks per table cell");
    f.add("--episodes-per-combination", "eval.episodes_per_combination", e.episodes_per_combination,
          "cross-class: fixed test tasks per combination of test classes");
  }
  if (parts & kEvalAdaptPart) {
    f.add("--eval-steps", "eval.maml.steps", e.maml.steps, "adaptation steps of validation and test tasks");
    f.add("--eval-lr", "eval.maml.lr", e.maml.lr, "adaptation learning rate of validation and test tasks");
  }
  f.add("--seed", "seed", uint64_t{0}, "seed of every random choice");
  f.add("--device", "device", std::string("auto"), "auto, cpu, cuda or cuda:<i>");
}

void refuse_unread(const PresetFlags& flags, const std::string& command, const std::vector<std::string>& ignored,
                   const std::string& why) {
  for (const auto& [flag, path] : flags.given()) {
    for (const std::string& prefix : ignored) {
      const bool under = path == prefix || path.rfind(prefix + ".", 0) == 0;
      PM_CHECK(!under, command, ": ", flag, " has no effect here (", why, "); leave it out");
    }
  }
}

Preset PresetFlags::resolve() const {
  Json j = config.empty() ? Json::object() : load_json(config);
  flags->apply(j);
  set_torch_threads(global().threads);
  try {
    return Preset::from_json(j);
  } catch (const Json::exception& e) {
    fail(cat(config.empty() ? std::string("flags") : config, ": expected a preset with arch, meta_train, train, eval; ",
             e.what()));
  } catch (const Error& e) {
    fail(cat(config.empty() ? std::string("flags") : config + " (with the flags)", ": ", e.what()));
  }
}

}  // namespace pointmaml::cli
