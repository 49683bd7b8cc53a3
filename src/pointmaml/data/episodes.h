#pragma once
// N-way K-shot episodes: the paper's Algorithm 1.
//   V ← n classes drawn from the eligible ones;
//   for each class V_i: S_i ← Rs(D(V_i), k), Q_i ← Rs(D(V_i) \ S_i, q)   (Rs: without replacement)
// where D(c) are the blocks of the class index for c and q = t·k query blocks per class (or a fixed
// count, as attMPTI's n_queries). No block appears twice in a task: blocks taken for one class are
// excluded for the next (attMPTI's black list), so S ∩ Q = ∅ over the whole task. Labels are
// remapped per task: class V_i → i + 1, every other class → 0 (background); padding (kPadLabel) and
// the query_ignored classes in queries → kIgnoreLabel.
#include <cstdint>
#include <vector>

#include "pointmaml/core/rng.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/task.h"

namespace pointmaml {

/// How a task's blocks are sampled down from their stored points (padding never taken).
struct PointSampling {
  int points = 0;  // M, points per block in the task (0: the blocks as stored)
  // attMPTI's sampler: a block drawn for class c takes ⌊π_c·M⌋ of its class-c points first (π_c:
  // c's share of the block; all of them when the block has < M points), then the rest uniformly
  // from all its points (without replacement unless it has < M). The target is denser than in the
  // scan, which COSeg showed leaks it. false: M uniformly. Features are recomputed over the
  // sampled points (block-local xyz from their minimum, normalised xyz from their extent).
  bool class_biased = false;
};

struct EpisodeOptions {
  int n_way = 2;
  int k_shot = 1;
  int t_query = 1;                    // query blocks per class = t_query · k_shot (the paper's t·k)
  int queries_per_class = 0;          // > 0: exactly this many query blocks per class instead (attMPTI)
  std::vector<int> eligible_classes;  // classes a task may use; empty = all present with enough blocks
  std::vector<int> background_only;   // never a way (clutter, held-out classes): always background
  std::vector<int> query_ignored;     // never a way; their points in queries are ignored (COSeg's test classes)
  PointSampling sampling;             // points per block of the tasks
  // An eligible class with fewer blocks than a task needs: Error (false) or left out with a
  // warning (true; e.g. the paper's cross-area test where a small area lacks some classes).
  bool skip_short_classes = false;
  int max_attempts = 100;  // redraws when classes share too many blocks for one task
};

/// A task without its data: which classes, which blocks (support: k per class, class-major).
struct EpisodeSpec {
  std::vector<int> classes;        // [n] original class of way i (task label i + 1)
  std::vector<int64_t> support;    // [n·k] block ids
  std::vector<int64_t> query;      // [n·q] block ids
  std::vector<int> query_ignored;  // classes whose query points get kIgnoreLabel
};

class EpisodeSampler {
 public:
  /// Keeps references: `blocks` and `index` must outlive the sampler. Error when the request is
  /// impossible (names the class, its block count and the count a task needs).
  EpisodeSampler(const BlockSet& blocks, const ClassIndex& index, EpisodeOptions options);
  // Temporaries would dangle.
  EpisodeSampler(BlockSet&&, const ClassIndex&, EpisodeOptions) = delete;
  EpisodeSampler(const BlockSet&, ClassIndex&&, EpisodeOptions) = delete;
  EpisodeSampler(BlockSet&&, ClassIndex&&, EpisodeOptions) = delete;

  /// All randomness comes from `rng` (the sampler is const), so resuming = restoring the Rng.
  /// The task's blocks are sampled down by options().sampling.
  Task sample(Rng& rng) const;
  std::vector<Task> sample_batch(int n_tasks, Rng& rng) const;
  EpisodeSpec sample_spec(Rng& rng) const;
  /// An episode for the given classes (each must be in the pool), e.g. fixed test combinations.
  EpisodeSpec sample_spec_for(const std::vector<int>& classes, Rng& rng) const;

  const std::vector<int>& pool() const { return pool_; }  // classes tasks are drawn from
  int queries_per_class() const;
  const EpisodeOptions& options() const { return options_; }

 private:
  bool try_sample(const std::vector<int>& classes, Rng& rng, EpisodeSpec& spec) const;

  const BlockSet& blocks_;
  const ClassIndex& index_;
  EpisodeOptions options_;
  std::vector<int> pool_;
};

/// The data of an episode: labels remapped to 0 (background) and 1..n (spec.classes), kIgnoreLabel
/// for padding and spec.query_ignored in the query. With sampling.points > 0 each block is sampled
/// down as `sampling` says, from `rng` (required then).
Task make_task(const BlockSet& blocks, const EpisodeSpec& spec, const PointSampling& sampling = {}, Rng* rng = nullptr);

/// A site-adaptation task in the full label space (Task.background = false): label = index of the
/// point's class in `classes`. Error for a label not in `classes`, ids out of range, overlaps.
Task make_site_task(const BlockSet& blocks, const std::vector<int64_t>& support_ids,
                    const std::vector<int64_t>& query_ids, const std::vector<int>& classes);

}  // namespace pointmaml
