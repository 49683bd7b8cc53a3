#pragma once
// Extremely randomised trees (Geurts, Ernst & Wehenkel 2006): a forest of classification trees,
// each grown on every training row, each node split on the best (weighted Gini) of a few random
// features at a threshold drawn uniformly between the node's lowest and highest value there. With
// class-balanced row weights, for the descriptor head (data/descriptor_classifier.h): on the
// point descriptors of five labelled blocks they tell the classes of a street apart where a
// linear model cannot (README "Real scans").
#include <cstdint>
#include <vector>

namespace pointmaml {

struct ExtraTreesOptions {
  int trees = 100;
  int min_leaf = 5;      // rows a leaf holds at least
  int features = 0;      // features tried at a node (0: the square root of the dimension, rounded)
  bool balanced = true;  // each class weighs the same in total (else each row)
  uint64_t seed = 0;
};

struct ExtraTrees {
  struct Node {
    int32_t feature = -1;  // -1: a leaf, its class shares at leaf_share[left * classes ...]
    float threshold = 0;   // rows with x[feature] <= threshold go left
    int32_t left = 0, right = 0;
  };
  int dim = 0, classes = 0;
  std::vector<int32_t> roots;  // each tree's first node
  std::vector<Node> nodes;
  std::vector<float> leaf_share;  // [leaves, classes]

  bool empty() const { return roots.empty(); }
  /// p[classes]: the mean over the trees of the class shares of the leaf `x` ([dim]) falls in.
  void probabilities(const float* x, float* p) const;
};

/// Grows the forest on x ([M, dim]) with labels y ([M], 0..classes-1; other values: not used).
/// Error when no row is labelled or the options are out of range.
ExtraTrees train_extra_trees(const std::vector<float>& x, const std::vector<int32_t>& y, int dim, int classes,
                             const ExtraTreesOptions& options = {});

}  // namespace pointmaml
