// Points labelled kIgnoreLabel (COSeg's padding and held-out classes) are neither trained on nor
// scored, and a 6-d model reads the first six block features.
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include "model/random_weights.h"
#include "pointmaml/data/task.h"
#include "pointmaml/meta/adapt.h"
#include "pointmaml/meta/baselines.h"
#include "pointmaml/meta/evaluate.h"
#include "pointmaml/model/pointnet.h"

using namespace pointmaml;

namespace {

PointNetOptions tiny(Norm norm = Norm::kNone) { return fixtures::small_pointnet(0.0625, 3, norm); }

at::Tensor longs(const std::vector<int64_t>& v) { return at::tensor(at::ArrayRef<int64_t>(v)); }

}  // namespace

TEST(IgnoreLabel, PaddingByRepeatsLabelledIgnoredIsNoPadding) {
  // A block of 20 real points against the same block padded to 32 with repeats labelled
  // kIgnoreLabel: the real points' logits, the loss and its gradient are the same (no batch norm
  // over points here; with batch norm the repeats weigh in its statistics).
  at::manual_seed(3);
  const PointNetOptions o = tiny();
  const Params p = init_pointnet(o, 1).clone_leaves();
  const at::Tensor x = at::rand({1, 20, 9});
  const at::Tensor y = at::randint(0, 3, {1, 20}, at::kLong);
  const at::Tensor rep = at::randint(0, 20, {12}, at::kLong);
  const at::Tensor xp = at::cat({x, x.index_select(1, rep)}, 1);
  const at::Tensor yp = at::cat({y, at::full({1, 12}, kIgnoreLabel, at::kLong)}, 1);
  const ForwardResult a = forward(p, o, x), b = forward(p, o, xp);
  EXPECT_LT((a.logits - b.logits.narrow(1, 0, 20)).abs().max().item<double>(), 1e-5);
  const at::Tensor la = segmentation_loss(a, y), lb = segmentation_loss(b, yp);
  EXPECT_NEAR(la.item<double>(), lb.item<double>(), 1e-5);
  const auto ga = torch::autograd::grad({la}, p.tensors()), gb = torch::autograd::grad({lb}, p.tensors());
  double worst = 0;
  for (size_t i = 0; i < ga.size(); ++i) worst = std::max(worst, (ga[i] - gb[i]).abs().max().item<double>());
  EXPECT_LT(worst, 1e-5);
  // Had the repeats kept their labels, the loss would differ.
  const at::Tensor yk = at::cat({y, y.index_select(1, rep)}, 1);
  EXPECT_GT(std::abs(segmentation_loss(b, yk).item<double>() - la.item<double>()), 1e-4);
}

TEST(IgnoreLabel, NotScoredNotWeighedNoPrototype) {
  const at::Tensor pred = longs({0, 1, 1, 2});
  const at::Tensor gt = longs({0, kIgnoreLabel, 1, kIgnoreLabel});
  const ConfusionMatrix cm = task_confusion(pred, gt, 3);
  EXPECT_EQ(cm.total(), 2);
  EXPECT_EQ(cm.oacc(), 1.0);
  const at::Tensor w = balanced_class_weights(longs({0, 0, 0, 1, kIgnoreLabel, kIgnoreLabel}), 3);
  EXPECT_NEAR(w[0].item<double>(), 4.0 / (2 * 3), 1e-6);
  EXPECT_NEAR(w[1].item<double>(), 4.0 / (2 * 1), 1e-6);
  EXPECT_EQ(w[2].item<double>(), 0.0);
  // Prototypes from the labelled support points only: an ignored point far from both does not move them.
  const at::Tensor sf = at::tensor({1.f, 0.f, 0.f, 1.f, -1.f, -1.f}).view({1, 3, 2});
  const at::Tensor sl = longs({0, 1, kIgnoreLabel}).view({1, 3});
  const at::Tensor qf = at::tensor({0.9f, 0.1f, 0.1f, 0.9f}).view({1, 2, 2});
  const at::Tensor out = prototype_predict(sf, sl, qf, 2);
  EXPECT_EQ(out[0][0].item<int64_t>(), 0);
  EXPECT_EQ(out[0][1].item<int64_t>(), 1);
}

TEST(IgnoreLabel, SixDimensionalModelReadsTheFirstSixFeatures) {
  PointNetOptions o = tiny(Norm::kBatch);
  o.in_dim = 6;
  const Params p = init_pointnet(o, 2);
  EXPECT_EQ(p["point.0.weight"].size(1), 6);
  const at::Tensor x = at::rand({2, 16, 9});
  const at::Tensor a = forward(p, o, x).logits;
  const at::Tensor b = forward(p, o, x.narrow(2, 0, 6).contiguous()).logits;
  EXPECT_EQ((a - b).abs().max().item<double>(), 0.0);
  // The other three features do not matter.
  const at::Tensor x2 = at::cat({x.narrow(2, 0, 6), at::rand({2, 16, 3})}, 2);
  EXPECT_EQ((forward(p, o, x2).logits - a).abs().max().item<double>(), 0.0);
}
