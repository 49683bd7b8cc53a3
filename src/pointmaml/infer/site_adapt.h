#pragma once
// Few-shot adaptation to a new site: k labelled blocks of the site → an adapted checkpoint that
// predicts the classes of the support (the construction-robot use case).
#include <string>
#include <vector>

#include "pointmaml/data/block_choice.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/infer/site_head.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/room.h"
#include "pointmaml/meta/adapt.h"
#include "pointmaml/model/checkpoint.h"

namespace pointmaml {

/// k blocks (non-overlapping grid, at least min_points points) of a labelled room, suggested from
/// geometry and colour (data/block_choice.h) or drawn at random; or the given block ids of that
/// grid. Error when the room has no labels or too few blocks. `type_weight`: suggest_blocks' weight
/// of point-type coverage (kTypeCoverageWeight for a support whose points train the descriptor
/// head: the scan's own; 0: typical blocks). `scan` (optional): the descriptors of another scan
/// and of this room (describe_site), whose kinds of point the suggested blocks then cover
/// (data/block_choice.h scan_point_types) instead of the room's own.
BlockSet select_support_blocks(const Room& room, const BlockOptions& blocks, int k_shot,
                               const std::vector<int64_t>& ids, uint64_t seed, BlockPick pick, double type_weight = 0.0,
                               const SiteDescriptors* scan = nullptr);

/// Adapts `model` on the support blocks. A model whose head covers the 13 S3DIS classes keeps
/// its head (labels = class index); an episodic model (n-way + background head) gets a new head
/// over the classes present in the support. The result has kind "adapted" and the support's block
/// size (when known) as its features' block_size; a batch-norm model
/// also keeps the support's statistics under φ' (group "support_stats", see NormStats). `seed`
/// seeds the new head and the adaptation's dropout: the same inputs give the same model.
Checkpoint adapt_to_site(const Checkpoint& model, const BlockSet& support, const AdaptOptions& opts, uint64_t seed,
                         const at::Device& device);

/// `segment --support` adapts this many networks on the support, from different seeds (dropout
/// masks, points drawn from the blocks), and averages their probabilities (SegmentOptions::ensemble)
/// unless --ensemble says otherwise: one adaptation's seed moved a suggested draw by up to ±5 mIoU
/// points; measured on the real scans (README "Real scans").
constexpr int kEnsembleByDefault = 3;

/// The seed of the ensemble's k-th network (k = 0: `seed` itself).
uint64_t ensemble_seed(uint64_t seed, int k);

/// The ensemble: `model` adapted on `support` with `opts` from ensemble_seed(seed, k), k = 0 ..
/// members − 1 (the first is adapt_to_site(model, support, opts, seed)), side by side on the CPU
/// (meta/side_by_side.h: each network on its share of the threads, its own dropout stream; the
/// networks of the same seeds in turn where each runs on the same number of threads). With
/// self-training only the first network is self-trained.
std::vector<Checkpoint> adapt_ensemble(const Checkpoint& model, const BlockSet& support, const AdaptOptions& opts,
                                       uint64_t seed, int members, const at::Device& device);

/// Which statistics a batch-norm model normalises with when it segments a scan: those of blocks
/// drawn across the scan itself (transductive, the segmenter's way) or those of the support it was
/// adapted on (stored in the adapted checkpoint as "support_stats"). Measured on the real scans
/// (README "Real scans"); supervised checkpoints always use their running statistics.
enum class NormStats { kScan, kSupport };
NormStats parse_norm_stats(const std::string& name);  // "scan" | "support"; Error otherwise
/// The statistics `model` segments with under `choice`: true and `running` set, or false for the
/// scan's own batch statistics. Error when the support's are asked of a model that has none.
bool normalisation_stats(const Checkpoint& model, NormStats choice, Params& running);

/// The ensemble's other networks (adapt_ensemble's after the first) on `device` with the statistics
/// `choice` gives each (normalisation_stats), for SegmentOptions::ensemble; they must outlive the
/// segmentation.
struct EnsembleMembers {
  std::vector<Params> params, running;
  /// Appends them to o.ensemble.
  void add_to(SegmentOptions& o) const;
};
EnsembleMembers ensemble_members(const std::vector<Checkpoint>& others, NormStats choice, const at::Device& device);

/// The adaptation a checkpoint's own run validated, used by `adapt` and `segment --support` unless
/// flags override it: a meta-trained model's validation recipe (eval steps and β, SGD), an adapted
/// model's recipe, else fine-tuning (30 Adam steps at 0.001, the presets' `eval.finetune`).
/// Whether adaptation to a site weighs every class of the support the same (AdaptOptions::balance)
/// unless --balance says otherwise: measured on the real scans (README "Real scans").
constexpr bool kBalanceByDefault = false;
/// Whether segmenting after adaptation to a site re-weighs the classes from the support's shares
/// to the scan's (EM, infer/label_shift.h) unless --label-shift says otherwise: measured on the
/// real scans (README "Real scans"): it gained on the forest plots (+2.6–3.1) and lost on
/// Oakland's tiles and both Kinect sets (2026-12-25), so it is off unless asked for.
constexpr bool kLabelShiftByDefault = false;

struct AdaptRecipe {
  AdaptOptions options;
  std::string source;  // where it came from, for the user
};
AdaptRecipe adaptation_recipe(const Checkpoint& model);

/// The labelled support of `adapt` and `segment --support`: blocks of an .h5 file (all, or
/// `block_ids`), or `shots` disjoint blocks of a labelled scan cut as the model's blocks (points
/// per block from the checkpoint's features; block size `block_size`, or with 0 the checkpoint's,
/// grown for a sparse support, or a sparse `scan` it labels, by block_size_for_scans, which is logged).
struct SupportOptions {
  std::string path;
  std::vector<int64_t> block_ids;
  int shots = 5;
  uint64_t seed = 0;
  BlockPick pick = BlockPick::kSuggest;  // how the shots are chosen from a labelled scan
  UpAxis up = UpAxis::kAuto;             // a support file read here is levelled so (data/levelling.h)
  Levelling scan_levelling;              // how `scan` was levelled: a support of its points is turned the same way
  double block_size = 0;                 // m; 0: the checkpoint's, grown for a sparse scan
  /// The scan to be segmented (segment --support): when the support is a part of the scan's own
  /// points (what `pointmaml label` writes; infer/site_head.h support_is_a_part), the blocks are
  /// cut from the scan, on its grid and at its density, as the label page showed them, each holding
  /// the painted points (their labels) and the unpainted ones (labelled past the classes: not
  /// trained on); every block a tenth painted is taken. Null: the support file's own blocks.
  const Room* scan = nullptr;
  /// The support file as the caller already read it, with its points' rows in `scan`
  /// (segment reads it once for the blocks, the descriptor head and the score); null: read here.
  const SupportScan* read = nullptr;
  /// Another scan's support whose blocks are suggested: the two scans' descriptors, computed here
  /// for support_type_weight (infer/site_head.h), kept for the descriptor head; null: not kept.
  SiteDescriptors* descriptors = nullptr;
  /// How a support file (not .h5) is read: its format and a text file's label column, and the
  /// class map its label values go through (a text file's codes; empty: none).
  SupportRead reading;
};
BlockSet load_support(const SupportOptions& options, const Checkpoint& model);

/// The same architecture with fresh random weights (PointNet's initialisation): the scratch
/// baseline a site's prior is compared against.
Checkpoint scratch_model(const Checkpoint& model, uint64_t seed);

/// Leave-one-block-out on the support (k ≥ 2): for each block, adapt on the others and score the
/// held-out block after each of `steps` (ascending) adaptation steps. miou[f][s]: fold f, steps[s].
struct HeldOutScores {
  std::vector<int> steps;
  std::vector<std::vector<double>> miou;
  std::vector<double> mean() const;  // per steps[s], over the folds
};
HeldOutScores held_out_scores(const Checkpoint& model, const BlockSet& support, const AdaptOptions& recipe,
                              const std::vector<int>& steps, uint64_t seed, const at::Device& device);

/// `--steps auto`: the candidate whose mean held-out mIoU is highest (the fewest steps on a tie
/// within 0.5 points); `why` says what was measured.
struct StepsChoice {
  int steps = 0;
  HeldOutScores scores;
  std::string why;
};
StepsChoice choose_steps(const Checkpoint& model, const BlockSet& support, const AdaptOptions& recipe, uint64_t seed,
                         const at::Device& device);

/// Points of `room` inside the span of any of the support blocks cut from it (1 = a support
/// point): a block labelled by the user is labelled in full, not only in the points sampled from it.
/// The support must come from this room (its point_index rows are rows of `room`).
std::vector<uint8_t> support_point_mask(const Room& room, const BlockSet& support);

/// The index in `space` (default: S3DIS's 13) of each head output, by name; the head index when the
/// name is not in `space`.
std::vector<int32_t> head_to_class_ids(const std::vector<std::string>& class_names,
                                       const std::vector<std::string>& space = s3dis_class_names());

}  // namespace pointmaml
