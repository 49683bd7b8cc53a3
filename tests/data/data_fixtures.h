#pragma once
// Tiny seeded fixtures for the data tests: rooms with random points, block sets with known classes.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/core/rng.h"
#include "pointmaml/data/block_set.h"
#include "pointmaml/io/room.h"

namespace pointmaml::fixtures {

/// n points uniform in origin + [0, extent]^3, rgb and labels in [0, num_classes) unless disabled.
inline Room random_room(const std::string& name, int64_t n, const double extent[3], const double origin[3],
                        int num_classes, uint64_t seed, bool rgb = true, bool labels = true) {
  Rng rng(seed);
  Room room;
  room.name = name;
  for (int64_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) room.xyz.push_back(static_cast<float>(origin[a] + rng.uniform(0, extent[a])));
    if (rgb) {
      for (int a = 0; a < 3; ++a) room.rgb.push_back(static_cast<uint8_t>(rng.uniform_int(256)));
    }
    if (labels) room.label.push_back(static_cast<int32_t>(rng.uniform_int(num_classes)));
  }
  return room;
}

/// num_blocks blocks of P points; block b holds 1-3 "major" classes (each ≥ 25% of the block) and a
/// sprinkle of other labels; rooms alternate Area_1_room_<i> / Area_2_room_<i>.
inline BlockSet synthetic_blocks(int64_t num_blocks, int points, int num_classes, uint64_t seed) {
  Rng rng(seed);
  BlockSet b;
  b.points = points;
  b.room_names = {"Area_1_room_0", "Area_2_room_0", "Area_1_room_1", "Area_2_room_1"};
  for (int64_t k = 0; k < num_blocks; ++k) {
    const int majors = 1 + static_cast<int>(rng.uniform_int(3));
    std::vector<int64_t> cls = rng.choose(num_classes, majors);
    for (int p = 0; p < points; ++p) {
      int label;
      if (p < points * 3 / 4) {
        label = static_cast<int>(cls[static_cast<size_t>(p % majors)]);
      } else {
        label = static_cast<int>(rng.uniform_int(num_classes));
      }
      b.label.push_back(static_cast<uint8_t>(label));
      for (int f = 0; f < kFeatureDim; ++f) b.data.push_back(static_cast<float>(rng.uniform(-1, 1)));
      b.point_index.push_back(k * points + p);
    }
    b.room.push_back(static_cast<int32_t>(k % 4));
    b.with_replacement.push_back(static_cast<uint8_t>(k % 3 == 0));
  }
  return b;
}

}  // namespace pointmaml::fixtures
