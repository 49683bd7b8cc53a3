#include "pointmaml/meta/maml.h"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include "gradients.h"
#include "pointmaml/core/check.h"
#include "pointmaml/meta/adapt.h"
#include "pointmaml/meta/side_by_side.h"
#include "pointmaml/model/batch_norm_relu.h"
#include "pointmaml/model/gemm.h"

using namespace pointmaml;

namespace {

PointNetOptions tiny() {
  PointNetOptions o;
  o.width = 0.0625;
  o.classes = 3;
  o.dropout = 0.0;
  return o;
}

Params leaves_double(const Params& p) {
  std::vector<at::Tensor> t;
  for (const auto& x : p.tensors()) t.push_back(x.to(at::kDouble).detach().set_requires_grad(true));
  return p.with_tensors(t);
}

std::vector<TaskTensors> tasks(int n, at::ScalarType type) {
  std::vector<TaskTensors> out;
  for (int i = 0; i < n; ++i) {
    TaskTensors t;
    t.support = {at::rand({2, 6, 9}, type), at::randint(0, 3, {2, 6}, at::kLong)};
    t.query = {at::rand({2, 6, 9}, type), at::randint(0, 3, {2, 6}, at::kLong)};
    t.num_labels = 3;
    out.push_back(t);
  }
  return out;
}

// Tasks of 8 blocks × 64 points with labels that depend on the points: a well-conditioned
// meta-gradient (random labels leave one that is all cancellation, and batch norm over 2 blocks
// amplifies any rounding of the global feature).
std::vector<TaskTensors> structured_tasks(int n) {
  auto part = [] {
    const at::Tensor x = at::rand({8, 64, 9});
    return Batch{x, (x.select(2, 0) > 0.5).to(at::kLong) + (x.select(2, 1) > 0.5).to(at::kLong)};
  };
  std::vector<TaskTensors> out;
  for (int i = 0; i < n; ++i) {
    TaskTensors t;
    t.support = part();
    t.query = part();
    t.num_labels = 3;
    out.push_back(t);
  }
  return out;
}

// The meta-objective (1/n) Σ L_Q(φ'ᵢ) evaluated without autograd tricks: for finite differences.
double meta_objective(const Params& theta, const PointNetOptions& o, const MamlOptions& m,
                      const std::vector<TaskTensors>& ts) {
  double sum = 0;
  for (const auto& t : ts) {
    const Params leaves = theta.clone_leaves();
    const Params phi =
        inner_loop(leaves, Params(), o, m, t.support, m.inner_steps, InnerGraph::kDetach, InnerDropout::kOff);
    sum += segmentation_loss(forward(phi, o, t.query.x), t.query.y).item<double>();
  }
  return sum / static_cast<double>(ts.size());
}

}  // namespace

TEST(Maml, SecondOrderMetaGradientMatchesFiniteDifferences) {
  at::manual_seed(0);
  const auto o = tiny();
  MamlOptions m;
  m.inner_steps = 2;
  m.inner_lr = 0.5;  // large enough that the second-order term matters
  const Params theta = leaves_double(init_pointnet(o, 3));
  const auto ts = tasks(2, at::kDouble);
  const MetaGradient g = meta_gradient(theta, Params(), o, m, ts);
  MamlOptions fo = m;
  fo.first_order = true;
  const MetaGradient g1 = meta_gradient(theta, Params(), o, fo, ts);
  const double eps = 1e-6;
  double max_diff_first_second = 0;
  for (const std::string name : {"point.1.weight", "fc2.weight", "seg2.bias", "head.weight"}) {
    const size_t k =
        static_cast<size_t>(std::find(theta.names().begin(), theta.names().end(), name) - theta.names().begin());
    for (int64_t j : {int64_t{1}, theta[name].numel() - 2}) {
      auto shifted = [&](double d) {
        std::vector<at::Tensor> t;
        for (const auto& v : theta.tensors()) t.push_back(v.detach().clone());
        t[k].view({-1})[j] += d;
        return meta_objective(theta.with_tensors(t), o, m, ts);
      };
      const double fd = (shifted(eps) - shifted(-eps)) / (2 * eps);
      const double ad = g.theta[k].view({-1})[j].item<double>();
      EXPECT_NEAR(ad, fd, 1e-6 + 1e-4 * std::abs(fd)) << name << "[" << j << "]";
      max_diff_first_second = std::max(max_diff_first_second, std::abs(g1.theta[k].view({-1})[j].item<double>() - ad));
    }
  }
  EXPECT_GT(max_diff_first_second, 1e-6) << "first and second order should differ at beta=0.5";
}

