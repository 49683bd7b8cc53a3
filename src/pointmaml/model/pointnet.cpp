#include "pointmaml/model/pointnet.h"

#include <cmath>
#include <tuple>
#include <utility>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/model/batch_norm_relu.h"
#include "pointmaml/model/block_ops.h"
#include "pointmaml/model/checkpoint.h"
#include "pointmaml/model/gemm.h"

namespace pointmaml {
namespace {

const char* kPoint[] = {"point.0", "point.1", "point.2", "point.3", "point.4"};
const char* kPointBn[] = {"point_bn.0", "point_bn.1", "point_bn.2", "point_bn.3", "point_bn.4"};

at::Tensor uniform_tensor(Rng& rng, std::vector<int64_t> shape, double bound) {
  int64_t n = 1;
  for (auto s : shape) n *= s;
  std::vector<float> v(static_cast<size_t>(n));
  for (auto& x : v) x = static_cast<float>(rng.uniform(-bound, bound));
  return at::from_blob(v.data(), shape, at::kFloat).clone();
}

void add_linear(Params& p, Rng& rng, const std::string& name, int in, int out) {
  const double bound = 1.0 / std::sqrt(static_cast<double>(in));
  p.add(name + ".weight", uniform_tensor(rng, {out, in}, bound));
  p.add(name + ".bias", uniform_tensor(rng, {out}, bound));
}

void add_norm(Params& p, const PointNetOptions& o, const std::string& name, int c) {
  if (o.norm == Norm::kNone) return;
  p.add(name + ".weight", at::ones({c}));
  p.add(name + ".bias", at::zeros({c}));
}

// Shared MLP and FC layers on rows [N, C] (points of all blocks, or blocks): one GEMM each.
// Rows beat a 1x1 convolution here: its double backward (second-order MAML) takes slow paths.
// bf16: the product in bfloat16 (oneDNN, fp32 accumulation), its result back in fp32.
// fp32: oneDNN's sgemm where this build has it (model/gemm.h), else at::mm.
at::Tensor mm(const at::Tensor& h, const at::Tensor& w, bool bf16) {
  if (!bf16) return gemm(h, w.t());
  return at::mm(h.to(at::kBFloat16), w.to(at::kBFloat16).t()).to(at::kFloat);
}

at::Tensor linear(const at::Tensor& h, const Params& p, const std::string& name, bool bf16 = false) {
  if (!bf16 && !fast_gemm_enabled()) return at::addmm(p[name + ".bias"], h, p[name + ".weight"].t());
  return mm(h, p[name + ".weight"], bf16) + p[name + ".bias"];
}

// The running statistics batch norm `name` reads (eval) or updates (training with update_running);
// undefined tensors otherwise.
std::pair<at::Tensor, at::Tensor> running_stats(const ForwardOptions& f, const std::string& name) {
  if (f.running == nullptr || !(f.use_running_stats || f.update_running)) return {};
  return {f.running->at(name + ".running_mean"), f.running->at(name + ".running_var")};
}

// h: [N, C] rows; `blocks` = B when the rows are B blocks of N/B points (per-block norms).
at::Tensor normalize(const at::Tensor& h, const Params& p, const PointNetOptions& o, const std::string& name,
                     const ForwardOptions& f, int64_t blocks) {
  switch (o.norm) {
    case Norm::kNone:
      return h;
    case Norm::kBatch: {
      const auto [rm, rv] = running_stats(f, name);
      const bool training = !f.use_running_stats;
      return at::batch_norm(h, p[name + ".weight"], p[name + ".bias"], rm, rv, training, f.momentum, 1e-5,
                            /*cudnn_enabled=*/true);
    }
    case Norm::kGroup:
    case Norm::kLayer: {
      const int64_t c = h.size(1);
      int64_t g = o.norm == Norm::kLayer ? 1 : std::min<int64_t>(o.groups, c);
      while (c % g != 0) --g;
      // Per-block statistics: [B, C, P] for group_norm, rows again after.
      const int64_t b = h.size(0) == blocks ? h.size(0) : blocks;
      const at::Tensor t = h.size(0) == blocks ? h : h.view({b, -1, c}).transpose(1, 2);
      const at::Tensor n = at::group_norm(t, g, p[name + ".weight"], p[name + ".bias"], 1e-5, true);
      return h.size(0) == blocks ? n : n.transpose(1, 2).reshape({-1, c});
    }
  }
  return h;
}

// relu(normalize(h)): batch norm over the batch's statistics as one fused operation
// (model/batch_norm_relu.h), any other norm as normalize then relu.
at::Tensor normalize_relu(const at::Tensor& h, const Params& p, const PointNetOptions& o, const std::string& name,
                          const ForwardOptions& f, int64_t blocks) {
  if (o.norm != Norm::kBatch || f.use_running_stats) return at::relu(normalize(h, p, o, name, f, blocks));
  const auto [rm, rv] = running_stats(f, name);
  return batch_norm_relu(h, p[name + ".weight"], p[name + ".bias"], rm, rv, f.momentum, 1e-5);
}

// Whether batch norm over this batch's statistics follows: it subtracts each channel's mean, so a
// bias added before it cancels exactly (its gradient is zero) and is not added. Kept where running
// statistics are read or written, which hold the biased means.
bool bias_cancels(const PointNetOptions& o, const ForwardOptions& f) {
  return o.norm == Norm::kBatch && !f.use_running_stats && !f.update_running;
}

at::Tensor layer(const at::Tensor& h, const Params& p, const PointNetOptions& o, const std::string& lin,
                 const std::string& norm, const ForwardOptions& f, int64_t blocks, bool bf16 = false) {
  // The linear layer's bias costs an addition over every row and a reduction in each backward.
  const at::Tensor z = bias_cancels(o, f) ? mm(h, p[lin + ".weight"], bf16) : linear(h, p, lin, bf16);
  return normalize_relu(z, p, o, norm, f, blocks);
}

// T-Net: rows [B·P, k] → transform [B, k, k] (identity at initialisation).
at::Tensor tnet(const at::Tensor& h, const Params& p, const PointNetOptions& o, const std::string& pre, int k,
                const ForwardOptions& f, int64_t blocks) {
  at::Tensor t = layer(h, p, o, pre + ".conv.0", pre + ".bn.0", f, blocks);
  t = layer(t, p, o, pre + ".conv.1", pre + ".bn.1", f, blocks);
  t = layer(t, p, o, pre + ".conv.2", pre + ".bn.2", f, blocks);
  t = block_max(t, blocks);
  t = layer(t, p, o, pre + ".fc.0", pre + ".fcbn.0", f, blocks);
  t = layer(t, p, o, pre + ".fc.1", pre + ".fcbn.1", f, blocks);
  t = linear(t, p, pre + ".out");
  return t.view({-1, k, k}) + at::eye(k, h.options());
}

at::Tensor orthogonality(const at::Tensor& a) {
  const int64_t k = a.size(1);
  const at::Tensor d = at::bmm(a, a.transpose(1, 2)) - at::eye(k, a.options());
  return d.pow(2).sum({1, 2}).mean() * 0.5;
}

void add_tnet(Params& p, Rng& rng, const PointNetOptions& o, const std::string& pre, int k) {
  const int c0 = o.dim(64), c1 = o.dim(128), c2 = o.dim(1024), f0 = o.dim(512), f1 = o.dim(256);
  add_linear(p, rng, pre + ".conv.0", k, c0);
  add_norm(p, o, pre + ".bn.0", c0);
  add_linear(p, rng, pre + ".conv.1", c0, c1);
  add_norm(p, o, pre + ".bn.1", c1);
  add_linear(p, rng, pre + ".conv.2", c1, c2);
  add_norm(p, o, pre + ".bn.2", c2);
  add_linear(p, rng, pre + ".fc.0", c2, f0);
  add_norm(p, o, pre + ".fcbn.0", f0);
  add_linear(p, rng, pre + ".fc.1", f0, f1);
  add_norm(p, o, pre + ".fcbn.1", f1);
  // Zero output layer: the transform starts as the identity (PointNet's initialisation).
  p.add(pre + ".out.weight", at::zeros({k * k, f1}));
  p.add(pre + ".out.bias", at::zeros({k * k}));
}

}  // namespace

Norm parse_norm(const std::string& name) {
  if (name == "batch") return Norm::kBatch;
  if (name == "group") return Norm::kGroup;
  if (name == "layer") return Norm::kLayer;
  if (name == "none") return Norm::kNone;
  fail(cat("norm: expected one of batch, group, layer, none; got '", name, "'"));
}

std::string norm_name(Norm norm) {
  switch (norm) {
    case Norm::kBatch:
      return "batch";
    case Norm::kGroup:
      return "group";
    case Norm::kLayer:
      return "layer";
    case Norm::kNone:
      return "none";
  }
  return "?";
}

int PointNetOptions::dim(int c) const { return std::max(1, static_cast<int>(std::lround(c * width))); }

void PointNetOptions::validate() const { arch_fields().validate(*this); }

Params init_pointnet(const PointNetOptions& o, uint64_t seed) {
  o.validate();
  Rng rng = Rng::derive(seed, 0x504e);
  Params p;
  if (o.tnet) add_tnet(p, rng, o, "tnet_in", 3);
  const int dims[] = {o.in_dim, o.dim(64), o.dim(64), o.dim(64), o.dim(128), o.dim(1024)};
  for (int i = 0; i < 5; ++i) {
    add_linear(p, rng, kPoint[i], dims[i], dims[i + 1]);
    add_norm(p, o, kPointBn[i], dims[i + 1]);
    if (o.tnet && i == 1) add_tnet(p, rng, o, "tnet_feat", dims[2]);
  }
  add_linear(p, rng, "fc1", o.dim(1024), o.dim(256));
  add_norm(p, o, "fc1_bn", o.dim(256));
  add_linear(p, rng, "fc2", o.dim(256), o.dim(128));
  add_norm(p, o, "fc2_bn", o.dim(128));
  add_linear(p, rng, "seg1", o.dim(1024) + o.dim(128), o.dim(512));
  add_norm(p, o, "seg1_bn", o.dim(512));
  add_linear(p, rng, "seg2", o.dim(512), o.dim(256));
  add_norm(p, o, "seg2_bn", o.dim(256));
  add_linear(p, rng, "head", o.dim(256), o.classes);
  return p;
}

Params init_running_stats(const Params& params, const PointNetOptions& o) {
  Params r;
  if (o.norm != Norm::kBatch) return r;
  for (const auto& name : params.names()) {
    const auto pos = name.rfind(".weight");
    if (pos == std::string::npos || pos + 7 != name.size()) continue;
    const std::string layer = name.substr(0, pos);
    if (layer.find("bn") == std::string::npos) continue;
    const int64_t c = params[name].size(0);
    r.add(layer + ".running_mean", at::zeros({c}));
    r.add(layer + ".running_var", at::ones({c}));
  }
  return r;
}

std::vector<std::string> head_param_names() { return {"head.weight", "head.bias"}; }

ForwardResult forward(const Params& p, const PointNetOptions& o, const at::Tensor& x_in, const ForwardOptions& f) {
  PM_CHECK(x_in.dim() == 3 && x_in.size(2) >= o.in_dim, "pointnet::forward: expected x [B, P, >= ", o.in_dim, "], got ",
           x_in.sizes());
  // A 6-d model (COSeg's xyz rgb) reads the first six of the 9 block features.
  const at::Tensor x = x_in.size(2) == o.in_dim ? x_in : x_in.narrow(2, 0, o.in_dim).contiguous();
  ForwardResult out;
  const int64_t nb = x.size(0), np = x.size(1);
  at::Tensor h = x.reshape({nb * np, o.in_dim});  // rows: every point of every block
  if (o.tnet) {
    const at::Tensor xyz = x.narrow(2, 0, 3);
    const at::Tensor a = tnet(xyz.reshape({nb * np, 3}), p, o, "tnet_in", 3, f, nb);
    h = at::cat({at::bmm(xyz, a), x.narrow(2, 3, o.in_dim - 3)}, 2).reshape({nb * np, o.in_dim});
  }
  for (int i = 0; i < 5; ++i) {
    h = layer(h, p, o, kPoint[i], kPointBn[i], f, nb);
    if (o.tnet && i == 1) {
      const int64_t c = h.size(1);
      const at::Tensor a = tnet(h, p, o, "tnet_feat", static_cast<int>(c), f, nb);
      h = at::bmm(h.view({nb, np, c}), a).reshape({nb * np, c});
      out.transform_loss = orthogonality(a) * o.tnet_reg;
    }
  }
  at::Tensor g;  // [B, 1024]
  std::tie(h, g) = rows_and_block_max(h, nb);
  g = layer(g, p, o, "fc1", "fc1_bn", f, nb);
  g = layer(g, p, o, "fc2", "fc2_bn", f, nb);
  const at::Tensor& w1 = p["seg1.weight"];
  const int64_t ch = h.size(1);
  const at::Tensor wg = w1.narrow(1, ch, w1.size(1) - ch);
  // W·[h; g] + b = W_h·h + (W_g·g + b): the global part once per block, broadcast over points.
  const at::Tensor gpart = at::addmm(p["seg1.bias"], g, wg.t());  // [B, 512]
  at::Tensor s = (mm(h, w1.narrow(1, 0, ch), f.bf16).view({nb, np, -1}) + gpart.unsqueeze(1)).view({nb * np, -1});
  s = normalize_relu(s, p, o, "seg1_bn", f, nb);
  s = layer(s, p, o, "seg2", "seg2_bn", f, nb, f.bf16);
  out.features = s.view({nb, np, -1});
  if (f.train && o.dropout > 0) s = dropout(s, o.dropout, f.generator);
  out.logits = linear(s, p, "head", f.bf16).view({nb, np, -1});  // [B, P, C]
  return out;
}

at::Tensor segmentation_loss(const ForwardResult& out, const at::Tensor& labels, const at::Tensor& class_weight) {
  const int64_t c = out.logits.size(2);
  at::Tensor loss = at::cross_entropy_loss(out.logits.reshape({-1, c}), labels.reshape({-1}), class_weight);
  if (out.transform_loss.defined()) loss = loss + out.transform_loss;
  return loss;
}

double forward_macs(const PointNetOptions& o, double points) {
  const double dims[] = {static_cast<double>(o.in_dim),   static_cast<double>(o.dim(64)),
                         static_cast<double>(o.dim(64)),  static_cast<double>(o.dim(64)),
                         static_cast<double>(o.dim(128)), static_cast<double>(o.dim(1024))};
  double per_point = 0;
  for (int i = 0; i < 5; ++i) per_point += dims[i] * dims[i + 1];
  per_point += static_cast<double>(o.dim(1024)) * o.dim(512) + static_cast<double>(o.dim(512)) * o.dim(256) +
               static_cast<double>(o.dim(256)) * o.classes;
  double per_block = static_cast<double>(o.dim(1024)) * o.dim(256) + static_cast<double>(o.dim(256)) * o.dim(128) +
                     static_cast<double>(o.dim(128)) * o.dim(512);
  if (o.tnet) {
    for (const int k : {3, o.dim(64)}) {
      per_point += static_cast<double>(k) * o.dim(64) + static_cast<double>(o.dim(64)) * o.dim(128) +
                   static_cast<double>(o.dim(128)) * o.dim(1024) + static_cast<double>(k) * k;  // convs and x·A
      per_block += static_cast<double>(o.dim(1024)) * o.dim(512) + static_cast<double>(o.dim(512)) * o.dim(256) +
                   static_cast<double>(o.dim(256)) * k * k;
    }
  }
  return per_point * points + per_block;
}

}  // namespace pointmaml
