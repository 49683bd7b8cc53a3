#pragma once
// Batch norm over the batch's statistics followed by ReLU, as one differentiable operation on fp32
// CPU rows [N, C]: y = max(0, γ·(x − μ)/√(σ² + ε) + β), μ and σ² the per-channel mean and biased
// variance over the N rows. LibTorch runs this as native_batch_norm, its backward and a double
// backward composed of some thirty whole-tensor operations (second-order MAML differentiates
// through the first backward); here each direction is two passes over the rows: one reduction
// per channel, one elementwise pass, with x̂ recomputed from x instead of stored. The double
// backward (derivation in the .cpp) covers second-order MAML; a third derivative is refused.
// Anything else (CUDA, other dtypes, N ≤ 1, the switch off) is at::relu(at::batch_norm(...)).
#include <ATen/ATen.h>

namespace pointmaml {

/// relu(batch_norm(x, weight, bias, training = true)) for rows x [N, C]; running_mean and
/// running_var, when defined, are updated as at::batch_norm does (momentum, unbiased variance).
at::Tensor batch_norm_relu(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                           const at::Tensor& running_mean, const at::Tensor& running_var, double momentum, double eps);

/// The switch for this file's kernels and those of model/block_ops.h: true unless switched off.
bool fused_kernels_enabled();
/// Off: LibTorch's own operations (at::batch_norm + at::relu, amax, at::dropout), the path that
/// tests and benchmarks compare against.
void set_fused_kernels(bool on);

}  // namespace pointmaml
