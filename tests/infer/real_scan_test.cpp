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
#include "pointmaml/infer/site_eval.h"
#include "pointmaml/io/class_map.h"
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

}  // namespace

TEST(RealScan, BlockLocalFeaturesTransferBetweenForestPlotsWherePointNetsDoNot) {
  PM_SKIP_WITHOUT_SHARED(root, "forest_tls");
  const ClassMap classes = ClassMap::load(std::string(PM_SOURCE_DIR) + "/configs/classes/forest.classes");
  std::vector<Room> plots;
  for (const auto& entry : list_s3dis_rooms(root)) {
    Room r = read_s3dis_room(entry, classes);
    r.class_names = classes.names();
    plots.push_back(every_nth(r, 6));
  }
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
  // Measured with the demo's prior and recipe (README "Real scans"): scratch on the suggested
  // blocks 45.3 (block-local) vs 17.9 (PointNet's), random draws 36.2 vs 23.7 on average.
  // This fast configuration, this machine: 0.374 vs 0.253 suggested, 0.264 vs 0.172 random.
  std::map<std::string, double> suggested, random_mean;
  for (const std::string mode : {"normalized", "pointnet"}) {
    const SiteEvalResult r = evaluate_site(tiny_prior(mode), target, &support, o, at::Device(at::kCPU));
    EXPECT_NEAR(r.constant_miou, 0.47, 0.01);
    // The scratch rows: random weights trained on the same blocks, so only the features differ.
    for (const auto& row : r.rows) {
      if (row.model != "scratch") continue;
      (row.pick == "suggest" ? suggested : random_mean)[mode] = row.miou_ci.mean;
    }
  }
  std::printf("scratch mIoU, suggested / mean of random blocks: block-local %.3f / %.3f, PointNet's %.3f / %.3f\n",
              suggested["normalized"], random_mean["normalized"], suggested["pointnet"], random_mean["pointnet"]);
  EXPECT_GT(suggested["normalized"], suggested["pointnet"] + 0.05)
      << "suggested blocks: block-local " << suggested["normalized"] << ", PointNet's " << suggested["pointnet"]
      << " (a constant 'tree' predictor: 0.47)";
  EXPECT_GT(random_mean["normalized"], random_mean["pointnet"])
      << "random blocks: block-local " << random_mean["normalized"] << ", PointNet's " << random_mean["pointnet"];
}
