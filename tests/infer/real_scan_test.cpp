// The real effect of the choice of block features on real data: two forest TLS plots of
// ../shared/data (ground / tree / clutter, heights to 20 m and 44 m), support blocks from one
// plot, every point of the other scored. PointNet's room-normalised features (height above the
// plot's lowest point, and over the plot's height) mean something else on the other plot;
// attMPTI's block-local ones (coordinates from the block's own minimum) mean the same. Measured
// with `site-eval` (README "Real scans"); here a fast configuration (a tiny PointNet, every
// 6th point, 256-point blocks).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

#include "io/io_fixture.h"
#include "pointmaml/data/block_choice.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/data/metrics.h"
#include "pointmaml/data/point_descriptors.h"
#include "pointmaml/infer/label_shift.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/infer/site_eval.h"
#include "pointmaml/infer/site_head.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/s3dis_reader.h"

using namespace pointmaml;

namespace {

Room every_nth(const Room& room, int n) {
  Room r;
  r.name = room.name;
  r.class_names = room.class_names;
  for (int64_t i = 0; i < room.size(); i += n) {
    r.xyz.insert(r.xyz.end(), room.xyz.begin() + 3 * i, room.xyz.begin() + 3 * i + 3);
    r.rgb.insert(r.rgb.end(), room.rgb.begin() + 3 * i, room.rgb.begin() + 3 * i + 3);
    r.label.push_back(room.label[static_cast<size_t>(i)]);
  }
  return r;
}

Checkpoint tiny_prior(const std::string& features) {
  Checkpoint c;
  c.arch.width = 0.125;
  c.arch.dropout = 0.0;
  c.arch.norm = Norm::kBatch;
  c.arch.classes = 3;
  c.class_names = {"ground", "tree", "clutter"};
  c.groups["params"] = init_pointnet(c.arch, 1);
  c.features = {{"mode", features}, {"points", 256}, {"block_size", 1.0}};
  c.state = {{"kind", "maml"}};
  return c;
}

// The two forest plots (Park_1, linchang_2) of `root`, classes ground / tree / clutter, every 6th point.
std::vector<Room> forest_plots(const std::string& root) {
  const ClassMap classes = ClassMap::load(std::string(PM_SOURCE_DIR) + "/configs/classes/forest.classes");
  std::vector<Room> plots;
  for (const auto& entry : list_s3dis_rooms(root)) {
    Room r = read_s3dis_room(entry, classes);
    r.class_names = classes.names();
    plots.push_back(every_nth(r, 6));
  }
  return plots;
}

}  // namespace

