#include "pointmaml/data/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pointmaml/core/check.h"

using namespace pointmaml;

TEST(Metrics, HandComputedConfusionMatrix) {
  // gt:   0 0 0 1 1 2
  // pred: 0 0 1 1 2 2
  ConfusionMatrix cm(3);
  const int64_t gt[] = {0, 0, 0, 1, 1, 2}, pred[] = {0, 0, 1, 1, 2, 2};
  cm.add(pred, gt, 6);
  EXPECT_DOUBLE_EQ(cm.oacc(), 4.0 / 6);
  EXPECT_DOUBLE_EQ(cm.macc(), (2.0 / 3 + 1.0 / 2 + 1.0) / 3);
  // IoU_i = c_i / (n_i + w_i): class 0: 2/(3+0); class 1: 1/(2+1); class 2: 1/(1+1).
  EXPECT_DOUBLE_EQ(cm.iou(0), 2.0 / 3);
  EXPECT_DOUBLE_EQ(cm.iou(1), 1.0 / 3);
  EXPECT_DOUBLE_EQ(cm.iou(2), 0.5);
  EXPECT_DOUBLE_EQ(cm.miou(), (2.0 / 3 + 1.0 / 3 + 0.5) / 3);
  EXPECT_DOUBLE_EQ(cm.miou({1, 2}), (1.0 / 3 + 0.5) / 2);
}

TEST(Metrics, AbsentClassesAreLeftOutOrPenalised) {
  ConfusionMatrix cm(4);
  cm.add(int64_t{0}, int64_t{0}, int64_t{5});
  cm.add(int64_t{1}, int64_t{1}, int64_t{5});
  cm.add(int64_t{3}, int64_t{1}, int64_t{5});  // class 3 never in the ground truth, but predicted: IoU 0, counted
  // class 2: neither in the ground truth nor predicted: undefined, left out
  EXPECT_TRUE(std::isnan(cm.iou(2)));
  EXPECT_DOUBLE_EQ(cm.iou(3), 0.0);
  EXPECT_DOUBLE_EQ(cm.miou(), (1.0 + 0.5 + 0.0) / 3);
  EXPECT_DOUBLE_EQ(cm.macc(), (1.0 + 0.5) / 2);
  const Json j = metrics_json(cm, {"a", "b", "c", "d"});
  EXPECT_TRUE(j["iou"]["c"].is_null());
  EXPECT_DOUBLE_EQ(j["iou"]["d"].get<double>(), 0.0);
}

TEST(Metrics, EmptyMatrixDoesNotDivideByZero) {
  ConfusionMatrix cm(3);
  EXPECT_TRUE(std::isnan(cm.oacc()));
  EXPECT_TRUE(std::isnan(cm.miou()));
  EXPECT_TRUE(std::isnan(cm.macc()));
  EXPECT_THROW(cm.add(int64_t{3}, int64_t{0}), Error);
  EXPECT_THROW(cm.add(int64_t{0}, int64_t{-1}), Error);
}

TEST(Metrics, IntervalOverEpisodes) {
  const Interval i = mean_interval({0.2, 0.4, 0.6, std::nan("")});
  EXPECT_EQ(i.count, 3);
  EXPECT_NEAR(i.mean, 0.4, 1e-12);
  EXPECT_NEAR(i.half_width, 1.96 * 0.2 / std::sqrt(3.0), 1e-12);
  EXPECT_EQ(mean_interval({0.5}).half_width, 0.0);
}
