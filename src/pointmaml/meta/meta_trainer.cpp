#include "pointmaml/meta/meta_trainer.h"

#include <ATen/core/grad_mode.h>
#include <fmt/format.h>

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/augment.h"
#include "pointmaml/meta/evaluate.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/model/device.h"
#include "pointmaml/model/optimizer.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

double lr_at(const MetaTrainOptions& o, int64_t step) {
  if (!o.cosine) return o.meta_lr;
  const double total = static_cast<double>(o.epochs) * o.steps_per_epoch;
  const double t = std::min(1.0, static_cast<double>(step) / std::max(1.0, total));
  return o.min_lr + 0.5 * (o.meta_lr - o.min_lr) * (1 + std::cos(3.141592653589793 * t));
}

}  // namespace

TaskSampler episodic_sampler(const BlockSet& blocks, ClassIndex index, EpisodeOptions options) {
  auto owned = std::make_shared<const ClassIndex>(std::move(index));  // the sampler keeps a reference
  auto sampler = std::make_shared<EpisodeSampler>(blocks, *owned, std::move(options));
  return [owned, sampler](Rng& rng) { return sampler->sample(rng); };
}

TaskSampler site_sampler(const BlockSet& blocks, int k_shot, int t_query, int num_classes) {
  // Rooms with enough blocks for k support + t query blocks.
  std::map<int32_t, std::vector<int64_t>> by_room;
  for (int64_t b = 0; b < blocks.size(); ++b)
    by_room[blocks.room.empty() ? 0 : blocks.room[static_cast<size_t>(b)]].push_back(b);
  auto rooms = std::make_shared<std::vector<std::vector<int64_t>>>();
  for (auto& [r, ids] : by_room) {
    if (static_cast<int>(ids.size()) >= k_shot + t_query) rooms->push_back(std::move(ids));
  }
  PM_CHECK(!rooms->empty(), "site tasks: expected a room with at least ", k_shot + t_query, " blocks (k-shot ", k_shot,
           " + t ", t_query, "), got none among ", by_room.size(), " rooms");
  std::vector<int> classes(static_cast<size_t>(num_classes));
  for (int c = 0; c < num_classes; ++c) classes[static_cast<size_t>(c)] = c;
  return [&blocks, rooms, k_shot, t_query, classes](Rng& rng) {
    const auto& ids = (*rooms)[static_cast<size_t>(rng.uniform_int(static_cast<int64_t>(rooms->size())))];
    const auto pick = rng.choose(static_cast<int64_t>(ids.size()), k_shot + t_query);
    std::vector<int64_t> s, q;
    for (size_t i = 0; i < pick.size(); ++i)
      (i < static_cast<size_t>(k_shot) ? s : q).push_back(ids[static_cast<size_t>(pick[i])]);
    return make_site_task(blocks, s, q, classes);
  };
}

const Fields<MetaTrainOptions>& MetaTrainOptions::fields() {
  using M = MetaTrainOptions;
  static const Fields<M> f =
      Fields<M>("meta_train")
          .add("epochs", &M::epochs, "meta-training epochs", Range::at_least(1))
          .add("steps_per_epoch", &M::steps_per_epoch, "meta-steps per epoch", Range::at_least(1))
          .add("meta_batch", &M::meta_batch, "tasks per meta-step", Range::at_least(1))
          .add("meta_lr", &M::meta_lr, "meta learning rate alpha (Adam)", Range::above(0))
          .add("cosine", &M::cosine, "cosine annealing of alpha to min_lr")
          .add("min_lr", &M::min_lr, "alpha at the end of cosine annealing", Range::at_least(0))
          .group("maml", &M::maml, MamlOptions::fields(), "")
          .add("n_way", &M::n_way, "classes per task", Range::at_least(1))
          .add("k_shot", &M::k_shot, "support blocks per class", Range::at_least(1))
          .add("t_query", &M::t_query, "query blocks per class = t * k", Range::at_least(1))
          .add("val_episodes", &M::val_episodes, "validation tasks per epoch (they choose best.ckpt)",
               Range::at_least(0))
          .add("val_every", &M::val_every, "validate every this many epochs, and after the last", Range::at_least(1))
          .add_at(
              "eval_steps", +[](M& m) -> int& { return m.eval.steps; }, "adaptation steps of validation tasks",
              Range::at_least(0))
          .no_flag()  // the preset's eval.maml
          .add_at(
              "eval_lr", +[](M& m) -> double& { return m.eval.lr; }, "adaptation rate of validation tasks",
              Range::at_least(0))
          .no_flag()
          .choice_at(
              "eval_optimizer", +[](M& m) -> AdaptOptimizer& { return m.eval.optimizer; },
              {{"sgd", AdaptOptimizer::kSgd}, {"adam", AdaptOptimizer::kAdam}},
              "adaptation optimizer of validation tasks")
          .no_flag()
          .add_at(
              "eval_head_only", +[](M& m) -> bool& { return m.eval.head_only; }, "validation adapts the head only")
          .no_flag()
          .add_at(
              "eval_dropout", +[](M& m) -> bool& { return m.eval.dropout; }, "dropout in validation adaptation")
          .no_flag()
          .add_at(
              "eval_balance", +[](M& m) -> bool& { return m.eval.balance; }, "class-balanced validation adaptation")
          .no_flag()
          .add("checkpoint_every", &M::checkpoint_every, "meta-steps between checkpoints", Range::at_least(1))
          .add("explode_ratio", &M::explode_ratio, "stop when the loss exceeds this times its first value",
               Range::above(0))
          .add("seed", &M::seed, "seed of every random choice")
          .no_flag()  // the preset's seed
          .add("device", &M::device, "auto, cpu, cuda or cuda:<i>")
          .no_flag()
          .group("augment", &M::augment, AugmentOptions::fields(), "augment-");
  return f;
}

