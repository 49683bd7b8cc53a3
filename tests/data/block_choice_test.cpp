#include "pointmaml/data/block_choice.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "io/io_fixture.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/point_descriptors.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "temp_dir.h"

using namespace pointmaml;

namespace {

// A 10 m × 1 m strip: 8 blocks of bare grey floor and, at x in [3, 4] and [7, 8], 2 blocks with a
// red table 0.8 m high. Labels: random (they must not matter).
Room strip(uint64_t seed) {
  Room r;
  r.name = "strip";
  Rng rng(seed);
  for (int i = 0; i < 6000; ++i) {
    const double x = rng.uniform(0, 10), y = rng.uniform(0, 1);
    const bool table_block = (x > 3.05 && x < 3.95) || (x > 7.05 && x < 7.95);
    const bool on_table = table_block && rng.bernoulli(0.6);
    r.xyz.insert(r.xyz.end(), {static_cast<float>(x), static_cast<float>(y),
                               static_cast<float>(on_table ? 0.8 : rng.uniform(0, 0.02))});
    const uint8_t g = static_cast<uint8_t>(110 + rng.uniform_int(20));
    if (on_table)
      r.rgb.insert(r.rgb.end(), {200, 30, 30});
    else
      r.rgb.insert(r.rgb.end(), {g, g, g});
    r.label.push_back(static_cast<int32_t>(rng.uniform_int(13)));
  }
  r.xyz.insert(r.xyz.end(), {0, 0, 2.5f});  // a ceiling point: the scan's height
  r.rgb.insert(r.rgb.end(), {0, 0, 0});
  r.label.push_back(0);
  return r;
}

BlockOptions opts() {
  BlockOptions o;
  o.block_size = 1.0;
  o.points = 128;
  o.min_points = 50;
  return o;
}

// The 1 m block of the strip (its x cell) that block k of `b` was cut from: its points' mean x.
int block_x(const BlockSet& b, int64_t k, const Room& room) {
  double x = 0;
  for (int64_t q = 0; q < b.points; ++q)
    x += room.xyz[static_cast<size_t>(3 * b.point_index[static_cast<size_t>(k * b.points + q)])];
  return static_cast<int>(x / static_cast<double>(b.points));
}

bool is_table_block(const BlockSet& b, int64_t k, const Room& room) {
  const int x = block_x(b, k, room);
  return x == 3 || x == 7;
}

TEST(BlockChoice, TwoPicksCoverFloorAndTable) {
  const Room room = strip(1);
  const BlockSet c = support_candidates(room, opts());
  ASSERT_EQ(c.size(), 10);
  std::vector<double> coverage;
  const std::vector<int64_t> two = suggest_blocks(c, room, 2, &coverage, 0.0);  // facility location alone
  ASSERT_EQ(two.size(), 2u);
  EXPECT_NE(is_table_block(c, two[0], room), is_table_block(c, two[1], room));  // one of each kind
  // With point types (the default) the floor's own kinds of point (along the strip's edges, in
  // its middle) come first, and a table by the third pick.
  const std::vector<int64_t> three = suggest_blocks(c, room, 3);
  EXPECT_TRUE(std::any_of(three.begin(), three.end(), [&](int64_t k) { return is_table_block(c, k, room); }));
  EXPECT_LT(coverage[0], coverage[1]);
  EXPECT_LE(coverage[1], 1.0 + 1e-12);
  // Random pairs hold one of each kind 16/45 of the time; k-center would pick the outliers first.
  const std::vector<int64_t> all = suggest_blocks(c, room, 10);
  EXPECT_EQ(std::set<int64_t>(all.begin(), all.end()).size(), 10u);  // no block twice
  EXPECT_THROW(suggest_blocks(c, room, 11), Error);
  EXPECT_THROW(suggest_blocks(c, room, 0), Error);
}

enum class Kind { kGround, kWall, kBush };

// A 1 m-wide strip of 1 m blocks along x, one per entry of `kinds`: each holds 400 points of
// ground (z 0..1 cm) and, for a wall, 800 points of the plane y = 0.5 from 0.05 to 1 m high, for a
// bush 800 points scattered through 1 × 0.5 × 1 m. Grey `greys[b]` for every point of block b
// (wall and bush 200), or no colour when `greys` is empty.
Room strip_of(uint64_t seed, const std::vector<Kind>& kinds, const std::vector<uint8_t>& greys) {
  Room r;
  r.name = "strip_of_kinds";
  Rng rng(seed);
  const auto grey = [&](uint8_t g) {
    if (!greys.empty()) r.rgb.insert(r.rgb.end(), {g, g, g});
  };
  for (int b = 0; b < static_cast<int>(kinds.size()); ++b) {
    for (int i = 0; i < 400; ++i) {
      r.xyz.insert(r.xyz.end(), {static_cast<float>(b + rng.uniform(0.02, 0.98)), static_cast<float>(rng.uniform(0, 1)),
                                 static_cast<float>(rng.uniform(0, 0.01))});
      grey(greys.empty() ? 0 : greys[static_cast<size_t>(b)]);
    }
    if (kinds[static_cast<size_t>(b)] == Kind::kGround) continue;
    for (int i = 0; i < 800; ++i) {
      const double x = b + rng.uniform(0.02, 0.98), z = rng.uniform(0.05, 1.0);
      const double y = kinds[static_cast<size_t>(b)] == Kind::kWall ? 0.5 : rng.uniform(0.25, 0.75);
      r.xyz.insert(r.xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
      grey(200);
    }
  }
  return r;
}

// A colourless 12 m strip of ground: blocks 2..5 hold a wall, blocks 7..10 a bush. Wall and bush
// have the same height profile, density and (no) colour: only the shape of the surface tells them apart.
Room wall_and_bush(uint64_t seed) {
  std::vector<Kind> kinds(12, Kind::kGround);
  for (int b = 2; b <= 5; ++b) kinds[static_cast<size_t>(b)] = Kind::kWall;
  for (int b = 7; b <= 10; ++b) kinds[static_cast<size_t>(b)] = Kind::kBush;
  Room r = strip_of(seed, kinds, {});
  r.xyz.insert(r.xyz.end(), {0.5f, 0.5f, 2.5f});  // the scan's height
  return r;
}

// The strip's 1 m blocks, 256 points each.
BlockSet strip_blocks(const Room& room) {
  BlockOptions o = opts();
  o.points = 256;
  return support_candidates(room, o);
}

TEST(BlockChoice, ThreePicksTellAWallFromABushByItsSurface) {
  const Room room = wall_and_bush(4);
  const BlockSet c = strip_blocks(room);
  ASSERT_EQ(c.size(), 12);
  std::set<int> kinds;  // 0 ground, 1 wall, 2 bush
  for (int64_t k : suggest_blocks(c, room, 3)) {
    const int b = block_x(c, k, room);
    kinds.insert(b >= 2 && b <= 5 ? 1 : b >= 7 && b <= 10 ? 2 : 0);
  }
  EXPECT_EQ(kinds.size(), 3u) << "expected one ground, one wall and one bush block";
}

// A grey 12 m strip of ground: blocks 0..2 dark, 3..5 light, 6..10 with a wall, block 11 a bush:
// one rare kind of point among common ones.
Room ground_wall_and_one_bush(uint64_t seed) {
  std::vector<Kind> kinds(12, Kind::kGround);
  std::vector<uint8_t> greys(12, 200);
  for (int b = 0; b < 3; ++b) greys[static_cast<size_t>(b)] = 40;
  for (int b = 6; b <= 10; ++b) kinds[static_cast<size_t>(b)] = Kind::kWall;
  kinds[11] = Kind::kBush;
  return strip_of(seed, kinds, greys);
}

TEST(BlockChoice, PointTypesSetTheScatteredAndUprightPointsApartFromBareGround) {
  const Room room = ground_wall_and_one_bush(3);
  const BlockSet c = strip_blocks(room);
  ASSERT_EQ(c.size(), 12);
  const auto types = block_point_types(c, room, kPointTypes);
  EXPECT_EQ(types, block_point_types(c, room, kPointTypes));  // a fixed seed: the same scan, the same types
  ASSERT_EQ(types.size(), 12u);
  for (const auto& t : types) {
    ASSERT_EQ(t.size(), static_cast<size_t>(kPointTypes));
    double sum = 0;
    for (double v : t) sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-9);
  }
  // Most points of the bush block and of a wall block are of types no bare-ground block holds.
  for (int64_t k = 0; k < c.size(); ++k) {
    const int x = block_x(c, k, room);
    if (x != 11 && x != 8) continue;
    double foreign = 0;
    for (int t = 0; t < kPointTypes; ++t) {
      bool on_ground = false;
      for (int64_t g = 0; g < c.size(); ++g)
        on_ground |= block_x(c, g, room) < 6 && types[static_cast<size_t>(g)][static_cast<size_t>(t)] > 0.02;
      if (!on_ground) foreign += types[static_cast<size_t>(k)][static_cast<size_t>(t)];
    }
    EXPECT_GT(foreign, 0.5) << "block " << x;
  }
}

// Another scan's support covers the kinds of point of the scan it labels (scan_point_types): a
// support strip of ground with one wall block and one bush block gives 2 blocks that hold the wall
// for a scan half walls, the bush for a scan half bushes; its own types weigh both alike.
TEST(BlockChoice, AnotherScansSupportCoversTheKindsOfPointOfTheScanItLabels) {
  std::vector<Kind> kinds(12, Kind::kGround);
  kinds[4] = Kind::kWall;
  kinds[8] = Kind::kBush;
  Room support = strip_of(5, kinds, {});
  support.xyz.insert(support.xyz.end(), {0.5f, 0.5f, 2.5f});  // the scans' height
  const BlockSet c = strip_blocks(support);
  ASSERT_EQ(c.size(), 12);
  const DescriptorOptions d{1.0, 1};
  const std::vector<float> described = point_descriptors(support, d);
  const auto scan_of = [&](Kind kind) {
    std::vector<Kind> k(12, Kind::kGround);
    for (int b = 0; b < 12; b += 2) k[static_cast<size_t>(b)] = kind;
    Room scan = strip_of(6, k, {});
    scan.xyz.insert(scan.xyz.end(), {0.5f, 0.5f, 2.5f});
    return point_descriptors(scan, d);
  };
  for (const Kind kind : {Kind::kWall, Kind::kBush}) {
    const ScanTypes types = scan_point_types(c, described, scan_of(kind), kPointTypes);
    ASSERT_EQ(types.scan_share.size(), static_cast<size_t>(kPointTypes));
    ASSERT_EQ(types.block_share.size(), 12u);
    double sum = 0;
    for (double v : types.scan_share) sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-9);
    for (const auto& t : types.block_share) {
      double b = 0;
      for (double v : t) b += v;
      EXPECT_NEAR(b, 1.0, 1e-9);
    }
    std::set<int> picked;
    for (int64_t k : suggest_blocks(c, support, 2, nullptr, kTypeCoverageWeight, &types))
      picked.insert(block_x(c, k, support));
    const int want = kind == Kind::kWall ? 4 : 8, other = kind == Kind::kWall ? 8 : 4;
    EXPECT_TRUE(picked.count(want)) << "the scan's kind of block, " << want << ", not among the 2 picks";
    EXPECT_FALSE(picked.count(other)) << "block " << other << ", a kind the scan lacks, picked";
  }
  EXPECT_THROW(scan_point_types(c, described, {}, kPointTypes), Error);
  EXPECT_THROW(scan_point_types(c, std::vector<float>(described.begin(), described.begin() + kDescriptorDim),
                                scan_of(Kind::kWall), kPointTypes),
               Error);  // candidate rows beyond the described support points
}