TEST(RealScan, BlockLocalFeaturesTransferBetweenForestPlotsWherePointNetsDoNot) {
  PM_SKIP_WITHOUT_SHARED(root, "forest_tls");
  const std::vector<Room> plots = forest_plots(root);
  ASSERT_EQ(plots.size(), 2u);
  const Room& support = plots[0];  // Park_1: support
  const Room& target = plots[1];   // linchang_2: scored
  // A constant predictor: every point "tree" (94% of linchang_2's points) gives IoU 0.94 for
  // tree and 0 for ground: mIoU 0.47 over the two classes present.
  SiteEvalOptions o;
  o.shots = 5;
  o.draws = 2;
  o.recipe.steps = 40;
  o.recipe.lr = 0.1;
  o.segment.batch = 8;
  o.label_shift = false;  // the features alone: no label shift, no descriptor head
  o.head_weight = 0;
  o.block_size = 1.0;  // as the prior's (every 6th point would otherwise make them 2 m)
  // Measured with the demo's prior and recipe (README "Real scans"): scratch on the suggested
  // blocks 45.3 (block-local) vs 17.9 (PointNet's), random draws 36.2 vs 23.7 on average.
  // This fast configuration, this machine (2026-12-22): suggested 0.247 vs 0.203, random 0.241 vs
  // 0.178; one draw moves by ±0.03 with the rounding of the arithmetic (a bias left out before a
  // batch norm, exact in real numbers, moved the suggested draw 0.240 → 0.247 and PointNet's 0.177
  // → 0.203), so the test reads the mean over the four draws (two seeds, suggested and random blocks).
  std::map<std::string, double> mean_of_draws;
  for (const std::string mode : {"normalized", "pointnet"}) {
    const SiteEvalResult r = evaluate_site(tiny_prior(mode), target, &support, o, at::Device(at::kCPU));
    EXPECT_NEAR(r.constant_miou, 0.47, 0.01);
    // The scratch rows: random weights trained on the same blocks, so only the features differ.
    double sum = 0;
    int n = 0;
    for (const auto& row : r.rows) {
      if (row.model != "scratch") continue;
      for (double v : row.miou) sum += v, ++n;
    }
    ASSERT_EQ(n, 4);
    mean_of_draws[mode] = sum / n;
  }
  std::printf("scratch mIoU, mean of the suggested and random draws: block-local %.3f, PointNet's %.3f\n",
              mean_of_draws["normalized"], mean_of_draws["pointnet"]);
  EXPECT_GT(mean_of_draws["normalized"], mean_of_draws["pointnet"] + 0.03)
      << "block-local " << mean_of_draws["normalized"] << ", PointNet's " << mean_of_draws["pointnet"]
      << " (a constant 'tree' predictor: 0.47)";
}

// The label-shift correction on the same pair of plots: the support plot (Park_1) is 43% ground,
// the scored one (linchang_2) 6%, so a model adapted on the support over-predicts ground there;
// EM estimates linchang_2's shares from the model's own probabilities. Measured with the demo's
// prior (README "Real scans"): 48.5 → 51.6 mIoU on the suggested blocks, 41.2 → 44.1 on random
// ones. Here the fast configuration (a tiny PointNet from random weights adapted on 5 suggested
// blocks): the estimated share of ground moves from the support's towards linchang_2's.
TEST(RealScan, LabelShiftEstimatesTheScoredPlotsShareOfGround) {
  PM_SKIP_WITHOUT_SHARED(root, "forest_tls");
  const std::vector<Room> plots = forest_plots(root);
  ASSERT_EQ(plots.size(), 2u);
  const Room& target = plots[1];
  double truth = 0;
  for (int32_t l : target.label) truth += l == 0;
  truth /= static_cast<double>(target.size());
  const Checkpoint prior = tiny_prior("geometry");
  BlockOptions bo;
  bo.points = 256;
  bo.features = FeatureMode::kGeometry;
  const BlockSet support = select_support_blocks(plots[0], bo, 5, {}, 0, BlockPick::kSuggest);
  AdaptOptions a;
  a.steps = 40;
  a.lr = 0.1;
  const Checkpoint adapted = adapt_to_site(scratch_model(prior, 0), support, a, 0, at::Device(at::kCPU));
  SegmentOptions so;
  so.points = 256;
  so.features = FeatureMode::kGeometry;
  so.progress = false;
  LabelShift ls;
  const std::vector<double> source = support_class_shares(support, adapted.class_names);
  segment_with_label_shift(target, adapted.params(), adapted.arch, nullptr, so, source, at::Device(at::kCPU), &ls);
  const size_t g = static_cast<size_t>(std::find(adapted.class_names.begin(), adapted.class_names.end(), "ground") -
                                       adapted.class_names.begin());
  ASSERT_LT(g, ls.target.size());
  std::printf("ground: support %.3f, estimated %.3f, linchang_2 %.3f\n", ls.source[g], ls.target[g], truth);
  // This configuration, this machine: 0.492 → 0.354 (linchang_2: 0.060).
  EXPECT_LT(std::abs(ls.target[g] - truth), std::abs(ls.source[g] - truth) - 0.08)
      << "the estimate must move towards the scored plot's share";
}

