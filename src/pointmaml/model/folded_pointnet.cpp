#include "pointmaml/model/folded_pointnet.h"

#include <c10/core/InferenceMode.h>

#include <algorithm>
#include <numeric>

#include "pointmaml/core/check.h"
#include "pointmaml/model/gemm.h"

namespace pointmaml {
namespace {

constexpr double kEps = 1e-5;  // at::batch_norm's ε, as forward() uses it

// The layer `lin` followed by the norm `norm` (empty: none) as one affine map.
FoldedLayer fold_layer(const Params& p, const PointNetOptions& o, const Params* stats, const std::string& lin,
                       const std::string& norm, at::ScalarType dtype) {
  at::Tensor w = p[lin + ".weight"].detach().to(at::kFloat);
  at::Tensor b = p[lin + ".bias"].detach().to(at::kFloat);
  if (!norm.empty() && o.norm == Norm::kBatch) {
    PM_CHECK(stats != nullptr && stats->contains(norm + ".running_mean"), "fold_pointnet: expected statistics for ",
             norm);
    const at::Tensor mean = (*stats)[norm + ".running_mean"].detach().to(at::kFloat);
    const at::Tensor var = (*stats)[norm + ".running_var"].detach().to(at::kFloat);
    const at::Tensor s = p[norm + ".weight"].detach().to(at::kFloat) / at::sqrt(var + kEps);
    w = w * s.unsqueeze(1);
    b = (b - mean) * s + p[norm + ".bias"].detach().to(at::kFloat);
  }
  return {w.to(dtype).contiguous(), b.to(dtype).contiguous()};
}

// fp32 through oneDNN's sgemm where the build has it (model/gemm.h); bf16 through at::addmm,
// which LibTorch sends to oneDNN's bf16 kernels.
at::Tensor apply(const FoldedLayer& l, const at::Tensor& h) {
  if (h.scalar_type() == at::kFloat && fast_gemm_enabled()) return gemm(h, l.weight.t()).add_(l.bias);
  return at::addmm(l.bias, h, l.weight.t());
}
at::Tensor apply_relu(const FoldedLayer& l, const at::Tensor& h) { return apply(l, h).relu_(); }

bool uniform(const std::vector<int64_t>& lengths) {
  return std::all_of(lengths.begin(), lengths.end(), [&](int64_t n) { return n == lengths[0]; });
}

// Max over the points of each block: rows [R, C] → [K, C].
at::Tensor block_max(const at::Tensor& h, const std::vector<int64_t>& lengths) {
  const int64_t k = static_cast<int64_t>(lengths.size());
  if (uniform(lengths))
    return h.view({k, lengths[0], h.size(1)}).amax(1);  // amax: max(1) also finds indices, 10-25x slower
  std::vector<at::Tensor> parts;
  int64_t at_row = 0;
  for (const int64_t n : lengths) {
    parts.push_back(h.narrow(0, at_row, n).amax(0));
    at_row += n;
  }
  return at::stack(parts);
}

// Row-wise product of each block's rows with its own matrix: h [R, c] · a[k] [c, c].
at::Tensor block_transform(const at::Tensor& h, const at::Tensor& a, const std::vector<int64_t>& lengths) {
  const int64_t k = static_cast<int64_t>(lengths.size()), c = h.size(1);
  if (uniform(lengths)) return at::bmm(h.view({k, lengths[0], c}), a).view({-1, c});
  std::vector<at::Tensor> parts;
  int64_t at_row = 0;
  for (size_t i = 0; i < lengths.size(); ++i) {
    parts.push_back(at::mm(h.narrow(0, at_row, lengths[i]), a[static_cast<int64_t>(i)]));
    at_row += lengths[i];
  }
  return at::cat(parts);
}

FoldedTNet fold_tnet(const Params& p, const PointNetOptions& o, const Params* stats, const std::string& pre, int k,
                     at::ScalarType dtype) {
  FoldedTNet t;
  t.k = k;
  for (int j = 0; j < 3; ++j) {
    t.conv[j] = fold_layer(p, o, stats, pre + ".conv." + std::to_string(j), pre + ".bn." + std::to_string(j), dtype);
  }
  for (int j = 0; j < 2; ++j) {
    t.fc[j] = fold_layer(p, o, stats, pre + ".fc." + std::to_string(j), pre + ".fcbn." + std::to_string(j), dtype);
  }
  t.out = fold_layer(p, o, stats, pre + ".out", "", dtype);
  return t;
}

// rows [R, k] → transforms [K, k, k].
at::Tensor run_tnet(const FoldedTNet& t, const at::Tensor& h, const std::vector<int64_t>& lengths) {
  at::Tensor x = apply_relu(t.conv[0], h);
  x = apply_relu(t.conv[1], x);
  x = apply_relu(t.conv[2], x);
  x = block_max(x, lengths);
  x = apply_relu(t.fc[0], x);
  x = apply_relu(t.fc[1], x);
  return apply(t.out, x).view({-1, t.k, t.k}) + at::eye(t.k, x.options());
}

}  // namespace

bool cpu_has_fast_bf16() {
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
  return __builtin_cpu_supports("avx512bf16") != 0;
#else
  return false;
#endif
}

Precision parse_precision(const std::string& name, const at::Device& device) {
  if (name == "fp32") return Precision::kFloat32;
  if (name == "bf16") return Precision::kBFloat16;
  if (name == "auto") return device.is_cpu() && cpu_has_fast_bf16() ? Precision::kBFloat16 : Precision::kFloat32;
  fail(cat("precision: expected one of auto, fp32, bf16; got '", name, "'"));
}

std::string precision_name(Precision p) { return p == Precision::kBFloat16 ? "bf16" : "fp32"; }

bool can_fold(const PointNetOptions& arch) { return arch.norm == Norm::kBatch || arch.norm == Norm::kNone; }

Params batch_statistics(const Params& params, const PointNetOptions& arch, const at::Tensor& x) {
  PM_CHECK(arch.norm == Norm::kBatch, "batch_statistics: expected a batch-norm model, got norm ", norm_name(arch.norm));
  c10::InferenceMode guard;
  Params stats = init_running_stats(params, arch).to(x.device());
  ForwardOptions f;
  f.running = &stats;
  f.update_running = true;
  f.momentum = 1.0;  // running ← this batch
  forward(params, arch, x, f);
  // at::batch_norm keeps the unbiased variance; the batch was normalised with the biased one.
  const double blocks = static_cast<double>(x.size(0)), rows = blocks * static_cast<double>(x.size(1));
  for (const auto& name : stats.names()) {
    if (name.find("running_var") == std::string::npos) continue;
    const bool per_block = name.rfind("fc", 0) == 0 || name.find(".fcbn.") != std::string::npos;
    const double n = per_block ? blocks : rows;
    if (n > 1) stats.at(name).mul_((n - 1) / n);
  }
  return stats;
}

FoldedPointNet fold_pointnet(const Params& p, const PointNetOptions& o, const Params* stats, Precision precision) {
  PM_CHECK(can_fold(o), "fold_pointnet: norm '", norm_name(o.norm), "' uses per-block statistics and cannot be folded");
  FoldedPointNet n;
  n.arch = o;
  n.dtype = precision == Precision::kBFloat16 ? at::kBFloat16 : at::kFloat;
  n.has_tnet = o.tnet;
  if (o.tnet) {
    n.tnet_in = fold_tnet(p, o, stats, "tnet_in", 3, n.dtype);
    n.tnet_feat = fold_tnet(p, o, stats, "tnet_feat", o.dim(64), n.dtype);
  }
  for (int i = 0; i < 5; ++i) {
    n.point[i] = fold_layer(p, o, stats, "point." + std::to_string(i), "point_bn." + std::to_string(i), n.dtype);
  }
  n.fc1 = fold_layer(p, o, stats, "fc1", "fc1_bn", n.dtype);
  n.fc2 = fold_layer(p, o, stats, "fc2", "fc2_bn", n.dtype);
  const FoldedLayer seg1 = fold_layer(p, o, stats, "seg1", "seg1_bn", n.dtype);
  const int64_t ch = o.dim(1024);
  n.seg1_point = {seg1.weight.narrow(1, 0, ch).contiguous(), at::Tensor()};
  n.seg1_global = {seg1.weight.narrow(1, ch, seg1.weight.size(1) - ch).contiguous(), seg1.bias};
  n.seg2 = fold_layer(p, o, stats, "seg2", "seg2_bn", n.dtype);
  n.head = fold_layer(p, o, stats, "head", "", n.dtype);
  return n;
}

at::Tensor folded_logits(const FoldedPointNet& n, const at::Tensor& rows_in, const std::vector<int64_t>& lengths) {
  PM_CHECK(rows_in.dim() == 2 && rows_in.size(1) >= n.arch.in_dim,
           "folded_logits: expected rows [R, >= ", n.arch.in_dim, "], got ", rows_in.sizes());
  const at::Tensor rows = rows_in.size(1) == n.arch.in_dim ? rows_in : rows_in.narrow(1, 0, n.arch.in_dim);
  PM_CHECK(!lengths.empty() && std::accumulate(lengths.begin(), lengths.end(), int64_t{0}) == rows.size(0) &&
               *std::min_element(lengths.begin(), lengths.end()) >= 1,
           "folded_logits: expected block lengths >= 1 summing to ", rows.size(0));
  at::Tensor h = rows.to(n.dtype);
  if (n.has_tnet) {
    const at::Tensor xyz = h.narrow(1, 0, 3);
    const at::Tensor a = run_tnet(n.tnet_in, xyz.contiguous(), lengths);
    h = at::cat({block_transform(xyz, a, lengths), h.narrow(1, 3, n.arch.in_dim - 3)}, 1);
  }
  for (int i = 0; i < 5; ++i) {
    h = apply_relu(n.point[i], h);
    if (n.has_tnet && i == 1) h = block_transform(h, run_tnet(n.tnet_feat, h, lengths), lengths);
  }
  at::Tensor g = block_max(h, lengths);
  g = apply_relu(n.fc1, g);
  g = apply_relu(n.fc2, g);
  const at::Tensor gpart = apply(n.seg1_global, g);  // [K, 512]: seg1's global half, once per block
  at::Tensor s = h.scalar_type() == at::kFloat ? gemm(h, n.seg1_point.weight.t()) : at::mm(h, n.seg1_point.weight.t());
  if (uniform(lengths)) {
    s.view({static_cast<int64_t>(lengths.size()), lengths[0], -1}).add_(gpart.unsqueeze(1));
  } else {
    int64_t at_row = 0;
    for (size_t i = 0; i < lengths.size(); ++i) {
      s.narrow(0, at_row, lengths[i]).add_(gpart[static_cast<int64_t>(i)]);
      at_row += lengths[i];
    }
  }
  s.relu_();
  s = apply_relu(n.seg2, s);
  return apply(n.head, s).to(at::kFloat);
}

}  // namespace pointmaml
