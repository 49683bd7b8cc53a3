#pragma once
// A multinomial logistic regression on standardised point descriptors (data/point_descriptors.h),
// trained on the labelled points of a site's support blocks, with an L2 penalty; and its fusion with the network's
// probabilities (a weighted geometric mean). Few parameters (classes × 22), so that five labelled blocks are enough
// data for it.
#include <cstdint>
#include <vector>

#include "pointmaml/data/extra_trees.h"

namespace pointmaml {

struct DescriptorClassifier {
  int dim = 0, classes = 0;
  std::vector<float> mean, inv_std;  // [dim] standardisation of the training descriptors
  std::vector<float> weight;         // [classes, dim + 1] (bias last)
  std::vector<uint8_t> trained;      // [classes] 1 when the training points held the class
  ExtraTrees trees;                  // when grown (DescriptorModel::kExtraTrees): the model, in place of the weights

  /// p[classes], summing to 1 over the trained classes; 0 for a class the training points lacked.
  void probabilities(const float* descriptor, float* p) const;
};

/// The logistic regression, or Extra-Trees (data/extra_trees.h) on the same descriptors.
enum class DescriptorModel { kLogistic, kExtraTrees };

struct DescriptorClassifierOptions {
  DescriptorModel model = DescriptorModel::kLogistic;
  ExtraTreesOptions trees;  // kExtraTrees (its seed: `seed`)
  int iterations = 300;     // full-batch Adam steps
  double lr = 0.05;
  double l2 = 1e-3;        // on the weights (not the biases), per class
  int max_points = 20000;  // training points kept (an even draw) when the support holds more
  uint64_t seed = 0;
};

/// Trains on x ([M, dim]) with labels y ([M], 0..classes-1; negative: not used). Error when no
/// point is labelled.
DescriptorClassifier train_descriptor_classifier(const std::vector<float>& x, const std::vector<int32_t>& y, int dim,
                                                 int classes, const DescriptorClassifierOptions& options = {});

/// How well a logistic regression tells the rows of `a` ([Na, dim]) from those of `b` ([Nb, dim]):
/// its balanced accuracy (0.5: alike; 1: apart) on held-out rows. A random draw (`seed`) of at most
/// `max_points` rows of each, half to training and half to testing; trained as above (a proxy of
/// the A-distance between the two, Ben-David et al. 2007). 0.5 when either has fewer than 2 rows.
double descriptor_separability(const std::vector<float>& a, const std::vector<float>& b, int dim,
                               int max_points = 20000, uint64_t seed = 0);

/// p_net ← p_net^(1−w) · p_head^w, renormalised (classes values; w in 0..1). Where `trained` is
/// given, the head has no opinion on the classes it lacks: for those p_head is p_net, and the
/// trained classes share the rest of the mass.
void fuse_probabilities(float* p_net, const float* p_head, int classes, float w,
                        const std::vector<uint8_t>* trained = nullptr);

}  // namespace pointmaml
