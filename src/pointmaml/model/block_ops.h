#pragma once
// PointNet's two other non-GEMM operations in fast CPU form, for fp32 CPU rows (anything else, or
// the switch of model/batch_norm_relu.h off, is LibTorch's own operation):
// - block_max: the max over each block's points, finding the winning row once in the forward pass;
//   its backward puts the gradient on that row (amax's backward rebuilds an equality mask, counts
//   and divides on every pass: ~5 passes over the rows, each direction and order), and the
//   backward of that is a gather, so second-order MAML differentiates through it. Ties share the
//   gradient under amax and go to the first row here: the same for repeated points (padding), whose
//   rows are equal all the way down.
// - dropout: the mask from a counter-based hash (of a seed drawn from the given generator, else
//   LibTorch's default one, and the element's index: reproducible from the generator's seed, the
//   same on any number of threads) instead of at::dropout's Bernoulli draws (≈ 20 ns an element here).
#include <ATen/ATen.h>

#include <utility>

namespace pointmaml {

/// Max over the points of each block: rows h [B·P, C] → [B, C], differentiable twice.
at::Tensor block_max(const at::Tensor& h, int64_t blocks);

/// (h, block_max(h)) for rows that go on to another layer too: the two gradients of h are added
/// in one pass here (the engine would add a dense copy of the pooled gradient to the other).
std::pair<at::Tensor, at::Tensor> rows_and_block_max(const at::Tensor& h, int64_t blocks);

/// Training-mode dropout: each element zeroed with probability p, the rest scaled by 1/(1 − p).
/// The draws come from `generator` where given (a task's own stream, so that tasks run on several
/// threads draw the same masks in any order), else from LibTorch's default generator.
at::Tensor dropout(const at::Tensor& x, double p, const c10::optional<at::Generator>& generator = c10::nullopt);

}  // namespace pointmaml
