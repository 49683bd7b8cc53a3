// Label shift (EM of Saerens et al.): the scan's class shares recovered from a calibrated model's
// probabilities, the guards for classes the support barely holds, and the support's shares by name.
#include "pointmaml/infer/label_shift.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"

using namespace pointmaml;

namespace {

// Points of 3 classes whose feature x ~ N(μ_c, 1) (μ = −1.5, 0, 1.5), drawn with `shares`; the
// probabilities are the Bayes posterior under `source` shares (a calibrated model trained there).
std::vector<float> posteriors(const std::vector<double>& shares, const std::vector<double>& source, int n,
                              uint64_t seed) {
  Rng rng(seed);
  const double mu[3] = {-1.5, 0.0, 1.5};
  std::vector<float> out;
  for (int i = 0; i < n; ++i) {
    double u = rng.uniform(0, 1);
    int c = 0;
    while (c < 2 && u > shares[static_cast<size_t>(c)]) u -= shares[static_cast<size_t>(c++)];
    const double x = rng.normal(mu[c], 1.0);
    double p[3], sum = 0;
    for (int k = 0; k < 3; ++k)
      sum += p[k] = source[static_cast<size_t>(k)] * std::exp(-0.5 * (x - mu[k]) * (x - mu[k]));
    for (int k = 0; k < 3; ++k) out.push_back(static_cast<float>(p[k] / sum));
  }
  return out;
}

}  // namespace

TEST(LabelShift, EmRecoversTheScansClassShares) {
  const std::vector<double> source = {0.45, 0.45, 0.10}, target = {0.06, 0.24, 0.70};
  const LabelShift ls = estimate_label_shift(posteriors(target, source, 40000, 1), source);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(ls.target[static_cast<size_t>(k)], target[static_cast<size_t>(k)], 0.03) << "class " << k;
    EXPECT_NEAR(ls.weights[static_cast<size_t>(k)], target[static_cast<size_t>(k)] / source[static_cast<size_t>(k)],
                0.3)
        << "class " << k;
  }
  EXPECT_GT(ls.iterations, 1);
  // No shift: weights stay near 1.
  const LabelShift same = estimate_label_shift(posteriors(source, source, 40000, 2), source);
  for (float w : same.weights) EXPECT_NEAR(w, 1.0, 0.1);
}

TEST(LabelShift, ClassesTheSupportBarelyHoldsKeepWeightOneAndWeightsAreBounded) {
  // Class 2 is 0.5% of the support but 70% of the scan: EM would inflate it without end.
  const std::vector<double> source = {0.6, 0.395, 0.005};
  const LabelShift ls = estimate_label_shift(posteriors({0.1, 0.2, 0.7}, source, 20000, 3), source);
  EXPECT_EQ(ls.weights[2], 1.0f);
  EXPECT_EQ(ls.target[2], source[2]);
  for (float w : ls.weights) {
    EXPECT_GE(w, 1.0 / kMaxWeight - 1e-6);
    EXPECT_LE(w, kMaxWeight + 1e-6);
  }
  EXPECT_THROW(estimate_label_shift(std::vector<float>(5, 0.2f), source), Error);
}

TEST(LabelShift, SupportSharesAreCountedByClassNameWithoutPadding) {
  BlockSet support;
  support.points = 4;
  support.class_names = {"ground", "tree", "clutter"};
  support.label = {0, 0, 1, kPadLabel, 1, 1, 1, kUnlabeled};
  const std::vector<double> shares = support_class_shares(support, {"tree", "ground", "pole"});
  ASSERT_EQ(shares.size(), 3u);
  EXPECT_DOUBLE_EQ(shares[0], 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(shares[1], 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(shares[2], 0.0);
  EXPECT_THROW(support_class_shares(support, {"pole"}), Error);
}
