#pragma once
// PointNet segmentation (PointNet's sem_seg/model.py) as a free function of its weights.
//   shared MLP 9→64→64→64→128→1024, max pool, FC 1024→256→128, concat [point 1024; global 128],
//   1152→512→256, dropout, →C; optional T-Net input (3×3) and feature (64×64) transforms.
// The concat is folded into seg1: W·[h; g] = W_h·h + W_g·g, with W_g·g computed once per block.
#include <ATen/ATen.h>

#include <string>

#include "pointmaml/model/params.h"

namespace pointmaml {

/// Normalisation after each layer. kBatch (default, what MAML uses): statistics of the current
/// batch (a task's support or query blocks); running statistics are kept for plain inference.
/// kGroup / kLayer: per-block statistics (group norm with `groups` / one group); kNone: none.
enum class Norm { kBatch, kGroup, kLayer, kNone };
Norm parse_norm(const std::string& name);  // "batch" | "group" | "layer" | "none"
std::string norm_name(Norm norm);

struct PointNetOptions {
  int in_dim = 9;          // PointNet's 9 block features (6: COSeg's xyz rgb, the first six)
  int classes = 13;        // output classes (n-way + background for a task)
  double width = 1.0;      // channel multiplier: 0.25 gives a 16x smaller, CPU-friendly model
  double dropout = 0.3;    // before the last layer (PointNet: keep 0.7)
  bool tnet = false;       // input 3x3 and feature 64x64 transforms (the paper's T-Net)
  double tnet_reg = 1e-3;  // weight of the orthogonality regulariser |I - A Aᵀ|²
  Norm norm = Norm::kBatch;
  int groups = 8;

  /// Channels of a layer of PointNet width c after the multiplier.
  int dim(int c) const;
  void validate() const;
};

/// Seeded initialisation as PyTorch's defaults (U(±1/sqrt(fan_in)) for weights and biases,
/// norm weight 1, bias 0, T-Net output to identity). Names follow PyTorch: point.0.weight, ...
Params init_pointnet(const PointNetOptions& opts, uint64_t seed);

/// Running mean/var of every batch-norm layer ("<layer>.running_mean"/"running_var").
Params init_running_stats(const Params& params, const PointNetOptions& opts);

/// Names of the classifier head (the last layer): what ANIL adapts and fine-tune-head trains.
std::vector<std::string> head_param_names();

struct ForwardOptions {
  bool train = false;                      // dropout on
  c10::optional<at::Generator> generator;  // dropout's draws (none: LibTorch's default generator)
  bool use_running_stats = false;          // normalise with `running` instead of the batch (kBatch only)
  Params* running = nullptr;               // running statistics to use or update
  bool update_running = false;             // update `running` from this batch (supervised training)
  double momentum = 0.1;
  /// Mixed precision: the per-point GEMMs of the segmentation head (seg1, seg2, head: 80% of the
  /// FLOPs) in bfloat16, fp32 accumulation; weights, norms, the feature layers and the loss stay
  /// fp32. The feature layers stay fp32 because the batch norm of the global feature over a few
  /// blocks amplifies their rounding (all layers in bf16: gradients 30% off; this way ~10%).
  bool bf16 = false;
};

struct ForwardResult {
  at::Tensor logits;          // [B, P, C]
  at::Tensor features;        // [B, P, 256] last hidden features (ProtoNet), before dropout
  at::Tensor transform_loss;  // scalar regulariser when tnet, else undefined
};

/// x: [B, P, F ≥ in_dim] float (the first in_dim features are read) → logits [B, P, C].
ForwardResult forward(const Params& params, const PointNetOptions& opts, const at::Tensor& x,
                      const ForwardOptions& fwd = {});

/// Cross-entropy of logits [B,P,C] against labels [B,P] int64 (+ the T-Net regulariser).
/// class_weight [C] (optional): cross-entropy weighted per label, normalised by the weights of the targets.
at::Tensor segmentation_loss(const ForwardResult& out, const at::Tensor& labels, const at::Tensor& class_weight = {});

/// Multiply-adds of one forward pass over a block of `points` points, counting what forward()
/// computes: the point layers, seg1's point half, seg2 and the head per point; the global
/// feature layers (fc1, fc2) and seg1's global half once per block; the T-Nets when enabled.
/// (../shared/bench's references charge seg1's global half per point, as their models compute it.)
double forward_macs(const PointNetOptions& opts, double points);

}  // namespace pointmaml
