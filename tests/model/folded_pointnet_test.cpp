// The folded inference network against forward(): same logits, for fixed statistics and for
// the statistics of a batch, with and without T-Nets, blocks of any size; bf16 close to fp32.
#include "pointmaml/model/folded_pointnet.h"

#include <c10/core/InferenceMode.h>
#include <gtest/gtest.h>

#include "model/random_weights.h"
#include "pointmaml/core/check.h"

using namespace pointmaml;

namespace {

PointNetOptions arch(bool tnet, Norm norm = Norm::kBatch) {
  PointNetOptions o;
  o.width = 0.125;
  o.classes = 5;
  o.dropout = 0.0;
  o.tnet = tnet;
  o.norm = norm;
  return o;
}

// Weights whose norms and T-Nets do something (init gives γ = 1, β = 0, identity transforms).
double max_rel_diff(const at::Tensor& a, const at::Tensor& b) {
  return (a - b).abs().max().item<double>() / std::max(1e-6, b.abs().max().item<double>());
}

}  // namespace

TEST(FoldedPointNet, EqualsForwardWithRunningStatistics) {
  c10::InferenceMode guard;
  for (bool tnet : {false, true}) {
    const PointNetOptions o = arch(tnet);
    const Params p = fixtures::random_pointnet(o, 3);
    Params stats = fixtures::random_running_stats(p, o);
    const at::Tensor x = at::rand({3, 64, 9});
    ForwardOptions f;
    f.running = &stats;
    f.use_running_stats = true;
    const at::Tensor want = forward(p, o, x, f).logits.reshape({-1, o.classes});
    const FoldedPointNet net = fold_pointnet(p, o, &stats, Precision::kFloat32);
    const at::Tensor got = folded_logits(net, x.reshape({-1, 9}), {64, 64, 64});
    EXPECT_LT(max_rel_diff(got, want), 1e-4) << "tnet " << tnet;
  }
}

TEST(FoldedPointNet, BlocksOfDifferentSizesInOneCall) {
  c10::InferenceMode guard;
  for (bool tnet : {false, true}) {
    const PointNetOptions o = arch(tnet);
    const Params p = fixtures::random_pointnet(o, 4);
    Params stats = fixtures::random_running_stats(p, o);
    const FoldedPointNet net = fold_pointnet(p, o, &stats, Precision::kFloat32);
    const std::vector<int64_t> lengths = {7, 40, 1, 23};
    const at::Tensor rows = at::rand({71, 9});
    const at::Tensor got = folded_logits(net, rows, lengths);
    ASSERT_EQ(got.sizes(), (std::vector<int64_t>{71, 5}));
    ForwardOptions f;
    f.running = &stats;
    f.use_running_stats = true;
    int64_t at_row = 0;
    for (const int64_t n : lengths) {
      // Each block alone through forward(): its max-pool sees only its own points.
      const at::Tensor want = forward(p, o, rows.narrow(0, at_row, n).view({1, n, 9}), f).logits.view({n, -1});
      EXPECT_LT(max_rel_diff(got.narrow(0, at_row, n), want), 1e-4) << "block of " << n << ", tnet " << tnet;
      at_row += n;
    }
  }
}

TEST(FoldedPointNet, BatchStatisticsReproduceTheBatchNormalisedForward) {
  c10::InferenceMode guard;
  for (bool tnet : {false, true}) {
    const PointNetOptions o = arch(tnet);
    const Params p = fixtures::random_pointnet(o, 5);
    const at::Tensor x = at::rand({4, 50, 9}) * 2;
    const at::Tensor want = forward(p, o, x).logits.reshape({-1, o.classes});  // normalised with this batch
    const Params stats = batch_statistics(p, o, x);
    const at::Tensor got =
        folded_logits(fold_pointnet(p, o, &stats, Precision::kFloat32), x.reshape({-1, 9}), {50, 50, 50, 50});
    EXPECT_LT(max_rel_diff(got, want), 1e-3) << "tnet " << tnet;
  }
}

