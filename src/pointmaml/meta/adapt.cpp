#include "pointmaml/meta/adapt.h"

#include <ATen/core/grad_mode.h>
#include <torch/csrc/autograd/autograd.h>

#include "pointmaml/core/check.h"
#include "pointmaml/meta/maml.h"
#include "pointmaml/meta/side_by_side.h"
#include "pointmaml/model/optimizer.h"

namespace pointmaml {

AdaptOptimizer parse_adapt_optimizer(const std::string& name) {
  if (name == "sgd") return AdaptOptimizer::kSgd;
  if (name == "adam") return AdaptOptimizer::kAdam;
  fail(cat("adapt optimizer: expected sgd or adam, got '", name, "'"));
}

const Fields<AdaptOptions>& AdaptOptions::fields() {
  using A = AdaptOptions;
  static const Fields<A> f =
      Fields<A>("adapt")
          .add("steps", &A::steps, "adaptation steps", Range::at_least(0))
          .add("lr", &A::lr, "adaptation learning rate (SGD's beta or Adam's alpha)", Range::at_least(0))
          .choice("optimizer", &A::optimizer, {{"sgd", AdaptOptimizer::kSgd}, {"adam", AdaptOptimizer::kAdam}},
                  "adaptation optimizer")
          .add("head_only", &A::head_only, "adapt only the classifier head")
          .add("dropout", &A::dropout, "dropout during the adaptation steps (as in meta-training)")
          .add("balance", &A::balance, "class-balanced loss: each label of the support weighs the same");
  return f;
}

at::Tensor balanced_class_weights(const at::Tensor& labels, int classes) {
  const at::Tensor flat = labels.reshape({-1}).cpu();
  const at::Tensor counts =
      at::bincount(flat.masked_select(flat.ge(0)), {}, classes).to(at::kFloat);  // not kIgnoreLabel
  const at::Tensor present = counts > 0;
  // Inverse frequency over the labels present (mean weight 1 per labelled point), 0 for the absent.
  at::Tensor w =
      at::where(present, counts.sum() / (present.sum().to(at::kFloat) * counts.clamp_min(1)), at::zeros_like(counts));
  return w.to(labels.device());
}

Params adapt(const Params& theta, const PointNetOptions& arch, const Batch& support, const AdaptOptions& opts) {
  PM_CHECK(opts.steps >= 0, "adapt: expected steps >= 0, got ", opts.steps);
  PM_CHECK(support.blocks() > 0, "adapt: expected at least one support block, got none");
  const int64_t labels = support.y.max().item<int64_t>() + 1;
  PM_CHECK(labels <= arch.classes, "adapt: the support has labels up to ", labels - 1, " but the model predicts ",
           arch.classes, " classes; train a model with more ways or use --n-way ", arch.classes - 1);
  at::AutoGradMode enable(true);
  Params leaves = theta.clone_leaves();
  if (opts.steps == 0) return leaves.detached();
  Batch s_batch = support;
  if (opts.balance && !s_batch.class_weight.defined())
    s_batch.class_weight = balanced_class_weights(support.y, arch.classes);
  const c10::optional<at::Generator> generator = task_dropout_generator(opts.dropout_seed, support.x.device());
  if (opts.optimizer == AdaptOptimizer::kSgd) {
    MamlOptions m;
    m.inner_lr = opts.lr;
    m.anil = opts.head_only;
    const Params none;
    const Params phi = inner_loop(leaves, opts.rates != nullptr ? *opts.rates : none, arch, m, s_batch, opts.steps,
                                  InnerGraph::kDetach, opts.dropout ? InnerDropout::kOn : InnerDropout::kOff, nullptr,
                                  nullptr, generator);
    return phi.detached();
  }
  MamlOptions sel;
  sel.anil = opts.head_only;
  const std::vector<int64_t> idx = adapted_indices(leaves, sel);
  Adam adam(leaves, AdamOptions{opts.lr});
  for (int s = 0; s < opts.steps; ++s) {
    ForwardOptions f;
    f.train = opts.dropout;
    f.generator = generator;
    const at::Tensor loss = segmentation_loss(forward(leaves, arch, support.x, f), s_batch.y, s_batch.class_weight);
    std::vector<at::Tensor> inputs;
    for (int64_t i : idx) inputs.push_back(leaves.tensors()[static_cast<size_t>(i)]);
    const auto g = torch::autograd::grad({loss}, inputs, {}, false, false, true);
    std::vector<at::Tensor> grads(static_cast<size_t>(leaves.size()));
    for (size_t k = 0; k < idx.size(); ++k) grads[static_cast<size_t>(idx[k])] = g[k];
    adam.step(leaves, grads);
  }
  return leaves.detached();
}

at::Tensor predict_logits(const Params& params, const PointNetOptions& arch, const at::Tensor& x, const Params* running,
                          int64_t batch) {
  at::NoGradGuard no_grad;
  ForwardOptions f;
  Params run;
  if (running != nullptr && running->size() > 0) {
    run = *running;
    f.running = &run;
    f.use_running_stats = true;
  }
  const int64_t b = x.size(0);
  if (batch <= 0 || batch >= b) return forward(params, arch, x, f).logits;
  std::vector<at::Tensor> parts;
  for (int64_t s = 0; s < b; s += batch)
    parts.push_back(forward(params, arch, x.narrow(0, s, std::min(batch, b - s)), f).logits);
  return at::cat(parts, 0);
}

Params replace_head(const Params& params, PointNetOptions& arch, int classes, uint64_t seed) {
  PointNetOptions fresh = arch;
  fresh.classes = classes;
  const Params init = init_pointnet(fresh, seed);
  std::vector<at::Tensor> t;
  for (const auto& name : init.names()) {
    const bool head = name.rfind("head.", 0) == 0;
    t.push_back(head ? init[name].to(params[name].device()) : params[name]);
  }
  arch = fresh;
  return init.with_tensors(std::move(t));
}

}  // namespace pointmaml