// The real effect: on the five Oakland street tiles of ../shared/data (ground, vegetation, facade,
// vehicle, other; blocks grown as segment --support cuts a sparse scan), 5 blocks chosen with
// point types hold more of the classes than typical blocks alone (measured with site-eval:
// 19 → 22 classes over the five tiles; README "Real scans"). Labels are read for the count only.
TEST(BlockChoice, OnOaklandsTilesPointTypesPutMoreClassesInTheSupport) {
  PM_SKIP_WITHOUT_SHARED(root, "oakland3d");
  const ClassMap classes = ClassMap::load(std::string(PM_SOURCE_DIR) + "/configs/classes/oakland.classes");
  int typical_total = 0, typed_total = 0;
  for (int t = 1; t <= 5; ++t) {
    CloudReadOptions r;
    r.format = CloudFormat::kText;
    r.label_column = 3;
    Room room = read_cloud(root + "/oakland_part2_" + std::to_string(t) + ".xyz_label_conf", r);
    apply_class_map(room, classes);
    BlockOptions bo;
    bo.points = 1024;
    bo.block_size = block_size_for_density(room, 1.0);
    bo.min_points = std::min(bo.min_points, std::max(10, bo.points / 8));
    const BlockSet c = support_candidates(room, bo);
    const auto held = [&](const std::vector<int64_t>& picks) {
      std::set<int> present;
      for (int64_t k : picks)
        for (int64_t q = 0; q < c.points; ++q) present.insert(c.label[static_cast<size_t>(k * c.points + q)]);
      return static_cast<int>(present.size());
    };
    const int typical = held(suggest_blocks(c, room, 5, nullptr, 0.0));
    const int typed = held(suggest_blocks(c, room, 5, nullptr, kTypeCoverageWeight));
    std::printf("Oakland tile %d (%.0f m blocks): classes in 5 typical blocks %d, with point types %d\n", t,
                bo.block_size, typical, typed);
    EXPECT_GE(typed, typical) << "tile " << t;
    typical_total += typical;
    typed_total += typed;
  }
  EXPECT_GE(typed_total, typical_total + 2);
}