TEST(FoldedPointNet, WithoutNormalisation) {
  c10::InferenceMode guard;
  const PointNetOptions o = arch(false, Norm::kNone);
  const Params p = init_pointnet(o, 6);
  const at::Tensor x = at::rand({2, 30, 9});
  const at::Tensor want = forward(p, o, x).logits.reshape({-1, o.classes});
  const at::Tensor got = folded_logits(fold_pointnet(p, o, nullptr, Precision::kFloat32), x.reshape({-1, 9}), {30, 30});
  EXPECT_LT(max_rel_diff(got, want), 1e-4);
}

// bf16 (explicitly asked for: it runs on any CPU, fast only with AVX-512 BF16 / AMX) close to
// fp32, and not fp32 itself: bfloat16 rounds at 2^-9 = 2e-3 relative, fp32 at 6e-8. Measured
// largest probability difference: bf16 5.4e-4; fp32 through oneDNN vs at::addmm 6e-8. Above
// 1e-5, the products ran in bfloat16.
TEST(FoldedPointNet, Bf16AgreesWithFp32) {
  c10::InferenceMode guard;
  try {
    (void)at::mm(at::ones({2, 2}, at::kBFloat16), at::ones({2, 2}, at::kBFloat16));
  } catch (const std::exception& e) {
    GTEST_SKIP() << "this LibTorch build has no bfloat16 matrix product on CPU: " << e.what();
  }
  PointNetOptions o = arch(false);
  o.width = 0.5;
  const Params p = fixtures::random_pointnet(o, 7);
  Params stats = fixtures::random_running_stats(p, o);
  const at::Tensor rows = at::rand({4 * 512, 9});
  const std::vector<int64_t> lengths(4, 512);
  const FoldedPointNet bf16 = fold_pointnet(p, o, &stats, Precision::kBFloat16);
  ASSERT_EQ(bf16.dtype, at::kBFloat16);
  const at::Tensor full =
      at::softmax(folded_logits(fold_pointnet(p, o, &stats, Precision::kFloat32), rows, lengths), 1);
  const at::Tensor half = at::softmax(folded_logits(bf16, rows, lengths), 1);
  ASSERT_EQ(half.scalar_type(), at::kFloat);
  const double agree = full.argmax(1).eq(half.argmax(1)).to(at::kDouble).mean().item<double>();
  const double prob = (full - half).abs().max().item<double>();
  EXPECT_GT(agree, 0.97) << "labels agreeing";
  EXPECT_LT(prob, 0.05) << "largest probability difference";
  EXPECT_GT(prob, 1e-5) << "bf16 probabilities equal fp32's to fp32 rounding: the bf16 path did not run";
  RecordProperty("largest_probability_difference", cat(prob));
}

TEST(FoldedPointNet, RefusesWhatItCannotFold) {
  const PointNetOptions g = arch(false, Norm::kGroup);
  EXPECT_FALSE(can_fold(g));
  EXPECT_THROW(fold_pointnet(init_pointnet(g, 1), g, nullptr, Precision::kFloat32), Error);
  const PointNetOptions b = arch(false);
  const Params p = init_pointnet(b, 1);
  EXPECT_THROW(fold_pointnet(p, b, nullptr, Precision::kFloat32), Error);  // batch norm needs statistics
  Params stats = init_running_stats(p, b);
  const FoldedPointNet ok = fold_pointnet(p, b, &stats, Precision::kFloat32);
  EXPECT_THROW(folded_logits(ok, at::rand({10, 9}), {4, 5}), Error);  // lengths must sum to the rows
  EXPECT_THROW(folded_logits(ok, at::rand({10, 6}), {10}), Error);
  EXPECT_THROW(parse_precision("fp16", at::kCPU), Error);
  EXPECT_EQ(parse_precision("fp32", at::kCPU), Precision::kFloat32);
  EXPECT_EQ(parse_precision("auto", at::kCPU), cpu_has_fast_bf16() ? Precision::kBFloat16 : Precision::kFloat32);
}
