#include "pointmaml/data/protocols.h"

#include <algorithm>
#include <cctype>

#include "pointmaml/core/check.h"

namespace pointmaml {
namespace {

std::vector<int> all_s3dis_classes() {
  std::vector<int> v(kS3disNumClasses);
  for (int c = 0; c < kS3disNumClasses; ++c) v[static_cast<size_t>(c)] = c;
  return v;
}

void combinations(const std::vector<int>& items, int k, size_t start, std::vector<int>& current,
                  std::vector<std::vector<int>>& out) {
  if (static_cast<int>(current.size()) == k) {
    out.push_back(current);
    return;
  }
  for (size_t i = start; i < items.size(); ++i) {
    current.push_back(items[i]);
    combinations(items, k, i + 1, current, out);
    current.pop_back();
  }
}

}  // namespace

int s3dis_class_id(const std::string& name) {
  const auto& names = s3dis_class_names();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it != names.end()) return static_cast<int>(it - names.begin());
  std::string all;
  for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
  fail(cat("S3DIS class: expected one of ", all, "; got '", name, "'"));
}

std::vector<int> cross_class_fold(int fold) {
  PM_CHECK(fold == 0 || fold == 1, "cross-class: expected fold 0 or 1, got ", fold);
  static const char* s0[] = {"beam", "board", "bookcase", "ceiling", "chair", "column"};
  static const char* s1[] = {"door", "floor", "sofa", "table", "wall", "window"};
  std::vector<int> out;
  for (const char* n : fold == 0 ? s0 : s1) out.push_back(s3dis_class_id(n));
  std::sort(out.begin(), out.end());
  return out;
}

std::string Protocol::name() const {
  switch (kind) {
    case ProtocolKind::kCrossArea:
      return "cross-area";
    case ProtocolKind::kCrossClass:
      return "cross-class";
    case ProtocolKind::kSiteAdaptation:
      return "site";
  }
  return "unknown";
}

EpisodeOptions Protocol::episode_options(Split split, int n_way, int k_shot, int t_query) const {
  EpisodeOptions o;
  o.n_way = n_way;
  o.k_shot = k_shot;
  o.t_query = t_query;
  o.eligible_classes = eligible(split);
  o.background_only = background_only;
  o.sampling = sampling;
  const std::vector<int>& other = eligible(split == Split::kTrain ? Split::kTest : Split::kTrain);
  // COSeg: the test classes' points in training queries are ignored, not background.
  const bool ignore_other =
      kind == ProtocolKind::kCrossClass && benchmark == Benchmark::kCoSeg && split == Split::kTrain;
  for (int c : other) {
    const bool mine = std::find(o.eligible_classes.begin(), o.eligible_classes.end(), c) != o.eligible_classes.end();
    const bool listed = std::find(o.background_only.begin(), o.background_only.end(), c) != o.background_only.end();
    if (!mine && !listed) (ignore_other ? o.query_ignored : o.background_only).push_back(c);
  }
  std::sort(o.background_only.begin(), o.background_only.end());
  std::sort(o.query_ignored.begin(), o.query_ignored.end());
  // A single area need not hold every class often enough; the class-split protocols must.
  o.skip_short_classes = kind != ProtocolKind::kCrossClass;
  return o;
}

Protocol cross_area_protocol(const std::vector<int>& train_areas, const std::vector<int>& test_areas) {
  for (int a : train_areas) {
    PM_CHECK(std::find(test_areas.begin(), test_areas.end(), a) == test_areas.end(), "cross-area: area ", a,
             " is in both the training and the test areas; expected an unseen test area");
  }
  Protocol p;
  p.kind = ProtocolKind::kCrossArea;
  p.train_areas = train_areas;
  p.test_areas = test_areas;
  p.train_classes = all_s3dis_classes();
  p.test_classes = all_s3dis_classes();
  return p;
}

const char* benchmark_name(Benchmark b) { return b == Benchmark::kAttMpti ? "attmpti" : "coseg"; }

Benchmark parse_benchmark(const std::string& name) {
  if (name == "attmpti") return Benchmark::kAttMpti;
  if (name == "coseg") return Benchmark::kCoSeg;
  fail(cat("benchmark protocol: expected one of attmpti, coseg; got '", name, "'"));
}

Protocol cross_class_protocol(int fold, Benchmark benchmark, PointSampling sampling) {
  Protocol p;
  p.kind = ProtocolKind::kCrossClass;
  p.benchmark = benchmark;
  p.sampling = sampling;
  p.fold = fold;
  p.test_classes = cross_class_fold(fold);
  p.train_classes = cross_class_fold(1 - fold);
  p.background_only = {kS3disClutter};
  return p;
}

Protocol site_adaptation_protocol() {
  Protocol p;
  p.kind = ProtocolKind::kSiteAdaptation;
  p.train_classes = all_s3dis_classes();
  p.test_classes = all_s3dis_classes();
  return p;
}

