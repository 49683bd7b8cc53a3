#pragma once
// The evaluation protocols: which classes (and areas) each split may use.
//   cross-area (the paper, Tables 2–3): meta-train on some areas, test on an unseen one; all 13
//     classes eligible in both (classes an area lacks are left out with a warning).
//   cross-class (attMPTI's folds, as COSeg keeps them): clutter is never a way; fold f's classes are the test classes
//     (attMPTI's cvfold), the other fold trains; classes outside the split's fold are background.
//   site adaptation: k labelled blocks of a new site, full label space, query = the other blocks.
// Class ids are S3DIS's: ceiling 0 floor 1 wall 2 beam 3 column 4 window 5 door 6 table 7 chair 8
// sofa 9 bookcase 10 board 11 clutter 12.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/core/rng.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/data/class_index.h"
#include "pointmaml/data/episodes.h"
#include "pointmaml/data/task.h"
#include "pointmaml/io/class_map.h"

namespace pointmaml {

constexpr int kS3disNumClasses = 13;
constexpr int kS3disClutter = 12;

/// "chair" → 8 (names from io/class_map.h's s3dis_class_names()); Error listing them otherwise.
int s3dis_class_id(const std::string& name);
/// S0 = {beam, board, bookcase, ceiling, chair, column}, S1 = {door, floor, sofa, table, wall,
/// window}.
std::vector<int> cross_class_fold(int fold);

enum class ProtocolKind { kCrossArea, kCrossClass, kSiteAdaptation };
/// The cross-class benchmark as each paper's code runs it:
///   kAttMpti (CVPR 2021): blocks of M = 2048 points drawn by its class-biased sampler
///     (PointSampling::class_biased), 9-d input, training queries' test-class points background;
///   kCoSeg (CVPR 2024): 2 cm voxels, up to 20,480 points per block drawn uniformly, no padding
///     (Padding::kIgnored), 6-d input, test-class points in training queries ignored.
/// Blocks, features and points per episode come from the preset; the protocol sets the labels.
enum class Benchmark { kAttMpti, kCoSeg };
const char* benchmark_name(Benchmark benchmark);  // "attmpti" | "coseg"
/// Error listing the names otherwise.
Benchmark parse_benchmark(const std::string& name);
enum class Split { kTrain, kTest };

struct Protocol {
  ProtocolKind kind = ProtocolKind::kCrossArea;
  int fold = 0;                  // cross-class: the test fold
  std::vector<int> train_areas;  // cross-area: S3DIS area numbers
  std::vector<int> test_areas;
  std::vector<int> train_classes;  // eligible classes per split (ascending)
  std::vector<int> test_classes;
  std::vector<int> background_only;           // never a way in any split (clutter in cross-class)
  Benchmark benchmark = Benchmark::kAttMpti;  // cross-class: whose protocol
  PointSampling sampling;                     // how episodes sample their blocks' points

  std::string name() const;  // "cross-area", "cross-class", "site"
  const std::vector<int>& eligible(Split split) const { return split == Split::kTrain ? train_classes : test_classes; }
  /// Episode options for a split: eligible classes, background-only classes (the other split's
  /// classes too; in COSeg's training, ignored in queries instead), sampling, and for cross-area
  /// skip_short_classes.
  EpisodeOptions episode_options(Split split, int n_way, int k_shot, int t_query = 1) const;
};

Protocol cross_area_protocol(const std::vector<int>& train_areas = {1, 2, 3, 4, 5},
                             const std::vector<int>& test_areas = {6});
/// fold 0: test S0, train S1; fold 1: test S1, train S0 (attMPTI's cvfold).
Protocol cross_class_protocol(int fold, Benchmark benchmark = Benchmark::kAttMpti, PointSampling sampling = {});
Protocol site_adaptation_protocol();
/// "cross-area" | "cross-class" | "site"; Error listing them otherwise.
Protocol make_protocol(const std::string& name, int fold = 0);

/// "Area_3_office_1" → 3; -1 when the name does not start with Area_<n>_.
int area_of_room(const std::string& room_name);
/// Ids of the blocks whose room is in one of `areas` (ascending).
std::vector<int64_t> blocks_in_areas(const BlockSet& blocks, const std::vector<int>& areas);

struct TestEpisodeOptions {
  int n_way = 2;
  int k_shot = 1;
  int episodes_per_combination = 100;
  int queries_per_class = 1;  // attMPTI: one query block per way
  uint64_t seed = 0;          // combination c uses Rng::derive(seed, c)
};

/// The fixed test set: for every combination of n_way classes of `classes` (lexicographic over
/// the sorted list), episodes_per_combination episodes. Same inputs and seed → same episodes.
std::vector<EpisodeSpec> make_test_episode_specs(const BlockSet& blocks, const ClassIndex& index,
                                                 const std::vector<int>& classes, const TestEpisodeOptions& options);
/// Test episode `episode` of a fixed set with its data: blocks sampled by protocol.sampling from a
/// stream fixed by (seed, episode), so a saved set of specs gives the same tasks again.
Task make_test_task(const BlockSet& blocks, const EpisodeSpec& spec, const Protocol& protocol, uint64_t seed,
                    size_t episode);
/// The cross-class test episodes of `protocol` (its test classes), with their data.
std::vector<Task> make_test_episodes(const BlockSet& blocks, const ClassIndex& index, const Protocol& protocol,
                                     const TestEpisodeOptions& options = {});

/// Site adaptation: k_shot random blocks of `blocks` as support, all the others as query.
struct SiteSplit {
  std::vector<int64_t> support;
  std::vector<int64_t> query;
};
SiteSplit split_site(int64_t num_blocks, int k_shot, Rng& rng);

}  // namespace pointmaml