Json as_recorded_now(Json config) {
  if (!config.contains("meta_train") || !config["meta_train"].is_object()) return config;
  const Json defaults = MetaTrainOptions{}.to_json();
  for (const char* k : {"eval_optimizer", "eval_head_only", "eval_dropout", "eval_balance", "val_every"})
    if (!config["meta_train"].contains(k)) config["meta_train"][k] = defaults[k];
  return config;
}

namespace {

// Validation mIoU (adapted and unadapted) and oAcc of the fixed tasks, each worker scoring
// tasks rank, rank+W, ...; every task's adaptation draws dropout from its own seed.
std::array<double, 3> validate_split(const Params& theta, const PointNetOptions& arch, const MetaTrainOptions& opts,
                                     const std::vector<Task>& tasks, int num_classes, const at::Device& device,
                                     Collective& group) {
  const int64_t n = static_cast<int64_t>(tasks.size());
  at::Tensor scores = at::zeros({3, n}, at::kDouble);
  AdaptOptions none = opts.eval;
  none.steps = 0;
  std::vector<Task> mine;
  EvaluateOptions eo{"", false, std::nullopt};
  eo.side_by_side = opts.maml.side_by_side;
  for (int64_t i = group.rank(); i < n; i += group.world_size()) {
    mine.push_back(tasks[static_cast<size_t>(i)]);
    eo.episode_seeds.push_back(Rng::derive(opts.seed ^ 0x76616cULL, static_cast<uint64_t>(i)).next_u64());
  }
  if (!mine.empty()) {
    const EpisodeScores s =
        evaluate_episodes("maml", maml_predictor(theta, arch, opts.eval), mine, num_classes, device, eo);
    const EpisodeScores u =
        evaluate_episodes("unadapted", maml_predictor(theta, arch, none), mine, num_classes, device, eo);
    for (size_t k = 0; k < mine.size(); ++k) {
      const int64_t i = group.rank() + static_cast<int64_t>(k) * group.world_size();
      scores[0][i] = s.miou_fg[k];
      scores[1][i] = u.miou_fg[k];
      scores[2][i] = s.oacc[k];
    }
  }
  std::vector<at::Tensor> buf{scores};
  group.all_reduce_sum(buf);
  const at::Tensor mean = buf[0].mean(1);
  return {mean[0].item<double>(), mean[1].item<double>(), mean[2].item<double>()};
}

// What a run carries from step to step, and what last.ckpt keeps of it.
struct MetaState {
  Params theta, rates;  // θ and the learned inner rates (LSLR; empty without)
  Adam adam, rate_adam;
  int64_t step = 0;
  double best = -1, first_loss = -1;

