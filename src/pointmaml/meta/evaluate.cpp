#include "pointmaml/meta/evaluate.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/meta/side_by_side.h"

namespace pointmaml {

ConfusionMatrix task_confusion(const at::Tensor& pred, const at::Tensor& gt, int labels) {
  at::Tensor p = pred.reshape({-1}).to(at::kCPU, at::kLong).contiguous();
  at::Tensor g = gt.reshape({-1}).to(at::kCPU, at::kLong).contiguous();
  PM_CHECK(p.numel() == g.numel(), "task_confusion: expected as many predictions as labels, got ", p.numel(), " and ",
           g.numel());
  const at::Tensor known = g.ne(kIgnoreLabel);  // padding, ignored classes: not scored
  p = p.masked_select(known).contiguous();
  g = g.masked_select(known).contiguous();
  ConfusionMatrix cm(labels);
  cm.add(p.data_ptr<int64_t>(), g.data_ptr<int64_t>(), p.numel());
  return cm;
}

namespace {

// The task's foreground labels: all but the background label 0 where the task has one.
std::vector<int> foreground_labels(const Task& task) {
  std::vector<int> fg;
  for (int l = task.background ? 1 : 0; l < task.num_labels(); ++l) fg.push_back(l);
  return fg;
}

}  // namespace

EpisodeScores evaluate_episodes(const std::string& method, const Predictor& predictor, const std::vector<Task>& tasks,
                                int num_classes, const at::Device& device, const EvaluateOptions& opts) {
  PM_CHECK(opts.episode_seeds.empty() || opts.episode_seeds.size() == tasks.size(), "evaluate_episodes: expected ",
           tasks.size(), " episode seeds, got ", opts.episode_seeds.size());
  EpisodeScores s;
  s.method = method;
  s.by_class = ConfusionMatrix(num_classes + 1);
  std::unique_ptr<ProgressBar> bar;
  if (opts.progress)
    bar = std::make_unique<ProgressBar>(static_cast<int64_t>(tasks.size()), opts.label.empty() ? method : opts.label,
                                        "task");
  // Each episode's task-label confusion; summed below in episode order, however the episodes ran.
  std::vector<ConfusionMatrix> matrices(tasks.size());
  std::mutex progress;
  std::vector<double> finished;  // the finished episodes' foreground mIoU, for the bar
  auto one = [&](int64_t i) {
    const Task& task = tasks[static_cast<size_t>(i)];
    TaskTensors t = to_tensors(task, device);
    if (!opts.episode_seeds.empty())
      t.dropout_seed = opts.episode_seeds[static_cast<size_t>(i)];
    else if (opts.seed)
      t.dropout_seed = Rng::derive(*opts.seed ^ 0x65766cULL, static_cast<uint64_t>(i)).next_u64();
    const at::Tensor pred = predictor(t).to(at::kCPU);
    ConfusionMatrix& cm = matrices[static_cast<size_t>(i)];
    cm = task_confusion(pred, t.query.y, task.num_labels());
    const std::lock_guard<std::mutex> lock(progress);
    finished.push_back(cm.miou(foreground_labels(task)));
    if (bar) bar->advance(1, fmt::format("mIoU {:.1f}", 100 * mean_interval(finished).mean));
  };
  const auto start = std::chrono::steady_clock::now();
  // Side by side only where every episode has its own dropout stream, on the CPU (another device
  // reseeds LibTorch's generators per episode, so its episodes run in turn).
  const bool seeded = opts.seed || !opts.episode_seeds.empty();
  run_tasks(static_cast<int64_t>(tasks.size()), one, opts.side_by_side && seeded && device.is_cpu());
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (size_t i = 0; i < tasks.size(); ++i) {
    const Task& task = tasks[i];
    const ConfusionMatrix& cm = matrices[i];
    // Map task labels back to original classes (background → index num_classes).
    const int offset = task.background ? 1 : 0;
    auto original = [&](int l) { return l < offset ? num_classes : task.classes[static_cast<size_t>(l - offset)]; };
    for (int g = 0; g < cm.classes(); ++g) {
      for (int p = 0; p < cm.classes(); ++p) {
        if (cm.at(g, p) > 0) s.by_class.add(original(p), original(g), cm.at(g, p));
      }
    }
    s.miou_fg.push_back(cm.miou(foreground_labels(task)));
    s.miou_all.push_back(cm.miou());
    s.oacc.push_back(cm.oacc());
    ++s.episodes;
  }
  return s;
}

Json EpisodeScores::to_json(const std::vector<std::string>& class_names) const {
  auto iv = [](const std::vector<double>& v) {
    const Interval i = mean_interval(v);
    return Json{
        {"mean", std::isnan(i.mean) ? Json(nullptr) : Json(i.mean)}, {"ci95", i.half_width}, {"episodes", i.count}};
  };
  std::vector<std::string> names = class_names;
  names.resize(static_cast<size_t>(by_class.classes() - 1));
  names.push_back("background");
  // Accumulated mIoU over the classes that were ways in some episode (attMPTI's figure).
  std::vector<int> seen;
  for (int c = 0; c + 1 < by_class.classes(); ++c) {
    if (by_class.gt_count(c) > 0) seen.push_back(c);
  }
  Json j = metrics_json(by_class, names, seen);
  j["method"] = method;
  j["miou_episode"] = iv(miou_fg);
  j["miou_with_background"] = iv(miou_all);
  j["oacc_episode"] = iv(oacc);
  j["seconds_per_task"] = episodes > 0 ? seconds / static_cast<double>(episodes) : 0.0;
  j["episodes"] = episodes;
  return j;
}

}  // namespace pointmaml
