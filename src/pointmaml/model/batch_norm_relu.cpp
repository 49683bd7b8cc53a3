#include "pointmaml/model/batch_norm_relu.h"

#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <atomic>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/model/simd_clones.h"

// Notation, per channel over N rows: x̂ = (x − μ)·r with r = 1/√(σ² + ε); z = γ·x̂ + β; y = max(0, z);
// m = [y > 0]. Sums Σ run over the rows.
//
// Backward, given gy: gz = m·gy, A = Σ gz, B = Σ gz·x̂,
//   gβ = A,  gγ = B,  gx = γ·r·(gz − A/N − x̂·B/N).
// Double backward, given the gradients ggx, ggγ, ggβ of a loss L with respect to (gx, gγ, gβ), with
// a = A/N, b = B/N, G = Σ ggx, T = Σ ggx·x̂, S = Σ ggx·gz, and using dx̂_i/dx_k = r·(δ_ik − 1/N − x̂_i·x̂_k/N),
// dr/dx_k = −r²·x̂_k/N:
//   ∂L/∂gy = m·(γ·r·(ggx − G/N − x̂·T/N) + ggγ·x̂ + ggβ)
//   ∂L/∂γ  = r·(S − a·G − b·T)
//   ∂L/∂x  = c0·x̂ + c1·gz + c2·ggx + c3, with
//            c0 = −γr²·(S − aG − bT)/N + 2γr²·bT/N − ggγ·r·b,   c1 = −γr²·T/N + ggγ·r,
//            c2 = −γr²·b,                                         c3 = γr²·(aT + bG)/N − ggγ·r·a.
// The ReLU mask and β enter only through m, whose derivative is zero almost everywhere (as for
// at::relu's own double backward).

namespace pointmaml {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

std::atomic<bool> g_fused{true};

constexpr int64_t kTile = 128;  // rows summed in float before they are added to the double totals

// The loops below are written to vectorise (no branches: the ReLU mask is a 0/1 factor).
inline float relu_mask(float y) { return y > 0.f ? 1.f : 0.f; }

// acc1 += x − pivot, acc2 += (x − pivot)², over `rows` rows of width w (leading dimension ld).
PM_SIMD_CLONES void tile_stats(const float* __restrict x, int64_t ld, int64_t rows, const float* __restrict pivot,
                               int64_t w, float* __restrict acc1, float* __restrict acc2) {
  for (int64_t i = 0; i < rows; ++i) {
    const float* __restrict r = x + i * ld;
    for (int64_t j = 0; j < w; ++j) {
      const float d = r[j] - pivot[j];
      acc1[j] += d;
      acc2[j] += d * d;
    }
  }
}

// With u = m·g: acc0 += u, acc1 += u·x̂; with h (if given): acc0 += h, acc1 += h·x̂, acc2 += h·u.
PM_SIMD_CLONES void tile_sums(const float* __restrict g, const float* __restrict y, const float* __restrict h,
                              const float* __restrict x, int64_t ld, int64_t rows, const float* __restrict mu,
                              const float* __restrict rs, int64_t w, float* __restrict acc0, float* __restrict acc1,
                              float* __restrict acc2) {
  for (int64_t i = 0; i < rows; ++i) {
    const int64_t o = i * ld;
    if (h == nullptr) {
      for (int64_t j = 0; j < w; ++j) {
        const float u = g[o + j] * relu_mask(y[o + j]);
        acc0[j] += u;
        acc1[j] += u * ((x[o + j] - mu[j]) * rs[j]);
      }
    } else {
      for (int64_t j = 0; j < w; ++j) {
        const float u = g[o + j] * relu_mask(y[o + j]), v = h[o + j];
        acc0[j] += v;
        acc1[j] += v * ((x[o + j] - mu[j]) * rs[j]);
        acc2[j] += v * u;
      }
    }
  }
}

// y = max(0, x·scale + shift).
PM_SIMD_CLONES void rows_forward(const float* __restrict x, float* __restrict y, int64_t rows, int64_t c,
                                 const float* __restrict scale, const float* __restrict shift) {
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t j = 0; j < c; ++j) y[i * c + j] = std::max(0.f, x[i * c + j] * scale[j] + shift[j]);
}