// The command picks what `segment --support` picks with the demo's prior (1024 points per block,
// 1 m grown on a sparse scan: infer/site_adapt.cpp load_support): a 12 m × 4 m scan of sparse
// ground (28 points per m²: under 32 per 1 m block) with a thin wall and a bush gets 2 m blocks.
TEST(BlockChoice, TheCommandSuggestsTheBlocksSegmentPicksOnASparseScan) {
  Room room;
  room.name = "sparse";
  Rng rng(8);
  auto put = [&](double x, double y, double z) {
    room.xyz.insert(room.xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
  };
  for (int i = 0; i < 28 * 48; ++i) put(rng.uniform(0, 12), rng.uniform(0, 4), rng.uniform(0, 0.01));
  for (int i = 0; i < 150; ++i) put(rng.uniform(2, 6), 1.5, rng.uniform(0.05, 1));
  for (int i = 0; i < 150; ++i) put(rng.uniform(7, 11), rng.uniform(1, 2), rng.uniform(0.05, 1));
  // The file's own label codes (Oakland's 1400 for a facade): never read, never checked as classes.
  room.label.assign(static_cast<size_t>(room.size()), 1400);
  const pointmaml::testing::TempDir dir("suggest_cli");
  write_cloud(dir / "sparse.ply", room);
  Room read = read_cloud(dir / "sparse.ply");
  read.label.clear();
  BlockOptions bo;
  bo.points = 1024;
  bo.block_size = block_size_for_density(read, 1.0);
  ASSERT_EQ(bo.block_size, 2.0);
  const std::vector<int64_t> want = suggest_blocks(support_candidates(read, bo), read, 2);
  std::string out;
  FILE* p = popen((std::string(PM_CLI) + " suggest-blocks " + (dir / "sparse.ply") + " --shots 2 2>&1").c_str(), "r");
  std::array<char, 4096> buf{};
  for (size_t n; (n = fread(buf.data(), 1, buf.size(), p)) > 0;) out.append(buf.data(), n);
  ASSERT_EQ(pclose(p), 0) << out;
  EXPECT_NE(out.find("2 m blocks"), std::string::npos) << out;
  std::vector<int64_t> got;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    int pick = 0;
    long long block = -1;
    if (std::sscanf(line.c_str(), "%d %lld", &pick, &block) == 2 && pick == static_cast<int>(got.size()) + 1)
      got.push_back(block);
  }
  EXPECT_EQ(got, want) << out;
}