TEST(Maml, FirstOrderEqualsTheQueryGradientAtTheAdaptedWeights) {
  at::manual_seed(1);
  const auto o = tiny();
  MamlOptions m;
  m.first_order = true;
  m.inner_steps = 2;
  m.inner_lr = 0.3;
  const Params theta = leaves_double(init_pointnet(o, 4));
  const auto ts = tasks(1, at::kDouble);
  const MetaGradient g = meta_gradient(theta, Params(), o, m, ts);
  const Params phi =
      inner_loop(theta.clone_leaves(), Params(), o, m, ts[0].support, 2, InnerGraph::kDetach, InnerDropout::kOff)
          .clone_leaves();
  const auto direct =
      pointmaml::testing::gradients(segmentation_loss(forward(phi, o, ts[0].query.x), ts[0].query.y), phi.tensors());
  for (size_t k = 0; k < direct.size(); ++k) EXPECT_LT((direct[k] - g.theta[k]).abs().max().item<double>(), 1e-10);
}

TEST(Maml, ZeroInnerRateGivesThePlainQueryGradient) {
  at::manual_seed(2);
  const auto o = tiny();
  MamlOptions m;
  m.inner_lr = 0.0;
  const Params theta = leaves_double(init_pointnet(o, 5));
  const auto ts = tasks(1, at::kDouble);
  const MetaGradient g = meta_gradient(theta, Params(), o, m, ts);
  const auto plain = pointmaml::testing::gradients(segmentation_loss(forward(theta, o, ts[0].query.x), ts[0].query.y),
                                                   theta.tensors());
  for (size_t k = 0; k < plain.size(); ++k) EXPECT_LT((plain[k] - g.theta[k]).abs().max().item<double>(), 1e-10);
}

TEST(Maml, AnilAdaptsOnlyTheHeadAndLearnedRatesGetGradients) {
  at::manual_seed(3);
  const auto o = tiny();
  MamlOptions m;
  m.anil = true;
  m.learn_inner_lr = true;
  m.inner_steps = 2;
  const Params theta = init_pointnet(o, 6).clone_leaves();
  const Params rates = init_inner_rates(theta, m);
  EXPECT_EQ(rates.size(), 2);
  const auto ts = tasks(2, at::kFloat);
  const Params phi = inner_loop(theta, rates, o, m, ts[0].support, 2, InnerGraph::kDetach, InnerDropout::kOff);
  EXPECT_TRUE(at::equal(phi["point.0.weight"], theta["point.0.weight"]));
  EXPECT_FALSE(at::equal(phi["head.weight"], theta["head.weight"]));
  const MetaGradient g = meta_gradient(theta, rates, o, m, ts);
  ASSERT_EQ(g.lslr.size(), 2u);
  EXPECT_GT(g.lslr[0].abs().sum().item<double>(), 0.0);
}