// gx = k1·gz + k2·x̂ + k3, gz = m·gy.
PM_SIMD_CLONES void rows_backward(const float* __restrict gy, const float* __restrict y, const float* __restrict x,
                                  float* __restrict gx, int64_t rows, int64_t c, const float* __restrict mu,
                                  const float* __restrict rs, const float* __restrict k1, const float* __restrict k2,
                                  const float* __restrict k3) {
  for (int64_t i = 0; i < rows; ++i) {
    const int64_t o = i * c;
    for (int64_t j = 0; j < c; ++j) {
      const float gz = gy[o + j] * relu_mask(y[o + j]);
      gx[o + j] = k1[j] * gz + k2[j] * ((x[o + j] - mu[j]) * rs[j]) + k3[j];
    }
  }
}

// ∂L/∂x = c0·x̂ + c1·gz + c2·ggx + c3;  ∂L/∂gy = m·(d2·ggx + d0·x̂ + d3).
PM_SIMD_CLONES void rows_double_backward(const float* __restrict gy, const float* __restrict y,
                                         const float* __restrict x, const float* __restrict ggx,
                                         float* __restrict out_x, float* __restrict out_gy, int64_t rows, int64_t c,
                                         const float* __restrict mu, const float* __restrict rs,
                                         const float* __restrict k /* c0 c1 c2 c3 d0 d2 d3, each [c] */) {
  const float *c0 = k, *c1 = k + c, *c2 = k + 2 * c, *c3 = k + 3 * c, *d0 = k + 4 * c, *d2 = k + 5 * c, *d3 = k + 6 * c;
  for (int64_t i = 0; i < rows; ++i) {
    const int64_t o = i * c;
    for (int64_t j = 0; j < c; ++j) {
      const float m = relu_mask(y[o + j]);
      const float xh = (x[o + j] - mu[j]) * rs[j], gz = gy[o + j] * m, h = ggx[o + j];
      out_x[o + j] = c0[j] * xh + c1[j] * gz + c2[j] * h + c3[j];
      out_gy[o + j] = m * (d2[j] * h + d0[j] * xh + d3[j]);
    }
  }
}

// Threads over channel ranges (reductions: each thread owns its channels, no combining step) or
// row ranges (elementwise passes); small tensors stay on one thread.
template <class F>
void over_channels(int64_t n, int64_t c, const F& f) {
  at::parallel_for(0, c, std::max<int64_t>(16, (int64_t{1} << 15) / std::max<int64_t>(1, n)), f);
}
template <class F>
void over_rows(int64_t n, int64_t c, const F& f) {
  at::parallel_for(0, n, std::max<int64_t>(1, (int64_t{1} << 15) / std::max<int64_t>(1, c)), f);
}

// Per-channel mean, 1/√(var + ε) and unbiased variance, shifted by the first row for accuracy.
void channel_stats(const float* x, int64_t n, int64_t c, double eps, float* mean, float* rstd, float* var_unbiased) {
  over_channels(n, c, [&](int64_t c0, int64_t c1) {
    const int64_t w = c1 - c0;
    std::vector<double> s1(static_cast<size_t>(w), 0.0), s2(static_cast<size_t>(w), 0.0);
    std::vector<float> t1(static_cast<size_t>(w)), t2(static_cast<size_t>(w));
    const float* pivot = x + c0;
    for (int64_t i0 = 0; i0 < n; i0 += kTile) {
      std::fill(t1.begin(), t1.end(), 0.f);
      std::fill(t2.begin(), t2.end(), 0.f);
      tile_stats(x + i0 * c + c0, c, std::min(kTile, n - i0), pivot, w, t1.data(), t2.data());
      for (size_t j = 0; j < t1.size(); ++j) {
        s1[j] += t1[j];
        s2[j] += t2[j];
      }
    }
    for (int64_t j = 0; j < w; ++j) {
      const double m = s1[static_cast<size_t>(j)] / static_cast<double>(n);
      const double v = std::max(0.0, s2[static_cast<size_t>(j)] / static_cast<double>(n) - m * m);
      mean[c0 + j] = static_cast<float>(pivot[j] + m);
      rstd[c0 + j] = static_cast<float>(1.0 / std::sqrt(v + eps));
      var_unbiased[c0 + j] = static_cast<float>(v * static_cast<double>(n) / static_cast<double>(n - 1));
    }
  });
}