// The real effect of the descriptor head's source: Oakland's tiles of one street have alike point
// descriptors, so a head trained on one tile's 5 suggested blocks labels the next tile well on its
// own (no network: 34.2% mIoU on tile 1 from tile 2, the constant 13.9%; site-eval's default path
// across tiles: 33.5 → 39.2, README "Real scans"); two of mOSD's tabletop scenes are told apart,
// so their head keeps to the scan's own points.
TEST(RealScan, OaklandTilesShareTheirDescriptorsWhereTabletopScenesDoNot) {
  PM_SKIP_WITHOUT_SHARED(oak, "oakland3d");
  PM_SKIP_WITHOUT_SHARED(mosd, "mosd_learn");
  const ClassMap classes = ClassMap::load(std::string(PM_SOURCE_DIR) + "/configs/classes/oakland.classes");
  std::vector<Room> tiles;
  for (int t : {2, 1}) {
    CloudReadOptions r;
    r.format = CloudFormat::kText;
    r.label_column = 3;
    tiles.push_back(read_cloud(oak + "/oakland_part2_" + std::to_string(t) + ".xyz_label_conf", r));
    apply_class_map(tiles.back(), classes);
    tiles.back().class_names = classes.names();
  }
  const Room &support = tiles[0], &scan = tiles[1];
  BlockOptions bo;
  bo.points = 1024;
  bo.block_size = block_size_for_scans(support, scan, 1.0);  // 2 m: tile 1 is sparse
  bo.min_points = std::min(bo.min_points, std::max(10, bo.points / 8));
  const DescriptorOptions d{bo.block_size, 2};
  const std::vector<float> ds = point_descriptors(support, d), dt = point_descriptors(scan, d);
  double separability = 0;
  EXPECT_TRUE(descriptors_carry(ds, dt, &separability));
  const BlockSet blocks = select_support_blocks(support, bo, 5, {}, 0, BlockPick::kSuggest);
  const DescriptorClassifier head = train_site_head(support, ds, blocks, classes.names(), 0);
  ConfusionMatrix cm(classes.num_classes()), constant(classes.num_classes());
  std::vector<float> p(static_cast<size_t>(classes.num_classes()));
  for (int64_t i = 0; i < scan.size(); ++i) {
    head.probabilities(dt.data() + i * kDescriptorDim, p.data());
    cm.add(std::max_element(p.begin(), p.end()) - p.begin(), scan.label[static_cast<size_t>(i)]);
    constant.add(0, scan.label[static_cast<size_t>(i)]);  // ground, the tile's majority
  }
  CloudReadOptions m;
  m.mosd_two_class = true;
  Room a = read_cloud(mosd + "/learn0.pcd", m), b = read_cloud(mosd + "/learn1.pcd", m);
  level_scan(a, UpAxis::kAuto, "learn0");
  level_scan(b, UpAxis::kAuto, "learn1");
  const DescriptorOptions dm{1.0, 2};
  double apart = 0;
  EXPECT_FALSE(descriptors_carry(point_descriptors(a, dm), point_descriptors(b, dm), &apart));
  std::printf(
      "Oakland tile 2 / tile 1 told apart at %.3f, tile 1 by tile 2's head alone %.1f%% mIoU (constant %.1f%%); "
      "mOSD learn0 / learn1 at %.3f\n",
      separability, 100 * cm.miou(), 100 * constant.miou(), apart);
  EXPECT_GT(cm.miou(), constant.miou() + 0.15);
}

