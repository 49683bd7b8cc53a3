#include "pointmaml/data/descriptor_classifier.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"

namespace pointmaml {

void DescriptorClassifier::probabilities(const float* descriptor, float* p) const {
  if (!trees.empty()) {
    trees.probabilities(descriptor, p);  // a class the training points lacked has no share in any leaf
    return;
  }
  float top = -std::numeric_limits<float>::infinity();
  for (int c = 0; c < classes; ++c) {
    if (!trained[static_cast<size_t>(c)]) continue;
    const float* w = &weight[static_cast<size_t>(c * (dim + 1))];
    float z = w[dim];
    for (int d = 0; d < dim; ++d)
      z += w[d] * (descriptor[d] - mean[static_cast<size_t>(d)]) * inv_std[static_cast<size_t>(d)];
    p[c] = z;
    top = std::max(top, z);
  }
  float sum = 0;
  for (int c = 0; c < classes; ++c)
    if (trained[static_cast<size_t>(c)]) sum += p[c] = std::exp(p[c] - top);
  for (int c = 0; c < classes; ++c) p[c] = trained[static_cast<size_t>(c)] ? p[c] / sum : 0.0f;
}

DescriptorClassifier train_descriptor_classifier(const std::vector<float>& x_in, const std::vector<int32_t>& y_in,
                                                 int dim, int classes, const DescriptorClassifierOptions& o) {
  PM_CHECK(dim > 0 && classes > 0 && x_in.size() == y_in.size() * static_cast<size_t>(dim),
           "descriptor classifier: expected [M, ", dim, "] descriptors for ", y_in.size(), " labels, got ", x_in.size(),
           " values");
  // The labelled points, an even draw of at most max_points.
  std::vector<size_t> rows;
  for (size_t i = 0; i < y_in.size(); ++i)
    if (y_in[i] >= 0 && y_in[i] < classes) rows.push_back(i);
  PM_CHECK(!rows.empty(), "descriptor classifier: expected labelled training points, got none");
  if (static_cast<int>(rows.size()) > o.max_points) {
    Rng rng(o.seed);
    std::vector<size_t> kept;
    for (int64_t k : rng.choose(static_cast<int64_t>(rows.size()), o.max_points))
      kept.push_back(rows[static_cast<size_t>(k)]);
    std::sort(kept.begin(), kept.end());
    rows.swap(kept);
  }
  const size_t m = rows.size(), D = static_cast<size_t>(dim), C = static_cast<size_t>(classes);
  DescriptorClassifier h;
  h.dim = dim;
  h.classes = classes;
  h.mean.assign(D, 0.0f);
  h.inv_std.assign(D, 1.0f);
  h.trained.assign(C, 0);
  std::vector<double> count(C, 0.0);
  for (size_t r : rows) {
    count[static_cast<size_t>(y_in[r])] += 1;
    for (size_t d = 0; d < D; ++d) h.mean[d] += x_in[r * D + d] / static_cast<float>(m);
  }
  for (size_t d = 0; d < D; ++d) {
    double var = 0;
    for (size_t r : rows) var += std::pow(x_in[r * D + d] - h.mean[d], 2) / static_cast<double>(m);
    h.inv_std[d] = static_cast<float>(1.0 / std::max(std::sqrt(var), 1e-3));
  }
  for (size_t c = 0; c < C; ++c) h.trained[c] = count[c] > 0;
  if (o.model == DescriptorModel::kExtraTrees) {  // trees need no standardising: mean / inv_std stay for the record
    std::vector<float> xs(m * D);
    std::vector<int32_t> ys(m);
    for (size_t i = 0; i < m; ++i) {
      std::copy_n(x_in.begin() + static_cast<std::ptrdiff_t>(rows[i] * D), D,
                  xs.begin() + static_cast<std::ptrdiff_t>(i * D));
      ys[i] = y_in[rows[i]];
    }
    ExtraTreesOptions t = o.trees;
    t.seed = o.seed;
    h.trees = train_extra_trees(xs, ys, dim, classes, t);
    return h;
  }
  // Standardised rows with a 1 for the bias.
  std::vector<float> x(m * (D + 1));
  std::vector<int32_t> y(m);
  for (size_t i = 0; i < m; ++i) {
    for (size_t d = 0; d < D; ++d) x[i * (D + 1) + d] = (x_in[rows[i] * D + d] - h.mean[d]) * h.inv_std[d];
    x[i * (D + 1) + D] = 1.0f;
    y[i] = y_in[rows[i]];
  }
  // Every point weighs the same (the mean loss), as in the network's adaptation (--balance off).
  const double row_weight = 1.0 / static_cast<double>(m);
  // Full-batch Adam on the weighted cross-entropy (classes the points lack are left out).
  const size_t P = C * (D + 1);
  std::vector<double> w(P, 0.0), g(P), m1(P, 0.0), m2(P, 0.0), z(C);
  const double b1 = 0.9, b2 = 0.999;
  for (int it = 1; it <= o.iterations; ++it) {
    std::fill(g.begin(), g.end(), 0.0);
    for (size_t i = 0; i < m; ++i) {
      const float* xi = &x[i * (D + 1)];
      double top = -1e300;
      for (size_t c = 0; c < C; ++c) {
        if (!h.trained[c]) continue;
        double s = 0;
        for (size_t d = 0; d <= D; ++d) s += w[c * (D + 1) + d] * xi[d];
        z[c] = s;
        top = std::max(top, s);
      }
      double sum = 0;
      for (size_t c = 0; c < C; ++c)
        if (h.trained[c]) sum += z[c] = std::exp(z[c] - top);
      for (size_t c = 0; c < C; ++c) {
        if (!h.trained[c]) continue;
        const double err = (z[c] / sum - (static_cast<size_t>(y[i]) == c ? 1.0 : 0.0)) * row_weight;
        for (size_t d = 0; d <= D; ++d) g[c * (D + 1) + d] += err * xi[d];
      }
    }
    const double c1 = 1 - std::pow(b1, it), c2 = 1 - std::pow(b2, it);
    for (size_t k = 0; k < P; ++k) {
      if (k % (D + 1) != D) g[k] += o.l2 * w[k];
      m1[k] = b1 * m1[k] + (1 - b1) * g[k];
      m2[k] = b2 * m2[k] + (1 - b2) * g[k] * g[k];
      w[k] -= o.lr * (m1[k] / c1) / (std::sqrt(m2[k] / c2) + 1e-8);
    }
  }
  h.weight.assign(w.begin(), w.end());
  return h;
}

double descriptor_separability(const std::vector<float>& a, const std::vector<float>& b, int dim, int max_points,
                               uint64_t seed) {
  PM_CHECK(dim > 0 && a.size() % static_cast<size_t>(dim) == 0 && b.size() % static_cast<size_t>(dim) == 0,
           "descriptor separability: expected [N, ", dim, "] descriptors, got ", a.size(), " and ", b.size(),
           " values");
  PM_CHECK(max_points >= 2, "descriptor separability: expected max_points >= 2, got ", max_points);
  const size_t D = static_cast<size_t>(dim);
  const size_t rows[2] = {a.size() / D, b.size() / D};
  if (rows[0] < 2 || rows[1] < 2) return 0.5;
  std::vector<float> x_train, x_test;
  std::vector<int32_t> y_train, y_test;
  Rng rng(seed);
  for (int side = 0; side < 2; ++side) {
    const std::vector<float>& x = side == 0 ? a : b;
    const size_t n = rows[side];
    // A random draw in random order, alternately to training and testing (an even draw would
    // split by the rows' order: a scanner's interleaved lines, a generator's alternating classes).
    const std::vector<int64_t> drawn =
        rng.choose(static_cast<int64_t>(n), static_cast<int64_t>(std::min(n, static_cast<size_t>(max_points))));
    for (size_t k = 0; k < drawn.size(); ++k) {
      const size_t r = static_cast<size_t>(drawn[k]);
      auto& to = k % 2 == 0 ? x_train : x_test;
      to.insert(to.end(), x.begin() + static_cast<std::ptrdiff_t>(r * D),
                x.begin() + static_cast<std::ptrdiff_t>((r + 1) * D));
      (k % 2 == 0 ? y_train : y_test).push_back(side);
    }
  }
  DescriptorClassifierOptions o;
  o.max_points = 2 * max_points;
  o.seed = seed;
  const DescriptorClassifier h = train_descriptor_classifier(x_train, y_train, dim, 2, o);
  double right[2] = {0, 0}, count[2] = {0, 0};
  for (size_t i = 0; i < y_test.size(); ++i) {
    float p[2];
    h.probabilities(x_test.data() + i * D, p);
    const int said = p[1] > p[0] ? 1 : 0;
    right[y_test[i]] += said == y_test[i];
    count[y_test[i]] += 1;
  }
  return 0.5 * (right[0] / count[0] + right[1] / count[1]);
}

void fuse_probabilities(float* p_net, const float* p_head, int classes, float w, const std::vector<uint8_t>* trained) {
  float untrained = 0;
  if (trained != nullptr)
    for (int c = 0; c < classes; ++c)
      if (!(*trained)[static_cast<size_t>(c)]) untrained += p_net[c];
  float sum = 0;
  for (int c = 0; c < classes; ++c) {
    const float h = trained == nullptr || (*trained)[static_cast<size_t>(c)] ? p_head[c] * (1 - untrained) : p_net[c];
    sum += p_net[c] = std::pow(std::max(p_net[c], 1e-12f), 1 - w) * std::pow(std::max(h, 1e-12f), w);
  }
  if (sum > 0)
    for (int c = 0; c < classes; ++c) p_net[c] /= sum;
}

}  // namespace pointmaml
