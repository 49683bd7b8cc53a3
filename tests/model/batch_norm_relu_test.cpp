// The fused batch norm + ReLU against at::relu(at::batch_norm(...)): values, running statistics,
// gradients and second-order gradients (what second-order MAML takes), on one and two threads,
// for offset inputs (where a naive variance loses digits), narrow and wide rows.
#include "pointmaml/model/batch_norm_relu.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <vector>

#include "pointmaml/core/check.h"

using namespace pointmaml;

namespace {

double rel(const at::Tensor& a, const at::Tensor& b) {
  return (a - b).abs().max().item<double>() / std::max(1e-6, b.abs().max().item<double>());
}

struct ThreadCount {
  explicit ThreadCount(int n) : before_(at::get_num_threads()) { at::set_num_threads(n); }
  ~ThreadCount() { at::set_num_threads(before_); }
  int before_;
};

struct Switch {
  explicit Switch(bool on) { set_fused_kernels(on); }
  ~Switch() { set_fused_kernels(true); }
};

struct Inputs {
  at::Tensor x, weight, bias, upstream;  // upstream: the next layer's weights, so gy depends on a leaf
};

Inputs in_double(const Inputs& in) {
  const auto d = [](const at::Tensor& t) { return t.detach().to(at::kDouble).requires_grad_(true); };
  return {d(in.x), d(in.weight), d(in.bias), d(in.upstream)};
}

Inputs inputs(int64_t n, int64_t c, uint64_t seed) {
  at::manual_seed(seed);
  Inputs in;
  in.x = (at::randn({n, c}) * 3 + 40).requires_grad_(true);  // offset mean: the shifted variance keeps its digits
  in.weight = (at::rand({c}) + 0.5).requires_grad_(true);
  in.bias = (at::randn({c}) * 0.3).requires_grad_(true);
  in.upstream = at::randn({c, 5}).requires_grad_(true);
  return in;
}

// Second-order objective of MAML's shape: L = Σ tanh(y·U), its gradient g with a graph, then
// M = Σ v ⊙ g (a fixed random direction per gradient), differentiated with respect to x, γ, β, U.
std::vector<at::Tensor> second_order(const Inputs& in, bool fused) {
  const Switch sw(fused);
  const at::Tensor y = batch_norm_relu(in.x, in.weight, in.bias, {}, {}, 0.1, 1e-5);
  const at::Tensor loss = at::tanh(at::mm(y, in.upstream)).sum();
  const auto g = torch::autograd::grad({loss}, {in.x, in.weight, in.bias}, {}, true, true);
  at::manual_seed(7);
  at::Tensor m = at::zeros({}, in.x.options());
  for (const auto& t : g) m = m + (t * at::randn(t.sizes()).to(t.scalar_type())).sum();
  std::vector<at::Tensor> out(g.begin(), g.end());
  const auto gg = torch::autograd::grad({m}, {in.x, in.weight, in.bias, in.upstream}, {}, false, false, true);
  for (const auto& t : gg) out.push_back(t.defined() ? t : at::zeros({}));
  out.insert(out.begin(), y.detach());
  return out;
}

}  // namespace

TEST(BatchNormRelu, ValuesAndRunningStatisticsMatchBatchNormThenRelu) {
  for (const int threads : {1, 2}) {
    const ThreadCount tc(threads);
    for (const auto& shape : std::vector<std::pair<int64_t, int64_t>>{{3, 7}, {300, 64}, {2051, 130}}) {
      const Inputs in = inputs(shape.first, shape.second, 1);
      at::Tensor rm0 = at::randn({shape.second}), rv0 = at::rand({shape.second}) + 1;
      at::Tensor rm1 = rm0.clone(), rv1 = rv0.clone();
      at::Tensor fused, plain;
      {
        const Switch sw(true);
        fused = batch_norm_relu(in.x, in.weight, in.bias, rm0, rv0, 0.1, 1e-5);
      }
      {
        const Switch sw(false);
        plain = batch_norm_relu(in.x, in.weight, in.bias, rm1, rv1, 0.1, 1e-5);
      }
      EXPECT_LT(rel(fused, plain), 1e-5) << shape.first << "x" << shape.second << " threads " << threads;
      EXPECT_LT(rel(rm0, rm1), 1e-5);
      EXPECT_LT(rel(rv0, rv1), 1e-5);
      EXPECT_GT((plain > 0).sum().item<int64_t>(), 0);  // the ReLU keeps some and drops some
      EXPECT_GT((plain == 0).sum().item<int64_t>(), 0);
    }
  }
}

