#include "pointmaml/cli/support_flags.h"

#include <fmt/format.h>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/infer/site_adapt.h"  // (a tensor command: the torch-free CLI leaves this file out)
#include "pointmaml/io/cloud_io.h"

namespace pointmaml::cli {

void SupportFlags::add(CLI::App& app, SupportCommand command) {
  auto* s =
      app.add_option("--support", support.path,
                     "labelled support: blocks (.h5) or a labelled scan (npy/ply/pcd/txt/las), cut as the model's "
                     "blocks");
  if (command == SupportCommand::kAdapt) s->required();
  app.add_option("--block-ids", support.block_ids, "the support blocks to use (default: --shots random blocks)")
      ->delimiter(',');
  app.add_option("--shots", support.shots, "k: labelled blocks taken from a labelled scan")->capture_default_str();
  app.add_option("--pick", pick,
                 "how the k blocks are taken from a labelled scan: suggest (coverage of geometry and colour, labels "
                 "unread; as `suggest-blocks` when the support is the scan's own points or another scan whose "
                 "point descriptors are nearly the scan's, else typical blocks only) or random")
      ->capture_default_str();
  app.add_option("--steps", steps,
                 "adaptation steps: a count, `auto` (leave-one-block-out on the support, k >= 2), or empty for the "
                 "checkpoint's validated recipe");
  app.add_option("--lr", lr, "adaptation learning rate (default: the checkpoint's recipe)");
  app.add_option("--optimizer", optimizer, "sgd (MAML's inner loop) or adam (default: the checkpoint's recipe)");
  app.add_flag("--head-only", head_only, "adapt only the classifier head");
  app.add_option(
         "--balance", balance,
         "on: class-balanced loss (each class of the support weighs the same), off: plain; default: the recipe's")
      ->check(CLI::IsMember({"on", "off"}));
  if (command == SupportCommand::kSegment) {
    app.add_option("--self-train", self_train.rounds,
                   "rounds of self-training on the scan: adapt, pseudo-label its confident points, adapt again on the "
                   "support plus those blocks (0: off)")
        ->capture_default_str();
    app.add_option("--pseudo-blocks", self_train.max_blocks, "self-training: pseudo-labelled blocks per round")
        ->capture_default_str();
  }
  app.add_flag("--scratch", scratch,
               "start from random weights of the same architecture (the baseline the prior must beat), same recipe");
  app.add_option("--seed", support.seed, "seed for the support choice, a new head and --scratch's weights")
      ->capture_default_str();
  app.add_option("--up", up, kUpAxisHelp)->capture_default_str()->check(CLI::IsMember(up_axis_names()));
  const bool segment = command == SupportCommand::kSegment;
  app.add_option("--support-format", support_format,
                 segment ? "the --support file's format when its extension does not say (auto: the scan's --format; "
                           "npy ply pcd text bin las e57)"
                         : "the --support file's format when its extension does not say (npy ply pcd text bin las e57)")
      ->capture_default_str();
  app.add_option("--support-label-column", support_label_column,
                 segment ? "a text --support file's 0-based label column (default: the scan's --label-column); its "
                           "label values go through the scan's --class-map"
                         : "a text --support file's 0-based label column (default: by its column count)")
      ->capture_default_str();
}

SupportRead support_reading(const std::string& path, const std::string& format, int label_column,
                            const CloudReadOptions& scan, const std::string& class_map) {
  SupportRead how;  // unused for a block file (.h5) or no support
  how.cloud.format = parse_cloud_format(format);
  if (how.cloud.format == CloudFormat::kAuto) {
    try {
      how.cloud.format = cloud_format_of(path);
    } catch (const Error&) {
      how.cloud.format = scan.format;  // auto too: read_cloud names the extensions it knows
    }
  }
  if (how.cloud.format == CloudFormat::kText) {
    how.cloud.label_column = label_column >= 0 ? label_column : scan.label_column;
    how.class_map = class_map;
  }
  return how;
}

SupportRead support_reading(const SupportFlags& f, const CloudReadOptions& scan, const std::string& class_map) {
  return support_reading(f.support.path, f.support_format, f.support_label_column, scan, class_map);
}

SupportPlan plan_support(const SupportFlags& f, const Checkpoint& prior, const at::Device& device) {
  SupportPlan p;
  SupportOptions so = f.support;
  so.pick = parse_block_pick(f.pick);
  so.up = f.up_axis();
  p.blocks = load_support(so, prior);
  const AdaptRecipe recipe = adaptation_recipe(prior);
  p.adapt = recipe.options;
  std::string from = recipe.source;
  if (f.lr > 0) p.adapt.lr = f.lr;
  if (!f.optimizer.empty()) p.adapt.optimizer = parse_adapt_optimizer(f.optimizer);
  p.adapt.head_only = f.head_only;
  if (!f.balance.empty()) p.adapt.balance = f.balance == "on";
  if (f.lr > 0 || !f.optimizer.empty()) from += "; overridden by flags";
  p.model = f.scratch ? scratch_model(prior, f.support.seed) : prior;
  if (f.steps == "auto") {
    PM_CHECK(p.blocks.size() >= 2, "--steps auto: expected at least 2 support blocks (one is held out in turn), got ",
             p.blocks.size());
    const StepsChoice c = choose_steps(p.model, p.blocks, p.adapt, f.support.seed, device);
    p.adapt.steps = c.steps;
    p.steps_why = c.why;
    from += "; steps chosen on the support";
  } else if (!f.steps.empty()) {
    char* end = nullptr;
    const long v = std::strtol(f.steps.c_str(), &end, 10);
    PM_CHECK(end && *end == '\0' && v >= 0 && v <= 100000, "--steps: expected a count 0..100000 or auto, got \"",
             f.steps, "\"");
    p.adapt.steps = static_cast<int>(v);
    from += "; steps from --steps";
  }
  p.recipe_line = fmt::format(
      "{} {} steps, {} lr {:g}{}{} on {} support blocks{} ({}){}", f.scratch ? "scratch:" : "adapt:", p.adapt.steps,
      p.adapt.optimizer == AdaptOptimizer::kSgd ? "SGD" : "Adam", p.adapt.lr, p.adapt.head_only ? ", head only" : "",
      p.adapt.balance ? ", class-balanced" : "", p.blocks.size(),
      f.support.block_ids.empty() && f.support.path.find(".h5") == std::string::npos
          ? fmt::format(" ({})", f.pick == "suggest" ? "suggested" : "random")
          : "",
      from, f.scratch ? ", from random weights" : "");
  if (!p.steps_why.empty()) p.recipe_line = p.steps_why + "\n" + p.recipe_line;
  return p;
}

}  // namespace pointmaml::cli
