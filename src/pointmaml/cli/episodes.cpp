// pointmaml episodes make / show: fixed sets of N-way K-shot test episodes, stored as block ids.
#include "pointmaml/data/episodes.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/episode_file.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/io/class_map.h"

namespace {

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::string class_label(int c, const std::vector<std::string>& names) {
  return c >= 0 && c < static_cast<int>(names.size()) ? names[static_cast<size_t>(c)] : "class " + std::to_string(c);
}

template <typename T>
std::string ids(const std::vector<T>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : " ") + std::to_string(x);
  return s;
}

// ---- make ------------------------------------------------------------------------------------

struct MakeOpts {
  std::vector<std::string> blocks;
  std::string protocol = "cross-class";
  std::string out;
  std::string class_map;
  int fold = 0;
  pointmaml::TestEpisodeOptions test;                 // n_way, k_shot, per combination, seed
  int episodes = 100;                                 // cross-area: total episodes
  int t_query = pointmaml::EpisodeOptions{}.t_query;  // cross-area: query blocks per class = t·k
  pointmaml::ClassIndexOptions index;
};

void run_make(const MakeOpts& o) {
  using namespace pointmaml;
  const Protocol protocol = make_protocol(o.protocol, o.fold);
  PM_CHECK(protocol.kind != ProtocolKind::kSiteAdaptation,
           "episodes make: expected --protocol cross-class or cross-area; site adaptation has no "
           "episodes");
  const ClassMap classes = ClassMap::load_or_default(o.class_map);
  const BlockSet blocks = load_blocks_many(o.blocks);
  const ClassIndex index = build_class_index(blocks, classes.num_classes(), o.index);
  EpisodeSet set;
  set.blocks = blocks_identity(blocks, join(o.blocks, ","));
  set.meta = {{"protocol", protocol.name()},
              {"n_way", o.test.n_way},
              {"k_shot", o.test.k_shot},
              {"seed", o.test.seed},
              {"block_files", o.blocks}};
  if (protocol.kind == ProtocolKind::kCrossClass) {
    set.episodes = make_test_episode_specs(blocks, index, protocol.test_classes, o.test);
    set.meta["fold"] = o.fold;
    set.meta["test_classes"] = protocol.test_classes;
    set.meta["episodes_per_combination"] = o.test.episodes_per_combination;
    set.meta["queries_per_class"] = o.test.queries_per_class;
  } else {
    PM_CHECK(o.episodes >= 1, "episodes make: expected --episodes >= 1, got ", o.episodes);
    const EpisodeSampler sampler(blocks, index,
                                 protocol.episode_options(Split::kTest, o.test.n_way, o.test.k_shot, o.t_query));
    Rng rng(o.test.seed);
    for (int i = 0; i < o.episodes; ++i) set.episodes.push_back(sampler.sample_spec(rng));
    set.meta["t_query"] = o.t_query;
    set.meta["classes"] = sampler.pool();
  }
  save_episodes(o.out, set);
  log::info("wrote {}: {} {} episodes ({}-way {}-shot) over {} blocks", o.out, set.episodes.size(), protocol.name(),
            o.test.n_way, o.test.k_shot, blocks.size());
}