// Per-channel sums of tile_sums (two without h, three with), float per tile, double across tiles.
void channel_sums(const float* g, const float* y, const float* h, const float* x, const float* mean, const float* rstd,
                  int64_t n, int64_t c, float* out0, float* out1, float* out2) {
  over_channels(n, c, [&](int64_t c0, int64_t c1) {
    const size_t w = static_cast<size_t>(c1 - c0);
    std::vector<double> s(3 * w, 0.0);
    std::vector<float> t(3 * w);
    for (int64_t i0 = 0; i0 < n; i0 += kTile) {
      std::fill(t.begin(), t.end(), 0.f);
      const int64_t o = i0 * c + c0;
      tile_sums(g + o, y + o, h == nullptr ? nullptr : h + o, x + o, c, std::min(kTile, n - i0), mean + c0, rstd + c0,
                c1 - c0, t.data(), t.data() + w, t.data() + 2 * w);
      for (size_t j = 0; j < t.size(); ++j) s[j] += t[j];
    }
    for (size_t j = 0; j < w; ++j) {
      out0[c0 + static_cast<int64_t>(j)] = static_cast<float>(s[j]);
      out1[c0 + static_cast<int64_t>(j)] = static_cast<float>(s[w + j]);
      if (out2 != nullptr) out2[c0 + static_cast<int64_t>(j)] = static_cast<float>(s[2 * w + j]);
    }
  });
}

const float* fp(const at::Tensor& t) { return t.data_ptr<float>(); }
float* fp_mut(at::Tensor& t) { return t.data_ptr<float>(); }

