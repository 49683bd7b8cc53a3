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

at::Tensor raw_gemm(const at::Tensor& a_in, const at::Tensor& b_in) {
  const int64_t m = a_in.size(0), k = a_in.size(1), n = b_in.size(1);
  at::Tensor c = at::empty({m, n}, a_in.options());
  if (m == 0 || n == 0) return c;
  if (k == 0) return c.zero_();
  char ta = 'N', tb = 'N';
  int64_t lda = 0, ldb = 0;
  const at::Tensor a = operand(a_in, ta, lda), b = operand(b_in, tb, ldb);
  const dnnl_status_t st =
      dnnl_sgemm(ta, tb, m, n, k, 1.f, a.data_ptr<float>(), lda, b.data_ptr<float>(), ldb, 0.f, c.data_ptr<float>(), n);
  PM_CHECK(st == dnnl_success, "gemm: oneDNN sgemm failed with status ", static_cast<int>(st), " for [", m, ",", k,
           "]·[", k, ",", n, "]");
  return c;
}

struct DnnlMm : public torch::autograd::Function<DnnlMm> {
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& a, const at::Tensor& b) {
    ctx->save_for_backward({a, b});
    return raw_gemm(a, b);
  }
  // d(a·b) = da·b + a·db: both through DnnlMm again, so a graph is recorded for double backward.
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor& a = saved[0];
    const at::Tensor& b = saved[1];
    const at::Tensor& g = grads[0];
    at::Tensor ga, gb;
    if (ctx->needs_input_grad(0)) ga = DnnlMm::apply(g, b.t());
    if (ctx->needs_input_grad(1)) gb = DnnlMm::apply(a.t(), g);
    return {ga, gb};
  }
};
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
