#pragma once
// MAML on the functional PointNet: the paper's Algorithm 2 and equations 1–7.
// A meta-batch of tasks (the paper's "collaborative network"): for each task φ = θ, s inner SGD
// steps φ ← φ − β∇L_S(φ), the query loss L_Q(φ'); θ ← Adam(θ, ∇θ (1/n) Σ L_Qᵢ(φ'ᵢ)).
#include <string>
#include <vector>

#include "pointmaml/core/fields.h"
#include "pointmaml/meta/task_tensors.h"
#include "pointmaml/model/params.h"
#include "pointmaml/model/pointnet.h"

namespace pointmaml {

struct MamlOptions {
  int inner_steps = 1;       // s: inner SGD steps per task in meta-training
  double inner_lr = 0.01;    // β
  bool first_order = false;  // FOMAML: no gradient through the inner gradients
  /// Memory budget for many inner steps: only the last k steps are differentiated to second
  /// order (the earlier ones first order), so memory grows with k, not with inner_steps. 0: all.
  int second_order_steps = 0;
  int first_order_epochs = 0;    // MAML++: first order for the first epochs, then second order
  bool multi_step_loss = false;  // MAML++: query loss after every inner step, annealed to the last
  int multi_step_epochs = 10;    // epochs over which the multi-step weights anneal to the last step
  bool learn_inner_lr = false;   // Meta-SGD / MAML++ LSLR: a learned β per layer and inner step
  bool anil = false;             // ANIL: adapt only the head in the inner loop
  double clip_grad = 0.0;        // max global norm of the meta-gradient (0: off)
  bool bf16 = false;             // mixed precision: the head's GEMMs in bfloat16 (ForwardOptions::bf16)
  bool side_by_side = true;      // the meta-batch's tasks side by side on the CPU's threads (meta_gradient)

  static const Fields<MamlOptions>& fields();  // each field once: JSON, flags, ranges
  void validate() const { fields().validate(*this); }
};

struct MetaGradient {
  std::vector<at::Tensor> theta;  // ∂/∂θ of the mean query loss, one per Params tensor
  std::vector<at::Tensor> lslr;   // ∂/∂β per layer and step (learn_inner_lr), else empty
  double query_loss = 0;          // mean over tasks (of the final step)
  double support_loss = 0;        // mean over tasks, before adaptation
  double query_acc = 0;           // point accuracy of φ' on the query blocks
  double pre_query_acc = 0;       // accuracy of θ (unadapted) on the query blocks
};

/// Names of the tensors the inner loop adapts (all, or the head for ANIL).
std::vector<int64_t> adapted_indices(const Params& theta, const MamlOptions& opts);

/// Learned inner rates: one tensor [inner_steps] per adapted tensor, initialised to β.
Params init_inner_rates(const Params& theta, const MamlOptions& opts);

/// The meta-gradient of one meta-batch. theta must require grad; `rates` may be empty.
/// epoch selects the MAML++ schedules (first-order epochs, multi-step weights).
/// With opts.side_by_side on, every task seeded (dropout_seed) and on the CPU, and 2 or more of
/// LibTorch's threads, the tasks run side by side (one thread each, the threads shared out among
/// them; up to min(threads, tasks) tasks' graphs in memory at once); otherwise one after another.
/// The sum is taken in task order either way.
MetaGradient meta_gradient(const Params& theta, const Params& rates, const PointNetOptions& arch,
                           const MamlOptions& opts, const std::vector<TaskTensors>& tasks, int epoch = 0);

/// Each task's part of meta_gradient: ∂/∂θ (and ∂/∂β) of `scale` × its query loss, its losses and
/// accuracy; as meta_gradient, side by side where the tasks allow it.
std::vector<MetaGradient> task_gradients(const Params& theta, const Params& rates, const PointNetOptions& arch,
                                         const MamlOptions& opts, const std::vector<TaskTensors>& tasks, int epoch,
                                         double scale = 1.0);

/// Whether the inner steps stay differentiable (second-order MAML) or are detached (first order, test time).
enum class InnerGraph { kDetach, kKeep };
/// Dropout during the inner steps (as in meta-training) or not.
enum class InnerDropout { kOff, kOn };

/// φ' after s inner steps on one support set, as in meta-training.
Params inner_loop(const Params& theta, const Params& rates, const PointNetOptions& arch, const MamlOptions& opts,
                  const Batch& support, int steps, InnerGraph graph, InnerDropout dropout,
                  std::vector<Params>* per_step = nullptr, double* first_loss = nullptr,
                  const c10::optional<at::Generator>& generator = c10::nullopt);

}  // namespace pointmaml
