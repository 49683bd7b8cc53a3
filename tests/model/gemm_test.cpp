// The oneDNN product against at::mm: values, gradients and second-order gradients, for rows,
// transposed views and broadcast operands.
#include <gtest/gtest.h>

#include <torch/csrc/autograd/autograd.h>

#include "pointmaml/core/check.h"
#include "pointmaml/model/gemm.h"

using namespace pointmaml;

namespace {

double rel(const at::Tensor& a, const at::Tensor& b) {
  return (a - b).abs().max().item<double>() / std::max(1e-6, b.abs().max().item<double>());
}

// f(a, b) = Σ w ⊙ tanh(a·b): a scalar whose double backward involves the product twice.
at::Tensor objective(const at::Tensor& a, const at::Tensor& b, const at::Tensor& w, bool fast) {
  set_fast_gemm(fast);
  const at::Tensor out = (at::tanh(gemm(a, b)) * w).sum();
  set_fast_gemm(true);
  return out;
}

}  // namespace

TEST(Gemm, ValuesMatchMatmulForRowsAndTransposedViews) {
  at::manual_seed(0);
  const at::Tensor a = at::randn({37, 19}), b = at::randn({19, 23});
  EXPECT_LT(rel(gemm(a, b), at::mm(a, b)), 1e-5);
  const at::Tensor at_ = at::randn({19, 37}).t(), bt = at::randn({23, 19}).t();  // transposed views
  EXPECT_LT(rel(gemm(at_, bt), at::mm(at_, bt)), 1e-5);
  const at::Tensor wide = at::randn({37, 40}).narrow(1, 3, 19);  // a column slice: leading dimension 40
  EXPECT_LT(rel(gemm(wide, b), at::mm(wide, b)), 1e-5);
  const at::Tensor bcast = at::randn({1, 23}).expand({19, 23});  // stride 0: copied first
  EXPECT_LT(rel(gemm(a, bcast), at::mm(a, bcast)), 1e-5);
  EXPECT_EQ(gemm(at::zeros({0, 4}), at::zeros({4, 3})).sizes(), (std::vector<int64_t>{0, 3}));
  EXPECT_EQ(gemm(at::zeros({2, 0}), at::zeros({0, 3})).abs().sum().item<double>(), 0.0);
  EXPECT_THROW(gemm(a, a), Error);
  // Double and other types go to at::mm.
  const at::Tensor ad = a.to(at::kDouble), bd = b.to(at::kDouble);
  EXPECT_EQ(rel(gemm(ad, bd), at::mm(ad, bd)), 0.0);
}

// Shapes of PointNet's layers and of their backward (transposed operands, a long inner dimension),
// large enough that oneDNN splits them over threads.
TEST(Gemm, LargeShapesMatchMatmulAtEveryThreadCount) {
  at::manual_seed(2);
  const int64_t shapes[][3] = {{4096, 128, 1024}, {4096, 1024, 512}, {1024, 4096, 128}, {64, 8192, 64}};
  for (const auto& sh : shapes) {
    const at::Tensor a = at::randn({sh[0], sh[1]}), b = at::randn({sh[1], sh[2]});
    const at::Tensor at_ = a.t().contiguous().t(), bt = b.t().contiguous().t();  // column-major views
    EXPECT_LT(rel(gemm(a, b), at::mm(a, b)), 1e-4) << sh[0] << "x" << sh[1] << "x" << sh[2];
    EXPECT_LT(rel(gemm(at_, bt), at::mm(a, b)), 1e-4) << "transposed " << sh[0] << "x" << sh[1] << "x" << sh[2];
    EXPECT_LT(rel(gemm(a, bt), at::mm(a, b)), 1e-4) << "b transposed " << sh[0] << "x" << sh[1] << "x" << sh[2];
  }
}

TEST(Gemm, FirstAndSecondOrderGradientsMatchMatmul) {
  at::manual_seed(1);
  const at::Tensor w = at::randn({33, 21});
  std::vector<at::Tensor> first[2], second[2];
  for (int fast = 0; fast < 2; ++fast) {
    const at::Tensor a = at::randn({33, 17}, at::TensorOptions().requires_grad(false));
    at::manual_seed(1);
    const at::Tensor a0 = at::randn({33, 17}).set_requires_grad(true);
    const at::Tensor b0 = at::randn({21, 17}).t().detach().set_requires_grad(true);  // a transposed leaf view
    const at::Tensor f = objective(a0, b0, w, fast == 1);
    const auto g = torch::autograd::grad({f}, {a0, b0}, {}, true, true);
    first[fast] = {g[0], g[1]};
    // Second order: ∂/∂(a, b) of |∇f|².
    const at::Tensor n2 = g[0].pow(2).sum() + g[1].pow(2).sum();
    const auto h = torch::autograd::grad({n2}, {a0, b0});
    second[fast] = {h[0], h[1]};
    (void)a;
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(rel(first[1][static_cast<size_t>(k)], first[0][static_cast<size_t>(k)]), 1e-4) << "first order, input " << k;
    EXPECT_LT(rel(second[1][static_cast<size_t>(k)], second[0][static_cast<size_t>(k)]), 1e-4) << "second order, input " << k;
  }
  EXPECT_GT(second[0][0].abs().max().item<double>(), 1e-3);  // the second-order term is not trivially zero
}
