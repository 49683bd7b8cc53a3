#pragma once
// The real-scan check a user can run on their own labelled scan: does the prior beat training from
// scratch on the same few blocks, and do suggested blocks beat random ones? The scan is split into
// a checkerboard of `square`-metre squares: the support is taken from the black squares, every point
// of the white squares is segmented and scored (or the support comes from a second scan, and the
// whole first scan is scored). For each support draw the prior and a scratch model (same
// architecture, random weights) are adapted with the same recipe on the same blocks, so the
// comparison is paired.
#include <string>
#include <vector>

#include "pointmaml/data/metrics.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/infer/self_train.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/infer/site_head.h"

namespace pointmaml {

struct SiteEvalOptions {
  int shots = 5;
  int draws = 5;                              // draws (seeds): random blocks each, and the suggested ones
  double square = 2.0;                        // checkerboard square (m); 0: no checkerboard (below)
  AdaptOptions recipe;                        // the adaptation (default: the checkpoint's recipe, set by the caller)
  SelfTrainOptions self_train;                // transductive rounds on the scored scan (its labels unread)
  NormStats norm_stats = NormStats::kScan;    // what a batch-norm model is normalised with when scored
  bool label_shift = kLabelShiftByDefault;    // re-weigh the classes to the scan's shares (infer/label_shift.h)
  SegmentOptions segment;                     // points <= 0: the prior's points per block
  double block_size = 0;                      // m; 0: the prior's, grown for sparse scans (block_size_for_scans)
  double head_weight = kHeadWeightByDefault;  // descriptor head's fusion weight (infer/site_head.h); 0: none, < 0: auto
  int ensemble = kEnsembleByDefault;          // networks adapted per model and draw, probabilities averaged
  uint64_t seed = 0;
};

struct SiteEvalRow {
  std::string model, pick;                     // "prior" | "scratch", "suggest" | "random"
  std::vector<double> miou, oacc;              // per draw
  Interval miou_ci;                            // mean ± t interval over draws
  std::vector<std::vector<double>> class_iou;  // per draw, per class (NaN: neither in the scan nor predicted)
  std::vector<int> support_classes;            // per draw: the classes present in the support blocks
  std::vector<double> shift_moved;             // per draw: ½ Σ|π_t − π_s| of the label-shift estimate (0: off)
};

struct SiteEvalResult {
  std::vector<SiteEvalRow> rows;
  std::vector<double> prior_minus_scratch;  // paired, per random draw (mIoU)
  Interval gain;                            // its mean ± t interval
  int64_t support_points = 0, scored_points = 0;
  int64_t unscored_points = 0;  // square 0: the support blocks' points left out of the scores, summed over draws
  int classes = 0;
  std::vector<std::string> class_names;  // [classes]
  std::vector<double> class_share;       // [classes]: each class's share of the scored points
  double constant_miou = 0;              // the scan's majority class for every point: the floor a model must clear
  double head_weight = 0;                // the descriptor head's fusion weight used (infer/site_head.h)
  bool head_on_scan = false;  // the head trained on the scored scan's confident points (support: another scan)
  double separability = -1;   // another scan's support: descriptors_carry's measure (infer/site_head.h), else -1
};

/// `target` scored; support from `support` (a second scan) or, when it is null, from the black
/// squares of `target` (then only its white squares are scored), or with square 0 from the whole
/// of `target`, as `segment --support` takes it from the scan itself: every point is segmented,
/// the chosen blocks' points are not scored. Labels: class indices.
SiteEvalResult evaluate_site(const Checkpoint& prior, const Room& target, const Room* support,
                             const SiteEvalOptions& options, const at::Device& device);

/// Mean over draws of each class's IoU in `row` (NaN draws left out; NaN when none has the class).
std::vector<double> mean_class_iou(const SiteEvalRow& row);

/// The result as a Markdown table.
std::string site_eval_table(const SiteEvalResult& result, const std::string& title);

}  // namespace pointmaml
