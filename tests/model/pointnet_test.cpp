#include "pointmaml/model/pointnet.h"

#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <algorithm>

#include "gradients.h"
#include "pointmaml/core/check.h"

using namespace pointmaml;

namespace {

PointNetOptions tiny(int classes = 3, bool tnet = false) {
  PointNetOptions o;
  o.width = 0.0625;  // 4-64 channels
  o.classes = classes;
  o.dropout = 0.0;
  o.tnet = tnet;
  return o;
}

Params to_double(const Params& p) {
  std::vector<at::Tensor> t;
  for (const auto& x : p.tensors()) t.push_back(x.to(at::kDouble).detach().set_requires_grad(true));
  return p.with_tensors(t);
}

}  // namespace

TEST(PointNet, OutputShapesForOddSizes) {
  for (bool tnet : {false, true}) {
    const auto o = tiny(5, tnet);
    const Params p = init_pointnet(o, 1);
    const auto out = forward(p, o, at::rand({2, 7, 9}));
    EXPECT_EQ(out.logits.sizes(), (std::vector<int64_t>{2, 7, 5}));
    EXPECT_EQ(out.features.sizes(), (std::vector<int64_t>{2, 7, o.dim(256)}));
    EXPECT_EQ(out.transform_loss.defined(), tnet);
  }
  EXPECT_THROW(forward(init_pointnet(tiny(), 1), tiny(), at::rand({2, 7, 6})), Error);
}

TEST(PointNet, SeededInitialisationIsDeterministic) {
  const auto o = tiny();
  EXPECT_EQ(max_abs_diff(init_pointnet(o, 3), init_pointnet(o, 3)), 0.0);
  EXPECT_GT(max_abs_diff(init_pointnet(o, 3), init_pointnet(o, 4)), 0.0);
}

TEST(PointNet, FullWidthMatchesPointNetSemSegShapes) {
  PointNetOptions o;
  const Params p = init_pointnet(o, 0);
  EXPECT_EQ(p["point.0.weight"].sizes(), (std::vector<int64_t>{64, 9}));
  EXPECT_EQ(p["point.4.weight"].sizes(), (std::vector<int64_t>{1024, 128}));
  EXPECT_EQ(p["fc1.weight"].sizes(), (std::vector<int64_t>{256, 1024}));
  EXPECT_EQ(p["seg1.weight"].sizes(), (std::vector<int64_t>{512, 1152}));
  EXPECT_EQ(p["head.weight"].sizes(), (std::vector<int64_t>{13, 256}));
}

TEST(PointNet, InvariantToTheOrderOfPoints) {
  for (bool tnet : {false, true}) {
    const auto o = tiny(4, tnet);
    const Params p = init_pointnet(o, 2);
    const at::Tensor x = at::rand({3, 11, 9});
    const at::Tensor perm = at::randperm(11);
    const at::Tensor a = forward(p, o, x).logits.index_select(1, perm);
    const at::Tensor b = forward(p, o, x.index_select(1, perm)).logits;
    // Relative to the logits' scale: float sums in another order (batch norm over the points, the
    // threads' split under load) differ in the last bits; a permutation bug differs by O(1).
    const double scale = std::max(1.0, a.abs().max().item<double>());
    EXPECT_LT((a - b).abs().max().item<double>(), 1e-4 * scale) << "logits up to " << scale;
  }
}

TEST(PointNet, GradientMatchesFiniteDifferencesInDouble) {
  for (Norm norm : {Norm::kBatch, Norm::kNone, Norm::kGroup}) {
    auto o = tiny(3);
    o.norm = norm;
    const Params p = to_double(init_pointnet(o, 5));
    const at::Tensor x = at::rand({2, 6, 9}, at::kDouble);
    const at::Tensor y = at::randint(0, 3, {2, 6}, at::kLong);
    auto loss_of = [&](const Params& q) { return segmentation_loss(forward(q, o, x), y); };
    const auto g = pointmaml::testing::gradients(loss_of(p), p.tensors());
    const double eps = 1e-6;
    for (const std::string name : {"point.0.weight", "fc1.bias", "seg1.weight", "head.weight"}) {
      const size_t k = static_cast<size_t>(std::find(p.names().begin(), p.names().end(), name) - p.names().begin());
      for (int64_t j : {int64_t{0}, p[name].numel() / 2, p[name].numel() - 1}) {
        auto shifted = [&](double d) {
          std::vector<at::Tensor> t;
          for (const auto& v : p.tensors()) t.push_back(v.detach().clone());
          t[k].view({-1})[j] += d;
          return loss_of(p.with_tensors(t)).item<double>();
        };
        const double fd = (shifted(eps) - shifted(-eps)) / (2 * eps);
        EXPECT_NEAR(g[k].view({-1})[j].item<double>(), fd, 1e-5 + 1e-4 * std::abs(fd))
            << name << "[" << j << "] norm " << norm_name(norm);
      }
    }
  }
}

