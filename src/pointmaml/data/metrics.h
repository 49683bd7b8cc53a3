#pragma once
// Segmentation metrics from one confusion matrix (the paper's Table 1 formulas):
//   oAcc = Σcᵢ / Σnᵢ,  mAcc = (1/m) Σ cᵢ/nᵢ,  IoUᵢ = cᵢ / (nᵢ + wᵢ),  mIoU = (1/m) Σ IoUᵢ
// with nᵢ the points of class i, cᵢ those predicted correctly, wᵢ the points wrongly predicted as i.
// A class absent from the ground truth: if it is never predicted either, it is left out of the
// means (IoU and accuracy are undefined, reported as NaN / null); if it is predicted, its IoU is 0
// and counts (false positives are penalised); it never enters mAcc (nᵢ = 0).
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/core/config.h"

namespace pointmaml {

class ConfusionMatrix {
 public:
  explicit ConfusionMatrix(int classes = 0);

  int classes() const { return n_; }
  /// pred and gt: [count] labels in 0..classes-1; out-of-range labels → Error.
  void add(const int64_t* pred, const int64_t* gt, int64_t count);
  void add(int64_t pred, int64_t gt, int64_t count = 1);
  void merge(const ConfusionMatrix& other);
  int64_t at(int gt, int pred) const { return m_[static_cast<size_t>(gt * n_ + pred)]; }
  int64_t total() const;
  int64_t gt_count(int c) const;
  int64_t pred_count(int c) const;

  double oacc() const;
  /// Mean accuracy over classes present in the ground truth, among `selected` (empty: all).
  double macc(const std::vector<int>& selected = {}) const;
  double iou(int c) const;  // NaN when the class is neither in the ground truth nor predicted
  double miou(const std::vector<int>& selected = {}) const;

 private:
  int n_;
  std::vector<int64_t> m_;
};

/// Mean and 95% confidence half-width (normal approximation, 1.96·s/√n) of per-episode values.
struct Interval {
  double mean = 0, half_width = 0;
  int64_t count = 0;
};
Interval mean_interval(const std::vector<double>& values);
/// The same with Student's t quantile for n − 1 degrees of freedom: for a handful of values
/// (support blocks, support draws), where 1.96 would understate the interval.
Interval mean_interval_t(const std::vector<double>& values);

/// {"oacc", "macc", "miou", "iou": {name: value|null}} for the given class names.
Json metrics_json(const ConfusionMatrix& cm, const std::vector<std::string>& class_names,
                  const std::vector<int>& selected = {});

/// A fixed-width text table of the metrics (per-class IoU, accuracy, point counts).
std::string metrics_table(const ConfusionMatrix& cm, const std::vector<std::string>& class_names);

}  // namespace pointmaml
