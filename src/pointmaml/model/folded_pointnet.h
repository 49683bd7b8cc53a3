#pragma once
// PointNet for inference with its normalisation folded into the weights. With fixed statistics a
// batch norm is one affine map per channel, s = γ/√(σ²+ε): W' = diag(s)·W, b' = s·(b − μ) + β.
// What is left is a chain of GEMM + bias + ReLU on rows of points, so
//   - blocks of any number of points go through in one call (no padding to P, no batch effects);
//   - the GEMMs can run in bfloat16: oneDNN's AVX-512 BF16 kernels are ~3× the fp32 GEMM on CPUs
//     that have them (accumulation stays fp32; the logits come back as fp32).
// Same outputs as forward(..., use_running_stats) to fp32 rounding (tests/model/folded_pointnet_test).
#include <ATen/ATen.h>

#include <string>
#include <vector>

#include "pointmaml/model/params.h"
#include "pointmaml/model/pointnet.h"

namespace pointmaml {

enum class Precision { kFloat32, kBFloat16 };
/// "fp32" | "bf16" | "auto" (bf16 where it is fast: a CPU with AVX-512 BF16 or AMX, else fp32).
Precision parse_precision(const std::string& name, const at::Device& device);
std::string precision_name(Precision p);
/// True when this CPU has native bfloat16 dot products (AVX-512 BF16 or AMX-BF16).
bool cpu_has_fast_bf16();

/// Statistics of one batch — what a batch-statistics model (MAML's) normalises with — as
/// running statistics: "<layer>.running_mean" / "<layer>.running_var" (biased variance).
/// x: [B, P, in_dim] float.
Params batch_statistics(const Params& params, const PointNetOptions& arch, const at::Tensor& x);

struct FoldedLayer {
  at::Tensor weight;  // [out, in] in the network's dtype
  at::Tensor bias;    // [out]
};

struct FoldedTNet {
  int k = 0;
  FoldedLayer conv[3], fc[2], out;
};

struct FoldedPointNet {
  PointNetOptions arch;
  at::ScalarType dtype = at::kFloat;
  bool has_tnet = false;
  FoldedTNet tnet_in, tnet_feat;
  FoldedLayer point[5];
  FoldedLayer fc1, fc2;
  FoldedLayer seg1_point;   // seg1's columns for the point feature (no bias)
  FoldedLayer seg1_global;  // seg1's columns for the global feature, with seg1's bias
  FoldedLayer seg2, head;
};

/// Folds `stats` (running statistics of every norm layer; may be null for Norm::kNone) into the
/// weights. Expected: arch.norm is kBatch (with stats) or kNone; per-block norms (group, layer)
/// cannot be folded — use forward() for them.
FoldedPointNet fold_pointnet(const Params& params, const PointNetOptions& arch, const Params* stats,
                             Precision precision);

/// True when fold_pointnet can represent this architecture.
bool can_fold(const PointNetOptions& arch);

/// rows: [R, in_dim] float, the points of blocks laid end to end; lengths: points of each block
/// (sum R, each ≥ 1) → logits [R, C] float.
at::Tensor folded_logits(const FoldedPointNet& net, const at::Tensor& rows, const std::vector<int64_t>& lengths);

}  // namespace pointmaml