namespace {

// The meta-gradient of second_order_steps = k of s inner steps, built by hand: the first s − k
// steps first order (values only: each step's gradient taken at a fresh leaf, no graph), then
// from that point ψ, itself a fresh leaf, k steps differentiated through. First-order steps are
// the identity to the meta-gradient (∂φ_{s−k}/∂θ = I), so ∂L_Q(φ')/∂ψ is the truncated one.
std::vector<at::Tensor> truncated_meta_gradient(const Params& theta, const PointNetOptions& o, double beta, int s,
                                                int k, const TaskTensors& t) {
  ForwardOptions f;
  f.train = true;  // as meta_gradient runs the inner loop and the query
  auto loss = [&](const std::vector<at::Tensor>& w, const Batch& b) {
    return segmentation_loss(forward(theta.with_tensors(w), o, b.x, f), b.y);
  };
  auto step = [&](const std::vector<at::Tensor>& w, bool graph) {
    const auto g = torch::autograd::grad({loss(w, t.support)}, w, {}, graph, graph, /*allow_unused=*/true);
    std::vector<at::Tensor> next;
    for (size_t i = 0; i < w.size(); ++i) next.push_back(g[i].defined() ? w[i] - beta * g[i] : w[i]);
    return next;
  };
  auto leaves = [](const std::vector<at::Tensor>& w) {
    std::vector<at::Tensor> out;
    for (const auto& x : w) out.push_back(x.detach().clone().set_requires_grad(true));
    return out;
  };
  std::vector<at::Tensor> w = leaves(theta.tensors());
  for (int i = 0; i < s - k; ++i) w = leaves(step(w, false));
  const std::vector<at::Tensor> psi = w;
  for (int i = 0; i < k; ++i) w = step(w, true);
  const auto g = torch::autograd::grad({loss(w, t.query)}, psi, {}, false, false, /*allow_unused=*/true);
  std::vector<at::Tensor> out;
  for (size_t i = 0; i < g.size(); ++i) out.push_back(g[i].defined() ? g[i] : at::zeros_like(psi[i]));
  return out;
}

double max_abs_diff(const std::vector<at::Tensor>& a, const std::vector<at::Tensor>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).abs().max().item<double>());
  return d;
}

}  // namespace

// second_order_steps = k of s = 3 inner steps: k = 1, 2 against the hand-built reference above,
// k = 3 (all) against full second order; each k differs from the others and from first order,
// so the truncation is neither silently full nor first order. Batch norm over 2 blocks of 6
// random points makes the second-order terms large (measured max |g|: first order 0.49, k = 1
// 247, full 4.3e3), so the agreement is relative to the gradient's size.
TEST(Maml, TruncatedSecondOrderInterpolatesBetweenOrders) {
  at::manual_seed(4);
  const auto o = tiny();
  MamlOptions full;
  full.inner_steps = 3;
  full.inner_lr = 0.4;
  const Params theta = leaves_double(init_pointnet(o, 7));
  const auto ts = tasks(1, at::kDouble);
  const auto second = meta_gradient(theta, Params(), o, full, ts).theta;
  MamlOptions fo = full;
  fo.first_order = true;
  const auto first = meta_gradient(theta, Params(), o, fo, ts).theta;
  auto size = [](const std::vector<at::Tensor>& g) {
    double m = 0;
    for (const auto& x : g) m = std::max(m, x.abs().max().item<double>());
    return m;
  };
  std::vector<std::vector<at::Tensor>> got;
  for (int k = 1; k <= 3; ++k) {
    MamlOptions m = full;
    m.second_order_steps = k;
    got.push_back(meta_gradient(theta, Params(), o, m, ts).theta);
    const auto want = truncated_meta_gradient(theta, o, full.inner_lr, 3, k, ts[0]);
    EXPECT_LT(max_abs_diff(got.back(), want), 1e-10 * size(want))
        << "second_order_steps " << k << ", max |g| " << size(want);
  }
  EXPECT_LT(max_abs_diff(got[2], second), 1e-10 * size(second)) << "k = all steps is full second order";
  // Measured: |k1 - first| 247, |k2 - k1| 271, |full - k2| 4.3e3; 1e-3 of the larger is far above rounding.
  const std::string sizes = cat("|k1 - first| ", max_abs_diff(got[0], first), " |k2 - k1| ",
                                max_abs_diff(got[1], got[0]), " |second - k2| ", max_abs_diff(second, got[1]));
  EXPECT_GT(max_abs_diff(got[0], first), 1e-3 * size(got[0])) << sizes;
  EXPECT_GT(max_abs_diff(got[1], got[0]), 1e-3 * size(got[1])) << sizes;
  EXPECT_GT(max_abs_diff(second, got[1]), 1e-3 * size(second)) << sizes;
  RecordProperty("differences", sizes);
}