  MetaState(const PointNetOptions& arch, const MetaTrainOptions& opts, const at::Device& device)
      : theta(init_pointnet(arch, opts.seed).to(device).clone_leaves()),
        rates(init_inner_rates(theta, opts.maml)),
        adam(theta, AdamOptions{opts.meta_lr}),
        rate_adam(rates, AdamOptions{opts.meta_lr}) {}

  // Continues from last.ckpt; Error unless it is the same run (every key of its config but the
  // length of the run, how often it is saved and where it runs).
  void resume(const std::string& last_path, const Json& config, const MetaTrainOptions& opts,
              const at::Device& device) {
    const Checkpoint ck = load_checkpoint(last_path);
    check_resumable(last_path, config, as_recorded_now(ck.config),
                    {"meta_train.epochs", "meta_train.checkpoint_every", "meta_train.device", "meta_train.val_every"});
    theta = ck.params().to(device).clone_leaves();
    adam = Adam(theta, AdamOptions{opts.meta_lr});
    adam.load_state(ck.groups.at("adam.m").to(device), ck.groups.at("adam.v").to(device), ck.state.at("adam_steps"));
    if (rates.size() > 0) {
      rates = ck.groups.at("lslr").to(device).clone_leaves();
      rate_adam = Adam(rates, AdamOptions{opts.meta_lr});
      rate_adam.load_state(ck.groups.at("lslr.m").to(device), ck.groups.at("lslr.v").to(device),
                           ck.state.at("adam_steps"));
    }
    step = ck.state.at("step").get<int64_t>();
    best = json_value(ck.state, "best_val_miou", -1.0);
    first_loss = json_value(ck.state, "first_loss", -1.0);
  }

  Checkpoint checkpoint(const PointNetOptions& arch, const MetaTrainInput& in, const Json& config) const {
    Checkpoint ck;
    ck.arch = arch;
    ck.class_names = in.label_names;
    ck.features = in.features;
    ck.config = config;
    ck.state = {{"kind", "maml"},
                {"step", step},
                {"best_val_miou", best},
                {"adam_steps", adam.steps()},
                {"first_loss", first_loss}};
    ck.groups["params"] = theta.detached();
    ck.groups["adam.m"] = adam.m();
    ck.groups["adam.v"] = adam.v();
    if (rates.size() > 0) {
      ck.groups["lslr"] = rates.detached();
      ck.groups["lslr.m"] = rate_adam.m();
      ck.groups["lslr.v"] = rate_adam.v();
    }
    return ck;
  }
};

// Error unless every worker of the group starts from the same meta-step (the same last.ckpt).
void check_same_step(Collective& group, int64_t step, const std::string& out_dir) {
  if (group.world_size() == 1) return;
  std::vector<at::Tensor> s{at::full({2}, static_cast<double>(step), at::kDouble)};
  s[0][1] = static_cast<double>(step * step);
  group.all_reduce_sum(s);
  const double w = group.world_size(), mean = s[0][0].item<double>() / w;
  PM_CHECK(std::abs(s[0][1].item<double>() / w - mean * mean) < 0.5, "meta-train: the ", group.world_size(),
           " workers start from different meta-steps (this one: ", step, "); they must share the run folder ", out_dir);
}

// The meta-gradient of one meta-step, summed over the whole meta-batch (all workers).
struct StepGradient {
  std::vector<at::Tensor> theta, rates;
  double query_loss = 0, support_loss = 0, query_acc = 0;

