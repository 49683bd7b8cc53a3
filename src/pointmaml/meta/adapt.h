#pragma once
// adapt(θ, support) → φ': the one adaptation routine that evaluation, the baselines and
// whole-scan segmentation all call.
#include <cstdint>
#include <optional>
#include <string>

#include "pointmaml/core/fields.h"
#include "pointmaml/meta/task_tensors.h"
#include "pointmaml/model/params.h"
#include "pointmaml/model/pointnet.h"

namespace pointmaml {

enum class AdaptOptimizer { kSgd, kAdam };
AdaptOptimizer parse_adapt_optimizer(const std::string& name);  // "sgd" | "adam"

struct AdaptOptions {
  int steps = 10;    // inner steps at test time
  double lr = 0.01;  // β for SGD; Adam's α for kAdam
  AdaptOptimizer optimizer = AdaptOptimizer::kSgd;
  bool head_only = false;         // ANIL / fine-tune-head: only the classifier moves
  bool dropout = true;            // dropout during the adaptation steps (as in meta-training)
  bool balance = false;           // class-balanced loss: each label present in the support weighs the same
  const Params* rates = nullptr;  // learned per-layer rates (MAML++ LSLR), used with kSgd
  /// The seed of the dropout draws (meta/side_by_side.h task_dropout_generator); none: LibTorch's
  /// generator as it stands.
  std::optional<uint64_t> dropout_seed = std::nullopt;

  static const Fields<AdaptOptions>& fields();  // each field but `rates` and the seed: JSON, flags, ranges
};

/// Inverse-frequency weights [classes] of the labels (0 for labels absent), on labels' device.
at::Tensor balanced_class_weights(const at::Tensor& labels, int classes);

/// φ' after opts.steps steps on the support blocks; detached (no graph kept).
Params adapt(const Params& theta, const PointNetOptions& arch, const Batch& support, const AdaptOptions& opts);

/// Logits [B, P, C] without dropout, `batch` blocks at a time (0: all), normalised with the
/// statistics of each forward batch, or with `running` when given.
at::Tensor predict_logits(const Params& params, const PointNetOptions& arch, const at::Tensor& x,
                          const Params* running = nullptr, int64_t batch = 0);

/// A copy of params with a freshly initialised head for `classes` outputs (fine-tuning).
Params replace_head(const Params& params, PointNetOptions& arch, int classes, uint64_t seed);

}  // namespace pointmaml
