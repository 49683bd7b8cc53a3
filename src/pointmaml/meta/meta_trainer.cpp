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

Json maml_to_json(const MamlOptions& m) {
  return Json{{"inner_steps", m.inner_steps},
              {"inner_lr", m.inner_lr},
              {"first_order", m.first_order},
              {"second_order_steps", m.second_order_steps},
              {"first_order_epochs", m.first_order_epochs},
              {"multi_step_loss", m.multi_step_loss},
              {"multi_step_epochs", m.multi_step_epochs},
              {"learn_inner_lr", m.learn_inner_lr},
              {"anil", m.anil},
              {"clip_grad", m.clip_grad},
              {"bf16", m.bf16}};
}

MamlOptions maml_from_json(const Json& j) {
  MamlOptions m;
  m.inner_steps = json_value(j, "inner_steps", m.inner_steps);
  m.inner_lr = json_value(j, "inner_lr", m.inner_lr);
  m.first_order = json_value(j, "first_order", m.first_order);
  m.second_order_steps = json_value(j, "second_order_steps", m.second_order_steps);
  m.first_order_epochs = json_value(j, "first_order_epochs", m.first_order_epochs);
  m.multi_step_loss = json_value(j, "multi_step_loss", m.multi_step_loss);
  m.multi_step_epochs = json_value(j, "multi_step_epochs", m.multi_step_epochs);
  m.learn_inner_lr = json_value(j, "learn_inner_lr", m.learn_inner_lr);
  m.anil = json_value(j, "anil", m.anil);
  m.clip_grad = json_value(j, "clip_grad", m.clip_grad);
  m.bf16 = json_value(j, "bf16", m.bf16);
  return m;
}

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

void MetaTrainOptions::validate() const {
  PM_CHECK(epochs >= 1 && steps_per_epoch >= 1, "meta-train: expected epochs and steps per epoch >= 1, got ", epochs,
           " and ", steps_per_epoch);
  PM_CHECK(meta_batch >= 1, "meta-train: expected a meta-batch of at least 1 task, got ", meta_batch);
  PM_CHECK(meta_lr > 0, "meta-train: expected a positive meta learning rate, got ", meta_lr);
  PM_CHECK(n_way >= 1 && k_shot >= 1 && t_query >= 1, "meta-train: expected n-way, k-shot, t >= 1, got ", n_way, ", ",
           k_shot, ", ", t_query);
  PM_CHECK(checkpoint_every >= 1, "meta-train: expected checkpoint_every >= 1, got ", checkpoint_every);
  maml.validate();
  augment.validate();
}

Json MetaTrainOptions::to_json() const {
  return Json{{"epochs", epochs},
              {"steps_per_epoch", steps_per_epoch},
              {"meta_batch", meta_batch},
              {"meta_lr", meta_lr},
              {"cosine", cosine},
              {"min_lr", min_lr},
              {"maml", maml_to_json(maml)},
              {"n_way", n_way},
              {"k_shot", k_shot},
              {"t_query", t_query},
              {"val_episodes", val_episodes},
              {"eval_steps", eval.steps},
              {"eval_lr", eval.lr},
              {"checkpoint_every", checkpoint_every},
              {"explode_ratio", explode_ratio},
              {"seed", seed},
              {"device", device},
              {"augment", augment.to_json()}};
}