void setup_make(CLI::App& app) {
  auto o = std::make_shared<MakeOpts>();
  app.add_option("--blocks", o->blocks, "block files (.h5), concatenated in this order")->required();
  app.add_option("--protocol", o->protocol, "cross-class | cross-area")->capture_default_str();
  app.add_option("--fold", o->fold, "cross-class: test fold (0: S0 test, S1 train; 1: the reverse)")
      ->capture_default_str();
  app.add_option("--n-way", o->test.n_way, "classes per episode")->capture_default_str();
  app.add_option("--k-shot", o->test.k_shot, "support blocks per class")->capture_default_str();
  app.add_option("--per-combination", o->test.episodes_per_combination,
                 "cross-class: episodes for every combination of n-way test classes")
      ->capture_default_str();
  app.add_option("--queries", o->test.queries_per_class, "cross-class: query blocks per class")->capture_default_str();
  app.add_option("--episodes", o->episodes, "cross-area: number of episodes")->capture_default_str();
  app.add_option("--t-query", o->t_query, "cross-area: query blocks per class = t·k")->capture_default_str();
  app.add_option("--seed", o->test.seed, "seed of the episode draws")->capture_default_str();
  app.add_option("--class-map", o->class_map, "class-map file (default: S3DIS's 13 classes)");
  app.add_option("--min-fraction", o->index.min_fraction, "fraction of a block a class needs to count")
      ->capture_default_str();
  app.add_option("--min-class-points", o->index.min_points, "points of a class a block needs to count")
      ->capture_default_str();
  app.add_option("--out", o->out, "episode file to write (.json)")->required();
  app.callback([o] { run_make(*o); });
}

// ---- show ------------------------------------------------------------------------------------

struct ShowOpts {
  std::string file;
  std::vector<std::string> blocks;
  std::string class_map;
  int first = 5;
};

void run_show(const ShowOpts& o) {
  using namespace pointmaml;
  const ClassMap classes = ClassMap::load_or_default(o.class_map);
  const auto& names = classes.names();
  EpisodeSet set;
  if (o.blocks.empty()) {
    set = read_episodes(o.file);
  } else {
    const BlockSet blocks = load_blocks_many(o.blocks);
    set = load_episodes(o.file, blocks);
  }
  std::printf("%s: %zu episodes\n", o.file.c_str(), set.episodes.size());
  std::printf("blocks: %s (%lld blocks of %d points, labels %s)%s\n", set.blocks.path.c_str(),
              static_cast<long long>(set.blocks.blocks), set.blocks.points, set.blocks.label_checksum.c_str(),
              o.blocks.empty() ? "" : ": match the given block files");
  std::printf("meta: %s\n", set.meta.dump().c_str());
  std::map<int, int64_t> per_class;
  std::map<std::vector<int>, int64_t> per_combination;
  std::map<std::pair<size_t, size_t>, int64_t> sizes;
  for (const auto& e : set.episodes) {
    for (int c : e.classes) ++per_class[c];
    std::vector<int> combo = e.classes;
    std::sort(combo.begin(), combo.end());
    ++per_combination[combo];
    ++sizes[{e.support.size(), e.query.size()}];
  }
  std::printf("episodes per class:");
  for (const auto& [c, n] : per_class)
    std::printf(" %s %lld,", class_label(c, names).c_str(), static_cast<long long>(n));
  std::printf("\ncombinations: %zu\n", per_combination.size());
  for (const auto& [s, n] : sizes) {
    std::printf("support %zu / query %zu blocks: %lld episodes\n", s.first, s.second, static_cast<long long>(n));
  }
  for (size_t i = 0; i < set.episodes.size() && static_cast<int>(i) < o.first; ++i) {
    const auto& e = set.episodes[i];
    std::vector<std::string> cls;
    for (int c : e.classes) cls.push_back(class_label(c, names));
    std::printf("episode %zu: classes [%s] support [%s] query [%s]\n", i, join(cls, ", ").c_str(),
                ids(e.support).c_str(), ids(e.query).c_str());
  }
}

void setup_show(CLI::App& app) {
  auto o = std::make_shared<ShowOpts>();
  app.add_option("FILE", o->file, "episode file")->required();
  app.add_option("--blocks", o->blocks, "block files the episodes index: checks that they match");
  app.add_option("--class-map", o->class_map, "class-map file (default: S3DIS's 13 classes)");
  app.add_option("--first", o->first, "episodes to list")->capture_default_str();
  app.callback([o] { run_show(*o); });
}

const pointmaml::cli::Registrar reg_make("episodes make",
                                         "make a fixed set of test episodes (block ids) for a protocol", setup_make);
const pointmaml::cli::Registrar reg_show("episodes show", "summarise an episode file (counts, classes, first episodes)",
                                         setup_show);

}  // namespace
