// Domain randomisation of the synthetic scans: occlusion by furniture (virtual scanning) and
// per-room variation, with the layout unchanged.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "pointmaml/core/check.h"
#include "pointmaml/synth/generator.h"
#include "pointmaml/synth/surfaces.h"

using namespace pointmaml;
using synth::Vec3;

namespace {

// A 4 m x 2 m wall at x = 4 facing the scanner at (0, 2, 1), and a 0.6 m box between them.
struct WallScene {
  std::vector<synth::Surface> surfaces;
  std::vector<synth::Solid> solids;
  synth::ScanSetup setup;
  WallScene() {
    synth::Surface wall;
    wall.shape = synth::Surface::Shape::kRect;
    wall.origin = {4, 0, 0};
    wall.u = {0, 4, 0};
    wall.v = {0, 0, 2};
    wall.normal = {-1, 0, 0};
    wall.object = 0;
    surfaces.push_back(wall);
    synth::Solid box;
    box.center = {2, 2, 1};
    box.half = {0.3, 0.3, 0.3};
    box.object = 1;
    solids.push_back(box);
    setup.scanners = {{0, 2, 1}};
    setup.density = 2000;
  }
  // Wall points inside the box's shadow (rays through the box's far face land within ±0.52 m).
  int64_t shadowed() {
    Rng rng(5);
    int64_t n = 0;
    for (const auto& p : synth::sample_surfaces(surfaces, solids, setup, rng))
      if (std::abs(p.p.y - 2) < 0.45 && std::abs(p.p.z - 1) < 0.45) ++n;
    return n;
  }
};

}  // namespace

TEST(VirtualScan, FurnitureShadowsWhatIsBehindIt) {
  WallScene scene;
  const int64_t without = scene.shadowed();
  EXPECT_GT(without, 200) << "without occlusion the wall behind the box is scanned";
  scene.setup.occlusion = true;
  EXPECT_EQ(scene.shadowed(), 0) << "no scanner sees the wall through the box";
  // A second scanner beside the box sees the shadowed wall again.
  scene.setup.scanners.push_back({3.2, 2, 1});
  EXPECT_GT(scene.shadowed(), 200);
}

TEST(VirtualScan, RandomisedRoomsKeepTheirLayoutAndLosePoints) {
  SynthOptions plain;
  SynthOptions random = plain;
  random.randomize = 1;
  const std::vector<SynthRoomSpec> specs = plan_area(1, plain);
  ASSERT_FALSE(specs.empty());
  int fewer = 0;
  for (size_t r = 0; r < std::min<size_t>(specs.size(), 3); ++r) {
    const Room a = generate_room(specs[r], plain), b = generate_room(specs[r], random);
    const Room again = generate_room(specs[r], random);
    EXPECT_EQ(b.xyz, again.xyz) << "deterministic for a seed";
    if (b.size() < a.size()) ++fewer;
    EXPECT_GT(b.size(), a.size() / 4) << specs[r].name;
    // The same classes are there (occlusion and dropouts hide parts, not the room).
    const std::set<int32_t> ca(a.label.begin(), a.label.end()), cb(b.label.begin(), b.label.end());
    EXPECT_GE(cb.size() + 2, ca.size()) << specs[r].name;
  }
  EXPECT_EQ(fewer, static_cast<int>(std::min<size_t>(specs.size(), 3))) << "occlusion removes points of every room";
  SynthOptions bad;
  bad.randomize = 1.5;
  EXPECT_THROW(check_synth_options(bad), Error);
}

TEST(VirtualScan, ImperfectWallsBowByAtMostTheirAmplitude) {
  WallScene scene;
  scene.solids.clear();
  Rng rng(2);
  double flat = 0;
  for (const auto& p : synth::sample_surfaces(scene.surfaces, scene.solids, scene.setup, rng))
    flat = std::max(flat, std::abs(p.p.x - 4));
  EXPECT_LT(flat, 1e-9) << "no sensor noise, no wave: the wall is a plane";
  scene.setup.wave = 0.012;
  scene.setup.wave_length = 2.0;
  scene.setup.wave_phase = {0.3, 1.1, 0.2};
  Rng rng2(2);
  double most = 0, sum = 0;
  int64_t n = 0;
  for (const auto& p : synth::sample_surfaces(scene.surfaces, scene.solids, scene.setup, rng2)) {
    most = std::max(most, std::abs(p.p.x - 4));
    sum += std::abs(p.p.x - 4);
    ++n;
  }
  ASSERT_GT(n, 1000);
  EXPECT_LE(most, 0.012 + 1e-9);
  EXPECT_GT(most, 0.006) << "the bow reaches most of its amplitude somewhere";
  EXPECT_GT(sum / n, 0.002) << "the wall is bowed, not flat";
}