namespace {

// Oakland's tile t (../shared/data/oakland3d, in `dir`), its codes mapped to `classes`.
Room oakland_tile(const std::string& dir, int t, const ClassMap& classes) {
  CloudReadOptions r;
  r.format = CloudFormat::kText;
  r.label_column = 3;
  Room room = read_cloud(dir + "/oakland_part2_" + std::to_string(t) + ".xyz_label_conf", r);
  apply_class_map(room, classes);
  room.class_names = classes.names();
  return room;
}

// The mIoU of `head` alone on `scan`, whose point descriptors are `descriptors`.
double head_alone_miou(const DescriptorClassifier& head, const std::vector<float>& descriptors, const Room& scan) {
  ConfusionMatrix cm(head.classes);
  std::vector<float> p(static_cast<size_t>(head.classes));
  for (int64_t i = 0; i < scan.size(); ++i) {
    head.probabilities(descriptors.data() + i * kDescriptorDim, p.data());
    cm.add(std::max_element(p.begin(), p.end()) - p.begin(), scan.label[static_cast<size_t>(i)]);
  }
  return cm.miou();
}

}  // namespace

// The real effect of covering another tile's point types (infer/site_head.h kTypesCarry): Oakland's
// tile 3 and tile 4 are told apart at about 61%, so tile 3's suggested blocks for tile 4 cover tile
// 4's kinds of point (data/block_choice.h scan_point_types). Its 5 typical blocks held ground,
// facade and cars but no tree (tile 4 is 29% vegetation); the type-covering ones hold vegetation
// and cars (8.6% of tile 4), and a head trained on them alone labels tile 4 better (README "Real
// scans").
TEST(RealScan, AnotherTilesSuggestedBlocksCoverItsKindsOfPoint) {
  PM_SKIP_WITHOUT_SHARED(oak, "oakland3d");
  const ClassMap classes = ClassMap::load(std::string(PM_SOURCE_DIR) + "/configs/classes/oakland.classes");
  const auto tile = [&](int t) { return oakland_tile(oak, t, classes); };
  const Room scan = tile(4);
  SupportScan s;
  s.room = tile(3);
  s.at = same_points(s.room, scan);
  Checkpoint prior;  // the demo prior's blocks: 1024 points, 1 m (grown to 2 m on these tiles)
  prior.features = {{"points", 1024}, {"block_size", 1.0}};
  const auto picked = [&](const Room* for_scan, SiteDescriptors* d) {
    SupportOptions o;
    o.path = "tile3";
    o.scan = for_scan;
    o.read = &s;
    o.descriptors = d;
    return load_support(o, prior);
  };
  SiteDescriptors d;
  const BlockSet typed = picked(&scan, &d), typical = picked(nullptr, nullptr);
  ASSERT_GE(d.separability, 0);
  EXPECT_LT(d.separability, kTypesCarry);
  const auto holds = [](const BlockSet& b, int c) { return std::count(b.label.begin(), b.label.end(), c) > 0; };
  const int vegetation = 1, vehicle = 3;
  EXPECT_FALSE(holds(typical, vegetation));
  EXPECT_TRUE(holds(typed, vegetation));
  // Types of tile 4's points alone put its cars' type on tile 3's facades: no car was taken.
  EXPECT_TRUE(holds(typed, vehicle));
  const auto head_miou = [&](const BlockSet& blocks) {
    return head_alone_miou(train_site_head(s.room, d.support, blocks, classes.names(), 0), d.scan, scan);
  };
  const double with_types = head_miou(typed), without = head_miou(typical);
  std::printf(
      "tile 4 from tile 3 (told apart at %.3f): the head alone %.1f%% mIoU on typical blocks, %.1f%% on "
      "type-covering ones\n",
      d.separability, 100 * without, 100 * with_types);
  EXPECT_GT(with_types, without + 0.05);
}

