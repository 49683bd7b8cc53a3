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
#include "pointmaml/meta/run_log.h"
#include "pointmaml/model/device.h"
#include "pointmaml/model/optimizer.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

// Blocks [ids] as tensors with mapped labels.
// The blocks `ids` as tensors on `device`, augmented when `augment` is given.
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
    for (int64_t j = 0; j < p; ++j) yd[i * p + j] = map.empty() ? l[j] : map[l[j]];
  }
  if (augment != nullptr) augment_blocks(xd, yd, n, static_cast<int>(p), b.features, *augment, *rng);
  return {x.to(device), y.to(device)};
}

}  // namespace

void TrainOptions::validate() const {
  PM_CHECK(epochs >= 1, "train: expected epochs >= 1, got ", epochs);
  PM_CHECK(batch >= 2, "train: expected a batch of at least 2 blocks (batch norm), got ", batch);
  PM_CHECK(lr > 0, "train: expected a positive learning rate, got ", lr);
  PM_CHECK(decay_epochs >= 1, "train: expected decay_epochs >= 1, got ", decay_epochs);
  augment.validate();
}

Json TrainOptions::to_json() const {
  return Json{{"epochs", epochs},
              {"batch", batch},
              {"lr", lr},
              {"decay_rate", decay_rate},
              {"decay_epochs", decay_epochs},
              {"steps_per_epoch", steps_per_epoch},
              {"checkpoint_every", checkpoint_every},
              {"val_blocks", val_blocks},
              {"seed", seed},
              {"device", device},
              {"augment", augment.to_json()}};
}

TrainOptions TrainOptions::from_json(const Json& j) {
  TrainOptions o;
  o.epochs = json_value(j, "epochs", o.epochs);
  o.batch = json_value(j, "batch", o.batch);
  o.lr = json_value(j, "lr", o.lr);
  o.decay_rate = json_value(j, "decay_rate", o.decay_rate);
  o.decay_epochs = json_value(j, "decay_epochs", o.decay_epochs);
  o.steps_per_epoch = json_value(j, "steps_per_epoch", o.steps_per_epoch);
  o.checkpoint_every = json_value(j, "checkpoint_every", o.checkpoint_every);
  o.val_blocks = json_value(j, "val_blocks", o.val_blocks);
  o.seed = json_value(j, "seed", o.seed);
  o.device = json_value(j, "device", o.device);
  if (j.contains("augment")) o.augment = AugmentOptions::from_json(j["augment"]);
  return o;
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
  for (size_t i = 0; i < blocks.label.size(); ++i) cm.add(pd[i], map.empty() ? blocks.label[i] : map[blocks.label[i]]);
  return cm;
}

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
  Params theta = init_pointnet(arch, opts.seed).to(device).clone_leaves(true);
  Params running = init_running_stats(theta, arch).to(device);
  Adam adam(theta, AdamOptions{opts.lr});
  int64_t step = 0;
  double best = -1;
  const int64_t n = in.train->size();
  const int64_t per_epoch = opts.steps_per_epoch > 0 ? opts.steps_per_epoch : std::max<int64_t>(1, n / opts.batch);
  const Json config = {
      {"train", opts.to_json()}, {"arch", arch_to_json(arch)}, {"features", in.features}, {"label_map", in.label_map}};
  if (resume && fs::exists(last_path)) {
    const Checkpoint ck = load_checkpoint(last_path);
    check_resumable(last_path, config, ck.config, {"train.epochs", "train.checkpoint_every", "train.device"});
    theta = ck.params().to(device).clone_leaves(true);
    running = ck.groups.at("running").to(device);
    adam = Adam(theta, AdamOptions{opts.lr});
    adam.load_state(ck.groups.at("adam.m").to(device), ck.groups.at("adam.v").to(device), ck.state.at("adam_steps"));
    step = ck.state.at("step");
    best = json_value(ck.state, "best_val_miou", -1.0);
    log::info("train: resuming {} at step {}", last_path, step);
  }
  save_json(out_dir + "/config.json", config);
  RunLog runlog(out_dir, resume ? step : -1);
  auto make_ckpt = [&]() {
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
  };
  const int64_t total = per_epoch * opts.epochs;
  const auto began = std::chrono::steady_clock::now();
  ProgressBar bar(total, "train", "step");
  bar.advance(step);
  double ema = -1;
  while (step < total) {
    const auto t_step = std::chrono::steady_clock::now();
    const int64_t epoch = step / per_epoch;
    // The order of an epoch depends only on (seed, epoch): resuming mid-epoch continues it.
    Rng order = Rng::derive(opts.seed, static_cast<uint64_t>(epoch));
    std::vector<int64_t> perm(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) perm[static_cast<size_t>(i)] = i;
    order.shuffle(perm);
    const int64_t in_epoch = step % per_epoch;
    std::vector<int64_t> ids;
    for (int64_t k = 0; k < opts.batch; ++k) ids.push_back(perm[static_cast<size_t>((in_epoch * opts.batch + k) % n)]);
    at::manual_seed(opts.seed * 1000003ULL + static_cast<uint64_t>(step));
    Rng augment_rng = Rng::derive(opts.seed ^ 0x617567ULL, static_cast<uint64_t>(step));
    const auto xy =
        gather(*in.train, ids, in.label_map, device, opts.augment.on ? &opts.augment : nullptr, &augment_rng);
    ForwardOptions f;
    f.train = true;
    f.running = &running;
    f.update_running = true;
    const at::Tensor loss = segmentation_loss(forward(theta, arch, xy.first, f), xy.second);
    const double l = loss.item<double>();
    PM_CHECK(std::isfinite(l), "train: the loss is not finite at step ", step, "; kept ", last_path, "; lower --lr");
    auto grads = torch::autograd::grad({loss}, theta.tensors(), {}, false, false, true);
    adam.set_lr(opts.lr * std::pow(opts.decay_rate, static_cast<double>(epoch / opts.decay_epochs)));
    adam.step(theta, grads);
    ++step;
    ema = ema < 0 ? l : 0.95 * ema + 0.05 * l;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_step).count();
    runlog.write({{"step", step}, {"epoch", epoch}, {"loss", l}, {"lr", adam.lr()}, {"seconds", secs}});
    bar.advance(1, fmt::format("loss {:.3f}", ema));
    const bool epoch_end = step % per_epoch == 0;
    if (epoch_end && in.val != nullptr && in.val->size() > 0) {
      const Checkpoint now = make_ckpt();
      BlockSet val = *in.val;
      if (opts.val_blocks > 0 && val.size() > opts.val_blocks) {
        val.data.resize(static_cast<size_t>(opts.val_blocks) * val.points * kFeatureDim);
        val.label.resize(static_cast<size_t>(opts.val_blocks) * val.points);
      }
      const ConfusionMatrix cm = score_blocks(predict_blocks(now, val, device), val, in.label_map, arch.classes);
      runlog.write({{"step", step}, {"epoch", epoch + 1}, {"val_miou", cm.miou()}, {"val_oacc", cm.oacc()}});
      if (cm.miou() > best) {
        best = cm.miou();
        save_checkpoint(best_path, make_ckpt());
      }
    }
    if (step % opts.checkpoint_every == 0 || epoch_end || step == total) save_checkpoint(last_path, make_ckpt());
  }
  bar.finish();
  if (!fs::exists(best_path)) save_checkpoint(best_path, make_ckpt());
  TrainResult r;
  r.best_path = best_path;
  r.last_path = last_path;
  r.best_val_miou = best;
  r.steps = step;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return r;
}

}  // namespace pointmaml
