// Geometry of the synthetic rooms: bounds, solids, openings, density, sizes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <set>

#include "pointmaml/synth/generator.h"

using namespace pointmaml;
using synth::RoomType;
using synth::Vec3;

namespace {

Vec3 point(const Room& r, size_t i) { return {r.xyz[3 * i], r.xyz[3 * i + 1], r.xyz[3 * i + 2]}; }

// One planned room of each type found in the six default areas (their layouts are cheap).
const std::vector<SynthRoomSpec>& one_room_per_type() {
  static const std::vector<SynthRoomSpec> rooms = [] {
    std::vector<SynthRoomSpec> out;
    std::set<RoomType> seen;
    for (int a = 1; a <= 6; ++a)
      for (SynthRoomSpec& s : plan_area(a, SynthOptions{}))
        if (seen.insert(s.type).second) out.push_back(std::move(s));
    return out;
  }();
  return rooms;
}

SynthOptions low_density() {
  SynthOptions o;
  o.density = 60;
  return o;
}

}  // namespace

TEST(SynthScene, RoomsHavePlausibleSizesNamesAndPlaces) {
  std::map<RoomType, int> types;
  for (int a = 1; a <= 6; ++a) {
    const auto specs = plan_area(a, SynthOptions{});
    ASSERT_EQ(specs.size(), 8u);
    std::set<std::string> names;
    for (size_t i = 0; i < specs.size(); ++i) {
      const SynthRoomSpec& s = specs[i];
      ++types[s.type];
      EXPECT_TRUE(names.insert(s.name).second) << s.name;
      EXPECT_TRUE(std::regex_match(s.name, std::regex(std::string(synth::room_type_name(s.type)) + "_[1-9][0-9]*")))
          << s.name;
      const double w = std::min(s.size.x, s.size.y), l = std::max(s.size.x, s.size.y);
      EXPECT_GE(s.size.z, 2.6) << s.name;
      EXPECT_LE(s.size.z, 4.6) << s.name;
      if (s.type == RoomType::kOffice) {
        EXPECT_GE(w, 2.5) << s.name;
        EXPECT_LE(l, 9.0) << s.name;
        EXPECT_GE(s.size.z, 2.7) << s.name;
        EXPECT_LE(s.size.z, 3.6) << s.name;
      }
      if (s.type == RoomType::kHallway) {
        EXPECT_LE(w, 2.8) << s.name;
        EXPECT_GE(l, 3.0 * w) << s.name;
      }
      // Rooms of an area do not overlap: they are side by side in one floor plan.
      for (size_t j = 0; j < i; ++j) {
        const SynthRoomSpec& o = specs[j];
        const bool apart = s.origin.x >= o.origin.x + o.size.x || o.origin.x >= s.origin.x + s.size.x ||
                           s.origin.y >= o.origin.y + o.size.y || o.origin.y >= s.origin.y + s.size.y;
        EXPECT_TRUE(apart) << s.name << " overlaps " << o.name;
      }
    }
  }
  EXPECT_GT(types[RoomType::kOffice], 10);
  EXPECT_GE(types[RoomType::kHallway], 6);
  EXPECT_GE(types.size(), 6u);  // several of S3DIS's room types in the default dataset
}

