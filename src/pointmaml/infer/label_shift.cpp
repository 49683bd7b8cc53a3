#include "pointmaml/infer/label_shift.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "pointmaml/core/check.h"
#include "pointmaml/io/class_map.h"

namespace pointmaml {

std::vector<double> support_class_shares(const BlockSet& support, const std::vector<std::string>& head_classes) {
  const std::vector<std::string>& names = support.class_names.empty() ? s3dis_class_names() : support.class_names;
  std::map<std::string, size_t> head;
  for (size_t k = 0; k < head_classes.size(); ++k) head[head_classes[k]] = k;
  std::vector<double> share(head_classes.size(), 0.0);
  double total = 0;
  for (uint8_t l : support.label) {
    if (l == kPadLabel || l == kUnlabeled || l >= names.size()) continue;
    const auto it = head.find(names[l]);
    if (it == head.end()) continue;
    share[it->second] += 1;
    total += 1;
  }
  PM_CHECK(total > 0, "label shift: the support has no labelled point of the head's classes");
  for (double& s : share) s /= total;
  return share;
}

std::vector<double> adapted_class_shares(const Checkpoint& model) {
  std::vector<double> shares = json_value(model.state, "support_shares", std::vector<double>());
  PM_CHECK(shares.empty() || static_cast<int64_t>(shares.size()) == model.arch.classes,
           "checkpoint: expected one support share per head class (", model.arch.classes, "), got ", shares.size());
  return shares;
}

LabelShift estimate_label_shift(const std::vector<float>& probabilities, const std::vector<double>& source,
                                int max_iterations) {
  const size_t c = source.size();
  PM_CHECK(c > 0 && probabilities.size() % c == 0, "label shift: expected [M, ", c, "] probabilities, got ",
           probabilities.size(), " values");
  const size_t m = probabilities.size() / c;
  LabelShift r;
  r.source = source;
  r.target = source;
  r.weights.assign(c, 1.0f);
  if (m == 0) return r;
  std::vector<double> w(c, 1.0), next(c), q(c);
  for (r.iterations = 0; r.iterations < max_iterations; ++r.iterations) {
    std::fill(next.begin(), next.end(), 0.0);
    for (size_t i = 0; i < m; ++i) {
      const float* p = &probabilities[i * c];
      double sum = 0;
      for (size_t k = 0; k < c; ++k) sum += q[k] = p[k] * w[k];
      if (!(sum > 0)) continue;
      for (size_t k = 0; k < c; ++k) next[k] += q[k] / sum;
    }
    double change = 0;
    for (size_t k = 0; k < c; ++k) {
      next[k] /= static_cast<double>(m);
      if (source[k] < kMinShare) continue;  // too few support points to shift: weight 1
      const double wk = std::clamp(next[k] / source[k], 1.0 / kMaxWeight, kMaxWeight);
      change = std::max(change, std::abs(wk - w[k]));
      w[k] = wk;
      r.target[k] = next[k];
    }
    if (change < 1e-6) break;
  }
  for (size_t k = 0; k < c; ++k) r.weights[k] = static_cast<float>(w[k]);
  return r;
}

Segmentation segment_with_label_shift(const Room& room, const Params& params, const PointNetOptions& arch,
                                      const Params* running, const SegmentOptions& options,
                                      const std::vector<double>& source, const at::Device& device, LabelShift* shift,
                                      int64_t sample_points) {
  PM_CHECK(static_cast<int64_t>(source.size()) == arch.classes, "label shift: expected one share per head class (",
           arch.classes, "), got ", source.size());
  const auto start = std::chrono::steady_clock::now();
  const int64_t n = room.size(), c = arch.classes,
                every = std::max<int64_t>(1, (n + sample_points - 1) / sample_points);
  // Every point's probabilities are kept when they fit, so that one sweep serves both the estimate
  // and the weighted labels; otherwise the network runs over the scan a second time.
  const bool keep = static_cast<double>(n) * static_cast<double>(c) * sizeof(float) <= kKeptProbabilityBytes;
  std::vector<float> sample, geometry, all;
  std::vector<uint8_t> seen;
  if (keep) {
    all.resize(static_cast<size_t>(n * c));
    seen.assign(static_cast<size_t>(n), 0);
  }
  SegmentOptions first = options;
  if (first.geometry_cache == nullptr) first.geometry_cache = &geometry;  // computed once for both sweeps
  first.class_weights.clear();
  first.on_point = [&](int64_t row, const float* p) {
    if (row % every == 0) sample.insert(sample.end(), p, p + c);
    if (keep) {
      std::copy(p, p + c, all.begin() + row * c);
      seen[static_cast<size_t>(row)] = 1;
    }
  };
  Segmentation seg = segment_room(room, params, arch, running, first, device);
  const LabelShift est = estimate_label_shift(sample, source);
  if (shift) *shift = est;
  if (keep) {
    // As segment_room labels with class_weights: the argmax of the weighted probabilities, the
    // points no block predicted from their nearest predicted neighbour.
    for (int64_t i = 0; i < n; ++i)
      if (seen[static_cast<size_t>(i)] &&
          !label_point(all.data() + i * c, c, 1.0f, est.weights, seg.label[static_cast<size_t>(i)],
                       seg.confidence[static_cast<size_t>(i)]))
        seen[static_cast<size_t>(i)] = 0;
    seg.predicted = std::count(seen.begin(), seen.end(), uint8_t{1});
    seg.filled = n - seg.predicted;
    if (seg.filled > 0) fill_from_neighbours(room.xyz, seen, seg.label, seg.confidence);
    seg.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return seg;
  }
  SegmentOptions second = first;
  second.on_point = nullptr;
  second.class_weights = est.weights;
  second.progress = false;
  return segment_room(room, params, arch, running, second, device);
}

Segmentation segment_sweep(const Room& room, const Params& params, const PointNetOptions& arch, const Params* running,
                           SegmentOptions options, const std::vector<double>& source,
                           const std::function<void(int64_t, float*)>& adjust, bool again, LabelShift& shift,
                           const at::Device& device) {
  if (source.empty()) {
    options.adjust_point = adjust;
    return segment_room(room, params, arch, running, options, device);
  }
  if (!again) {
    options.adjust_point = adjust;
    return segment_with_label_shift(room, params, arch, running, options, source, device, &shift);
  }
  // The first sweep's weights on the network's probabilities (renormalised), then the head's fusion.
  options.adjust_point = [&w = shift.weights, &adjust](int64_t row, float* p) {
    float sum = 0;
    for (size_t k = 0; k < w.size(); ++k) sum += p[k] *= w[k];
    if (sum > 0)
      for (size_t k = 0; k < w.size(); ++k) p[k] /= sum;
    if (adjust) adjust(row, p);
  };
  return segment_room(room, params, arch, running, options, device);
}

}  // namespace pointmaml
