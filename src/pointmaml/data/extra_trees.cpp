#include "pointmaml/data/extra_trees.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"

namespace pointmaml {

void ExtraTrees::probabilities(const float* x, float* p) const {
  std::fill(p, p + classes, 0.0f);
  for (const int32_t root : roots) {
    const Node* n = &nodes[static_cast<size_t>(root)];
    while (n->feature >= 0) n = &nodes[static_cast<size_t>(x[n->feature] <= n->threshold ? n->left : n->right)];
    const float* s = &leaf_share[static_cast<size_t>(n->left) * static_cast<size_t>(classes)];
    for (int c = 0; c < classes; ++c) p[c] += s[c];
  }
  if (!roots.empty())
    for (int c = 0; c < classes; ++c) p[c] /= static_cast<float>(roots.size());
}

namespace {

// The weighted Gini impurity times the weight: W − Σ_c w_c² / W.
double gini_mass(const std::vector<double>& w) {
  double total = 0, sq = 0;
  for (double v : w) total += v, sq += v * v;
  return total > 0 ? total - sq / total : 0.0;
}

}  // namespace

ExtraTrees train_extra_trees(const std::vector<float>& x, const std::vector<int32_t>& y, int dim, int classes,
                             const ExtraTreesOptions& o) {
  PM_CHECK(dim > 0 && classes > 0 && x.size() == y.size() * static_cast<size_t>(dim), "extra trees: expected [M, ", dim,
           "] rows for ", y.size(), " labels, got ", x.size(), " values");
  PM_CHECK(o.trees >= 1 && o.min_leaf >= 1 && o.features >= 0 && o.features <= dim,
           "extra trees: expected trees >= 1, min_leaf >= 1 and 0 <= features <= ", dim, ", got ", o.trees, ", ",
           o.min_leaf, ", ", o.features);
  std::vector<int32_t> rows;
  for (size_t i = 0; i < y.size(); ++i)
    if (y[i] >= 0 && y[i] < classes) rows.push_back(static_cast<int32_t>(i));
  PM_CHECK(!rows.empty(), "extra trees: expected labelled training rows, got none");
  const size_t C = static_cast<size_t>(classes), D = static_cast<size_t>(dim);
  std::vector<double> count(C, 0.0);
  for (int32_t r : rows) count[static_cast<size_t>(y[static_cast<size_t>(r)])] += 1;
  int present = 0;
  for (double c : count) present += c > 0;
  std::vector<double> class_weight(C, 1.0);
  if (o.balanced)
    for (size_t c = 0; c < C; ++c)
      class_weight[c] = count[c] > 0 ? static_cast<double>(rows.size()) / (present * count[c]) : 0.0;
  const int tries = o.features > 0 ? o.features : std::max(1, static_cast<int>(std::lround(std::sqrt(dim))));
  const auto value = [&](int32_t r, int f) { return x[static_cast<size_t>(r) * D + static_cast<size_t>(f)]; };
  const auto label = [&](int32_t r) { return static_cast<size_t>(y[static_cast<size_t>(r)]); };

  ExtraTrees t;
  t.dim = dim;
  t.classes = classes;
  Rng rng(o.seed);
  std::vector<int> order(D);
  std::vector<double> left_w(C), right_w(C), node_w(C);
  struct Pending {
    int32_t node, begin, end;
  };
  for (int tree = 0; tree < o.trees; ++tree) {
    std::vector<int32_t> idx = rows;  // each tree partitions its own copy in place
    t.roots.push_back(static_cast<int32_t>(t.nodes.size()));
    t.nodes.emplace_back();
    std::vector<Pending> stack{{t.roots.back(), 0, static_cast<int32_t>(idx.size())}};
    while (!stack.empty()) {
      const Pending at = stack.back();
      stack.pop_back();
      std::fill(node_w.begin(), node_w.end(), 0.0);
      for (int32_t i = at.begin; i < at.end; ++i)
        node_w[label(idx[static_cast<size_t>(i)])] += class_weight[label(idx[static_cast<size_t>(i)])];
      const int32_t n = at.end - at.begin;
      int kinds = 0;
      for (double w : node_w) kinds += w > 0;
      int best_f = -1;
      float best_t = 0;
      double best_mass = gini_mass(node_w) - 1e-12;  // a split must lower the impurity
      if (kinds > 1 && n >= 2 * o.min_leaf) {
        std::iota(order.begin(), order.end(), 0);
        int tried = 0;
        // Features in random order until `tries` of them vary in the node (constant ones are skipped).
        for (size_t k = 0; k < D && tried < tries; ++k) {
          std::swap(order[k], order[k + static_cast<size_t>(rng.uniform_int(static_cast<int64_t>(D - k)))]);
          const int f = order[k];
          float lo = value(idx[static_cast<size_t>(at.begin)], f), hi = lo;
          for (int32_t i = at.begin + 1; i < at.end; ++i) {
            const float v = value(idx[static_cast<size_t>(i)], f);
            lo = std::min(lo, v), hi = std::max(hi, v);
          }
          if (!(hi > lo)) continue;
          ++tried;
          float cut = static_cast<float>(rng.uniform(lo, hi));
          if (!(cut < hi)) cut = lo;  // rounding: keep the highest rows on the right
          std::fill(left_w.begin(), left_w.end(), 0.0);
          int32_t left_n = 0;
          for (int32_t i = at.begin; i < at.end; ++i) {
            const int32_t r = idx[static_cast<size_t>(i)];
            if (value(r, f) <= cut) left_w[label(r)] += class_weight[label(r)], ++left_n;
          }
          if (left_n < o.min_leaf || n - left_n < o.min_leaf) continue;
          for (size_t c = 0; c < C; ++c) right_w[c] = node_w[c] - left_w[c];
          const double mass = gini_mass(left_w) + gini_mass(right_w);
          if (mass < best_mass) best_mass = mass, best_f = f, best_t = cut;
        }
      }
      if (best_f < 0) {  // a leaf: its weighted class shares
        double total = 0;
        for (double w : node_w) total += w;
        t.nodes[static_cast<size_t>(at.node)].left = static_cast<int32_t>(t.leaf_share.size() / C);
        for (size_t c = 0; c < C; ++c) t.leaf_share.push_back(total > 0 ? static_cast<float>(node_w[c] / total) : 0.0f);
        continue;
      }
      const auto mid = std::partition(idx.begin() + at.begin, idx.begin() + at.end,
                                      [&](int32_t r) { return value(r, best_f) <= best_t; });
      const int32_t split = static_cast<int32_t>(mid - idx.begin());
      const int32_t left = static_cast<int32_t>(t.nodes.size());
      t.nodes.emplace_back();
      t.nodes.emplace_back();
      ExtraTrees::Node& node = t.nodes[static_cast<size_t>(at.node)];
      node.feature = best_f;
      node.threshold = best_t;
      node.left = left;
      node.right = left + 1;
      stack.push_back({left, at.begin, split});
      stack.push_back({left + 1, split, at.end});
    }
  }
  return t;
}

}  // namespace pointmaml
