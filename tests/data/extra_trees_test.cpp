#include "pointmaml/data/extra_trees.h"

#include <gtest/gtest.h>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/descriptor_classifier.h"

using namespace pointmaml;

namespace {

// A 2 × 2 checkerboard on [-1, 1]² (class 0 where x0·x1 > 0, else class 2; class 1 never seen)
// with a third, noise dimension: no linear model separates it.
struct Board {
  std::vector<float> x;
  std::vector<int32_t> y;
};
Board board(uint64_t seed, int rows) {
  Rng rng(seed);
  Board b;
  for (int i = 0; i < rows; ++i) {
    const double u = rng.uniform(-1, 1), v = rng.uniform(-1, 1);
    b.x.insert(b.x.end(), {static_cast<float>(u), static_cast<float>(v), static_cast<float>(rng.normal(0, 1))});
    b.y.push_back(u * v > 0 ? 0 : 2);
  }
  return b;
}

double accuracy(const DescriptorClassifier& h, const Board& b) {
  int right = 0;
  float p[3];
  for (size_t i = 0; i < b.y.size(); ++i) {
    h.probabilities(&b.x[3 * i], p);
    right += (p[2] > p[0] ? 2 : 0) == b.y[i];
  }
  return static_cast<double>(right) / static_cast<double>(b.y.size());
}

}  // namespace

TEST(ExtraTrees, LearnACheckerboardThatALinearHeadCannot) {
  const Board train = board(1, 1500), test = board(2, 2000);
  DescriptorClassifierOptions trees;
  trees.model = DescriptorModel::kExtraTrees;
  const DescriptorClassifier forest = train_descriptor_classifier(train.x, train.y, 3, 3, trees);
  const DescriptorClassifier linear = train_descriptor_classifier(train.x, train.y, 3, 3);
  ASSERT_FALSE(forest.trees.empty());
  EXPECT_EQ(forest.trained, (std::vector<uint8_t>{1, 0, 1}));
  const double a_forest = accuracy(forest, test), a_linear = accuracy(linear, test);
  std::printf("held-out checkerboard: Extra-Trees %.3f, logistic regression %.3f\n", a_forest, a_linear);
  EXPECT_GT(a_forest, 0.93);
  EXPECT_LT(a_linear, 0.7);
  float p[3];
  for (size_t i = 0; i < 50; ++i) {
    forest.probabilities(&test.x[3 * i], p);
    EXPECT_NEAR(p[0] + p[2], 1.0f, 1e-5);
    EXPECT_EQ(p[1], 0.0f);  // no leaf holds a class the rows lacked
  }
}

TEST(ExtraTrees, TheSameSeedGrowsTheSameForestAndBalancingFindsARareClass) {
  // Class 1 is 3% of the rows, in the corner x0 > 0.8; unbalanced, the leaves there are mostly class 0.
  Rng rng(4);
  std::vector<float> x;
  std::vector<int32_t> y;
  for (int i = 0; i < 3000; ++i) {
    const double u = rng.uniform(0, 1);
    x.push_back(static_cast<float>(u));
    x.push_back(static_cast<float>(rng.uniform(0, 1)));
    y.push_back(u > 0.97 && rng.bernoulli(0.8) ? 1 : 0);
  }
  ExtraTreesOptions o;
  o.trees = 20;
  const ExtraTrees a = train_extra_trees(x, y, 2, 2, o), b = train_extra_trees(x, y, 2, 2, o);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (size_t i = 0; i < a.nodes.size(); ++i) EXPECT_EQ(a.nodes[i].threshold, b.nodes[i].threshold);
  o.seed = 1;
  const ExtraTrees c = train_extra_trees(x, y, 2, 2, o);
  bool differs = c.nodes.size() != a.nodes.size();
  for (size_t i = 0; !differs && i < a.nodes.size(); ++i) differs = a.nodes[i].threshold != c.nodes[i].threshold;
  EXPECT_TRUE(differs);
  o.seed = 0;
  o.balanced = false;
  const ExtraTrees plain = train_extra_trees(x, y, 2, 2, o);
  const float corner[2] = {0.99f, 0.5f};
  float pa[2], pp[2];
  a.probabilities(corner, pa);
  plain.probabilities(corner, pp);
  EXPECT_GT(pa[1], 0.5f);          // balanced: the corner is the rare class's
  EXPECT_GT(pa[1], pp[1] + 0.1f);  // and more so than with every row weighing the same
}

TEST(ExtraTrees, BadInputIsAnError) {
  const std::vector<float> x = {0, 1, 2, 3};
  EXPECT_THROW(train_extra_trees(x, {-1, -1}, 2, 2), Error);  // no labelled row
  EXPECT_THROW(train_extra_trees(x, {0, 1}, 3, 2), Error);    // rows of another width
  ExtraTreesOptions o;
  o.trees = 0;
  EXPECT_THROW(train_extra_trees(x, {0, 1}, 2, 2, o), Error);
  o.trees = 1;
  o.features = 3;
  EXPECT_THROW(train_extra_trees(x, {0, 1}, 2, 2, o), Error);
  o.features = 0;
  const ExtraTrees one = train_extra_trees(x, {0, 1}, 2, 2, o);  // too few rows to split: one leaf
  float p[2];
  one.probabilities(x.data(), p);
  EXPECT_NEAR(p[0], 0.5f, 1e-6);
}