TEST(BlockChoice, ASliverBesideFullBlocksIsNoCandidate) {
  // The strip (about 600 points per 1 m block) with a sliver of 20 points past its end: above
  // min_points (10), under 5% of the median block's points: no user could label it usefully.
  Room room = strip(4);
  BlockOptions o = opts();
  o.min_points = 10;
  const BlockSet full = support_candidates(room, o);
  for (int i = 0; i < 20; ++i) {
    room.xyz.insert(room.xyz.end(), {10.2f + 0.001f * static_cast<float>(i), 0.5f, 0.01f});
    room.rgb.insert(room.rgb.end(), {120, 120, 120});
    room.label.push_back(0);
  }
  BlockOptions plain = o;
  plain.stride = plain.block_size;
  EXPECT_EQ(make_blocks(room, plain).size(), full.size() + 1);  // the sliver alone holds 20 ≥ 10 points
  EXPECT_GT(candidate_min_points(room, o), 20);
  const BlockSet c = support_candidates(room, o);
  EXPECT_EQ(c.size(), full.size());
  for (int64_t k = 0; k < c.size(); ++k) EXPECT_LT(block_x(c, k, room), 10);
  // The share never raises the threshold above what most blocks hold.
  EXPECT_LT(candidate_min_points(room, o), 100);
}