TEST(SynthScene, PointsStayInsideTheRoomAndOutOfSolids) {
  int64_t checked_table = 0, checked_bookcase = 0;
  for (const SynthRoomSpec& noisy : one_room_per_type()) {
    const SynthRoom nr = sample_room(noisy, low_density());
    ASSERT_GT(nr.room.size(), 1000) << noisy.name;
    const double tol = 0.03;  // 6 sigma of the sensor noise
    for (size_t i = 0; i < static_cast<size_t>(nr.room.size()); ++i) {
      const Vec3 p = point(nr.room, i);
      ASSERT_TRUE(p.x >= noisy.bounds_min.x - tol && p.x <= noisy.bounds_max.x + tol &&
                  p.y >= noisy.bounds_min.y - tol && p.y <= noisy.bounds_max.y + tol &&
                  p.z >= noisy.bounds_min.z - tol && p.z <= noisy.bounds_max.z + tol)
          << noisy.name << " point " << i << " at " << p.x << " " << p.y << " " << p.z;
    }
    // Without sensor noise the geometry is exact: no point inside any solid (beyond the
    // millimetre rounding and the 2 mm contact margin), so only outer faces are sampled.
    SynthRoomSpec spec = noisy;
    spec.scan.sensor_noise = 0;
    const SynthRoom r = sample_room(spec, low_density());
    for (const synth::Solid& s : spec.solids) {
      Vec3 lo, hi;
      s.bounds(lo, hi);
      const int label = spec.objects[static_cast<size_t>(s.object)].label;
      for (size_t i = 0; i < static_cast<size_t>(r.room.size()); ++i) {
        const Vec3 p = point(r.room, i);
        if (p.x < lo.x || p.y < lo.y || p.z < lo.z || p.x > hi.x || p.y > hi.y || p.z > hi.z) continue;
        if (label == kTable) ++checked_table;
        if (label == kBookcase) ++checked_bookcase;
        ASSERT_FALSE(s.contains(p, -0.003))
            << spec.name << ": a point of " << spec.objects[static_cast<size_t>(r.object[i])].kind
            << " lies inside a solid of " << spec.objects[static_cast<size_t>(s.object)].kind;
      }
    }
    // Floor hidden under things standing on it is not sampled.
    for (const synth::Solid& s : spec.solids) {
      if (s.center.z - s.half.z > spec.origin.z + 0.005) continue;
      for (size_t i = 0; i < static_cast<size_t>(r.room.size()); ++i) {
        if (r.room.label[i] != kFloor) continue;
        const Vec3 p = point(r.room, i);
        ASSERT_FALSE(s.contains({p.x, p.y, s.center.z}, -0.003))
            << spec.name << ": floor point under " << spec.objects[static_cast<size_t>(s.object)].kind;
      }
    }
  }
  // The checks above met tables and bookcases (points on their outer faces, near their solids).
  EXPECT_GT(checked_table, 100);
  EXPECT_GT(checked_bookcase, 100);
}

TEST(SynthScene, DoorsAndWindowsLieInWallPlanesAndCutTheWalls) {
  int doors = 0, windows = 0;
  for (const SynthRoomSpec& spec : one_room_per_type()) {
    const SynthRoom r = sample_room(spec, low_density());
    for (const SynthOpening& o : spec.openings) {
      (o.door ? doors : windows) += 1;
      int64_t own = 0;
      double mean_s = 0;
      for (size_t i = 0; i < static_cast<size_t>(r.room.size()); ++i) {
        const Vec3 p = point(r.room, i);
        const double c = o.axis == 0 ? p.x : p.y, u = o.axis == 0 ? p.y : p.x;
        const double s = (c - o.plane) * (o.axis == 0 ? o.inward.x : o.inward.y);  // + into the room
        if (r.object[i] == o.object) {
          ++own;
          mean_s += s;
          // Doors stand a few cm proud (handles a little more); windows are recessed a few cm.
          if (o.door) {
            ASSERT_GE(s, -0.02) << spec.name;
            ASSERT_LE(s, 0.10) << spec.name;
          } else {
            ASSERT_GE(s, -0.13) << spec.name;
            ASSERT_LE(s, 0.08) << spec.name;
          }
          ASSERT_GE(u, o.u0 - 0.12) << spec.name;
          ASSERT_LE(u, o.u1 + 0.12) << spec.name;
          ASSERT_GE(p.z, o.z0 - 0.08) << spec.name;
          ASSERT_LE(p.z, o.z1 + 0.12) << spec.name;
        }
        // No wall points inside the opening.
        if (r.room.label[i] == kWall && std::abs(s) < 0.02 && u > o.u0 + 0.02 && u < o.u1 - 0.02 && p.z > o.z0 + 0.02 &&
            p.z < o.z1 - 0.02)
          FAIL() << spec.name << ": a wall point inside a " << (o.door ? "door" : "window") << " opening";
      }
      ASSERT_GT(own, 20) << spec.name;
      mean_s /= static_cast<double>(own);
      if (o.door) {
        EXPECT_GT(mean_s, 0.01) << spec.name;  // proud of the wall
        EXPECT_LT(mean_s, 0.06) << spec.name;
      } else {
        EXPECT_LT(mean_s, 0.0) << spec.name;  // recessed
        EXPECT_GT(mean_s, -0.11) << spec.name;
      }
    }
  }
  EXPECT_GE(doors, 6);
  EXPECT_GE(windows, 3);
}

