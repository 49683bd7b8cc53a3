#pragma once
// The shared machinery of the experiments: a preset (architecture, meta-training, pre-training,
// evaluation), cached training runs, fixed test episodes and the methods scored on them.
#include <string>
#include <vector>

#include "pointmaml/core/config.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/eval/evaluate.h"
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
  PointNetOptions arch;
  MetaTrainOptions meta;
  TrainOptions train;
  EvalPreset eval;
  uint64_t seed = 0;
  std::string device = "auto";
  Json source = Json::object();  // the JSON it was read from (saved with results)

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

/// Meta-trains (or reuses a finished run in run_dir) on `train` with the protocol's train split.
struct TrainedModel {
  Checkpoint ckpt;
  double seconds = 0;  // training time (0 when reused: read from the run's log)
};
TrainedModel meta_train_cached(const BlockSet& train, const Protocol& protocol, const Preset& preset,
                               const std::string& run_dir);
TrainedModel pretrain_cached(const BlockSet& train, const BlockSet* val, const Protocol& protocol, const Preset& preset,
                             const std::string& run_dir);

/// Fixed test tasks of the protocol's test split from `blocks` (seeded: the same for every method).
std::vector<Task> cross_area_test_tasks(const BlockSet& blocks, const Protocol& protocol, int n_way, int k_shot,
                                        int count, uint64_t seed);

/// Methods for a table: "maml", "unadapted", "scratch", "finetune", "finetune-head", "protonet".
Predictor method_predictor(const std::string& method, const Preset& preset, const Checkpoint* meta,
                           const Checkpoint* pretrained);

}  // namespace pointmaml
