// The descriptor head (infer/site_head.h): fused with a network that learned nothing, it labels
// what its descriptors tell apart; with a support from another scan it learns that scan's points
// where the two scans' descriptors are alike, else the scored scan's confident points; the label page's support file is
// recognised as the scan's own points, which are then not scored.
#include "pointmaml/infer/site_head.h"

#include <gtest/gtest.h>

#include "infer/two_class_room.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/point_descriptors.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/infer/site_eval.h"
#include "pointmaml/io/cloud_io.h"

using namespace pointmaml;

namespace {

SiteEvalOptions options(double head_weight) {
  SiteEvalOptions o;
  o.shots = 2;
  o.draws = 2;
  o.square = 0;
  o.recipe.steps = 0;  // the network keeps its random weights: whatever is right comes from the head
  o.label_shift = false;
  o.block_size = 1.0;
  o.segment.progress = false;
  o.head_weight = head_weight;
  return o;
}

Room room(uint64_t seed) {
  Room r = pointmaml::testing::two_class_room(seed, 2.0, 4000);  // 8 blocks of 1 m
  r.class_names = {"ceiling", "floor"};
  return r;
}

}  // namespace

TEST(SiteHead, FusedWithAnUntrainedNetworkItLabelsWhatItsDescriptorsTellApart) {
  const Checkpoint prior = pointmaml::testing::tiny_prior({"ceiling", "floor"});
  const Room scan = room(5);
  const SiteEvalResult with = evaluate_site(prior, scan, nullptr, options(kHeadWeightAuto), at::Device(at::kCPU));
  const SiteEvalResult without = evaluate_site(prior, scan, nullptr, options(0), at::Device(at::kCPU));
  EXPECT_EQ(with.head_weight, kHeadWeight);  // auto, the support from the scan itself
  EXPECT_EQ(without.head_weight, 0);
  for (size_t k = 0; k < with.rows.size(); ++k) {
    // Floor and ceiling lie 2 m apart in height above the ground: the head alone separates them.
    EXPECT_GT(with.rows[k].miou_ci.mean, 0.95) << with.rows[k].model << " " << with.rows[k].pick;
    EXPECT_LT(without.rows[k].miou_ci.mean, with.rows[k].miou_ci.mean - 0.1) << without.rows[k].model;
  }
  EXPECT_NE(site_eval_table(without, "t").find("the network alone"), std::string::npos);
  EXPECT_LT(with.separability, 0);  // the scan's own support: nothing to measure
}

TEST(SiteHead, AnotherScansSupportTrainsTheHeadWhereTheirDescriptorsCarry) {
  const Checkpoint prior = pointmaml::testing::tiny_prior({"ceiling", "floor"});
  const Room scan = room(5);
  // Another room of the same kind (another draw of its slabs): the support's own points train the
  // head, which alone labels the scan (the network learned nothing).
  const Room alike = room(6);
  const SiteEvalResult cross = evaluate_site(prior, scan, &alike, options(kHeadWeightAuto), at::Device(at::kCPU));
  EXPECT_EQ(cross.head_weight, kHeadWeightAnotherScan);  // auto: the Extra-Trees of another scan's support
  EXPECT_FALSE(cross.head_on_scan);
  EXPECT_GE(cross.separability, 0);
  EXPECT_LT(cross.separability, 0.65);
  for (const auto& row : cross.rows) EXPECT_GT(row.miou_ci.mean, 0.95) << row.model << " " << row.pick;
  EXPECT_NE(site_eval_table(cross, "t").find("the support blocks' points"), std::string::npos);
  // A room of flat floor and ceiling beside the scan's slabs: every point's surface differs, the
  // descriptors are told apart and the head learns the scored scan's confident points instead.
  Room flat = room(6);
  for (int64_t i = 0; i < flat.size(); ++i)
    flat.xyz[static_cast<size_t>(3 * i + 2)] = flat.label[static_cast<size_t>(i)] == 0 ? 3.0f : 0.0f;
  const SiteEvalResult apart = evaluate_site(prior, scan, &flat, options(kHeadWeightAuto), at::Device(at::kCPU));
  EXPECT_TRUE(apart.head_on_scan);
  EXPECT_GE(apart.separability, kDescriptorsCarry);
  EXPECT_NE(site_eval_table(apart, "t").find("the scored scan's confident points"), std::string::npos);
  // segment's head makes the same choice and says it.
  const BlockSet blocks = make_blocks(alike, BlockOptions{});
  const SegmentHead h =
      segment_head(scan, alike, same_points(alike, scan), blocks, {"ceiling", "floor"}, kHeadWeightAuto, 1.0, 1, 0);
  EXPECT_FALSE(h.on_scan);
  EXPECT_NE(h.line.find("trained on the support blocks' points (another scan"), std::string::npos) << h.line;
  const SegmentHead g = segment_head(scan, flat, same_points(flat, scan), make_blocks(flat, BlockOptions{}),
                                     {"ceiling", "floor"}, kHeadWeightAuto, 1.0, 1, 0);
  EXPECT_TRUE(g.on_scan);
  EXPECT_NE(g.line.find("they do not carry"), std::string::npos) << g.line;
}

