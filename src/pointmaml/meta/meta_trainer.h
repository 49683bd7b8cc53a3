#pragma once
// `pointmaml meta-train`: the paper's schedule (50 epochs × 500 meta-steps, α = 1e-3) by default.
// Validation episodes each epoch, best and last checkpoints, exact resume after a kill.
#include <functional>
#include <memory>
#include <string>

#include "pointmaml/data/augment.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/episodes.h"
#include "pointmaml/meta/adapt.h"
#include "pointmaml/meta/collective.h"
#include "pointmaml/meta/maml.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/model/checkpoint.h"

namespace pointmaml {

struct MetaTrainOptions {
  int epochs = 50;  // the paper: 50 × 500 meta-steps
  int steps_per_epoch = 500;
  int meta_batch = 2;     // tasks per meta-step (the collaborative network's n)
  double meta_lr = 1e-3;  // α (Adam)
  bool cosine = false;    // cosine annealing of α to min_lr over the run
  double min_lr = 1e-5;
  MamlOptions maml;
  int n_way = 2, k_shot = 2, t_query = 1;  // tasks: n-way k-shot, t·k query blocks per class
  int val_episodes = 20;                   // fixed validation tasks per epoch (0: none)
  int val_every = 1;                       // validate after every val_every-th epoch and the last
  AdaptOptions eval;                       // adaptation at validation/test time (steps, β)
  int checkpoint_every = 25;               // meta-steps between last.ckpt writes
  double explode_ratio = 50;               // stop when the loss exceeds this × its first value
  uint64_t seed = 0;
  std::string device = "auto";
  AugmentOptions augment;  // of the training tasks' support and query blocks (off: none)

  static const Fields<MetaTrainOptions>& fields();  // each field once: JSON, flags, ranges
  void validate() const { fields().validate(*this); }
  Json to_json() const { return fields().to_json(*this); }
  static MetaTrainOptions from_json(const Json& j) { return fields().from_json(j); }  // missing: defaults
};

/// A meta-training run's recorded config (checkpoint or config.json) as this version records it: the
/// keys recorded since (the validation recipe beyond steps and lr), at the defaults the run had, so
/// that older runs still resume and caches still match.
Json as_recorded_now(Json config);

/// Where tasks come from: the protocol decides (episodic n-way tasks with background, or site
/// tasks in the full label space); the trainer only samples and learns.
using TaskSampler = std::function<Task(Rng& rng)>;

struct MetaTrainInput {
  TaskSampler sample_train;
  std::vector<Task> val_tasks;           // fixed validation tasks (may be empty)
  int num_labels = 3;                    // head size: n-way + background, or the class count
  std::vector<std::string> label_names;  // names of the head's outputs ("background", "way1", ... or classes)
  std::vector<std::string> class_names;  // the original label space (for scoring)
  Json features = Json::object();
  FeatureMode feature_mode = FeatureMode::kPointNet;  // of the blocks the sampler draws (augmentation)
  Json protocol = Json::object();                     // saved in the checkpoint's config
};

/// An n-way k-shot sampler over a BlockSet (the paper's Algorithm 1); it keeps its own copy of
/// the class index, and a reference to `blocks`.
TaskSampler episodic_sampler(const BlockSet& blocks, ClassIndex index, EpisodeOptions options);
/// Site tasks: a random room, k support and t query blocks of it, labels = the class index.
TaskSampler site_sampler(const BlockSet& blocks, int k_shot, int t_query, int num_classes);

struct MetaTrainResult {
  std::string best_path, last_path;
  int64_t steps = 0;
  double best_val_miou = 0;
  double seconds = 0;
};

/// Meta-trains into out_dir (config.json, log.jsonl, last.ckpt, best.ckpt). With kResume and an
/// existing last.ckpt, continues exactly where it stopped (θ, Adam, step).
///
/// Task i of meta-step s is drawn from its own stream (seed, s·T + i), dropout likewise, so the
/// run does not depend on how the meta-batch is split: with a group of W workers, worker r
/// computes tasks r, r+W, … of every step, the meta-gradients are summed over the group and
/// every worker takes the same Adam step; W workers give the θ of one worker to rounding.
/// Validation tasks are split the same way. Worker 0 alone writes the run folder.
MetaTrainResult meta_train(const MetaTrainInput& in, PointNetOptions arch, const MetaTrainOptions& opts,
                           const std::string& out_dir, RunStart start, const GroupOptions& group = {});

}  // namespace pointmaml