TEST(SynthScene, DensityFallsOffWithDistanceToTheScanners) {
  // The longest hallway, scanned from one end only: its floor runs near and far from the scanner.
  SynthRoomSpec hall;
  for (int a = 1; a <= 6; ++a)
    for (const SynthRoomSpec& s : plan_area(a, SynthOptions{}))
      if (s.type == RoomType::kHallway && std::max(s.size.x, s.size.y) > std::max(hall.size.x, hall.size.y)) hall = s;
  ASSERT_GT(std::max(hall.size.x, hall.size.y), 7.0);
  const bool along_x = hall.size.x > hall.size.y;
  const Vec3 scanner = hall.origin + Vec3{along_x ? 0.5 : hall.size.x / 2, along_x ? hall.size.y / 2 : 0.5, 1.5};
  hall.scan.scanners = {scanner};
  SynthOptions o;
  o.density = 400;
  const SynthRoom r = sample_room(hall, o);
  // Points per m² of floor within 1.5 m of the scanner's foot and beyond 5 m.
  const double len = std::max(hall.size.x, hall.size.y), wid = std::min(hall.size.x, hall.size.y);
  double near_area = 0, far_area = 0;
  const int grid = 400;
  for (int i = 0; i < grid; ++i) {
    const double along = (i + 0.5) * len / grid;
    for (int j = 0; j < 40; ++j) {
      const double across = (j + 0.5) * wid / 40 - wid / 2;
      const double d = std::hypot(along - 0.5, across);
      const double cell = len * wid / (grid * 40.0);
      if (d < 1.5) near_area += cell;
      if (d > 5.0) far_area += cell;
    }
  }
  int64_t near_points = 0, far_points = 0;
  for (size_t i = 0; i < static_cast<size_t>(r.room.size()); ++i) {
    if (r.room.label[i] != kFloor) continue;
    const double d = std::hypot(r.room.xyz[3 * i] - scanner.x, r.room.xyz[3 * i + 1] - scanner.y);
    if (d < 1.5) ++near_points;
    if (d > 5.0) ++far_points;
  }
  const double near_density = near_points / near_area, far_density = far_points / far_area;
  EXPECT_GT(near_density, 3.0 * far_density) << near_density << " vs " << far_density;
  EXPECT_GT(far_points, 0);  // far floor is sparse, not missing
}

TEST(SynthScene, DensitySetsThePointCountAndReachesS3disScale) {
  const auto specs = plan_area(1, SynthOptions{});
  const auto office =
      std::find_if(specs.begin(), specs.end(), [](const SynthRoomSpec& s) { return s.type == RoomType::kOffice; });
  ASSERT_NE(office, specs.end());
  SynthOptions o;
  o.density = 100;
  const int64_t at100 = sample_room(*office, o).room.size();
  o.density = 200;
  const int64_t at200 = sample_room(*office, o).room.size();
  EXPECT_NEAR(static_cast<double>(at200) / at100, 2.0, 0.15);
  // S3DIS's density: about a million points for an office.
  o.density = 8000;
  const SynthRoom big = sample_room(*office, o);
  EXPECT_GT(big.room.size(), 400000);
  std::set<int> labels(big.room.label.begin(), big.room.label.end());
  EXPECT_GE(labels.size(), 8u);
}

TEST(SynthScene, FurnitureHasItsUsualHeights) {
  int tables = 0, chairs = 0;
  for (const SynthRoomSpec& spec : one_room_per_type()) {
    const SynthRoom r = sample_room(spec, low_density());
    std::map<int32_t, double> top;  // highest point per object, above the floor
    for (size_t i = 0; i < static_cast<size_t>(r.room.size()); ++i) {
      double& t = top[r.object[i]];
      t = std::max(t, r.room.xyz[3 * i + 2] - spec.origin.z);
    }
    for (const auto& [obj, h] : top) {
      const SynthObject& o = spec.objects[static_cast<size_t>(obj)];
      if (o.label == kTable && (o.kind == "desk" || o.kind == "table")) {
        ++tables;
        EXPECT_GT(h, 0.66) << spec.name << " " << o.kind;
        EXPECT_LT(h, 0.84) << spec.name << " " << o.kind;
      }
      if (o.label == kChair) {
        ++chairs;
        EXPECT_GT(h, 0.7) << spec.name;  // a seat at ~0.45 m plus a back
        EXPECT_LT(h, 1.15) << spec.name;
      }
    }
  }
  EXPECT_GT(tables, 3);
  EXPECT_GT(chairs, 8);
}