  // The step's line of log.jsonl.
  Json record(int64_t step, int epoch, double grad_norm, double lr, double seconds) const {
    return {{"step", step},
            {"epoch", epoch},
            {"query_loss", query_loss},
            {"support_loss", support_loss},
            {"query_acc", query_acc},
            {"grad_norm", grad_norm},
            {"lr", lr},
            {"seconds", seconds}};
  }
};

// This worker's share of the meta-batch: tasks rank, rank+W, ... as rows of one flat buffer.
// Every worker then sums all T rows in task order, so the sum (and Adam's step, which amplifies
// rounding in near-zero components) is bit for bit the one of a single worker.
StepGradient meta_batch_gradient(const MetaTrainInput& in, const MetaState& st, const PointNetOptions& arch,
                                 const MetaTrainOptions& opts, const at::Device& device, Collective& group) {
  const int T = opts.meta_batch, W = group.world_size(), share = (T + W - 1) / W;
  const int epoch = static_cast<int>(st.step / opts.steps_per_epoch);
  std::vector<TaskTensors> mine;
  for (int i = group.rank(); i < T; i += W) {
    const uint64_t id = static_cast<uint64_t>(st.step) * static_cast<uint64_t>(T) + static_cast<uint64_t>(i);
    Rng task_rng = Rng::derive(opts.seed ^ 0x7472ULL, id);
    Task task = in.sample_train(task_rng);
    if (opts.augment.on) {
      augment_batch(task.support, in.feature_mode, opts.augment, task_rng);
      augment_batch(task.query, in.feature_mode, opts.augment, task_rng);
    }
    mine.push_back(to_tensors(task, device));
    // Dropout draws from the task's own generator: seeded per task, so resume and any split are
    // exact, and this worker's tasks may run side by side (meta/maml.h).
    mine.back().dropout_seed = Rng::derive(opts.seed ^ 0x64726fULL, id).next_u64();
  }
  const std::vector<MetaGradient> grads = task_gradients(st.theta, st.rates, arch, opts.maml, mine, epoch);
  at::Tensor rows, stat_rows = at::zeros({share, 3}, at::kDouble);
  for (size_t j = 0; j < grads.size(); ++j) {
    const MetaGradient& g = grads[j];
    std::vector<at::Tensor> parts;
    for (const auto& t : g.theta) parts.push_back(t.reshape({-1}));
    for (const auto& t : g.lslr) parts.push_back(t.reshape({-1}));
    const at::Tensor flat = at::cat(parts) / static_cast<double>(T);
    if (!rows.defined()) rows = at::zeros({share, flat.numel()}, flat.options());
    rows[static_cast<int64_t>(j)].copy_(flat);
    stat_rows[static_cast<int64_t>(j)][0] = g.query_loss / T;
    stat_rows[static_cast<int64_t>(j)][1] = g.support_loss / T;
    stat_rows[static_cast<int64_t>(j)][2] = g.query_acc / T;
  }
  const std::vector<at::Tensor> all_rows = group.all_gather(rows), all_stats = group.all_gather(stat_rows);
  at::Tensor flat_sum, stat_sum;
  for (int i = 0; i < T; ++i) {
    const at::Tensor r = all_rows[static_cast<size_t>(i % W)][i / W], s = all_stats[static_cast<size_t>(i % W)][i / W];
    flat_sum = i == 0 ? r.clone() : flat_sum + r;
    stat_sum = i == 0 ? s.clone() : stat_sum + s;
  }
  StepGradient out;
  out.query_loss = stat_sum[0].item<double>();
  out.support_loss = stat_sum[1].item<double>();
  out.query_acc = stat_sum[2].item<double>();
  int64_t offset = 0;
  for (const auto& t : st.theta.tensors()) {
    out.theta.push_back(flat_sum.narrow(0, offset, t.numel()).view(t.sizes()));
    offset += t.numel();
  }
  for (const auto& t : st.rates.tensors()) {
    out.rates.push_back(flat_sum.narrow(0, offset, t.numel()).view(t.sizes()));
    offset += t.numel();
  }
  return out;
}

// Adam's step of θ (and the rates) after the checks that stop a diverging run; returns the
// meta-gradient's norm before clipping.
double take_step(MetaState& st, StepGradient& g, const MetaTrainOptions& opts, const std::string& last_path) {
  if (st.first_loss < 0) st.first_loss = g.query_loss;
  PM_CHECK(g.query_loss < opts.explode_ratio * std::max(st.first_loss, 1e-3), "meta-train: the query loss exploded to ",
           g.query_loss, " at meta-step ", st.step, " (first: ", st.first_loss, "); kept ", last_path,
           " from before; lower --meta-lr or set --clip-grad");
  const double gnorm = clip_grad_norm(g.theta, opts.maml.clip_grad);
  PM_CHECK(std::isfinite(gnorm), "meta-train: the meta-gradient is not finite at meta-step ", st.step, "; kept ",
           last_path);
  st.adam.set_lr(lr_at(opts, st.step));
  st.adam.step(st.theta, g.theta);
  if (st.rates.size() > 0) {
    st.rate_adam.set_lr(lr_at(opts, st.step));
    st.rate_adam.step(st.rates, g.rates);
  }
  ++st.step;
  return gnorm;
}

// Validation at the end of `epoch` (logged); returns the adapted mIoU that chooses best.ckpt.
double validate_epoch(const MetaState& st, const MetaTrainInput& in, const PointNetOptions& arch,
                      const MetaTrainOptions& opts, const at::Device& device, Collective& group, int epoch,
                      RunLog* runlog) {
  const auto v = validate_split(st.theta.detached(), arch, opts, in.val_tasks, static_cast<int>(in.class_names.size()),
                                device, group);
  if (runlog != nullptr)
    runlog->write({{"step", st.step},
                   {"epoch", epoch + 1},
                   {"val_miou", v[0]},
                   {"val_miou_unadapted", v[1]},
                   {"val_oacc", v[2]}});
  log::debug("epoch {}: val mIoU {:.3f} (unadapted {:.3f})", epoch + 1, v[0], v[1]);
  return v[0];
}

}  // namespace

