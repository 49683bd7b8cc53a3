#pragma once
// A preset: architecture, meta-training, pre-training and evaluation options of a run, read from
// configs/*.json (unknown keys refused with the nearest valid name) and saved with every result.
#include <cstdint>
#include <string>

#include "pointmaml/core/config.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/meta/adapt.h"
#include "pointmaml/meta/meta_trainer.h"
#include "pointmaml/meta/supervised.h"
#include "pointmaml/model/pointnet.h"

namespace pointmaml {

struct EvalPreset {
  int test_episodes = 20;                    // fixed test tasks per cell (cross-area)
  int episodes_per_combination = 10;         // cross-class: tasks per combination of test classes
  int episodes_one_way = 0;                  // cross-class, 1-way: the same (0: episodes_per_combination; COSeg: 1000)
  Benchmark protocol = Benchmark::kAttMpti;  // cross-class: whose protocol (data/protocols.h)
  int sample_points = 0;        // cross-class: points per block drawn by attMPTI's sampler per episode (0: as cut)
  AdaptOptions maml{10, 0.01};  // test-time adaptation of meta-trained models (--eval-steps, ...)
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

  static const Fields<Preset>& fields();  // the sections' tables: JSON, flags, ranges
  /// Refuses unknown keys (naming the nearest valid one) and out-of-range values.
  static Preset from_json(const Json& j);
  Json to_json() const;
};

Preset load_preset(const std::string& path);

}  // namespace pointmaml
