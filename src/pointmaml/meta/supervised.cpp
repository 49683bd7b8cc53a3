#include "pointmaml/meta/supervised.h"

#include <ATen/core/grad_mode.h>
#include <fmt/format.h>
#include <torch/csrc/autograd/autograd.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/task.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/model/device.h"
#include "pointmaml/model/optimizer.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

// A block label through the label map: padding and unlabelled points (and classes the map
// ignores) → kIgnoreLabel.
int64_t mapped_label(uint8_t l, const std::vector<int>& map) {
  if (l == kPadLabel || l == kUnlabeled) return kIgnoreLabel;
  if (map.empty()) return l;
  PM_CHECK(l < map.size(), "train: expected block labels below ", map.size(), " (the label map), got ", int(l));
  return map[l];
}

// The blocks `ids` as tensors on `device` with mapped labels, augmented when `augment` is given.
std::pair<at::Tensor, at::Tensor> gather(const BlockSet& b, const std::vector<int64_t>& ids,
                                         const std::vector<int>& map, const at::Device& device,
                                         const AugmentOptions* augment = nullptr, Rng* rng = nullptr) {
  const int64_t p = b.points, n = static_cast<int64_t>(ids.size());
  at::Tensor x = at::empty({n, p, kFeatureDim}, at::kFloat);
  at::Tensor y = at::empty({n, p}, at::kLong);
  float* xd = x.data_ptr<float>();
  int64_t* yd = y.data_ptr<int64_t>();
  for (int64_t i = 0; i < n; ++i) {
    std::copy_n(b.block_data(ids[static_cast<size_t>(i)]), p * kFeatureDim, xd + i * p * kFeatureDim);
    const uint8_t* l = b.block_label(ids[static_cast<size_t>(i)]);
    for (int64_t j = 0; j < p; ++j) yd[i * p + j] = mapped_label(l[j], map);
  }
  if (augment != nullptr) augment_blocks(xd, yd, n, static_cast<int>(p), b.features, *augment, *rng);
  return {x.to(device), y.to(device)};
}

}  // namespace

const Fields<TrainOptions>& TrainOptions::fields() {
  using T = TrainOptions;
  static const Fields<T> f =
      Fields<T>("train")
          .add("epochs", &T::epochs, "supervised epochs", Range::at_least(1))
          .add("batch", &T::batch, "supervised batch (blocks; batch norm needs 2)", Range::at_least(2))
          .add("lr", &T::lr, "supervised learning rate (Adam)", Range::above(0))
          .add("decay_rate", &T::decay_rate, "step decay: lr * decay_rate^(epoch / decay_epochs)", Range::above(0))
          .add("decay_epochs", &T::decay_epochs, "epochs between learning-rate decays", Range::at_least(1))
          .add("steps_per_epoch", &T::steps_per_epoch, "supervised steps per epoch (0: one pass)", Range::at_least(0))
          .add("checkpoint_every", &T::checkpoint_every, "supervised steps between checkpoints", Range::at_least(1))
          .add("val_blocks", &T::val_blocks, "validation blocks scored each epoch (0: all)", Range::at_least(0))
          .flag("max-val-blocks")
          .add("seed", &T::seed, "seed of every random choice")
          .no_flag()  // the preset's seed
          .add("device", &T::device, "auto, cpu, cuda or cuda:<i>")
          .no_flag()
          .group("augment", &T::augment, AugmentOptions::fields(), "augment-");
  return f;
}

at::Tensor predict_blocks(const Checkpoint& ck, const BlockSet& blocks, const at::Device& device, int64_t batch) {
  at::NoGradGuard no_grad;
  const Params p = ck.params().to(device);
  Params running;
  if (ck.groups.count("running") != 0) running = ck.groups.at("running").to(device);
  ForwardOptions f;
  if (running.size() > 0) {
    f.running = &running;
    f.use_running_stats = true;
  }
  std::vector<at::Tensor> out;
  for (int64_t s = 0; s < blocks.size(); s += batch) {
    std::vector<int64_t> ids;
    for (int64_t i = s; i < std::min(blocks.size(), s + batch); ++i) ids.push_back(i);
    const auto xy = gather(blocks, ids, {}, device);
    out.push_back(forward(p, ck.arch, xy.first, f).logits.argmax(-1).cpu());
  }
  return out.empty() ? at::empty({0, blocks.points}, at::kLong) : at::cat(out, 0);
}

