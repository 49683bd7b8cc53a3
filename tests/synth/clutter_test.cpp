// The clutter builders of a building site (ladders, toolboxes, buckets, cable reels, sacks,
// cables) and the table's bottles, which randomised rooms add after the furniture: each adds one clutter object of its
// own surfaces, standing within its placement footprint on the floor, and different draws give different shapes.
#include "pointmaml/synth/clutter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "pointmaml/synth/generator.h"
#include "pointmaml/synth/styles.h"

using namespace pointmaml;
using namespace pointmaml::synth;

namespace {

struct Built {
  int object = -1, surfaces = 0;
  double reach = 0, top = 0, bottom = 1e9;  // horizontal distance from the pose, height range
};

Built build(ClutterKind kind, uint64_t seed) {
  SynthRoomSpec spec;
  spec.size = {6, 5, 3};
  const AreaStyle style = area_style(1);
  Rng rng(seed);
  RoomBuilder b(spec, style, rng);
  Built out;
  out.object = add_clutter(b, Pose{{3, 2.5, 0}, 0.3}, kind);
  for (const Surface& s : spec.surfaces) out.surfaces += s.object == out.object;
  // The solids' bounds: how far from the pose and how high the object reaches.
  for (const Solid& solid : spec.solids) {
    if (solid.object != out.object) continue;
    Vec3 lo, hi;
    solid.bounds(lo, hi);
    for (const double x : {lo.x, hi.x})
      for (const double y : {lo.y, hi.y}) out.reach = std::max(out.reach, std::hypot(x - 3, y - 2.5));
    out.top = std::max(out.top, hi.z);
    out.bottom = std::min(out.bottom, lo.z);
  }
  return out;
}

}  // namespace

TEST(SynthClutter, BuildingSiteKindsAreClutterWithinTheirFootprints) {
  const ClutterKind kinds[] = {ClutterKind::kStepLadder, ClutterKind::kToolbox, ClutterKind::kBucket,
                               ClutterKind::kCableReel,  ClutterKind::kSacks,   ClutterKind::kCables,
                               ClutterKind::kBottle};
  for (const ClutterKind kind : kinds) {
    const Built a = build(kind, 1), b = build(kind, 2);
    EXPECT_GT(a.surfaces, 0) << static_cast<int>(kind);
    EXPECT_GE(a.bottom, -1e-9) << static_cast<int>(kind);  // stands on the floor, not under it
    EXPECT_LT(a.top, 2.2) << static_cast<int>(kind);
    EXPECT_GT(a.top, 0.005) << static_cast<int>(kind);
    // Within a disc a little wider than the footprint placement reserves (cables: a random walk).
    EXPECT_LT(a.reach, kind == ClutterKind::kCables ? 2.5 : 0.9) << static_cast<int>(kind);
    // Sizes are drawn, not fixed (cables lie flat: their course is drawn).
    EXPECT_NE(kind == ClutterKind::kCables ? a.reach : a.top, kind == ClutterKind::kCables ? b.reach : b.top)
        << static_cast<int>(kind);
  }
}

TEST(SynthClutter, RandomisedRoomsAddSiteClutterAndKeepTheRest) {
  SynthOptions plain;
  SynthOptions random = plain;
  random.randomize = 1;
  const std::vector<SynthRoomSpec> a = plan_area(2, plain), b = plan_area(2, random);
  ASSERT_EQ(a.size(), b.size());
  size_t added = 0;
  for (size_t r = 0; r < a.size(); ++r) {
    // Every object of the plain room is there, in the same place; the site clutter comes after.
    ASSERT_GE(b[r].objects.size(), a[r].objects.size()) << a[r].name;
    ASSERT_GE(b[r].solids.size(), a[r].solids.size()) << a[r].name;
    for (size_t o = 0; o < a[r].objects.size(); ++o) EXPECT_EQ(a[r].objects[o].kind, b[r].objects[o].kind);
    for (size_t k = 0; k < a[r].solids.size(); ++k) {
      EXPECT_EQ(a[r].solids[k].center.x, b[r].solids[k].center.x) << a[r].name;
      EXPECT_EQ(a[r].solids[k].center.y, b[r].solids[k].center.y) << a[r].name;
    }
    for (size_t o = a[r].objects.size(); o < b[r].objects.size(); ++o) EXPECT_EQ(b[r].objects[o].label, kClutter);
    added += b[r].objects.size() - a[r].objects.size();
    EXPECT_EQ(a[r].scan.scanners.size(), b[r].scan.scanners.size()) << a[r].name;
  }
  EXPECT_GT(added, a.size()) << "more than one site item per room on average";
}
