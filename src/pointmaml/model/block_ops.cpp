#include "pointmaml/model/block_ops.h"

#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/model/batch_norm_relu.h"
#include "pointmaml/model/simd_clones.h"

namespace pointmaml {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

bool fits(const at::Tensor& t) {
  return t.device().is_cpu() && t.scalar_type() == at::kFloat && t.layout() == at::kStrided;
}

// best/at = max over `points` rows of width w (leading dimension ld) and the first row reaching it.
PM_SIMD_CLONES void column_argmax(const float* __restrict x, int64_t ld, int64_t points, int64_t w,
                                  float* __restrict best, int32_t* __restrict at) {
  for (int64_t j = 0; j < w; ++j) {
    best[j] = x[j];
    at[j] = 0;
  }
  for (int64_t p = 1; p < points; ++p) {
    const float* __restrict r = x + p * ld;
    const int32_t pi = static_cast<int32_t>(p);
    for (int64_t j = 0; j < w; ++j) {
      const bool gt = r[j] > best[j];
      best[j] = gt ? r[j] : best[j];
      at[j] = gt ? pi : at[j];
    }
  }
}

// Work items of (block, channel range): channels in chunks of ≥ 64 so each thread reads whole lines.
template <class F>
void over_blocks_and_channels(int64_t blocks, int64_t c, const F& f) {
  const int64_t chunk = std::max<int64_t>(64, (c + 3) / 4), chunks = (c + chunk - 1) / chunk;
  at::parallel_for(0, blocks * chunks, 1, [&](int64_t i0, int64_t i1) {
    for (int64_t i = i0; i < i1; ++i) {
      const int64_t b = i / chunks, c0 = (i % chunks) * chunk;
      f(b, c0, std::min(c, c0 + chunk) - c0);
    }
  });
}

// rows[b·P + winner[b, j], j] += g[b, j].
void scatter_add_winners(at::Tensor& rows, const at::Tensor& g_in, const at::Tensor& winner, int64_t points) {
  const at::Tensor g = g_in.contiguous();
  const int64_t blocks = winner.size(0), c = winner.size(1);
  const float* pg = g.data_ptr<float>();
  const int32_t* pw = winner.data_ptr<int32_t>();
  float* po = rows.data_ptr<float>();
  for (int64_t b = 0; b < blocks; ++b)
    for (int64_t j = 0; j < c; ++j) po[(b * points + pw[b * c + j]) * c + j] += pg[b * c + j];
}

// out[b, j] = rows[b·P + winner[b, j], j].
at::Tensor gather_winners(const at::Tensor& rows_in, const at::Tensor& winner, int64_t points) {
  const at::Tensor rows = rows_in.contiguous();
  const int64_t blocks = winner.size(0), c = winner.size(1);
  at::Tensor out = at::empty({blocks, c}, rows.options());
  const float* pr = rows.data_ptr<float>();
  const int32_t* pw = winner.data_ptr<int32_t>();
  float* po = out.data_ptr<float>();
  for (int64_t b = 0; b < blocks; ++b)
    for (int64_t j = 0; j < c; ++j) po[b * c + j] = pr[(b * points + pw[b * c + j]) * c + j];
  return out;
}

// (g_rows [B·P, C] or undefined, g_pooled [B, C]) → g_rows + g_pooled at each block's winning rows;
// its backward: (gg, gg gathered at the winners).
struct RowsAndMaxBackward : public torch::autograd::Function<RowsAndMaxBackward> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& g_rows, const at::Tensor& g_pooled,
                            const at::Tensor& winner, int64_t points) {
    const int64_t blocks = winner.size(0), c = winner.size(1);
    at::Tensor out = g_rows.defined() ? g_rows.contiguous().clone()
                                      : at::zeros({blocks * points, c}, winner.options().dtype(at::kFloat));
    if (g_pooled.defined()) scatter_add_winners(out, g_pooled, winner, points);
    ctx->saved_data["winner"] = winner;
    ctx->saved_data["points"] = points;
    return out;
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    PM_CHECK(!at::GradMode::is_enabled(), "block_max: a third derivative was asked for; it has two");
    const at::Tensor winner = ctx->saved_data["winner"].toTensor();
    const at::Tensor pooled = gather_winners(grads[0], winner, ctx->saved_data["points"].toInt());
    return {grads[0], pooled, at::Tensor(), at::Tensor()};
  }
};