TEST(SiteHead, OnAnotherScansSupportTheHeadLearnsTheScansConfidentPointsAndMendsTheRest) {
  const Room scan = room(7);
  // A first sweep that is right on 3 points in 4 with confidence 0.9, and wrong on the others with 0.6.
  Segmentation first;
  Rng rng(11);
  for (int64_t i = 0; i < scan.size(); ++i) {
    const bool wrong = rng.bernoulli(0.25);
    first.label.push_back(wrong ? 1 - scan.label[static_cast<size_t>(i)] : scan.label[static_cast<size_t>(i)]);
    first.confidence.push_back(wrong ? 0.6f : 0.9f);
  }
  SegmentHead head;
  head.weight = kHeadWeight;
  head.on_scan = true;
  head.scan_descriptors = point_descriptors(scan, {1.0, 1});
  int sweeps = 0;
  std::vector<bool> again;
  const HeadSweep sweep = [&](const std::function<void(int64_t, float*)>& adjust, bool second) {
    ++sweeps;
    again.push_back(second);
    if (!adjust) return first;
    Segmentation s = first;
    for (int64_t i = 0; i < scan.size(); ++i) {
      const size_t u = static_cast<size_t>(i);
      float p[2];
      p[first.label[u]] = first.confidence[u];
      p[1 - first.label[u]] = 1 - first.confidence[u];
      adjust(i, p);
      s.label[u] = p[1] > p[0] ? 1 : 0;
    }
    return s;
  };
  const auto accuracy = [&](const Segmentation& s) {
    int64_t right = 0;
    for (size_t i = 0; i < s.label.size(); ++i) right += s.label[i] == scan.label[i];
    return static_cast<double>(right) / static_cast<double>(s.label.size());
  };
  const Segmentation fused = segment_with_head(head, 2, sweep, 0);
  EXPECT_EQ(sweeps, 2);                                // one to label the scan, one with the head
  EXPECT_EQ(again, (std::vector<bool>{false, true}));  // the second applies the first's label shift
  EXPECT_FALSE(head.on_scan);
  EXPECT_LT(accuracy(first), 0.8);
  EXPECT_GT(accuracy(fused), 0.97);  // floor and ceiling lie 2 m apart: the head corrects the 0.6s
  // Weight 0: the network's sweep alone.
  SegmentHead off;
  sweeps = 0;
  EXPECT_EQ(accuracy(segment_with_head(off, 2, sweep, 0)), accuracy(first));
  EXPECT_EQ(sweeps, 1);
}

