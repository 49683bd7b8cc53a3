// pointmaml train: supervised PointNet (PointNet's recipe), the baseline and the pre-training.
#include <filesystem>

#include "pointmaml/cli/command.h"
#include "pointmaml/cli/model_flags.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/eval/study.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::vector<std::string> blocks, val_blocks;
  std::string out, protocol = "cross-area";
  int fold = 0;
  bool no_resume = false;
  cli::PresetFlags preset;
};

void run(const Opts& o) {
  Preset p = o.preset.resolve();
  const BlockSet train = load_blocks_many(o.blocks);
  check_blocks_match(p.blocks, train, o.blocks.front());
  BlockSet val;
  if (!o.val_blocks.empty()) val = load_blocks_many(o.val_blocks);
  const std::string run_dir = o.out;
  if (o.no_resume) std::filesystem::remove(run_dir + "/last.ckpt");
  const TrainedModel m =
      pretrain_cached(train, o.val_blocks.empty() ? nullptr : &val, make_protocol(o.protocol, o.fold), p, run_dir);
  std::printf("train: %s (best validation mIoU %.1f%%)\n", (run_dir + "/best.ckpt").c_str(),
              100 * json_value(m.ckpt.state, "best_val_miou", 0.0));
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("--blocks", o->blocks, "training block files (.h5)")->required();
  app.add_option("--val-blocks", o->val_blocks, "validation block files (scored each epoch: oAcc, mIoU)");
  app.add_option("--out", o->out, "run folder")->required();
  app.add_option("--protocol", o->protocol, "cross-area: all 13 classes; cross-class: the training fold's classes")
      ->capture_default_str();
  app.add_option("--fold", o->fold, "cross-class: the held-out fold")->capture_default_str();
  app.add_flag("--no-resume", o->no_resume, "start afresh");
  o->preset.add(app, cli::kArchPart | cli::kTrainPart);
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("train", "supervised PointNet training (Adam, step decay, batch 24)", setup);

}  // namespace
