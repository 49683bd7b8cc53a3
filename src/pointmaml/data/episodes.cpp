#include "pointmaml/data/episodes.h"

#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <unordered_set>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/block_features.h"

namespace pointmaml {
namespace {

bool contains(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }
bool contains(const std::vector<int64_t>& v, int64_t x) { return std::find(v.begin(), v.end(), x) != v.end(); }

std::string list(const std::vector<int>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + "]";
}

// Label map value of a class a site task does not list (an Error when met).
constexpr int64_t kRefused = std::numeric_limits<int64_t>::min();

// attMPTI's sampler (PointSampling) on block b drawn for class `cls` (-1: uniform): rows of the block.
std::vector<int> sampled_rows(const BlockSet& blocks, int64_t b, int cls, const PointSampling& s, Rng& rng) {
  const uint8_t* l = blocks.block_label(b);
  std::vector<int> real;
  real.reserve(static_cast<size_t>(blocks.points));
  for (int q = 0; q < blocks.points; ++q)
    if (l[q] != kPadLabel) real.push_back(q);
  const int64_t n = static_cast<int64_t>(real.size()), m = s.points;
  std::vector<int> out;
  out.reserve(static_cast<size_t>(m));
  if (s.class_biased && cls >= 0) {
    std::vector<int> of_class;
    for (int q : real)
      if (l[q] == cls) of_class.push_back(q);
    const int64_t take = n < m ? static_cast<int64_t>(of_class.size())
                               : static_cast<int64_t>(of_class.size()) * m / std::max<int64_t>(n, 1);
    for (int64_t i : rng.choose(static_cast<int64_t>(of_class.size()), take))
      out.push_back(of_class[static_cast<size_t>(i)]);
  }
  const int64_t rest = m - static_cast<int64_t>(out.size());
  if (n >= rest) {
    for (int64_t i : rng.choose(n, rest)) out.push_back(real[static_cast<size_t>(i)]);
  } else {
    for (int64_t i = 0; i < rest; ++i) out.push_back(real[static_cast<size_t>(rng.uniform_int(n))]);
  }
  return out;
}

// Features of the sampled rows, re-derived where they depend on the block's points (data/block_features.h).
void copy_sampled_features(const BlockSet& blocks, int64_t b, const std::vector<int>& rows, float* out) {
  const float* x = blocks.block_data(b);
  for (size_t q = 0; q < rows.size(); ++q)
    std::copy_n(x + static_cast<int64_t>(rows[q]) * kFeatureDim, kFeatureDim, out + q * kFeatureDim);
  rederive_block_local(out, static_cast<int64_t>(rows.size()), blocks.features);
}

// Copies blocks `ids` into `batch` with labels mapped through `lut` (kRefused: an Error). With
// sampling.points > 0 each block is sampled down; block i was drawn for class classes[i / per_class].
void fill_batch(const BlockSet& blocks, const std::vector<int64_t>& ids, const std::array<int64_t, 256>& lut,
                const std::vector<int>& classes, const PointSampling& sampling, Rng* rng, BlockBatch& batch) {
  const int64_t n = blocks.size();
  const bool resample = sampling.points > 0;
  PM_CHECK(!resample || rng != nullptr, "task: sampling blocks down needs a random stream");
  const size_t p = static_cast<size_t>(resample ? sampling.points : blocks.points);
  const size_t per_class = classes.empty() ? ids.size() : std::max<size_t>(1, ids.size() / classes.size());
  batch.blocks = static_cast<int64_t>(ids.size());
  batch.points = static_cast<int>(p);
  batch.block_ids = ids;
  batch.x.resize(ids.size() * p * kFeatureDim);
  batch.y.resize(ids.size() * p);
  std::vector<int> rows(static_cast<size_t>(blocks.points));
  for (int q = 0; q < blocks.points; ++q) rows[static_cast<size_t>(q)] = q;
  for (size_t i = 0; i < ids.size(); ++i) {
    const int64_t b = ids[i];
    PM_CHECK(b >= 0 && b < n, "task: expected block ids in [0, ", n, "), got ", b);
    float* x = batch.x.data() + i * p * kFeatureDim;
    if (resample) {
      const size_t way = i / per_class;
      rows = sampled_rows(blocks, b, way < classes.size() ? classes[way] : -1, sampling, *rng);
      copy_sampled_features(blocks, b, rows, x);
    } else {
      std::copy_n(blocks.block_data(b), p * kFeatureDim, x);  // the whole block, in one copy
    }
    const uint8_t* l = blocks.block_label(b);
    int64_t* y = batch.y.data() + i * p;
    bool refused = false;
    for (size_t q = 0; q < p; ++q) {
      const int64_t t = lut[l[rows[q]]];
      refused |= t == kRefused;
      y[q] = t;
    }
    if (!refused) continue;
    for (size_t q = 0; q < p; ++q)
      PM_CHECK(lut[l[rows[q]]] != kRefused, "site task: block ", b, " point ", rows[q],
               ": expected a label among the task's classes ", list(classes), ", got ", int(l[rows[q]]),
               "; list every class of the site");
  }
}

}  // namespace

EpisodeSampler::EpisodeSampler(const BlockSet& blocks, const ClassIndex& index, EpisodeOptions options)
    : blocks_(blocks), index_(index), options_(std::move(options)) {
  const EpisodeOptions& o = options_;
  PM_CHECK(o.n_way >= 1, "episodes: expected n_way >= 1, got ", o.n_way);
  PM_CHECK(o.k_shot >= 1, "episodes: expected k_shot >= 1, got ", o.k_shot);
  PM_CHECK(o.queries_per_class >= 0, "episodes: expected queries_per_class >= 0, got ", o.queries_per_class);
  PM_CHECK(o.queries_per_class > 0 || o.t_query >= 1, "episodes: expected t_query >= 1, got ", o.t_query);
  PM_CHECK(o.max_attempts >= 1, "episodes: expected max_attempts >= 1, got ", o.max_attempts);
  PM_CHECK(o.sampling.points >= 0 && o.sampling.points <= blocks.points,
           "episodes: expected 0 <= sampling.points <= ", blocks.points, " (the blocks' points), got ",
           o.sampling.points, "; cut the blocks with more points");
  for (int c = 0; c < index.num_classes; ++c) {
    const auto& ids = index.blocks[static_cast<size_t>(c)];
    PM_CHECK(ids.empty() || ids.back() < blocks.size(), "episodes: the class index refers to block ", ids.back(),
             " but the block set has ", blocks.size(), " blocks; build the index from these blocks");
  }
  const int64_t need = o.k_shot + queries_per_class();
  const std::string why = cat(" (k_shot ", o.k_shot, " + ", queries_per_class(), " query)");
  std::vector<int> candidates = o.eligible_classes;
  const bool all_present = candidates.empty();
  if (all_present) {
    for (int c = 0; c < index.num_classes; ++c) {
      if (index.block_count(c) > 0 && !contains(o.background_only, c) && !contains(o.query_ignored, c))
        candidates.push_back(c);
    }
  }
  for (int c : candidates) {
    PM_CHECK(c >= 0 && c < index.num_classes, "episodes: expected eligible classes in [0, ", index.num_classes,
             "), got ", c);
    PM_CHECK(!contains(o.background_only, c), "episodes: class ", c,
             " is both eligible and background-only; expected disjoint lists");
    PM_CHECK(!contains(o.query_ignored, c), "episodes: class ", c,
             " is both eligible and ignored in queries; expected disjoint lists");
    PM_CHECK(!contains(pool_, c), "episodes: class ", c, " is listed twice among the eligible classes");
    const int64_t have = index.block_count(c);
    if (have >= need) {
      pool_.push_back(c);
    } else if (all_present || o.skip_short_classes) {
      log::warn("episodes: class {} left out: it has {} blocks, a task needs {}{}", c, have, need, why);
    } else {
      fail(cat("episodes: class ", c, " has ", have, " blocks with at least ", index.threshold,
               " of its points, expected at least ", need, why,
               "; lower k_shot / the query count or leave the class out"));
    }
  }
  if (static_cast<int>(pool_.size()) < o.n_way) {
    std::string counts;
    for (int c : candidates) counts += cat(counts.empty() ? "" : ", ", "class ", c, ": ", index.block_count(c));
    fail(cat("episodes: expected at least n_way = ", o.n_way, " classes with >= ", need, " blocks each", why, ", got ",
             pool_.size(), " (blocks per class: ", counts.empty() ? "none" : counts,
             "); lower n_way or k_shot, or add blocks"));
  }
}

int EpisodeSampler::queries_per_class() const {
  return options_.queries_per_class > 0 ? options_.queries_per_class : options_.t_query * options_.k_shot;
}

bool EpisodeSampler::try_sample(const std::vector<int>& classes, Rng& rng, EpisodeSpec& spec) const {
  const int k = options_.k_shot, q = queries_per_class();
  spec.classes = classes;
  spec.query_ignored = options_.query_ignored;
  spec.support.clear();
  spec.query.clear();
  std::vector<int64_t> used;  // every block of the task so far (at most n·(k+q): linear search is fine)
  for (int c : classes) {
    const std::vector<int64_t>& d = index_.blocks_of(c);
    int64_t taken = 0;
    for (int64_t b : used) taken += std::binary_search(d.begin(), d.end(), b) ? 1 : 0;
    const int64_t size = static_cast<int64_t>(d.size());
    if (size - taken < k + q) return false;
    // Uniform draws without replacement from D(c) \ used, by rejection (used is tiny).
    std::vector<int64_t> pick;
    while (static_cast<int>(pick.size()) < k + q) {
      const int64_t b = d[static_cast<size_t>(rng.uniform_int(size))];
      if (!contains(used, b) && !contains(pick, b)) pick.push_back(b);
    }
    spec.support.insert(spec.support.end(), pick.begin(), pick.begin() + k);
    spec.query.insert(spec.query.end(), pick.begin() + k, pick.end());
    used.insert(used.end(), pick.begin(), pick.end());
  }
  return true;
}

EpisodeSpec EpisodeSampler::sample_spec(Rng& rng) const {
  EpisodeSpec spec;
  for (int attempt = 0; attempt < options_.max_attempts; ++attempt) {
    const std::vector<int64_t> pick = rng.choose(static_cast<int64_t>(pool_.size()), options_.n_way);
    std::vector<int> classes;
    for (int64_t i : pick) classes.push_back(pool_[static_cast<size_t>(i)]);
    if (try_sample(classes, rng, spec)) return spec;
  }
  fail(cat("episodes: no task of ", options_.n_way, " classes from ", list(pool_), " without sharing blocks after ",
           options_.max_attempts, " draws: the classes share too many blocks; lower k_shot or the query count"));
}

EpisodeSpec EpisodeSampler::sample_spec_for(const std::vector<int>& classes, Rng& rng) const {
  PM_CHECK(!classes.empty(), "episodes: expected at least one class for a task");
  for (size_t i = 0; i < classes.size(); ++i) {
    PM_CHECK(contains(pool_, classes[i]), "episodes: class ", classes[i], " is not among the sampler's classes ",
             list(pool_));
    for (size_t j = 0; j < i; ++j) PM_CHECK(classes[j] != classes[i], "episodes: class ", classes[i], " given twice");
  }
  EpisodeSpec spec;
  for (int attempt = 0; attempt < options_.max_attempts; ++attempt) {
    if (try_sample(classes, rng, spec)) return spec;
  }
  std::string counts;
  for (int c : classes) counts += cat(counts.empty() ? "" : ", ", "class ", c, ": ", index_.block_count(c));
  fail(cat("episodes: classes ", list(classes), " share too many blocks to give each ", options_.k_shot, " + ",
           queries_per_class(), " distinct blocks (blocks per class: ", counts, ")"));
}

Task EpisodeSampler::sample(Rng& rng) const {
  const EpisodeSpec spec = sample_spec(rng);
  return make_task(blocks_, spec, options_.sampling, &rng);
}

std::vector<Task> EpisodeSampler::sample_batch(int n_tasks, Rng& rng) const {
  PM_CHECK(n_tasks >= 0, "episodes: expected n_tasks >= 0, got ", n_tasks);
  std::vector<Task> tasks;
  tasks.reserve(static_cast<size_t>(n_tasks));
  for (int i = 0; i < n_tasks; ++i) tasks.push_back(sample(rng));
  return tasks;
}

Task make_task(const BlockSet& blocks, const EpisodeSpec& spec, const PointSampling& sampling, Rng* rng) {
  std::array<int64_t, 256> lut;
  lut.fill(0);
  lut[kPadLabel] = kIgnoreLabel;
  for (size_t i = 0; i < spec.classes.size(); ++i) {
    const int c = spec.classes[i];
    PM_CHECK(c >= 0 && c < kPadLabel, "task: expected classes in [0, ", int(kPadLabel), "), got ", c);
    PM_CHECK(lut[static_cast<size_t>(c)] == 0, "task: class ", c, " given twice");
    lut[static_cast<size_t>(c)] = static_cast<int64_t>(i) + 1;
  }
  Task task;
  task.classes = spec.classes;
  task.background = true;
  fill_batch(blocks, spec.support, lut, spec.classes, sampling, rng, task.support);
  for (int c : spec.query_ignored) {
    PM_CHECK(c >= 0 && c < 255 && lut[static_cast<size_t>(c)] == 0, "task: class ", c,
             " is ignored in the query, expected a class in [0, 255) that is not a way");
    lut[static_cast<size_t>(c)] = kIgnoreLabel;
  }
  fill_batch(blocks, spec.query, lut, spec.classes, sampling, rng, task.query);
  return task;
}

Task make_site_task(const BlockSet& blocks, const std::vector<int64_t>& support_ids,
                    const std::vector<int64_t>& query_ids, const std::vector<int>& classes) {
  PM_CHECK(!classes.empty(), "site task: expected at least one class");
  PM_CHECK(!support_ids.empty(), "site task: expected at least one support block");
  std::array<int64_t, 256> lut;
  lut.fill(kRefused);
  lut[kPadLabel] = kIgnoreLabel;
  for (size_t i = 0; i < classes.size(); ++i) {
    const int c = classes[i];
    PM_CHECK(c >= 0 && c < kPadLabel, "site task: expected classes in [0, ", int(kPadLabel), "), got ", c);
    PM_CHECK(lut[static_cast<size_t>(c)] == kRefused, "site task: class ", c, " given twice");
    lut[static_cast<size_t>(c)] = static_cast<int64_t>(i);
  }
  std::unordered_set<int64_t> seen;
  for (int64_t b : support_ids) PM_CHECK(seen.insert(b).second, "site task: support block ", b, " given twice");
  for (int64_t b : query_ids) {
    PM_CHECK(seen.insert(b).second, "site task: block ", b,
             " is in the query twice or in both support and query; expected disjoint sets");
  }
  Task task;
  task.classes = classes;
  task.background = false;
  fill_batch(blocks, support_ids, lut, classes, {}, nullptr, task.support);
  fill_batch(blocks, query_ids, lut, classes, {}, nullptr, task.query);
  return task;
}

}  // namespace pointmaml