TEST(SiteHead, TheLabelPagesSupportIsTheScansOwnPoints) {
  const Room scan = room(5);
  Room painted;  // every third point, as the label page writes the painted ones
  for (int64_t i = 0; i < scan.size(); i += 3) {
    painted.xyz.insert(painted.xyz.end(), scan.xyz.begin() + 3 * i, scan.xyz.begin() + 3 * i + 3);
    painted.label.push_back(scan.label[static_cast<size_t>(i)]);
  }
  const std::vector<int64_t> at = same_points(painted, scan);
  for (size_t k = 0; k < at.size(); ++k) EXPECT_EQ(at[k], static_cast<int64_t>(3 * k));
  // Its points are what the user labelled: left out of the scan's score.
  const SupportScan s{painted, at};
  EXPECT_TRUE(support_is_the_scans(at));
  const std::vector<uint8_t> mask = user_labelled(scan, BlockSet(), s, false);
  ASSERT_EQ(mask.size(), static_cast<size_t>(scan.size()));
  for (size_t i = 0; i < mask.size(); ++i) EXPECT_EQ(mask[i], i % 3 == 0 ? 1 : 0) << i;
  Room moved = painted;
  for (float& v : moved.xyz) v += 0.01f;  // 1 cm off: not the scan's points
  const std::vector<int64_t> none = same_points(moved, scan);
  for (int64_t r : none) EXPECT_EQ(r, -1);
  EXPECT_FALSE(support_is_the_scans(none));
  EXPECT_TRUE(user_labelled(scan, BlockSet(), SupportScan{moved, none}, false).empty());
  EXPECT_EQ(parse_head_weight("auto"), kHeadWeightAuto);
  EXPECT_EQ(parse_head_weight("0.25"), 0.25);
  EXPECT_THROW(parse_head_weight("1.5"), Error);
  EXPECT_THROW(parse_head_weight("half"), Error);
  EXPECT_EQ(head_weight_for(kHeadWeightAuto), kHeadWeight);
  EXPECT_EQ(head_weight_for(0.75), 0.75);
}

TEST(SiteHead, APaintedSupportIsCutFromTheScansOwnGridWithItsUnpaintedPointsIgnored) {
  const Room scan = room(5);  // 4 × 2 m: eight 1 m cells
  // Painted as on the label page: every point of cell [0,1)×[0,1), half of those of [2,3)×[1,2).
  Room painted;
  painted.class_names = scan.class_names;
  int64_t half = 0;
  for (int64_t i = 0; i < scan.size(); ++i) {
    const float x = scan.xyz[3 * i], y = scan.xyz[3 * i + 1];
    const bool a = x < 1 && y < 1, b = x >= 2 && x < 3 && y >= 1 && (half++ % 2 == 0);
    if (!a && !b) continue;
    painted.xyz.insert(painted.xyz.end(), scan.xyz.begin() + 3 * i, scan.xyz.begin() + 3 * i + 3);
    painted.rgb.insert(painted.rgb.end(), scan.rgb.begin() + 3 * i, scan.rgb.begin() + 3 * i + 3);
    painted.label.push_back(scan.label[static_cast<size_t>(i)]);
  }
  const std::string file = ::testing::TempDir() + "pm_painted_support.ply";
  write_cloud(file, painted);
  const Checkpoint prior = pointmaml::testing::tiny_prior({"ceiling", "floor"});
  SupportOptions o;
  o.path = file;
  o.shots = 5;
  o.block_size = 1.0;
  o.scan = &scan;
  const BlockSet blocks = load_support(o, prior);
  ASSERT_EQ(blocks.size(), 2);  // the two painted cells of the scan's grid, whatever --shots says
  int64_t outside = 0;
  for (int64_t k = 0; k < blocks.size() * blocks.points; ++k) {
    const int64_t row = blocks.point_index[static_cast<size_t>(k)];  // a row of the scan
    ASSERT_LT(row, scan.size());
    const uint8_t l = blocks.label[static_cast<size_t>(k)];
    if (l == 2) {
      ++outside;  // unpainted: past the two classes
    } else {
      EXPECT_EQ(l, scan.label[static_cast<size_t>(row)]);
    }
  }
  EXPECT_GT(outside, 0);
  // Adaptation takes them: the unpainted points map to no class (kIgnoreLabel), not to class 0.
  AdaptOptions a;
  a.steps = 2;
  const Checkpoint adapted = adapt_to_site(prior, blocks, a, 0, at::Device(at::kCPU));
  EXPECT_EQ(adapted.class_names, (std::vector<std::string>{"ceiling", "floor"}));
}