// The real effect of the Extra-Trees head on another scan's support (infer/site_head.h head_model):
// on the suggested blocks of each of Oakland's six tile pairs, trees on the support's point
// descriptors label the other tile better than the softmax regression does, summed over the pairs
// (the head alone, 2026-12-25: 54.2 against 53.0 mIoU, four pairs of six; site-eval's default path,
// fused at 0.85: 54.6 against 53.3, README "Real scans").
TEST(RealScan, ExtraTreesLabelAnotherTileBetterThanASoftmaxRegression) {
  PM_SKIP_WITHOUT_SHARED(oak, "oakland3d");
  const ClassMap classes = ClassMap::load(std::string(PM_SOURCE_DIR) + "/configs/classes/oakland.classes");
  const auto tile = [&](int t) { return oakland_tile(oak, t, classes); };
  Checkpoint prior;  // the demo prior's blocks: 1024 points, 1 m (grown to 2 m on these tiles)
  prior.features = {{"points", 1024}, {"block_size", 1.0}};
  double trees_total = 0, linear_total = 0;
  for (const auto& [from, to] : std::vector<std::pair<int, int>>{{2, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}, {5, 1}}) {
    const Room scan = tile(to);
    SupportScan s;
    s.room = tile(from);
    s.at = same_points(s.room, scan);
    SupportOptions o;
    o.path = "tile" + std::to_string(from);
    o.scan = &scan;
    o.read = &s;
    SiteDescriptors d;
    o.descriptors = &d;
    const BlockSet blocks = load_support(o, prior);
    ASSERT_LT(d.separability, kDescriptorsCarry);
    const auto head_miou = [&](bool trees) {
      const DescriptorClassifier head = train_site_head(s.room, d.support, blocks, classes.names(), 0, trees);
      EXPECT_EQ(head.trees.empty(), !trees);
      return head_alone_miou(head, d.scan, scan);
    };
    const double with_trees = head_miou(true), linear = head_miou(false);
    std::printf("tile %d from tile %d: the head alone, softmax regression %.1f%%, Extra-Trees %.1f%% mIoU\n", to, from,
                100 * linear, 100 * with_trees);
    trees_total += with_trees;
    linear_total += linear;
  }
  EXPECT_GT(trees_total, linear_total + 0.05);
}

// The real effect of cutting another scan's support at the side the scan needs (data/blocks.h
// block_size_for_scans): Oakland's tile 2 alone holds 41 points a median 1 m cell (1 m blocks), the
// tile 1 it labels 19; at 1 m the head of its suggested blocks read tile 1 in 1 m neighbourhoods
// (the Extra-Trees head alone, 2026-12-25: 47.1% mIoU at 1 m, 64.4% at tile 1's 2 m).
TEST(RealScan, ADenseTilesSupportIsCutAtTheSideOfTheSparseTileItLabels) {
  PM_SKIP_WITHOUT_SHARED(oak, "oakland3d");
  const ClassMap classes = ClassMap::load(std::string(PM_SOURCE_DIR) + "/configs/classes/oakland.classes");
  const Room scan = oakland_tile(oak, 1, classes);
  SupportScan s;
  s.room = oakland_tile(oak, 2, classes);
  s.at = same_points(s.room, scan);
  EXPECT_EQ(block_size_for_density(s.room, 1.0), 1.0);
  Checkpoint prior;  // the demo prior's blocks: 1024 points, 1 m
  prior.features = {{"points", 1024}, {"block_size", 1.0}};
  const auto head_miou = [&](double side) {  // 0: the side load_support chooses
    SupportOptions o;
    o.path = "tile2";
    o.scan = &scan;
    o.read = &s;
    o.block_size = side;
    SiteDescriptors d;
    o.descriptors = &d;
    const BlockSet blocks = load_support(o, prior);
    EXPECT_EQ(d.block_size, blocks.block_size);
    if (side == 0) EXPECT_EQ(blocks.block_size, 2.0);
    return head_alone_miou(train_site_head(s.room, d.support, blocks, classes.names(), 0, true), d.scan, scan);
  };
  const double chosen = head_miou(0), support_side = head_miou(1.0);
  std::printf("tile 1 from tile 2: the Extra-Trees head alone %.1f%% mIoU at 1 m (tile 2's side), %.1f%% at 2 m\n",
              100 * support_side, 100 * chosen);
  EXPECT_GT(chosen, support_side + 0.04);
}