TEST(BatchNormRelu, FirstAndSecondOrderGradientsMatch) {
  for (const int threads : {1, 2}) {
    const ThreadCount tc(threads);
    for (const auto& shape : std::vector<std::pair<int64_t, int64_t>>{{4, 3}, {257, 64}, {1500, 129}}) {
      const Inputs in = inputs(shape.first, shape.second, 3);
      // Against LibTorch's own path in double precision (its fp32 path differs from it by ~1e-4 too).
      const auto fused = second_order(in, true), plain = second_order(in_double(in), false);
      ASSERT_EQ(fused.size(), plain.size());
      const char* names[] = {"y", "gx", "gγ", "gβ", "∂M/∂x", "∂M/∂γ", "∂M/∂β", "∂M/∂U"};
      for (size_t i = 0; i < fused.size(); ++i) {
        EXPECT_LT(rel(fused[i].to(at::kDouble), plain[i]), 1e-4)
            << names[i] << " " << shape.first << "x" << shape.second << " threads " << threads;
      }
      // Each second-order term is really there (not zero on both sides).
      EXPECT_GT(plain[4].abs().max().item<double>(), 0);
      EXPECT_GT(plain[5].abs().max().item<double>(), 0);
      EXPECT_GT(plain[7].abs().max().item<double>(), 0);
    }
  }
}

TEST(BatchNormRelu, AViewAsInputGetsTheSameSecondOrderGradients) {
  // x a transposed view: the kernels read a contiguous copy, the gradients still reach x.
  Inputs in = inputs(200, 24, 8);
  const at::Tensor base = in.x.detach().t().contiguous().requires_grad_(true);  // [24, 200]
  in.x = base.t();                                                              // [200, 24], not contiguous
  ASSERT_FALSE(in.x.is_contiguous());
  const auto fused = second_order(in, true);
  const auto plain = second_order(in, false);
  for (size_t i = 0; i < fused.size(); ++i) EXPECT_LT(rel(fused[i], plain[i]), 2e-3) << "output " << i;
  EXPECT_GT(plain[4].abs().max().item<double>(), 0);
}

TEST(BatchNormRelu, RefusesWhatItCannotDo) {
  const Switch sw(true);
  EXPECT_THROW(batch_norm_relu(at::zeros({4, 3}), at::ones({2}), at::zeros({2}), {}, {}, 0.1, 1e-5), Error);
  // A third derivative is refused with an Error rather than given wrong.
  const Inputs big = inputs(16, 4, 6);
  const at::Tensor y = batch_norm_relu(big.x, big.weight, big.bias, {}, {}, 0.1, 1e-5);
  const auto g = torch::autograd::grad({(y * y).sum()}, {big.x}, {}, true, true);
  EXPECT_THROW(torch::autograd::grad({(g[0] * g[0]).sum()}, {big.x}, {}, true, true), Error);
  EXPECT_NO_THROW(torch::autograd::grad({(g[0] * g[0]).sum()}, {big.x}));
}

TEST(BatchNormRelu, ASecondOrderGraphIsFreedWithItsTensors) {
  // Every meta-step builds such a graph; a reference cycle through a node's saved outputs would
  // keep each one alive (memory growing step after step).
  const Switch sw(true);
  c10::weak_intrusive_ptr<c10::TensorImpl> gx_alive{c10::intrusive_ptr<c10::TensorImpl>()},
      gw_alive{c10::intrusive_ptr<c10::TensorImpl>()};
  {
    const Inputs in = inputs(64, 8, 9);
    const at::Tensor y = batch_norm_relu(in.x, in.weight, in.bias, {}, {}, 0.1, 1e-5);
    const auto g = torch::autograd::grad({(at::mm(y, in.upstream).tanh()).sum()}, {in.x, in.weight}, {}, true, true);
    gx_alive = c10::weak_intrusive_ptr<c10::TensorImpl>(g[0].getIntrusivePtr());
    gw_alive = c10::weak_intrusive_ptr<c10::TensorImpl>(g[1].getIntrusivePtr());
    (g[0].sum() + g[1].sum()).backward();
    EXPECT_FALSE(gw_alive.expired());
  }
  EXPECT_TRUE(gx_alive.expired());
  EXPECT_TRUE(gw_alive.expired());
}