MetaTrainOptions MetaTrainOptions::from_json(const Json& j) {
  MetaTrainOptions o;
  o.epochs = json_value(j, "epochs", o.epochs);
  o.steps_per_epoch = json_value(j, "steps_per_epoch", o.steps_per_epoch);
  o.meta_batch = json_value(j, "meta_batch", o.meta_batch);
  o.meta_lr = json_value(j, "meta_lr", o.meta_lr);
  o.cosine = json_value(j, "cosine", o.cosine);
  o.min_lr = json_value(j, "min_lr", o.min_lr);
  if (j.contains("maml")) o.maml = maml_from_json(j["maml"]);
  o.n_way = json_value(j, "n_way", o.n_way);
  o.k_shot = json_value(j, "k_shot", o.k_shot);
  o.t_query = json_value(j, "t_query", o.t_query);
  o.val_episodes = json_value(j, "val_episodes", o.val_episodes);
  o.eval.steps = json_value(j, "eval_steps", o.eval.steps);
  o.eval.lr = json_value(j, "eval_lr", o.eval.lr);
  o.checkpoint_every = json_value(j, "checkpoint_every", o.checkpoint_every);
  o.explode_ratio = json_value(j, "explode_ratio", o.explode_ratio);
  o.seed = json_value(j, "seed", o.seed);
  o.device = json_value(j, "device", o.device);
  if (j.contains("augment")) o.augment = AugmentOptions::from_json(j["augment"]);
  return o;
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
  for (int64_t i = group.rank(); i < n; i += group.world_size()) {
    const std::vector<Task> one{tasks[static_cast<size_t>(i)]};
    at::manual_seed(Rng::derive(opts.seed ^ 0x76616cULL, static_cast<uint64_t>(i)).next_u64());
    const EpisodeScores s =
        evaluate_episodes("maml", maml_predictor(theta, arch, opts.eval), one, num_classes, device, {"", false});
    const EpisodeScores u =
        evaluate_episodes("unadapted", maml_predictor(theta, arch, none), one, num_classes, device, {"", false});
    scores[0][i] = s.miou_fg.at(0);
    scores[1][i] = u.miou_fg.at(0);
    scores[2][i] = s.oacc.at(0);
  }
  std::vector<at::Tensor> buf{scores};
  group.all_reduce_sum(buf);
  const at::Tensor mean = buf[0].mean(1);
  return {mean[0].item<double>(), mean[1].item<double>(), mean[2].item<double>()};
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
  const std::vector<Task>& val_tasks = in.val_tasks;

  Params theta = init_pointnet(arch, opts.seed).to(device).clone_leaves(true);
  Params rates = init_inner_rates(theta, opts.maml);
  Adam adam(theta, AdamOptions{opts.meta_lr});
  Adam rate_adam(rates, AdamOptions{opts.meta_lr});
  int64_t step = 0;
  double best = -1, first_loss = -1;

  const std::string last_path = out_dir + "/last.ckpt", best_path = out_dir + "/best.ckpt";
  Json config = {{"meta_train", opts.to_json()},
                 {"arch", arch_to_json(arch)},
                 {"features", in.features},
                 {"protocol", in.protocol},
                 {"class_names", in.class_names}};
  if (resume && fs::exists(last_path)) {
    const Checkpoint ck = load_checkpoint(last_path);
    // The same run: every key of its config but the length of the run, how often it is saved and
    // where it runs.
    check_resumable(last_path, config, ck.config,
                    {"meta_train.epochs", "meta_train.checkpoint_every", "meta_train.device"});
    theta = ck.params().to(device).clone_leaves(true);
    adam = Adam(theta, AdamOptions{opts.meta_lr});
    adam.load_state(ck.groups.at("adam.m").to(device), ck.groups.at("adam.v").to(device), ck.state.at("adam_steps"));
    if (rates.size() > 0) {
      rates = ck.groups.at("lslr").to(device).clone_leaves(true);
      rate_adam = Adam(rates, AdamOptions{opts.meta_lr});
      rate_adam.load_state(ck.groups.at("lslr.m").to(device), ck.groups.at("lslr.v").to(device),
                           ck.state.at("adam_steps"));
    }
    step = ck.state.at("step").get<int64_t>();
    best = json_value(ck.state, "best_val_miou", -1.0);
    first_loss = json_value(ck.state, "first_loss", -1.0);
    if (root) log::info("meta-train: resuming {} at meta-step {}", last_path, step);
  }
  if (group.world_size() > 1) {
    // Every worker must resume from the same step (the same last.ckpt).
    std::vector<at::Tensor> s{at::full({2}, static_cast<double>(step), at::kDouble)};
    s[0][1] = static_cast<double>(step * step);
    group.all_reduce_sum(s);
    const double w = group.world_size(), mean = s[0][0].item<double>() / w;
    PM_CHECK(std::abs(s[0][1].item<double>() / w - mean * mean) < 0.5, "meta-train: the ", group.world_size(),
             " workers start from different meta-steps (this one: ", step, "); they must share the run folder ",
             out_dir);
  }
  std::optional<RunLog> runlog;
  if (root) {
    save_json(out_dir + "/config.json", config);
    runlog.emplace(out_dir, resume ? step : -1);
  }

  auto make_ckpt = [&](int64_t at_step) {
    Checkpoint ck;
    ck.arch = arch;
    ck.class_names = in.label_names;
    ck.features = in.features;
    ck.config = config;
    ck.state = {{"kind", "maml"},
                {"step", at_step},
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
  };
  auto save = [&](const std::string& path, int64_t at_step) {
    if (root) save_checkpoint(path, make_ckpt(at_step));
  };

  const int64_t total = static_cast<int64_t>(opts.epochs) * opts.steps_per_epoch;
  const int T = opts.meta_batch;
  MetaTrainResult result;
  result.last_path = last_path;
  result.best_path = best_path;
  const auto began = std::chrono::steady_clock::now();
  if (!root) ProgressBar::set_enabled(false);
  ProgressBar bar(total, group.world_size() > 1 ? fmt::format("meta-train ×{}", group.world_size()) : "meta-train",
                  "step");
  bar.advance(step);
  double ema = -1;
  while (step < total) {
    const int epoch = static_cast<int>(step / opts.steps_per_epoch);
    const auto t0 = std::chrono::steady_clock::now();
    // This worker's share of the meta-batch: tasks rank, rank+W, ... as rows of one flat buffer.
    // Every worker then sums all T rows in task order, so the sum (and Adam's step, which
    // amplifies rounding in near-zero components) is bit for bit the one of a single worker.
    const int W = group.world_size(), share = (T + W - 1) / W;
    at::Tensor rows, stat_rows = at::zeros({share, 3}, at::kDouble);
    for (int j = 0, i = group.rank(); i < T; ++j, i += W) {
      const uint64_t id = static_cast<uint64_t>(step) * static_cast<uint64_t>(T) + static_cast<uint64_t>(i);
      Rng task_rng = Rng::derive(opts.seed ^ 0x7472ULL, id);
      Task task = in.sample_train(task_rng);
      if (opts.augment.on) {
        augment_batch(task.support, in.feature_mode, opts.augment, task_rng);
        augment_batch(task.query, in.feature_mode, opts.augment, task_rng);
      }
      const std::vector<TaskTensors> one{to_tensors(task, device)};
      // Dropout draws from LibTorch's generator: seeded per task, so resume and any split are exact.
      at::manual_seed(Rng::derive(opts.seed ^ 0x64726fULL, id).next_u64());
      const MetaGradient g = meta_gradient(theta, rates, arch, opts.maml, one, epoch);
      std::vector<at::Tensor> parts;
      for (const auto& t : g.theta) parts.push_back(t.reshape({-1}));
      for (const auto& t : g.lslr) parts.push_back(t.reshape({-1}));
      const at::Tensor flat = at::cat(parts) / static_cast<double>(T);
      if (!rows.defined()) rows = at::zeros({share, flat.numel()}, flat.options());
      rows[j].copy_(flat);
      stat_rows[j][0] = g.query_loss / T;
      stat_rows[j][1] = g.support_loss / T;
      stat_rows[j][2] = g.query_acc / T;
    }
    const std::vector<at::Tensor> all_rows = group.all_gather(rows), all_stats = group.all_gather(stat_rows);
    at::Tensor flat_sum, stat_sum;
    for (int i = 0; i < T; ++i) {
      const at::Tensor r = all_rows[static_cast<size_t>(i % W)][i / W],
                       st = all_stats[static_cast<size_t>(i % W)][i / W];
      flat_sum = i == 0 ? r.clone() : flat_sum + r;
      stat_sum = i == 0 ? st.clone() : stat_sum + st;
    }
    const double query_loss = stat_sum[0].item<double>(), support_loss = stat_sum[1].item<double>(),
                 query_acc = stat_sum[2].item<double>();
    std::vector<at::Tensor> g_theta, g_rates;
    int64_t offset = 0;
    for (const auto& t : theta.tensors()) {
      g_theta.push_back(flat_sum.narrow(0, offset, t.numel()).view(t.sizes()));
      offset += t.numel();
    }
    for (const auto& t : rates.tensors()) {
      g_rates.push_back(flat_sum.narrow(0, offset, t.numel()).view(t.sizes()));
      offset += t.numel();
    }
    if (first_loss < 0) first_loss = query_loss;
    PM_CHECK(query_loss < opts.explode_ratio * std::max(first_loss, 1e-3), "meta-train: the query loss exploded to ",
             query_loss, " at meta-step ", step, " (first: ", first_loss, "); kept ", last_path,
             " from before; lower --meta-lr or set --clip-grad");
    const double gnorm = clip_grad_norm(g_theta, opts.maml.clip_grad);
    PM_CHECK(std::isfinite(gnorm), "meta-train: the meta-gradient is not finite at meta-step ", step, "; kept ",
             last_path);
    adam.set_lr(lr_at(opts, step));
    adam.step(theta, g_theta);
    if (rates.size() > 0) {
      rate_adam.set_lr(lr_at(opts, step));
      rate_adam.step(rates, g_rates);
    }
    ++step;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ema = ema < 0 ? query_loss : 0.95 * ema + 0.05 * query_loss;
    if (runlog) {
      runlog->write({{"step", step},
                     {"epoch", epoch},
                     {"query_loss", query_loss},
                     {"support_loss", support_loss},
                     {"query_acc", query_acc},
                     {"grad_norm", gnorm},
                     {"lr", adam.lr()},
                     {"seconds", secs}});
    }
    bar.advance(1, fmt::format("loss {:.3f} acc {:.1f}%", ema, 100 * query_acc));
    const bool epoch_end = step % opts.steps_per_epoch == 0;
    if (epoch_end && !val_tasks.empty()) {
      const auto v = validate_split(theta.detached(), arch, opts, val_tasks, static_cast<int>(in.class_names.size()),
                                    device, group);
      if (runlog) {
        runlog->write({{"step", step},
                       {"epoch", epoch + 1},
                       {"val_miou", v[0]},
                       {"val_miou_unadapted", v[1]},
                       {"val_oacc", v[2]}});
      }
      log::debug("epoch {}: val mIoU {:.3f} (unadapted {:.3f})", epoch + 1, v[0], v[1]);
      if (v[0] > best) {
        best = v[0];
        save(best_path, step);
      }
    }
    if (step % opts.checkpoint_every == 0 || epoch_end || step == total) save(last_path, step);
  }
  bar.finish();
  if (root && !fs::exists(best_path)) save(best_path, step);
  result.steps = step;
  result.best_val_miou = best;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return result;
}

}  // namespace pointmaml