TEST(BlockChoice, NeverReadsLabels) {
  Room a = strip(2), b = a;
  for (auto& l : b.label) l = (l * 7 + 3) % 13;
  b.label.back() = a.label.back();
  const BlockSet ca = support_candidates(a, opts()), cb = support_candidates(b, opts());
  EXPECT_EQ(suggest_blocks(ca, a, 3), suggest_blocks(cb, b, 3));
  Room unlabelled = a;
  unlabelled.label.clear();
  EXPECT_EQ(suggest_blocks(support_candidates(unlabelled, opts()), unlabelled, 3), suggest_blocks(ca, a, 3));
}

TEST(BlockChoice, TheSameScanUnderAnotherNameGetsTheSameCandidatesAndPicks) {
  // The strip's blocks hold about 600 points, more than the 128 sampled: which are drawn used to
  // follow the room's name, and with them the picks (an Oakland tile as .ply and as
  // .xyz_label_conf: other blocks, 51 against 34 mIoU on the next tile).
  const Room a = strip(6);
  Room b = a;
  b.name = "the same strip, renamed";
  const BlockSet ca = support_candidates(a, opts()), cb = support_candidates(b, opts());
  EXPECT_EQ(ca.point_index, cb.point_index);
  EXPECT_EQ(suggest_blocks(ca, a, 3), suggest_blocks(cb, b, 3));
  // make_blocks itself keeps a stream per room (a dataset's rooms draw independently).
  BlockOptions o = opts();
  o.stride = o.block_size;
  EXPECT_NE(make_blocks(a, o).point_index, make_blocks(b, o).point_index);
}

TEST(BlockChoice, TheCommandReadsATextScanWithItsOwnColumns) {
  // Oakland's layout: x y z label confidence, under an extension that says nothing.
  const Room room = strip(7);
  const pointmaml::testing::TempDir dir("suggest_text");
  {
    std::ofstream f(dir / "tile.xyz_label_conf");
    for (int64_t i = 0; i < room.size(); ++i)
      f << room.xyz[3 * i] << ' ' << room.xyz[3 * i + 1] << ' ' << room.xyz[3 * i + 2] << " 1400 0.5\n";
  }
  const auto run = [&](const std::string& flags) {
    std::string out;
    FILE* p = popen(
        (std::string(PM_CLI) + " suggest-blocks " + (dir / "tile.xyz_label_conf") + " --shots 2 " + flags + " 2>&1")
            .c_str(),
        "r");
    std::array<char, 4096> buf{};
    for (size_t n; (n = fread(buf.data(), 1, buf.size(), p)) > 0;) out.append(buf.data(), n);
    return std::make_pair(pclose(p), out);
  };
  const auto [rc, out] = run("--format text --label-column 3");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("2 of the 10 blocks"), std::string::npos) << out;
  // The next command it prints reads the file the same way.
  EXPECT_NE(out.find("--format text --label-column 3"), std::string::npos) << out;
  const auto [bad, why] = run("");
  EXPECT_NE(bad, 0);
  EXPECT_NE(why.find("--format text"), std::string::npos) << why;
}

// Every point of a chosen block, sampled or not, by brute force over the closed spans.
TEST(BlockChoice, PointsInBlocksAgainstBruteForce) {
  const Room room = strip(3);
  const BlockSet c = support_candidates(room, opts());
  const std::vector<int64_t> chosen = {4, 1};
  const std::vector<int32_t> in = points_in_blocks(room, c, chosen);
  float lo = 1e30f;
  for (int64_t i = 0; i < room.size(); ++i) lo = std::min(lo, room.xyz[static_cast<size_t>(3 * i)]);
  for (int64_t i = 0; i < room.size(); ++i) {
    const double x = static_cast<double>(room.xyz[static_cast<size_t>(3 * i)]) - lo;
    const int32_t want = x >= 4 && x <= 5 ? 0 : x >= 1 && x <= 2 ? 1 : -1;  // blocks 4 and 1 of the x-major grid
    ASSERT_EQ(in[static_cast<size_t>(i)], want) << "point " << i << " at x " << x;
  }
}

TEST(BlockChoice, PickNames) {
  EXPECT_EQ(parse_block_pick("suggest"), BlockPick::kSuggest);
  EXPECT_EQ(parse_block_pick("random"), BlockPick::kRandom);
  EXPECT_THROW(parse_block_pick("best"), Error);
}

}  // namespace
