// The oneDNN product against at::mm: values, gradients and second-order gradients, for rows,
// transposed views and broadcast operands. A build without libdnnl has no fast path (gemm() is
// at::mm): the comparisons skip there rather than compare at::mm with itself.
#include "pointmaml/model/gemm.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include "pointmaml/core/check.h"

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

// gemm() goes through oneDNN: this build has libdnnl (POINTMAML_DNNL) and the switch is on.
bool has_fast_path() {
  set_fast_gemm(true);
  return fast_gemm_enabled();
}

constexpr const char* kNoFastPath = "this build has no libdnnl: gemm() is at::mm, nothing to compare it with";

// Sets the ATen/OpenMP thread count for a scope and restores the one before.
struct ThreadCount {
  explicit ThreadCount(int n) : before_(at::get_num_threads()) { at::set_num_threads(n); }
  ~ThreadCount() { at::set_num_threads(before_); }
  int before_;
};

}  // namespace

// What holds on every build, fast path or not.
TEST(Gemm, EmptyShapesAndMismatchedOperands) {
  EXPECT_EQ(gemm(at::zeros({0, 4}), at::zeros({4, 3})).sizes(), (std::vector<int64_t>{0, 3}));
  EXPECT_EQ(gemm(at::zeros({2, 0}), at::zeros({0, 3})).abs().sum().item<double>(), 0.0);
  const at::Tensor a = at::randn({37, 19});
  EXPECT_THROW(gemm(a, a), Error);
}

TEST(Gemm, ValuesMatchMatmulForRowsAndTransposedViews) {
  if (!has_fast_path()) GTEST_SKIP() << kNoFastPath;
  at::manual_seed(0);
  const at::Tensor a = at::randn({37, 19}), b = at::randn({19, 23});
  EXPECT_LT(rel(gemm(a, b), at::mm(a, b)), 1e-5);
  const at::Tensor at_ = at::randn({19, 37}).t(), bt = at::randn({23, 19}).t();  // transposed views
  EXPECT_LT(rel(gemm(at_, bt), at::mm(at_, bt)), 1e-5);
  const at::Tensor wide = at::randn({37, 40}).narrow(1, 3, 19);  // a column slice: leading dimension 40
  EXPECT_LT(rel(gemm(wide, b), at::mm(wide, b)), 1e-5);
  const at::Tensor bcast = at::randn({1, 23}).expand({19, 23});  // stride 0: copied first
  EXPECT_LT(rel(gemm(a, bcast), at::mm(a, bcast)), 1e-5);
  // Double and other types go to at::mm.
  const at::Tensor ad = a.to(at::kDouble), bd = b.to(at::kDouble);
  EXPECT_EQ(rel(gemm(ad, bd), at::mm(ad, bd)), 0.0);
}

// Shapes of PointNet's layers and of their backward (transposed operands, a long inner dimension),
// large enough that oneDNN splits them over threads: at 1, 2, 3 and 4 threads (an odd split, and
// more threads than this 2-core machine's cores), the count restored afterwards.
TEST(Gemm, LargeShapesMatchMatmulAtEveryThreadCount) {
  if (!has_fast_path()) GTEST_SKIP() << kNoFastPath;
  at::manual_seed(2);
  const int64_t shapes[][3] = {{4096, 128, 1024}, {4096, 1024, 512}, {1024, 4096, 128}, {64, 8192, 64}};
  const int before = at::get_num_threads();
  for (const int threads : {1, 2, 3, 4}) {
    const ThreadCount scope(threads);
    ASSERT_EQ(at::get_num_threads(), threads);
    for (const auto& sh : shapes) {
      const at::Tensor a = at::randn({sh[0], sh[1]}), b = at::randn({sh[1], sh[2]});
      const at::Tensor at_ = a.t().contiguous().t(), bt = b.t().contiguous().t();  // column-major views
      const at::Tensor want = at::mm(a, b);
      const std::string where = cat(sh[0], "x", sh[1], "x", sh[2], " at ", threads, " threads");
      EXPECT_LT(rel(gemm(a, b), want), 1e-4) << where;
      EXPECT_LT(rel(gemm(at_, bt), want), 1e-4) << "transposed " << where;
      EXPECT_LT(rel(gemm(a, bt), want), 1e-4) << "b transposed " << where;
    }
  }
  EXPECT_EQ(at::get_num_threads(), before);
}

TEST(Gemm, FirstSecondAndThirdOrderGradientsMatchMatmul) {
  if (!has_fast_path()) GTEST_SKIP() << kNoFastPath;
  at::manual_seed(1);
  const at::Tensor w = at::randn({33, 21});
  std::vector<at::Tensor> first[2], second[2], third[2];
  for (int fast = 0; fast < 2; ++fast) {
    const at::Tensor a = at::randn({33, 17}, at::TensorOptions().requires_grad(false));
    at::manual_seed(1);
    const at::Tensor a0 = at::randn({33, 17}).set_requires_grad(true);
    const at::Tensor b0 = at::randn({21, 17}).t().detach().set_requires_grad(true);  // a transposed leaf view
    const at::Tensor f = objective(a0, b0, w, fast == 1);
    const auto g = torch::autograd::grad({f}, {a0, b0}, {}, true, true);
    first[fast] = {g[0], g[1]};
    // Second order: ∂/∂(a, b) of |∇f|² (the backward's products in one node, their sum in one
    // GEMM); third: of |that|² (the node differentiated again, as no caller does today).
    const at::Tensor n2 = g[0].pow(2).sum() + g[1].pow(2).sum();
    const auto plain = torch::autograd::grad({n2}, {a0, b0}, {}, true, false);  // as MAML's last backward
    const auto h = torch::autograd::grad({n2}, {a0, b0}, {}, true, true);
    second[fast] = {plain[0], plain[1], h[0], h[1]};
    const at::Tensor n3 = h[0].pow(2).sum() + h[1].pow(2).sum();
    const auto t3 = torch::autograd::grad({n3}, {a0, b0});
    third[fast] = {t3[0], t3[1]};
    (void)a;
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(rel(first[1][static_cast<size_t>(k)], first[0][static_cast<size_t>(k)]), 1e-4)
        << "first order, input " << k;
    for (int graph = 0; graph < 2; ++graph)
      EXPECT_LT(rel(second[1][static_cast<size_t>(2 * graph + k)], second[0][static_cast<size_t>(2 * graph + k)]), 1e-4)
          << "second order, input " << k << (graph ? ", a graph recorded" : "");
    EXPECT_LT(rel(third[1][static_cast<size_t>(k)], third[0][static_cast<size_t>(k)]), 1e-4)
        << "third order, input " << k;
  }
  EXPECT_GT(second[0][0].abs().max().item<double>(), 1e-3);  // the second-order term is not trivially zero
}