MetaTrainResult meta_train(const MetaTrainInput& in, PointNetOptions arch, const MetaTrainOptions& opts,
                           const std::string& out_dir, RunStart start, const GroupOptions& group_options) {
  const bool resume = start == RunStart::kResume;
  opts.validate();
  PM_CHECK(static_cast<bool>(in.sample_train), "meta_train: expected a task sampler");
  PM_CHECK(group_options.world_size <= opts.meta_batch, "meta-train: expected at most as many workers (",
           group_options.world_size, ") as tasks per meta-step (--meta-batch ", opts.meta_batch, ")");
  Collective group(group_options);
  const bool root = group.is_root();
  ensure_directory(out_dir);
  const at::Device device = parse_device(opts.device);
  arch.classes = in.num_labels;

  const std::string last_path = out_dir + "/last.ckpt", best_path = out_dir + "/best.ckpt";
  const Json config = {{"meta_train", opts.to_json()},
                       {"arch", arch_to_json(arch)},
                       {"features", in.features},
                       {"protocol", in.protocol},
                       {"class_names", in.class_names}};
  MetaState st(arch, opts, device);
  if (resume && fs::exists(last_path)) {
    st.resume(last_path, config, opts, device);
    if (root) log::info("meta-train: resuming {} at meta-step {}", last_path, st.step);
  }
  check_same_step(group, st.step, out_dir);
  std::optional<RunLog> runlog;
  if (root) {
    save_json(out_dir + "/config.json", config);
    runlog.emplace(out_dir, resume ? st.step : -1);
  }
  auto save = [&](const std::string& path) {
    if (root) save_checkpoint(path, st.checkpoint(arch, in, config));
  };

  const int64_t total = static_cast<int64_t>(opts.epochs) * opts.steps_per_epoch;
  const auto began = std::chrono::steady_clock::now();
  if (!root) ProgressBar::set_enabled(false);
  ProgressBar bar(total, group.world_size() > 1 ? fmt::format("meta-train ×{}", group.world_size()) : "meta-train",
                  "step");
  bar.advance(st.step);
  double ema = -1;
  while (st.step < total) {
    const int epoch = static_cast<int>(st.step / opts.steps_per_epoch);
    const auto t0 = std::chrono::steady_clock::now();
    StepGradient g = meta_batch_gradient(in, st, arch, opts, device, group);
    const double gnorm = take_step(st, g, opts, last_path);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ema = ema < 0 ? g.query_loss : 0.95 * ema + 0.05 * g.query_loss;
    if (runlog) runlog->write(g.record(st.step, epoch, gnorm, st.adam.lr(), secs));
    bar.advance(1, fmt::format("loss {:.3f} acc {:.1f}%", ema, 100 * g.query_acc));
    const bool epoch_end = st.step % opts.steps_per_epoch == 0;
    // Every val_every-th epoch and the last one (training never reads the validation's streams).
    const bool validate = epoch_end && ((epoch + 1) % opts.val_every == 0 || st.step == total);
    if (validate && !in.val_tasks.empty()) {
      const double v = validate_epoch(st, in, arch, opts, device, group, epoch, runlog ? &*runlog : nullptr);
      if (v > st.best) {
        st.best = v;
        save(best_path);
      }
    }
    if (st.step % opts.checkpoint_every == 0 || epoch_end || st.step == total) save(last_path);
  }
  bar.finish();
  if (root && !fs::exists(best_path)) save(best_path);
  MetaTrainResult result;
  result.last_path = last_path;
  result.best_path = best_path;
  result.steps = st.step;
  result.best_val_miou = st.best;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return result;
}

}  // namespace pointmaml