ConfusionMatrix score_blocks(const at::Tensor& pred, const BlockSet& blocks, const std::vector<int>& map, int classes) {
  ConfusionMatrix cm(classes);
  const at::Tensor p = pred.contiguous();
  const int64_t* pd = p.data_ptr<int64_t>();
  for (size_t i = 0; i < blocks.label.size(); ++i) {
    const int64_t gt = mapped_label(blocks.label[i], map);
    if (gt != kIgnoreLabel) cm.add(pd[i], gt);
  }
  return cm;
}

namespace {

// What a supervised run carries from step to step, and what last.ckpt keeps of it.
struct TrainState {
  Params theta, running;
  Adam adam;
  int64_t step = 0;
  double best = -1;

  TrainState(const PointNetOptions& arch, const TrainOptions& opts, const at::Device& device)
      : theta(init_pointnet(arch, opts.seed).to(device).clone_leaves()),
        running(init_running_stats(theta, arch).to(device)),
        adam(theta, AdamOptions{opts.lr}) {}

  // Continues from last.ckpt; Error unless it is the same run.
  void resume(const std::string& last_path, const Json& config, const TrainOptions& opts, const at::Device& device) {
    const Checkpoint ck = load_checkpoint(last_path);
    check_resumable(last_path, config, ck.config, {"train.epochs", "train.checkpoint_every", "train.device"});
    theta = ck.params().to(device).clone_leaves();
    running = ck.groups.at("running").to(device);
    adam = Adam(theta, AdamOptions{opts.lr});
    adam.load_state(ck.groups.at("adam.m").to(device), ck.groups.at("adam.v").to(device), ck.state.at("adam_steps"));
    step = ck.state.at("step");
    best = json_value(ck.state, "best_val_miou", -1.0);
  }

  Checkpoint checkpoint(const PointNetOptions& arch, const TrainInput& in, const Json& config) const {
    Checkpoint ck;
    ck.arch = arch;
    ck.class_names = in.class_names;
    ck.features = in.features;
    ck.config = config;
    ck.state = {{"kind", "supervised"}, {"step", step}, {"best_val_miou", best}, {"adam_steps", adam.steps()}};
    ck.groups["params"] = theta.detached();
    ck.groups["running"] = running;
    ck.groups["adam.m"] = adam.m();
    ck.groups["adam.v"] = adam.v();
    return ck;
  }
};

// The blocks of step `step`: the order of an epoch depends only on (seed, epoch), so resuming
// mid-epoch continues it.
std::vector<int64_t> batch_ids(const TrainOptions& opts, int64_t step, int64_t per_epoch, int64_t n) {
  const int64_t epoch = step / per_epoch;
  Rng order = Rng::derive(opts.seed, static_cast<uint64_t>(epoch));
  std::vector<int64_t> perm(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) perm[static_cast<size_t>(i)] = i;
  order.shuffle(perm);
  const int64_t in_epoch = step % per_epoch;
  std::vector<int64_t> ids;
  for (int64_t k = 0; k < opts.batch; ++k) ids.push_back(perm[static_cast<size_t>((in_epoch * opts.batch + k) % n)]);
  return ids;
}

// One Adam step on a batch of training blocks; returns the loss.
double train_step(TrainState& st, const TrainInput& in, const PointNetOptions& arch, const TrainOptions& opts,
                  int64_t per_epoch, const at::Device& device, const std::string& last_path) {
  const int64_t epoch = st.step / per_epoch;
  const std::vector<int64_t> ids = batch_ids(opts, st.step, per_epoch, in.train->size());
  at::manual_seed(opts.seed * 1000003ULL + static_cast<uint64_t>(st.step));
  Rng augment_rng = Rng::derive(opts.seed ^ 0x617567ULL, static_cast<uint64_t>(st.step));
  const auto xy = gather(*in.train, ids, in.label_map, device, opts.augment.on ? &opts.augment : nullptr, &augment_rng);
  ForwardOptions f;
  f.train = true;
  f.running = &st.running;
  f.update_running = true;
  const at::Tensor loss = segmentation_loss(forward(st.theta, arch, xy.first, f), xy.second);
  const double l = loss.item<double>();
  PM_CHECK(std::isfinite(l), "train: the loss is not finite at step ", st.step, "; kept ", last_path, "; lower --lr");
  auto grads = torch::autograd::grad({loss}, st.theta.tensors(), {}, false, false, true);
  st.adam.set_lr(opts.lr * std::pow(opts.decay_rate, static_cast<double>(epoch / opts.decay_epochs)));
  st.adam.step(st.theta, grads);
  ++st.step;
  return l;
}

// mIoU and oAcc of `now` on (the first val_blocks of) the validation blocks.
ConfusionMatrix validation_scores(const Checkpoint& now, const TrainInput& in, const TrainOptions& opts,
                                  const at::Device& device) {
  BlockSet val = *in.val;
  if (opts.val_blocks > 0 && val.size() > opts.val_blocks) {
    val.data.resize(static_cast<size_t>(opts.val_blocks) * val.points * kFeatureDim);
    val.label.resize(static_cast<size_t>(opts.val_blocks) * val.points);
  }
  return score_blocks(predict_blocks(now, val, device), val, in.label_map, now.arch.classes);
}

}  // namespace

