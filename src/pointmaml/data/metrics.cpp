#include "pointmaml/data/metrics.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "pointmaml/core/check.h"

namespace pointmaml {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<int> all_or(const std::vector<int>& selected, int n) {
  if (!selected.empty()) return selected;
  std::vector<int> all(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) all[static_cast<size_t>(i)] = i;
  return all;
}
}  // namespace

ConfusionMatrix::ConfusionMatrix(int classes)
    : n_(classes), m_(static_cast<size_t>(classes) * static_cast<size_t>(classes), 0) {
  PM_CHECK(classes >= 0, "ConfusionMatrix: expected a non-negative class count, got ", classes);
}

void ConfusionMatrix::add(int64_t pred, int64_t gt, int64_t count) {
  PM_CHECK(gt >= 0 && gt < n_, "metrics: expected a ground-truth label in 0..", n_ - 1, ", got ", gt);
  PM_CHECK(pred >= 0 && pred < n_, "metrics: expected a predicted label in 0..", n_ - 1, ", got ", pred);
  m_[static_cast<size_t>(gt * n_ + pred)] += count;
}

void ConfusionMatrix::add(const int64_t* pred, const int64_t* gt, int64_t count) {
  for (int64_t i = 0; i < count; ++i) {
    PM_CHECK(gt[i] >= 0 && gt[i] < n_, "metrics: point ", i, ": expected a ground-truth label in 0..", n_ - 1, ", got ",
             gt[i]);
    PM_CHECK(pred[i] >= 0 && pred[i] < n_, "metrics: point ", i, ": expected a predicted label in 0..", n_ - 1,
             ", got ", pred[i]);
    ++m_[static_cast<size_t>(gt[i] * n_ + pred[i])];
  }
}

void ConfusionMatrix::merge(const ConfusionMatrix& o) {
  PM_CHECK(o.n_ == n_, "ConfusionMatrix::merge: expected ", n_, " classes, got ", o.n_);
  for (size_t i = 0; i < m_.size(); ++i) m_[i] += o.m_[i];
}

int64_t ConfusionMatrix::total() const {
  int64_t t = 0;
  for (auto v : m_) t += v;
  return t;
}

int64_t ConfusionMatrix::gt_count(int c) const {
  int64_t t = 0;
  for (int p = 0; p < n_; ++p) t += at(c, p);
  return t;
}

int64_t ConfusionMatrix::pred_count(int c) const {
  int64_t t = 0;
  for (int g = 0; g < n_; ++g) t += at(g, c);
  return t;
}

double ConfusionMatrix::oacc() const {
  const int64_t t = total();
  if (t == 0) return kNaN;
  int64_t c = 0;
  for (int i = 0; i < n_; ++i) c += at(i, i);
  return static_cast<double>(c) / static_cast<double>(t);
}

double ConfusionMatrix::macc(const std::vector<int>& selected) const {
  double sum = 0;
  int m = 0;
  for (int c : all_or(selected, n_)) {
    const int64_t n = gt_count(c);
    if (n == 0) continue;
    sum += static_cast<double>(at(c, c)) / static_cast<double>(n);
    ++m;
  }
  return m == 0 ? kNaN : sum / m;
}

double ConfusionMatrix::iou(int c) const {
  const int64_t n = gt_count(c), w = pred_count(c) - at(c, c);
  if (n + w == 0) return kNaN;
  return static_cast<double>(at(c, c)) / static_cast<double>(n + w);
}

double ConfusionMatrix::miou(const std::vector<int>& selected) const {
  double sum = 0;
  int m = 0;
  for (int c : all_or(selected, n_)) {
    const double v = iou(c);
    if (std::isnan(v)) continue;
    sum += v;
    ++m;
  }
  return m == 0 ? kNaN : sum / m;
}

Interval mean_interval(const std::vector<double>& values) {
  Interval r;
  double sum = 0;
  for (double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++r.count;
  }
  if (r.count == 0) {
    r.mean = kNaN;
    return r;
  }
  r.mean = sum / static_cast<double>(r.count);
  if (r.count < 2) return r;
  double ss = 0;
  for (double v : values) {
    if (!std::isnan(v)) ss += (v - r.mean) * (v - r.mean);
  }
  r.half_width = 1.96 * std::sqrt(ss / static_cast<double>(r.count - 1)) / std::sqrt(static_cast<double>(r.count));
  return r;
}

Interval mean_interval_t(const std::vector<double>& values) {
  Interval r = mean_interval(values);
  if (r.count < 2) return r;
  // t(0.975, df) for df = 1..30; beyond, the normal 1.96 is within 2%.
  static const double kT[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  const int64_t df = r.count - 1;
  r.half_width *= (df <= 30 ? kT[df - 1] : 1.96) / 1.96;
  return r;
}

Json metrics_json(const ConfusionMatrix& cm, const std::vector<std::string>& names, const std::vector<int>& selected) {
  auto num = [](double v) { return std::isnan(v) ? Json(nullptr) : Json(v); };
  Json iou = Json::object();
  for (int c = 0; c < cm.classes(); ++c) {
    const std::string name = c < static_cast<int>(names.size()) ? names[static_cast<size_t>(c)] : std::to_string(c);
    iou[name] = num(cm.iou(c));
  }
  return Json{{"oacc", num(cm.oacc())},
              {"macc", num(cm.macc(selected))},
              {"miou", num(cm.miou(selected))},
              {"iou", iou},
              {"points", cm.total()}};
}

std::string metrics_table(const ConfusionMatrix& cm, const std::vector<std::string>& names) {
  auto pct = [](double v) { return std::isnan(v) ? std::string("   -  ") : fmt::format("{:6.1f}", 100 * v); };
  std::string s = fmt::format("{:<12} {:>10} {:>10} {:>6} {:>6}\n", "class", "points", "predicted", "IoU", "acc");
  for (int c = 0; c < cm.classes(); ++c) {
    const std::string name = c < static_cast<int>(names.size()) ? names[static_cast<size_t>(c)] : std::to_string(c);
    const int64_t n = cm.gt_count(c);
    const double acc =
        n == 0 ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(cm.at(c, c)) / static_cast<double>(n);
    s += fmt::format("{:<12} {:>10} {:>10} {} {}\n", name, n, cm.pred_count(c), pct(cm.iou(c)), pct(acc));
  }
  s += fmt::format("oAcc {}%  mAcc {}%  mIoU {}%  ({} points)\n", pct(cm.oacc()), pct(cm.macc()), pct(cm.miou()),
                   cm.total());
  return s;
}

}  // namespace pointmaml
