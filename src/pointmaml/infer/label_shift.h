#pragma once
// Label shift between the support and the scan (transductive): the support's class shares are
// not the scan's (5 blocks of a forest plot that is 43% ground, a plot that is 6% ground), and a
// model adapted on them predicts the support's shares. Saerens, Latinne & Decaestecker (2002): with
// p(c|x) the adapted model's probabilities and π_s its support's class shares, the scan's shares π_t
// are the fixed point of π_t(c) = mean over the scan's points of q(c|x), q(c|x) ∝ p(c|x)·π_t(c)/π_s(c)
// (EM); each point then takes the argmax of q. Classes the support lacks, or holds less than
// kMinShare of (a few points the model barely learned, whose weight EM would inflate without end:
// 0.1% of a forest support became 65% of the plot), keep weight 1; weights stay within
// [1/kMaxWeight, kMaxWeight].
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pointmaml/data/block_set.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/model/checkpoint.h"

namespace pointmaml {

constexpr double kMinShare = 0.01;
constexpr double kMaxWeight = 20.0;

/// Share of each head class (by name) among the support's labelled points (padding and unlabelled
/// points not counted); 0 for a head class the support lacks.
std::vector<double> support_class_shares(const BlockSet& support, const std::vector<std::string>& head_classes);

/// The shares an adapted checkpoint was adapted on (adapt_to_site keeps them in its state as
/// "support_shares", one per head class); empty for any other checkpoint.
std::vector<double> adapted_class_shares(const Checkpoint& model);

struct LabelShift {
  std::vector<double> source;  // π_s per head class
  std::vector<double> target;  // π_t estimated on the scan (π_s for a class below kMinShare)
  std::vector<float> weights;  // π_t / π_s (1 for a class below kMinShare)
  int iterations = 0;
};

/// EM on `probabilities` ([M, C] rows, each summing to 1) from the shares `source` (C entries).
LabelShift estimate_label_shift(const std::vector<float>& probabilities, const std::vector<double>& source,
                                int max_iterations = 200);

/// One sweep of a segmentation with the descriptor head's `adjust` (SegmentOptions::adjust_point;
/// empty: none) and the label-shift correction from `source` (empty: no correction): a first sweep
/// estimates the shift into `shift` (segment_with_label_shift); `again`, the second sweep of a head
/// trained on the first sweep's labels (infer/site_head.h HeadSweep), applies that estimate to the
/// network's probabilities before `adjust` and estimates nothing again: estimating on the fused
/// probabilities would count the shift twice.
Segmentation segment_sweep(const Room& room, const Params& params, const PointNetOptions& arch, const Params* running,
                           SegmentOptions options, const std::vector<double>& source,
                           const std::function<void(int64_t, float*)>& adjust, bool again, LabelShift& shift,
                           const at::Device& device);

/// Most bytes of per-point probabilities segment_with_label_shift keeps to label in one sweep.
constexpr double kKeptProbabilityBytes = 512.0 * (1 << 20);

/// segment_room with the shift's weights: one sweep samples at most `sample_points` points'
/// probabilities across the scan to estimate the shift from `source` and keeps every point's
/// (when N × classes floats fit in kKeptProbabilityBytes: 10M points of 13 classes) to label them
/// as a second sweep with the weights would; larger scans get that second sweep. `shift` (when
/// not null) receives the estimate.
Segmentation segment_with_label_shift(const Room& room, const Params& params, const PointNetOptions& arch,
                                      const Params* running, const SegmentOptions& options,
                                      const std::vector<double>& source, const at::Device& device,
                                      LabelShift* shift = nullptr, int64_t sample_points = 500000);

}  // namespace pointmaml