// (gy, x, γ, y, μ, r) → (gx, gγ, gβ); differentiable once more (its backward is the double backward).
struct BnReluBackward : public torch::autograd::Function<BnReluBackward> {
  static variable_list forward(AutogradContext* ctx, const at::Tensor& gy_in, const at::Tensor& x_in,
                               const at::Tensor& weight, const at::Tensor& y, const at::Tensor& mean,
                               const at::Tensor& rstd) {
    const at::Tensor gy = gy_in.contiguous(), x = x_in.contiguous();
    const int64_t n = x.size(0), c = x.size(1);
    at::Tensor sum_gz = at::empty({c}, x.options()), sum_gzx = at::empty({c}, x.options());
    channel_sums(fp(gy), fp(y), nullptr, fp(x), fp(mean), fp(rstd), n, c, fp_mut(sum_gz), fp_mut(sum_gzx), nullptr);
    // gx = k1·gz + k2·x̂ + k3 per channel.
    const at::Tensor w = weight.contiguous();
    std::vector<float> k1(static_cast<size_t>(c)), k2(static_cast<size_t>(c)), k3(static_cast<size_t>(c));
    const float inv_n = 1.f / static_cast<float>(n);
    for (int64_t j = 0; j < c; ++j) {
      const float wr = fp(w)[j] * fp(rstd)[j];
      k1[static_cast<size_t>(j)] = wr;
      k2[static_cast<size_t>(j)] = -wr * fp(sum_gzx)[j] * inv_n;
      k3[static_cast<size_t>(j)] = -wr * fp(sum_gz)[j] * inv_n;
    }
    at::Tensor gx = at::empty_like(x);
    const float *pg = fp(gy), *px = fp(x), *py = fp(y), *pm = fp(mean), *pr = fp(rstd);
    float* po = fp_mut(gx);
    over_rows(n, c, [&](int64_t i0, int64_t i1) {
      rows_backward(pg + i0 * c, py + i0 * c, px + i0 * c, po + i0 * c, i1 - i0, c, pm, pr, k1.data(), k2.data(),
                    k3.data());
    });
    ctx->save_for_backward({gy, x, weight});
    ctx->saved_data["y"] = y;
    ctx->saved_data["mean"] = mean;
    ctx->saved_data["rstd"] = rstd;
    // Detached: the returned tensors become this node's outputs (their grad_fn is this node), and
    // holding them here would make a cycle that keeps every meta-step's graph alive.
    ctx->saved_data["sum_gz"] = sum_gz.detach();
    ctx->saved_data["sum_gzx"] = sum_gzx.detach();
    return {gx, sum_gzx, sum_gz};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    PM_CHECK(!at::GradMode::is_enabled(),
             "batch_norm_relu: a third derivative was asked for; its double backward is the last one it has");
    const auto saved = ctx->get_saved_variables();
    const at::Tensor& gy = saved[0];
    const at::Tensor x = saved[1].contiguous();
    const at::Tensor w = saved[2].contiguous();
    const at::Tensor y = ctx->saved_data["y"].toTensor();
    const at::Tensor mean = ctx->saved_data["mean"].toTensor();
    const at::Tensor rstd = ctx->saved_data["rstd"].toTensor();
    const at::Tensor sum_gz = ctx->saved_data["sum_gz"].toTensor();
    const at::Tensor sum_gzx = ctx->saved_data["sum_gzx"].toTensor();
    const int64_t n = x.size(0), c = x.size(1);
    const at::Tensor ggx = grads[0].defined() ? grads[0].contiguous() : at::zeros_like(x);
    const at::Tensor ggw = grads[1].defined() ? grads[1].contiguous() : at::zeros({c}, x.options());
    const at::Tensor ggb = grads[2].defined() ? grads[2].contiguous() : at::zeros({c}, x.options());
    at::Tensor sg = at::empty({c}, x.options()), st = at::empty({c}, x.options()), ss = at::empty({c}, x.options());
    // G = Σ ggx, T = Σ ggx·x̂, S = Σ ggx·gz (gz = m·gy).
    channel_sums(fp(gy), fp(y), fp(ggx), fp(x), fp(mean), fp(rstd), n, c, fp_mut(sg), fp_mut(st), fp_mut(ss));
    const float inv_n = 1.f / static_cast<float>(n);
    std::vector<float> k(static_cast<size_t>(7 * c));  // c0 c1 c2 c3 d0 d2 d3, each [c]
    float *c0 = k.data(), *c1 = c0 + c, *c2 = c1 + c, *c3 = c2 + c, *d0 = c3 + c, *d2 = d0 + c, *d3 = d2 + c;
    at::Tensor gw = at::empty({c}, x.options());
    for (int64_t j = 0; j < c; ++j) {
      const int64_t u = j;
      const float g = fp(w)[j], r = fp(rstd)[j], a = fp(sum_gz)[j] * inv_n, b = fp(sum_gzx)[j] * inv_n;
      const float G = fp(sg)[j], T = fp(st)[j], S = fp(ss)[j], hw = fp(ggw)[j], hb = fp(ggb)[j];
      const float grr = g * r * r, core = S - a * G - b * T;
      c0[u] = -grr * core * inv_n + 2.f * grr * b * T * inv_n - hw * r * b;
      c1[u] = -grr * T * inv_n + hw * r;
      c2[u] = -grr * b;
      c3[u] = grr * (a * T + b * G) * inv_n - hw * r * a;
      d2[u] = g * r;
      d0[u] = -g * r * T * inv_n + hw;
      d3[u] = -g * r * G * inv_n + hb;
      fp_mut(gw)[j] = r * core;
    }
    at::Tensor g_gy = at::empty_like(x), g_x = at::empty_like(x);
    const float *pg = fp(gy), *px = fp(x), *py = fp(y), *pm = fp(mean), *pr = fp(rstd), *ph = fp(ggx);
    float *oy = fp_mut(g_gy), *ox = fp_mut(g_x);
    over_rows(n, c, [&](int64_t i0, int64_t i1) {
      const int64_t o = i0 * c;
      rows_double_backward(pg + o, py + o, px + o, ph + o, ox + o, oy + o, i1 - i0, c, pm, pr, k.data());
    });
    return {g_gy, g_x, gw, at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

struct BnRelu : public torch::autograd::Function<BnRelu> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x_in, const at::Tensor& weight,
                            const at::Tensor& bias, const at::Tensor* running_mean, const at::Tensor* running_var,
                            double momentum, double eps) {
    const at::Tensor x = x_in.contiguous();
    const int64_t n = x.size(0), c = x.size(1);
    at::Tensor mean = at::empty({c}, x.options()), rstd = at::empty({c}, x.options()),
               var = at::empty({c}, x.options());
    channel_stats(fp(x), n, c, eps, fp_mut(mean), fp_mut(rstd), fp_mut(var));
    const at::Tensor w = weight.contiguous(), b = bias.contiguous();
    std::vector<float> scale(static_cast<size_t>(c)), shift(static_cast<size_t>(c));
    for (int64_t j = 0; j < c; ++j) {
      scale[static_cast<size_t>(j)] = fp(w)[j] * fp(rstd)[j];
      shift[static_cast<size_t>(j)] = fp(b)[j] - fp(mean)[j] * scale[static_cast<size_t>(j)];
    }
    at::Tensor y = at::empty_like(x);
    const float* px = fp(x);
    float* py = fp_mut(y);
    over_rows(n, c, [&](int64_t i0, int64_t i1) {
      rows_forward(px + i0 * c, py + i0 * c, i1 - i0, c, scale.data(), shift.data());
    });
    // The running statistics come as pointers: apply() takes no undefined tensor argument.
    if (running_mean->defined()) running_mean->mul_(1 - momentum).add_(mean, momentum);
    if (running_var->defined()) running_var->mul_(1 - momentum).add_(var, momentum);
    // x_in, not its contiguous copy: the backward passes it on as an input of BnReluBackward,
    // whose double backward reaches x through it (a copy has no history).
    ctx->save_for_backward({x_in, weight, y});
    ctx->saved_data["mean"] = mean;
    ctx->saved_data["rstd"] = rstd;
    return y;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor mean = ctx->saved_data["mean"].toTensor();
    const at::Tensor rstd = ctx->saved_data["rstd"].toTensor();
    // y enters only as the ReLU mask: no gradient flows through it.
    const variable_list g = BnReluBackward::apply(grads[0], saved[0], saved[1], saved[2].detach(), mean, rstd);
    return {g[0], g[1], g[2], at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

}  // namespace

bool fused_kernels_enabled() { return g_fused.load(); }
void set_fused_kernels(bool on) { g_fused.store(on); }

at::Tensor batch_norm_relu(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                           const at::Tensor& running_mean, const at::Tensor& running_var, double momentum, double eps) {
  PM_CHECK(x.dim() == 2 && weight.dim() == 1 && weight.size(0) == x.size(1) && bias.sizes() == weight.sizes(),
           "batch_norm_relu: expected rows [N, C] with weight and bias [C], got ", x.sizes(), ", ", weight.sizes(),
           ", ", bias.sizes());
  const auto fits = [&](const at::Tensor& t) {
    return !t.defined() || (t.device().is_cpu() && t.scalar_type() == at::kFloat && t.layout() == at::kStrided);
  };
  if (g_fused.load() && x.size(0) > 1 && fits(x) && fits(weight) && fits(bias) && fits(running_mean) &&
      fits(running_var) && (!running_mean.defined() || running_mean.is_contiguous()) &&
      (!running_var.defined() || running_var.is_contiguous())) {
    return BnRelu::apply(x, weight, bias, &running_mean, &running_var, momentum, eps);
  }
  return at::relu(at::batch_norm(x, weight, bias, running_mean, running_var, /*training=*/true, momentum, eps,
                                 /*cudnn_enabled=*/true));
}

}  // namespace pointmaml
