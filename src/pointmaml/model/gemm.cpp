#include "pointmaml/model/gemm.h"

#include <torch/csrc/autograd/custom_function.h>

#include <atomic>

#include "pointmaml/core/check.h"

#ifdef POINTMAML_DNNL
#include <dnnl.h>
#endif

namespace pointmaml {
namespace {

std::atomic<bool> g_fast{true};

#ifdef POINTMAML_DNNL
// How sgemm reads a 2-D tensor in place: 'N' rows with leading dimension ld, or 'T' (a transposed
// view). Anything else (broadcast, odd strides) is copied to rows first.
at::Tensor operand(const at::Tensor& t, char& trans, int64_t& ld) {
  const int64_t rows = t.size(0), cols = t.size(1);
  if (t.stride(1) == 1 && t.stride(0) >= std::max<int64_t>(1, cols)) {
    trans = 'N';
    ld = t.stride(0);
    return t;
  }
  if (t.stride(0) == 1 && t.stride(1) >= std::max<int64_t>(1, rows)) {
    trans = 'T';
    ld = t.stride(1);
    return t;
  }
  trans = 'N';
  ld = std::max<int64_t>(1, cols);
  return t.contiguous();
}

// c = a·b + beta·c (c: [m, n] rows, written in place).
void gemm_into(const at::Tensor& a_in, const at::Tensor& b_in, at::Tensor& c, float beta) {
  const int64_t m = a_in.size(0), k = a_in.size(1), n = b_in.size(1);
  if (m == 0 || n == 0) return;
  if (k == 0) {
    if (beta == 0.f) c.zero_();
    return;
  }
  char ta = 'N', tb = 'N';
  int64_t lda = 0, ldb = 0;
  const at::Tensor a = operand(a_in, ta, lda), b = operand(b_in, tb, ldb);
  const dnnl_status_t st = dnnl_sgemm(ta, tb, m, n, k, 1.f, a.data_ptr<float>(), lda, b.data_ptr<float>(), ldb, beta,
                                      c.data_ptr<float>(), n);
  PM_CHECK(st == dnnl_success, "gemm: oneDNN sgemm failed with status ", static_cast<int>(st), " for [", m, ",", k,
           "]·[", k, ",", n, "]");
}

at::Tensor raw_gemm(const at::Tensor& a, const at::Tensor& b) {
  at::Tensor c = at::empty({a.size(0), b.size(1)}, a.options());
  gemm_into(a, b, c, 0.f);
  return c;
}

struct DnnlMm;

// The backward of y = a·b as one node: (ga, gb) = (g·bᵀ, aᵀ·g). Second-order MAML differentiates
// it once more, and then g gets its gradient from both products: as one node they are summed in
// the GEMM that writes it (β = 1) instead of autograd adding two [m, n] results (the adds were
// 11% of a paper-shape meta-step).
struct DnnlMmGrads : public torch::autograd::Function<DnnlMmGrads> {
  static torch::autograd::variable_list forward(torch::autograd::AutogradContext* ctx, const at::Tensor& g,
                                                const at::Tensor& a, const at::Tensor& b) {
    ctx->save_for_backward({g, a, b});
    return {raw_gemm(g, b.t()), raw_gemm(a.t(), g)};
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads);
};

struct DnnlMm : public torch::autograd::Function<DnnlMm> {
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& a, const at::Tensor& b) {
    ctx->save_for_backward({a, b});
    return raw_gemm(a, b);
  }
  // d(a·b) = da·b + a·db: both in one differentiable node, so a graph is recorded for double backward.
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor &a = saved[0], &b = saved[1], &g = grads[0];
    const bool want_a = ctx->needs_input_grad(0), want_b = ctx->needs_input_grad(1);
    if (want_a && want_b) {
      auto both = DnnlMmGrads::apply(g, a, b);
      return {both[0], both[1]};
    }
    return {want_a ? DnnlMm::apply(g, b.t()) : at::Tensor(), want_b ? DnnlMm::apply(a.t(), g) : at::Tensor()};
  }
};

// (ga, gb) = (g·bᵀ, aᵀ·g): dg = Gga·b + a·Ggb, da = g·Ggbᵀ, db = Ggaᵀ·g. Differentiated again
// (a third order), through DnnlMm; otherwise with raw GEMMs, dg's two products in one buffer.
torch::autograd::variable_list DnnlMmGrads::backward(torch::autograd::AutogradContext* ctx,
                                                     torch::autograd::variable_list grads) {
  const auto saved = ctx->get_saved_variables();
  const at::Tensor &g = saved[0], &a = saved[1], &b = saved[2];
  const at::Tensor &gga = grads[0], &ggb = grads[1];
  const bool has_a = gga.defined(), has_b = ggb.defined();
  at::Tensor dg, da, db;
  if (at::GradMode::is_enabled()) {
    if (ctx->needs_input_grad(0)) {
      if (has_a) dg = DnnlMm::apply(gga, b);
      if (has_b) dg = dg.defined() ? dg + DnnlMm::apply(a, ggb) : DnnlMm::apply(a, ggb);
    }
    if (ctx->needs_input_grad(1) && has_b) da = DnnlMm::apply(g, ggb.t());
    if (ctx->needs_input_grad(2) && has_a) db = DnnlMm::apply(gga.t(), g);
  } else {
    if (ctx->needs_input_grad(0) && (has_a || has_b)) {
      dg = at::empty(g.sizes(), g.options());
      if (has_a) gemm_into(gga, b, dg, 0.f);
      if (has_b) gemm_into(a, ggb, dg, has_a ? 1.f : 0.f);
    }
    if (ctx->needs_input_grad(1) && has_b) da = raw_gemm(g, ggb.t());
    if (ctx->needs_input_grad(2) && has_a) db = raw_gemm(gga.t(), g);
  }
  return {dg, da, db};
}
#endif

}  // namespace

bool fast_gemm_enabled() {
#ifdef POINTMAML_DNNL
  return g_fast.load();
#else
  return false;
#endif
}

void set_fast_gemm(bool on) { g_fast.store(on); }

at::Tensor gemm(const at::Tensor& a, const at::Tensor& b) {
  PM_CHECK(a.dim() == 2 && b.dim() == 2 && a.size(1) == b.size(0), "gemm: expected [M,K]·[K,N], got ", a.sizes(), "·",
           b.sizes());
#ifdef POINTMAML_DNNL
  if (g_fast.load() && a.device().is_cpu() && b.device().is_cpu() && a.scalar_type() == at::kFloat &&
      b.scalar_type() == at::kFloat && !a.is_sparse() && !b.is_sparse()) {
    return DnnlMm::apply(a, b);
  }
#endif
  return at::mm(a, b);
}

}  // namespace pointmaml
