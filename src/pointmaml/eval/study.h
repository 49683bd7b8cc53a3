#pragma once
// The shared machinery of the experiments: cached training runs, fixed test episodes and the
// methods scored on them (the preset they read: eval/preset.h).
#include <string>
#include <vector>

#include "pointmaml/core/config.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/eval/preset.h"
#include "pointmaml/meta/evaluate.h"
#include "pointmaml/meta/meta_trainer.h"
#include "pointmaml/meta/supervised.h"

namespace pointmaml {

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
MetaTrainInput meta_train_input(const BlockSet& train, const BlockSet* val, const Protocol& protocol,
                                const Preset& preset, SelectOn select_on = SelectOn::kTrainClasses);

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