// h → (h, block max of h), the max's winning rows found once: the rows' own gradient and the
// pooled one meet in one pass here, instead of the engine adding a dense scatter of the pooled
// gradient to the rows' gradient. block_max alone leaves the rows' output unused.
struct RowsAndMax : public torch::autograd::Function<RowsAndMax> {
  static variable_list forward(AutogradContext* ctx, const at::Tensor& h_in, int64_t blocks) {
    const at::Tensor h = h_in.contiguous();
    const int64_t c = h.size(1), points = h.size(0) / blocks;
    at::Tensor out = at::empty({blocks, c}, h.options());
    at::Tensor winner = at::empty({blocks, c}, h.options().dtype(at::kInt));
    const float* ph = h.data_ptr<float>();
    float* po = out.data_ptr<float>();
    int32_t* pw = winner.data_ptr<int32_t>();
    over_blocks_and_channels(blocks, c, [&](int64_t b, int64_t c0, int64_t w) {
      column_argmax(ph + b * points * c + c0, c, points, w, po + b * c + c0, pw + b * c + c0);
    });
    ctx->saved_data["winner"] = winner;
    ctx->saved_data["points"] = points;
    return {h_in, out};
  }
  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const at::Tensor winner = ctx->saved_data["winner"].toTensor();
    return {RowsAndMaxBackward::apply(grads[0], grads[1], winner, ctx->saved_data["points"].toInt()), at::Tensor()};
  }
};

// The i-th element's uniform in [0, 1): 24 bits of a 32-bit integer hash (Wellons' lowbias32,
// applied twice with the seed's two halves) of its index; 32-bit products vectorise (AVX2).
PM_SIMD_CLONES void dropout_mask(uint64_t seed, int64_t i0, int64_t n, float drop_below, float scale,
                                 float* __restrict mask) {
  const uint32_t lo = static_cast<uint32_t>(seed), hi = static_cast<uint32_t>(seed >> 32);
  for (int64_t i = 0; i < n; ++i) {
    uint32_t z = static_cast<uint32_t>(i0 + i) * 0x9E3779B9u + lo;
    z ^= z >> 16;
    z *= 0x7feb352du;
    z ^= z >> 15;
    z *= 0x846ca68bu;
    z ^= z >> 16;
    z ^= hi;
    z *= 0x7feb352du;
    z ^= z >> 15;
    z *= 0x846ca68bu;
    z ^= z >> 16;
    const float u = static_cast<float>(z >> 8) * (1.f / 16777216.f);
    mask[i] = u < drop_below ? 0.f : scale;
  }
}

}  // namespace

std::pair<at::Tensor, at::Tensor> rows_and_block_max(const at::Tensor& h, int64_t blocks) {
  PM_CHECK(h.dim() == 2 && blocks > 0 && h.size(0) % blocks == 0, "block_max: expected rows [B·P, C] of ", blocks,
           " blocks, got ", h.sizes());
  if (!fused_kernels_enabled() || !fits(h) || h.size(0) == 0 || h.size(1) == 0 || h.size(0) / blocks > INT32_MAX)
    return {h, h.view({blocks, -1, h.size(1)}).amax(1)};  // amax, not max: max also finds indices, 10-25x slower
  const variable_list out = RowsAndMax::apply(h, blocks);
  return {out[0], out[1]};
}

at::Tensor block_max(const at::Tensor& h, int64_t blocks) { return rows_and_block_max(h, blocks).second; }

at::Tensor dropout(const at::Tensor& x, double p, const c10::optional<at::Generator>& generator) {
  PM_CHECK(p >= 0 && p < 1, "dropout: expected 0 ≤ p < 1, got ", p);
  if (p == 0) return x;
  if (!fused_kernels_enabled() || !fits(x)) {
    if (!generator) return at::dropout(x, p, /*train=*/true);
    return x * at::empty_like(x).bernoulli_(1.0 - p, generator).div_(1.0 - p);
  }
  const uint64_t seed =
      static_cast<uint64_t>(at::randint(0, int64_t{1} << 62, {1}, generator, at::kLong).item<int64_t>());
  at::Tensor mask = at::empty(x.sizes(), x.options());
  float* pm = mask.data_ptr<float>();
  const float drop_below = static_cast<float>(p), scale = static_cast<float>(1.0 / (1.0 - p));
  at::parallel_for(0, mask.numel(), 1 << 15,
                   [&](int64_t i0, int64_t i1) { dropout_mask(seed, i0, i1 - i0, drop_below, scale, pm + i0); });
  return x * mask;
}

}  // namespace pointmaml