TEST(PointNet, RunningStatisticsAreUpdatedAndUsed) {
  const auto o = tiny();
  const Params p = init_pointnet(o, 1);
  Params running = init_running_stats(p, o);
  ASSERT_GT(running.size(), 0);
  const at::Tensor before = running["point_bn.0.running_mean"].clone();
  ForwardOptions f;
  f.running = &running;
  f.update_running = true;
  forward(p, o, at::rand({2, 7, 9}) + 3.0, f);
  EXPECT_GT((running["point_bn.0.running_mean"] - before).abs().max().item<double>(), 0.0);
  // Running statistics make each block's prediction independent of the others in the batch.
  ForwardOptions e;
  e.running = &running;
  e.use_running_stats = true;
  const at::Tensor x = at::rand({2, 7, 9});
  const at::Tensor both = forward(p, o, x, e).logits;
  const at::Tensor one = forward(p, o, x.narrow(0, 0, 1), e).logits;
  EXPECT_LT((both.narrow(0, 0, 1) - one).abs().max().item<double>(), 1e-5);
}

// A linear layer's bias before batch norm over the batch's statistics cancels (model/pointnet.cpp
// skips it there); the pass that updates running statistics adds it. Both normalise with this
// batch's statistics, so with the biases set far from zero their logits and gradients still agree.
TEST(PointNet, BiasesBeforeBatchStatisticsNormsChangeNothing) {
  for (bool tnet : {false, true}) {
    const auto o = tiny(3, tnet);
    const Params init = init_pointnet(o, 4);
    std::vector<at::Tensor> t;
    for (size_t k = 0; k < init.tensors().size(); ++k) {
      const bool bias = init.names()[k].size() > 5 && init.names()[k].substr(init.names()[k].size() - 5) == ".bias";
      t.push_back(bias ? init.tensors()[k] + 3.0 * at::randn_like(init.tensors()[k]) : init.tensors()[k]);
    }
    const Params p = to_double(init.with_tensors(t));
    const at::Tensor x = at::rand({4, 16, 9}, at::kDouble), y = at::randint(0, 3, {4, 16}, at::kLong);
    ForwardOptions skipping;  // batch statistics, nothing read or written
    const Params stats = init_running_stats(p, o);
    std::vector<at::Tensor> st;
    for (const auto& v : stats.tensors()) st.push_back(v.to(at::kDouble));
    Params running = stats.with_tensors(st);
    ForwardOptions adding;
    adding.running = &running;
    adding.update_running = true;
    const ForwardResult a = forward(p, o, x, skipping), b = forward(p, o, x, adding);
    EXPECT_LT((a.logits - b.logits).abs().max().item<double>(), 1e-9) << "tnet " << tnet;
    const auto ga = torch::autograd::grad({segmentation_loss(a, y)}, {p["point.1.weight"]});
    const auto gb = torch::autograd::grad({segmentation_loss(b, y)}, {p["point.1.weight"]});
    EXPECT_LT((ga[0] - gb[0]).abs().max().item<double>(), 1e-9 * (1 + gb[0].abs().max().item<double>()));
    // The bias of the head (no norm after it) still counts.
    std::vector<at::Tensor> moved = p.tensors();
    const size_t head =
        static_cast<size_t>(std::find(p.names().begin(), p.names().end(), "head.bias") - p.names().begin());
    moved[head] = moved[head] + 1.0;
    EXPECT_GT((forward(p.with_tensors(moved), o, x, skipping).logits - a.logits).abs().max().item<double>(), 0.5);
  }
}