Protocol make_protocol(const std::string& name, int fold) {
  if (name == "cross-area") return cross_area_protocol();
  if (name == "cross-class") return cross_class_protocol(fold);
  if (name == "site") return site_adaptation_protocol();
  fail(cat("protocol: expected one of cross-area, cross-class, site; got '", name, "'"));
}

int area_of_room(const std::string& room_name) {
  const std::string prefix = "Area_";
  if (room_name.compare(0, prefix.size(), prefix) != 0) return -1;
  size_t i = prefix.size();
  int area = 0;
  const size_t start = i;
  while (i < room_name.size() && std::isdigit(static_cast<unsigned char>(room_name[i])) && i - start < 6) {
    area = area * 10 + (room_name[i] - '0');
    ++i;
  }
  if (i == start || (i < room_name.size() && room_name[i] != '_')) return -1;
  return area;
}

std::vector<int64_t> blocks_in_areas(const BlockSet& blocks, const std::vector<int>& areas) {
  std::vector<char> room_in(blocks.room_names.size(), 0);
  for (size_t r = 0; r < blocks.room_names.size(); ++r) {
    const int a = area_of_room(blocks.room_names[r]);
    room_in[r] = std::find(areas.begin(), areas.end(), a) != areas.end();
  }
  std::vector<int64_t> out;
  const int64_t n = blocks.size();
  PM_CHECK(blocks.room.size() == static_cast<size_t>(n), "blocks_in_areas: expected a room per block, got ",
           blocks.room.size(), " for ", n, " blocks");
  for (int64_t b = 0; b < n; ++b) {
    const int32_t r = blocks.room[static_cast<size_t>(b)];
    if (r >= 0 && static_cast<size_t>(r) < room_in.size() && room_in[static_cast<size_t>(r)]) out.push_back(b);
  }
  return out;
}

std::vector<EpisodeSpec> make_test_episode_specs(const BlockSet& blocks, const ClassIndex& index,
                                                 const std::vector<int>& classes, const TestEpisodeOptions& options) {
  PM_CHECK(options.episodes_per_combination >= 1, "test episodes: expected episodes_per_combination >= 1, got ",
           options.episodes_per_combination);
  PM_CHECK(options.queries_per_class >= 1, "test episodes: expected queries_per_class >= 1, got ",
           options.queries_per_class);
  std::vector<int> sorted = classes;
  std::sort(sorted.begin(), sorted.end());
  PM_CHECK(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end(), "test episodes: a class is listed twice");
  PM_CHECK(options.n_way >= 1 && options.n_way <= static_cast<int>(sorted.size()),
           "test episodes: expected 1 <= n_way <= ", sorted.size(), " (the test classes), got ", options.n_way);
  EpisodeOptions eo;
  eo.n_way = options.n_way;
  eo.k_shot = options.k_shot;
  eo.queries_per_class = options.queries_per_class;
  eo.eligible_classes = sorted;
  const EpisodeSampler sampler(blocks, index,
                               eo);  // Error here when a test class has too few blocks
  std::vector<std::vector<int>> combos;
  std::vector<int> current;
  combinations(sorted, options.n_way, 0, current, combos);
  std::vector<EpisodeSpec> out;
  out.reserve(combos.size() * static_cast<size_t>(options.episodes_per_combination));
  for (size_t c = 0; c < combos.size(); ++c) {
    Rng rng = Rng::derive(options.seed, c);
    for (int e = 0; e < options.episodes_per_combination; ++e) out.push_back(sampler.sample_spec_for(combos[c], rng));
  }
  return out;
}

std::vector<Task> make_test_episodes(const BlockSet& blocks, const ClassIndex& index, const Protocol& protocol,
                                     const TestEpisodeOptions& options) {
  std::vector<Task> tasks;
  const std::vector<EpisodeSpec> specs = make_test_episode_specs(blocks, index, protocol.test_classes, options);
  for (size_t e = 0; e < specs.size(); ++e)
    tasks.push_back(make_test_task(blocks, specs[e], protocol, options.seed, e));
  return tasks;
}

Task make_test_task(const BlockSet& blocks, const EpisodeSpec& spec, const Protocol& protocol, uint64_t seed,
                    size_t episode) {
  if (protocol.sampling.points == 0) return make_task(blocks, spec);
  Rng rng = Rng::derive(seed ^ 0x7e57'5a3b'1e00ULL, episode);  // the points of test episode e: fixed too
  return make_task(blocks, spec, protocol.sampling, &rng);
}

SiteSplit split_site(int64_t num_blocks, int k_shot, Rng& rng) {
  PM_CHECK(k_shot >= 1 && k_shot < num_blocks, "site adaptation: expected 1 <= k_shot < ", num_blocks,
           " (the site's blocks), got ", k_shot);
  SiteSplit s;
  s.support = rng.choose(num_blocks, k_shot);
  std::vector<char> in_support(static_cast<size_t>(num_blocks), 0);
  for (int64_t b : s.support) in_support[static_cast<size_t>(b)] = 1;
  for (int64_t b = 0; b < num_blocks; ++b) {
    if (!in_support[static_cast<size_t>(b)]) s.query.push_back(b);
  }
  return s;
}

}  // namespace pointmaml
