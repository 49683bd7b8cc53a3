#include "pointmaml/meta/maml.h"

#include <torch/csrc/autograd/autograd.h>

#include <algorithm>
#include <cmath>

#include "pointmaml/core/check.h"
#include "pointmaml/meta/side_by_side.h"

namespace pointmaml {
namespace {

double accuracy(const at::Tensor& logits, const at::Tensor& y) {
  const at::Tensor known = y.ge(0);  // kIgnoreLabel points are not scored
  const double n = known.sum().item<double>();
  return n > 0 ? logits.detach().argmax(-1).eq(y).logical_and(known).sum().item<double>() / n : 0.0;
}

// MAML++'s per-step loss weights: uniform at first, annealed towards the last step.
std::vector<double> step_weights(int steps, int epoch, int anneal_epochs) {
  std::vector<double> w(static_cast<size_t>(steps), 0.0);
  if (steps == 1 || epoch >= anneal_epochs) {
    w.back() = 1.0;
    return w;
  }
  const double base = 1.0 / steps, decay = base / anneal_epochs, floor = 0.03 / steps;
  for (int i = 0; i + 1 < steps; ++i) w[static_cast<size_t>(i)] = std::max(base - epoch * decay, floor);
  w.back() = std::min(base + epoch * (steps - 1) * decay, 1.0 - (steps - 1) * floor);
  return w;
}

}  // namespace

const Fields<MamlOptions>& MamlOptions::fields() {
  using M = MamlOptions;
  static const Fields<M> f =
      Fields<M>("maml")
          .add("inner_steps", &M::inner_steps, "inner SGD steps s in meta-training", Range::at_least(1))
          .add("inner_lr", &M::inner_lr, "inner learning rate beta", Range::at_least(0))
          .add("first_order", &M::first_order, "first-order MAML")
          .add("second_order_steps", &M::second_order_steps,
               "differentiate only the last k inner steps to second order (memory budget; 0: all)", Range::at_least(0))
          .add("first_order_epochs", &M::first_order_epochs, "first order for the first epochs, then second order",
               Range::at_least(0))
          .add("multi_step_loss", &M::multi_step_loss, "MAML++ multi-step query loss")
          .add("multi_step_epochs", &M::multi_step_epochs, "epochs over which the multi-step weights anneal",
               Range::at_least(1))
          .add("learn_inner_lr", &M::learn_inner_lr, "learn per-layer per-step inner rates (MAML++ LSLR)")
          .flag("lslr")
          .add("anil", &M::anil, "adapt only the head in the inner loop (ANIL)")
          .add("clip_grad", &M::clip_grad, "max meta-gradient norm (0: off)", Range::at_least(0))
          .add("side_by_side", &M::side_by_side,
               "run the meta-batch's tasks side by side on the CPU's threads, one thread each (faster; up to "
               "min(threads, tasks) tasks' graphs in memory at once)")
          .add("bf16", &M::bf16,
               "mixed precision: the segmentation head's GEMMs in bfloat16 (1.2-1.3x per meta-step on AVX-512 BF16 "
               "CPUs)");
  return f;
}

std::vector<int64_t> adapted_indices(const Params& theta, const MamlOptions& opts) {
  std::vector<int64_t> idx;
  const auto head = head_param_names();
  for (int64_t i = 0; i < theta.size(); ++i) {
    const auto& name = theta.names()[static_cast<size_t>(i)];
    if (!opts.anil || std::find(head.begin(), head.end(), name) != head.end()) idx.push_back(i);
  }
  return idx;
}

Params init_inner_rates(const Params& theta, const MamlOptions& opts) {
  Params rates;
  if (!opts.learn_inner_lr) return rates;
  for (int64_t i : adapted_indices(theta, opts)) {
    rates.add(theta.names()[static_cast<size_t>(i)],
              at::full({opts.inner_steps}, opts.inner_lr, theta.tensors()[static_cast<size_t>(i)].options())
                  .detach()
                  .set_requires_grad(true));
  }
  return rates;
}

Params inner_loop(const Params& theta, const Params& rates, const PointNetOptions& arch, const MamlOptions& opts,
                  const Batch& support, int steps, InnerGraph graph, InnerDropout dropout,
                  std::vector<Params>* per_step, double* first_loss, const c10::optional<at::Generator>& generator) {
  const bool create_graph = graph == InnerGraph::kKeep;
  const std::vector<int64_t> idx = adapted_indices(theta, opts);
  std::vector<at::Tensor> fast = theta.tensors();
  for (int s = 0; s < steps; ++s) {
    const Params phi = theta.with_tensors(fast);
    ForwardOptions f;
    f.train = dropout == InnerDropout::kOn;
    f.bf16 = opts.bf16;
    f.generator = generator;
    const at::Tensor loss = segmentation_loss(forward(phi, arch, support.x, f), support.y, support.class_weight);
    if (s == 0 && first_loss != nullptr) *first_loss = loss.item<double>();
    PM_CHECK(std::isfinite(loss.item<double>()), "inner loop: the support loss is not finite at step ", s,
             "; lower the inner learning rate (--inner-lr)");
    const bool second = create_graph && (opts.second_order_steps == 0 || s >= steps - opts.second_order_steps);
    std::vector<at::Tensor> inputs;
    inputs.reserve(idx.size());
    for (int64_t i : idx) inputs.push_back(fast[static_cast<size_t>(i)]);
    const auto grads = torch::autograd::grad({loss}, inputs, {}, second, second, /*allow_unused=*/true);
    for (size_t k = 0; k < idx.size(); ++k) {
      if (!grads[k].defined()) continue;
      const at::Tensor g = second ? grads[k] : grads[k].detach();
      at::Tensor& w = fast[static_cast<size_t>(idx[k])];
      if (rates.size() > 0) {
        const at::Tensor& r = rates.tensors()[k];
        w = w - r.select(0, std::min<int64_t>(s, r.size(0) - 1)) * g;
      } else {
        w = w - opts.inner_lr * g;
      }
    }
    if (per_step != nullptr) per_step->push_back(theta.with_tensors(fast));
  }
  return theta.with_tensors(std::move(fast));
}

namespace {

// One task's part of the meta-gradient: ∂/∂(θ, rates) of `scale` × its query loss, with its
// losses and accuracy (not scaled).
MetaGradient task_gradient(const Params& theta, const Params& rates, const PointNetOptions& arch,
                           const MamlOptions& opts, const TaskTensors& task, int epoch, double scale) {
  const bool first_order = opts.first_order || epoch < opts.first_order_epochs;
  std::vector<at::Tensor> wrt = theta.tensors();
  for (const auto& r : rates.tensors()) wrt.push_back(r);
  const std::vector<double> weights =
      opts.multi_step_loss ? step_weights(opts.inner_steps, epoch, opts.multi_step_epochs) : std::vector<double>{1.0};
  const c10::optional<at::Generator> generator = task_dropout_generator(task.dropout_seed, task.support.x.device());
  std::vector<Params> steps;
  MetaGradient out;
  const Params phi = inner_loop(theta, rates, arch, opts, task.support, opts.inner_steps,
                                first_order ? InnerGraph::kDetach : InnerGraph::kKeep, InnerDropout::kOn,
                                opts.multi_step_loss ? &steps : nullptr, &out.support_loss, generator);
  ForwardOptions f;
  f.train = true;
  f.bf16 = opts.bf16;
  f.generator = generator;
  at::Tensor qloss;
  at::Tensor final_logits;
  if (opts.multi_step_loss) {
    for (size_t j = 0; j < steps.size(); ++j) {
      if (weights[j] == 0) continue;
      const ForwardResult r = forward(steps[j], arch, task.query.x, f);
      const at::Tensor l = segmentation_loss(r, task.query.y) * weights[j];
      qloss = qloss.defined() ? qloss + l : l;
      if (j + 1 == steps.size()) final_logits = r.logits;
    }
  } else {
    const ForwardResult r = forward(phi, arch, task.query.x, f);
    qloss = segmentation_loss(r, task.query.y);
    final_logits = r.logits;
  }
  out.query_loss = qloss.item<double>();
  PM_CHECK(std::isfinite(out.query_loss), "meta-step: the query loss is not finite (", out.query_loss,
           "); lower --meta-lr or --inner-lr, or enable --clip-grad");
  const auto grads = torch::autograd::grad({qloss * scale}, wrt, {}, false, false, /*allow_unused=*/true);
  for (size_t k = 0; k < wrt.size(); ++k) {
    at::Tensor g = grads[k].defined() ? grads[k] : at::zeros_like(wrt[k]);
    (k < theta.tensors().size() ? out.theta : out.lslr).push_back(std::move(g));
  }
  out.query_acc = accuracy(final_logits, task.query.y);
  return out;
}

// Tasks run side by side (meta/side_by_side.h) when each has its own dropout stream, so that the
// masks do not depend on which thread draws first, and all are on the CPU.
bool seeded_on_cpu(const std::vector<TaskTensors>& tasks) {
  for (const auto& t : tasks)
    if (!t.dropout_seed || !t.support.x.device().is_cpu() || !t.query.x.device().is_cpu()) return false;
  return true;
}

}  // namespace

std::vector<MetaGradient> task_gradients(const Params& theta, const Params& rates, const PointNetOptions& arch,
                                         const MamlOptions& opts, const std::vector<TaskTensors>& tasks, int epoch,
                                         double scale) {
  opts.validate();
  std::vector<MetaGradient> out(tasks.size());
  auto one = [&](int64_t i) {
    out[static_cast<size_t>(i)] = task_gradient(theta, rates, arch, opts, tasks[static_cast<size_t>(i)], epoch, scale);
  };
  run_tasks(static_cast<int64_t>(tasks.size()), one, opts.side_by_side && seeded_on_cpu(tasks));
  return out;
}

MetaGradient meta_gradient(const Params& theta, const Params& rates, const PointNetOptions& arch,
                           const MamlOptions& opts, const std::vector<TaskTensors>& tasks, int epoch) {
  PM_CHECK(!tasks.empty(), "meta_gradient: expected at least one task, got none");
  const double n = static_cast<double>(tasks.size());
  const std::vector<MetaGradient> parts = task_gradients(theta, rates, arch, opts, tasks, epoch, 1.0 / n);
  MetaGradient out;
  for (const MetaGradient& g : parts) {  // in task order: the same sum however the tasks ran
    for (size_t k = 0; k < g.theta.size(); ++k) {
      if (out.theta.size() <= k)
        out.theta.push_back(g.theta[k]);
      else
        out.theta[k] = out.theta[k] + g.theta[k];
    }
    for (size_t k = 0; k < g.lslr.size(); ++k) {
      if (out.lslr.size() <= k)
        out.lslr.push_back(g.lslr[k]);
      else
        out.lslr[k] = out.lslr[k] + g.lslr[k];
    }
    out.query_loss += g.query_loss / n;
    out.support_loss += g.support_loss / n;
    out.query_acc += g.query_acc / n;
  }
  return out;
}

}  // namespace pointmaml