TrainResult train_supervised(const TrainInput& in, PointNetOptions arch, const TrainOptions& opts,
                             const std::string& out_dir, RunStart start) {
  const bool resume = start == RunStart::kResume;
  opts.validate();
  PM_CHECK(in.train != nullptr && in.train->size() >= 2, "train: expected at least 2 training blocks, got ",
           in.train == nullptr ? 0 : in.train->size());
  ensure_directory(out_dir);
  const at::Device device = parse_device(opts.device);
  arch.classes = static_cast<int>(in.class_names.size());
  const std::string last_path = out_dir + "/last.ckpt", best_path = out_dir + "/best.ckpt";
  const int64_t n = in.train->size();
  const int64_t per_epoch = opts.steps_per_epoch > 0 ? opts.steps_per_epoch : std::max<int64_t>(1, n / opts.batch);
  const Json config = {
      {"train", opts.to_json()}, {"arch", arch_to_json(arch)}, {"features", in.features}, {"label_map", in.label_map}};
  TrainState st(arch, opts, device);
  if (resume && fs::exists(last_path)) {
    st.resume(last_path, config, opts, device);
    log::info("train: resuming {} at step {}", last_path, st.step);
  }
  save_json(out_dir + "/config.json", config);
  RunLog runlog(out_dir, resume ? st.step : -1);
  auto save = [&](const std::string& path) { save_checkpoint(path, st.checkpoint(arch, in, config)); };

  const int64_t total = per_epoch * opts.epochs;
  const auto began = std::chrono::steady_clock::now();
  ProgressBar bar(total, "train", "step");
  bar.advance(st.step);
  double ema = -1;
  while (st.step < total) {
    const auto t_step = std::chrono::steady_clock::now();
    const int64_t epoch = st.step / per_epoch;
    const double l = train_step(st, in, arch, opts, per_epoch, device, last_path);
    ema = ema < 0 ? l : 0.95 * ema + 0.05 * l;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_step).count();
    runlog.write({{"step", st.step}, {"epoch", epoch}, {"loss", l}, {"lr", st.adam.lr()}, {"seconds", secs}});
    bar.advance(1, fmt::format("loss {:.3f}", ema));
    const bool epoch_end = st.step % per_epoch == 0;
    if (epoch_end && in.val != nullptr && in.val->size() > 0) {
      const ConfusionMatrix cm = validation_scores(st.checkpoint(arch, in, config), in, opts, device);
      runlog.write({{"step", st.step}, {"epoch", epoch + 1}, {"val_miou", cm.miou()}, {"val_oacc", cm.oacc()}});
      if (cm.miou() > st.best) {
        st.best = cm.miou();
        save(best_path);
      }
    }
    if (st.step % opts.checkpoint_every == 0 || epoch_end || st.step == total) save(last_path);
  }
  bar.finish();
  if (!fs::exists(best_path)) save(best_path);
  TrainResult r;
  r.best_path = best_path;
  r.last_path = last_path;
  r.best_val_miou = st.best;
  r.steps = st.step;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return r;
}

}  // namespace pointmaml
