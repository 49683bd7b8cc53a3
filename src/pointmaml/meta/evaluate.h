#pragma once
// Scoring a few-shot method on a fixed list of test episodes.
#include <optional>
#include <string>
#include <vector>

#include "pointmaml/data/metrics.h"
#include "pointmaml/data/task.h"
#include "pointmaml/meta/baselines.h"

namespace pointmaml {

struct EpisodeScores {
  std::string method;
  /// Accumulated over all episodes in the original label space: classes 0..C-1 and, last,
  /// "background" (the points of no chosen class).
  ConfusionMatrix by_class;
  std::vector<double> miou_fg;   // per episode: mIoU over the task's foreground labels 1..n
  std::vector<double> miou_all;  // per episode: mIoU including background
  std::vector<double> oacc;      // per episode
  double seconds = 0;            // wall time of all episodes (adaptation, prediction, scoring)
  int64_t episodes = 0;

  /// miou, miou_bg, oacc as mean ± 95% CI over episodes; class IoU from the accumulated matrix.
  Json to_json(const std::vector<std::string>& class_names) const;
};

struct EvaluateOptions {
  std::string label;  // progress bar label
  bool progress = true;
  /// Task i's dropout (adaptation, training from scratch) drawn from its own stream of this seed,
  /// so that a table is the same on every run and every method sees the same draws; none: the
  /// caller's generator as it stands.
  std::optional<uint64_t> seed;
  /// Episode i's dropout seed, in place of one derived from `seed` (empty: derived).
  std::vector<uint64_t> episode_seeds = {};
  /// With a seed, on the CPU: the episodes side by side, one thread each (meta/side_by_side.h; the
  /// scores are those of the episodes in turn where each runs on the same number of threads).
  bool side_by_side = true;
};

/// tasks: fixed episodes; num_classes: size of the original label space (e.g. 13).
EpisodeScores evaluate_episodes(const std::string& method, const Predictor& predictor, const std::vector<Task>& tasks,
                                int num_classes, const at::Device& device, const EvaluateOptions& opts = {});

/// The task-label confusion matrix of one episode's query predictions.
ConfusionMatrix task_confusion(const at::Tensor& pred, const at::Tensor& gt, int labels);

}  // namespace pointmaml
