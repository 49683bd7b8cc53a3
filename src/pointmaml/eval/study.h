#pragma once
// The shared machinery of the experiments: a preset (architecture, meta-training, pre-training,
// evaluation), cached training runs, fixed test episodes and the methods scored on them.
#include <string>
#include <vector>

#include "pointmaml/core/config.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/meta/evaluate.h"
#include "pointmaml/meta/meta_trainer.h"
#include "pointmaml/meta/supervised.h"

namespace pointmaml {

struct EvalPreset {
  int test_episodes = 20;         // fixed test tasks per cell (cross-area)
  int episodes_per_combination = 10;  // cross-class: tasks per combination of test classes
  AdaptOptions maml{10, 0.01};    // test-time adaptation of meta-trained models
  AdaptOptions scratch{100, 1e-3, AdaptOptimizer::kAdam};
  AdaptOptions finetune{50, 1e-3, AdaptOptimizer::kAdam};
};

struct Preset {
  BlocksPreset blocks;  // `demo` cuts its blocks so; train, meta-train, experiment refuse others
  PointNetOptions arch;
  MetaTrainOptions meta;
  TrainOptions train;
  EvalPreset eval;
  uint64_t seed = 0;
  std::string device = "auto";
  Json source = Json::object();  // the JSON it was read from (saved with results)

  /// Refuses unknown keys (naming the nearest valid one) and out-of-range values.
  static Preset from_json(const Json& j);
  Json to_json() const;
};

Preset load_preset(const std::string& path);

/// attMPTI's class-index rule, max(5% of the block, 100 points), is made for 2048-point blocks;
/// the 100-point floor scales with the block size (P/20.48, at most 100) for the smaller CPU presets.
ClassIndexOptions class_index_options(int points);
ClassIndex class_index_for(const BlockSet& blocks);

/// The prepared block files of a dataset folder: <dir>/Area_N.h5 for N in areas.
BlockSet load_area_blocks(const std::string& dir, const std::vector<int>& areas);

/// Which classes' validation episodes choose best.ckpt in cross-class meta-training.
enum class SelectOn {
  kTrainClasses,  // ours: episodes of the training classes; no test label is read
  kTestClasses,   // attMPTI's and COSeg's selection, only to reproduce their numbers
};
SelectOn parse_select_on(const std::string& name);

/// What meta_train needs for `protocol` on `train`: the task sampler, the head's labels, and
/// preset.meta.val_episodes fixed validation tasks from `val` (nullptr: from `train`), of the
/// training split (or of the test classes with SelectOn::kTestClasses, cross-class only).
MetaTrainInput meta_train_input(const BlockSet& train, const BlockSet* val, const Protocol& protocol, const Preset& preset,
                                SelectOn select_on = SelectOn::kTrainClasses);

/// Renames a cached file or folder that no longer matches to PATH.stale-N (the first free N),
/// never deleting it; returns the new name.
std::string set_aside(const std::string& path);

/// How a cached run whose config differs from the one asked for is treated.
enum class StaleRun {
  kRetrain,  // set it aside (DIR.stale-N), naming the keys that differ, and train again
  kReuse,    // reuse it anyway, with a warning naming the keys (--reuse-stale)
};

/// Meta-trains (or reuses a finished run in run_dir) on `train` with the protocol's train split.
struct TrainedModel {
  Checkpoint ckpt;
  double seconds = 0;  // training time, summed from the run's log.jsonl (also when reused)
};
TrainedModel meta_train_cached(const BlockSet& train, const Protocol& protocol, const Preset& preset,
                               const std::string& run_dir, StaleRun stale = StaleRun::kRetrain);
TrainedModel pretrain_cached(const BlockSet& train, const BlockSet* val, const Protocol& protocol, const Preset& preset,
                             const std::string& run_dir, StaleRun stale = StaleRun::kRetrain);

/// Fixed test tasks of the protocol's test split from `blocks` (seeded: the same for every method).
std::vector<Task> cross_area_test_tasks(const BlockSet& blocks, const Protocol& protocol, int n_way, int k_shot,
                                        int count, uint64_t seed);

/// Methods for a table: "maml", "unadapted", "scratch", "finetune", "finetune-head", "protonet".
Predictor method_predictor(const std::string& method, const Preset& preset, const Checkpoint* meta,
                           const Checkpoint* pretrained);

}  // namespace pointmaml