// Tasks with their own dropout seeds run side by side (meta/side_by_side.h), one thread each (4
// tasks on 2 threads: two full rounds): each task's gradient is the one a single thread computes
// alone, whatever the state of LibTorch's default generator, and the seeds do choose the dropout
// masks; with the fused kernels' dropout and with LibTorch's.
TEST(Maml, TasksSideBySideGiveTheGradientOfEachTaskAlone) {
  if (!tasks_side_by_side_built()) GTEST_SKIP() << "built without libgomp: the tasks run in turn";
  PointNetOptions o = tiny();
  o.width = 0.25;
  o.dropout = 0.3;
  MamlOptions m;
  m.inner_steps = 2;
  m.inner_lr = 0.1;
  at::manual_seed(11);
  const Params theta = init_pointnet(o, 12).clone_leaves();
  std::vector<TaskTensors> ts = structured_tasks(4);
  for (size_t i = 0; i < ts.size(); ++i) ts[i].dropout_seed = 100 + i;
  std::vector<TaskTensors> reseeded = ts;
  reseeded[1].dropout_seed = 7;
  const int threads = at::get_num_threads();
  for (bool fused : {true, false}) {
    set_fused_kernels(fused);
    at::set_num_threads(1);
    at::manual_seed(1);
    const MetaGradient alone = meta_gradient(theta, Params(), o, m, ts);
    at::set_num_threads(2);
    at::manual_seed(2);
    const MetaGradient together = meta_gradient(theta, Params(), o, m, ts);
    const MetaGradient other = meta_gradient(theta, Params(), o, m, reseeded);
    double same = 0, moved = 0;
    for (size_t k = 0; k < alone.theta.size(); ++k) {
      same = std::max(same, (alone.theta[k] - together.theta[k]).abs().max().item<double>());
      moved = std::max(moved, (other.theta[k] - together.theta[k]).abs().max().item<double>());
    }
    EXPECT_EQ(same, 0.0) << "fused " << fused;
    EXPECT_EQ(alone.query_loss, together.query_loss) << "fused " << fused;
    EXPECT_EQ(alone.support_loss, together.support_loss) << "fused " << fused;
    EXPECT_GT(moved, 1e-6) << "fused " << fused << ": another seed for one task should draw other dropout masks";
  }
  set_fused_kernels(true);
  at::set_num_threads(threads);
}

// The oneDNN GEMM path (model/gemm.h) against the same meta-gradient in double, beside plain
// at::mm. The meta-gradient is only piecewise smooth (ReLU, max-pool): a rounding difference can
// flip a kink, and then either fp32 path lands 5-10% away in a few components (measured: plain
// 2.7e-6 / fast 6.6% on one seed at 2 threads, plain 9.5% / fast 9.5% on another, 0.5% / 0.5% on
// a third). So the direction is asserted for several seeds; tests/model/gemm_test.cpp checks the
// product itself to 1e-4, to second order.
TEST(Maml, FastGemmMetaGradientPointsWhereTheExactOneDoes) {
  PointNetOptions o = tiny();
  o.width = 0.25;
  MamlOptions m;
  m.inner_steps = 2;
  m.inner_lr = 0.1;
  std::string report;
  for (int seed : {6, 7, 8}) {
    at::manual_seed(seed);
    const Params theta = init_pointnet(o, 9).clone_leaves();
    const auto ts = structured_tasks(2);
    std::vector<TaskTensors> ts_double = ts;
    for (auto& t : ts_double) {
      t.support.x = t.support.x.to(at::kDouble);
      t.query.x = t.query.x.to(at::kDouble);
    }
    const auto exact = meta_gradient(leaves_double(theta), Params(), o, m, ts_double);
    auto cosine = [&](const MetaGradient& g) {
      double dot = 0, a = 0, b = 0;
      for (size_t k = 0; k < g.theta.size(); ++k) {
        const at::Tensor x = g.theta[k].to(at::kDouble);
        dot += (x * exact.theta[k]).sum().item<double>();
        a += x.pow(2).sum().item<double>();
        b += exact.theta[k].pow(2).sum().item<double>();
      }
      return dot / std::sqrt(a * b);
    };
    set_fast_gemm(false);
    const auto plain = meta_gradient(theta, Params(), o, m, ts);
    set_fast_gemm(true);
    const auto fast = meta_gradient(theta, Params(), o, m, ts);
    EXPECT_GT(cosine(fast), 0.98) << "seed " << seed;
    EXPECT_NEAR(fast.query_loss, exact.query_loss, 1e-3) << "seed " << seed;
    report += cat("seed ", seed, ": cosine fast ", cosine(fast), " plain ", cosine(plain), "; ");
  }
  RecordProperty("cosine_to_double", report);
}

