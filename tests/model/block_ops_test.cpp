// block_max and rows_and_block_max against amax (values, first and second-order gradients, repeated rows) and the
// hashed dropout (its rate, scale, reproducibility, independence of the thread count, its gradient).
#include "pointmaml/model/block_ops.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <cmath>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/model/batch_norm_relu.h"

using namespace pointmaml;

namespace {

double rel(const at::Tensor& a, const at::Tensor& b) {
  return (a - b).abs().max().item<double>() / std::max(1e-6, b.abs().max().item<double>());
}

struct Switch {
  explicit Switch(bool on) { set_fused_kernels(on); }
  ~Switch() { set_fused_kernels(true); }
};

struct ThreadCount {
  explicit ThreadCount(int n) : before_(at::get_num_threads()) { at::set_num_threads(n); }
  ~ThreadCount() { at::set_num_threads(before_); }
  int before_;
};

// MAML's shape of use: h = x·W, pooled per block, a loss through U; its gradient with a graph,
// then a fixed random direction of it differentiated with respect to x, W and U.
// rows: the rows go on to another layer beside the pool (rows_and_block_max), as PointNet's do.
std::vector<at::Tensor> pooled_second_order(const at::Tensor& x, const at::Tensor& w, const at::Tensor& u,
                                            int64_t blocks, bool fused, bool rows) {
  const Switch sw(fused);
  const at::Tensor h = at::mm(x, w);
  at::Tensor loss;
  if (rows) {
    const auto [r, m] = rows_and_block_max(h, blocks);
    const at::Tensor per_point = (r.view({blocks, -1, r.size(1)}) * m.unsqueeze(1)).reshape({-1, r.size(1)});
    loss = at::tanh(at::mm(per_point, u)).sum();
  } else {
    loss = at::tanh(at::mm(block_max(h, blocks), u)).sum();
  }
  const auto g = torch::autograd::grad({loss}, {x, w, u}, {}, true, true);
  at::manual_seed(11);
  at::Tensor dir = at::zeros({});
  for (const auto& t : g) dir = dir + (t * at::randn(t.sizes())).sum();

  const auto gg = torch::autograd::grad({dir}, {x, w, u}, {}, false, false, true);
  std::vector<at::Tensor> out{loss.detach()};
  for (const auto& t : g) out.push_back(t.detach());
  for (const auto& t : gg) out.push_back(t.defined() ? t : at::zeros({}));
  return out;
}

}  // namespace

TEST(BlockMax, ValuesAndGradientsToSecondOrderMatchAmax) {
  for (const int threads : {1, 2}) {
    const ThreadCount tc(threads);
    for (const auto& shape : std::vector<std::vector<int64_t>>{{1, 5, 3, 2}, {3, 70, 8, 130}, {2, 300, 16, 64}}) {
      const int64_t blocks = shape[0], points = shape[1], in = shape[2], c = shape[3];
      at::manual_seed(2);
      const at::Tensor x = at::randn({blocks * points, in}).requires_grad_(true);
      const at::Tensor w = at::randn({in, c}).requires_grad_(true);
      const at::Tensor u = (at::randn({c, 4}) * (0.3 / std::sqrt(static_cast<double>(c)))).requires_grad_(true);
      for (const bool rows : {false, true}) {
        const auto fused = pooled_second_order(x, w, u, blocks, true, rows);
        const auto plain = pooled_second_order(x, w, u, blocks, false, rows);
        for (size_t i = 0; i < fused.size(); ++i)
          EXPECT_LT(rel(fused[i], plain[i]), 1e-5) << "output " << i << " rows " << rows;
        for (size_t i = 1; i < plain.size(); ++i)  // the gradients and second-order terms are really there
          EXPECT_GT(plain[i].abs().max().item<double>(), 1e-3) << "output " << i << " rows " << rows;
      }
    }
  }
}

TEST(BlockMax, RepeatedRowsGiveAmaxsTotalGradient) {
  // A block padded by repeating its rows: amax splits the gradient between equal rows, block_max
  // gives it to the first; the sum over the copies is the same.
  at::manual_seed(3);
  const at::Tensor base = at::randn({6, 9});
  const at::Tensor rows = at::cat({base, base.narrow(0, 0, 3)}).requires_grad_(true);  // one block of 9 rows
  at::Tensor g_fused, g_plain;
  {
    const Switch sw(true);
    g_fused = torch::autograd::grad({(block_max(rows, 1) * at::arange(9)).sum()}, {rows})[0];
  }
  {
    const Switch sw(false);
    g_plain = torch::autograd::grad({(block_max(rows, 1) * at::arange(9)).sum()}, {rows})[0];
  }
  const auto fold = [](const at::Tensor& g) {
    return g.narrow(0, 0, 6) + at::cat({g.narrow(0, 6, 3), at::zeros({3, 9})});
  };
  EXPECT_LT(rel(fold(g_fused), fold(g_plain)), 1e-6);
  EXPECT_GT(g_plain.narrow(0, 6, 3).abs().sum().item<double>(), 0);  // amax did split some
  EXPECT_EQ(g_fused.narrow(0, 6, 3).abs().sum().item<double>(), 0);  // block_max gave all to the first
  EXPECT_THROW(block_max(at::zeros({7, 2}), 2), Error);
}

TEST(Dropout, RateScaleReproducibilityAndGradient) {
  const double p = 0.3;
  const at::Tensor x = at::ones({4000, 50}).requires_grad_(true);
  at::manual_seed(5);
  const at::Tensor a = dropout(x, p);
  at::manual_seed(5);
  at::Tensor b;
  {
    const ThreadCount tc(1);
    b = dropout(x, p);
  }
  const at::Tensor c = dropout(x, p);
  EXPECT_TRUE(at::equal(a, b));   // same seed, other thread count: same mask
  EXPECT_FALSE(at::equal(b, c));  // the next call draws another mask
  const double kept = (a > 0).to(at::kDouble).mean().item<double>();
  const double sd = std::sqrt(p * (1 - p) / static_cast<double>(x.numel()));
  EXPECT_NEAR(kept, 1 - p, 5 * sd);
  EXPECT_NEAR(a.max().item<double>(), 1 / (1 - p), 1e-6);
  EXPECT_EQ(a.min().item<double>(), 0);
  // Rows and columns alike: no stripes (each column's keep rate near 1 − p).
  const at::Tensor per_column = (a > 0).to(at::kDouble).mean(0);
  EXPECT_LT((per_column - (1 - p)).abs().max().item<double>(), 0.05);
  const at::Tensor g = torch::autograd::grad({a.sum()}, {x})[0];
  EXPECT_TRUE(at::equal(g, a.detach()));  // d(x·mask)/dx = mask, here equal to the output of ones
  EXPECT_TRUE(at::equal(dropout(x, 0), x));
  EXPECT_THROW(dropout(x, 1.0), Error);
}