namespace {

// A 10 m × 1 m strip of grey floor (class 1) with a red table 0.8 m high (class 0) over the blocks
// at x 3..4 and 7..8; `bush`: every point scattered through a 1 m high volume instead.
Room strip(uint64_t seed, bool bush = false) {
  Room r;
  r.name = bush ? "bush" : "strip";
  r.class_names = {"table", "floor"};
  Rng rng(seed);
  for (int i = 0; i < 6000; ++i) {
    const double x = rng.uniform(0, 10), y = rng.uniform(0, 1);
    const bool on_table = ((x > 3.05 && x < 3.95) || (x > 7.05 && x < 7.95)) && rng.bernoulli(0.6);
    const double z = bush ? rng.uniform(0, 1) : on_table ? 0.8 : rng.uniform(0, 0.02);
    r.xyz.insert(r.xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    const uint8_t g = static_cast<uint8_t>(110 + rng.uniform_int(20));
    r.rgb.insert(r.rgb.end(), {on_table ? uint8_t{200} : g, on_table ? uint8_t{30} : g, on_table ? uint8_t{30} : g});
    r.label.push_back(on_table ? 0 : 1);
  }
  return r;
}

// The support blocks load_support picks from `support` (as segment --support reads it) for `scan`
// (null: no scan, typical blocks), its descriptors kept in `d`.
BlockSet picked(const Room* scan, const Room& support, SiteDescriptors* d = nullptr) {
  SupportScan s;
  s.room = support;
  if (scan != nullptr) s.at = same_points(support, *scan);
  SupportOptions o;
  o.path = "support.ply";
  o.shots = 2;
  o.scan = scan;
  o.read = &s;
  o.descriptors = d;
  return load_support(o, pointmaml::testing::tiny_prior({"table", "floor"}));
}

}  // namespace

// Another scan whose descriptors are like the scan's (another draw of the same strip) is chosen as
// a support of the scan's own is: its 2 blocks cover kinds of point, the scan's (data/block_choice.h
// scan_point_types: tested there), and hold the table and the floor as the scan's own choice does;
// one told apart (a volume of scattered points) keeps to its typical blocks. The descriptors
// computed for the choice are the head's.
TEST(SiteHead, AnotherScanLikeTheScanIsChosenAsTheScansOwn) {
  const Room scan = strip(1), alike = strip(2), apart = strip(3, true);
  const BlockSet own = picked(&alike, alike);  // the support is the scan's own points
  SiteDescriptors d;
  const BlockSet chosen = picked(&scan, alike, &d);
  const auto table_blocks = [](const BlockSet& b) {
    int n = 0;
    for (int64_t k = 0; k < b.size(); ++k)
      n += std::count(b.label.begin() + k * b.points, b.label.begin() + (k + 1) * b.points, 0) > 0;
    return n;
  };
  EXPECT_EQ(table_blocks(chosen), 1);
  EXPECT_EQ(table_blocks(own), 1);
  EXPECT_GE(d.separability, 0);
  EXPECT_LT(d.separability, kTypesCarry);
  EXPECT_EQ(d.block_size, chosen.block_size);
  EXPECT_EQ(d.scan.size(), static_cast<size_t>(scan.size()) * kDescriptorDim);
  EXPECT_EQ(d.support.size(), static_cast<size_t>(alike.size()) * kDescriptorDim);
  SiteDescriptors e;
  EXPECT_EQ(picked(&scan, apart, &e).point_index, picked(nullptr, apart).point_index);
  EXPECT_GE(e.separability, kTypesCarry);
  EXPECT_EQ(support_type_weight(true, -1), kTypeCoverageWeight);
  EXPECT_EQ(support_type_weight(false, -1), 0.0);
  // The head takes the kept descriptors as they are: told that they do not carry, it says so.
  d.separability = kDescriptorsCarry;
  const SegmentHead h = segment_head(scan, alike, same_points(alike, scan), chosen, {"table", "floor"}, kHeadWeightAuto,
                                     chosen.block_size, 1, 0, &d);
  EXPECT_TRUE(h.on_scan);
  EXPECT_EQ(h.separability, kDescriptorsCarry);
  EXPECT_EQ(h.scan_descriptors.size(), static_cast<size_t>(scan.size()) * kDescriptorDim);
}