// The bf16 fast path (mixed precision) against the fp32 meta-gradient: the same direction and
// size to bfloat16's precision (measured: cosine > 0.99, 13% relative difference), and not fp32
// itself: bfloat16 keeps 8 significant bits (rounding 2^-9 = 2e-3), fp32 24 (6e-8); fp32 through
// oneDNN vs at::mm differ by 2e-6 here. Above 1e-3, the products did run in bfloat16.
TEST(Maml, Bf16MetaGradientMatchesFp32ToItsPrecision) {
  try {
    (void)at::mm(at::ones({2, 2}, at::kBFloat16), at::ones({2, 2}, at::kBFloat16));
  } catch (const std::exception& e) {
    GTEST_SKIP() << "this LibTorch build has no bfloat16 matrix product on CPU: " << e.what();
  }
  at::manual_seed(5);
  PointNetOptions o = tiny();
  o.width = 0.25;
  MamlOptions m;
  m.inner_steps = 1;
  m.inner_lr = 0.1;
  const Params theta = init_pointnet(o, 8).clone_leaves();
  const auto ts = structured_tasks(2);
  const auto full = meta_gradient(theta, Params(), o, m, ts);
  MamlOptions half = m;
  half.bf16 = true;
  const auto fast = meta_gradient(theta, Params(), o, half, ts);
  std::vector<at::Tensor> a, b;
  for (size_t k = 0; k < full.theta.size(); ++k) {
    a.push_back(full.theta[k].flatten());
    b.push_back(fast.theta[k].flatten());
  }
  const at::Tensor ga = at::cat(a), gb = at::cat(b);
  const double cosine = (ga * gb).sum().item<double>() / (ga.norm().item<double>() * gb.norm().item<double>());
  const double rel = (ga - gb).norm().item<double>() / ga.norm().item<double>();
  EXPECT_GT(cosine, 0.99);
  EXPECT_LT(rel, 0.25);
  EXPECT_GT(rel, 1e-3) << "bf16 meta-gradient equals fp32's to fp32 rounding: the bf16 path did not run";
  EXPECT_NEAR(fast.query_loss, full.query_loss, 1e-2 * full.query_loss);
  EXPECT_NE(fast.query_loss, full.query_loss) << "bf16 query loss equals fp32's: the bf16 path did not run";
  RecordProperty("relative_difference", cat(rel));
}

TEST(Adapt, StepsLowerTheSupportLoss) {
  at::manual_seed(5);
  auto o = tiny();
  const Params theta = init_pointnet(o, 8);
  const auto ts = tasks(1, at::kFloat);
  auto loss = [&](const Params& p) {
    return segmentation_loss(forward(p, o, ts[0].support.x), ts[0].support.y).item<double>();
  };
  for (auto opt : {AdaptOptimizer::kSgd, AdaptOptimizer::kAdam}) {
    AdaptOptions a;
    a.steps = 30;
    a.optimizer = opt;
    a.lr = opt == AdaptOptimizer::kSgd ? 0.1 : 0.01;
    a.dropout = false;
    EXPECT_LT(loss(adapt(theta, o, ts[0].support, a)), loss(theta) * 0.8);
  }
  // The support must fit the head.
  Batch bad{ts[0].support.x, ts[0].support.y + 5};
  EXPECT_THROW(adapt(theta, o, bad, AdaptOptions{}), Error);
}
