#pragma once
// A synthetic room the site-adaptation tests share: 4 m × `depth` m of floor (z < 0.5, class 1)
// and ceiling (z > 2.5, class 0), random colour, 1 m blocks; and the tiny prior they adapt.
#include <string>
#include <vector>

#include "pointmaml/core/rng.h"
#include "pointmaml/io/room.h"
#include "pointmaml/model/checkpoint.h"
#include "pointmaml/model/pointnet.h"

namespace pointmaml::testing {

inline Room two_class_room(uint64_t seed, double depth = 1.0, int points = 1600) {
  Room r;
  r.name = "two_class";
  Rng rng(seed);
  for (int i = 0; i < points; ++i) {
    const bool ceiling = i % 2 == 0;
    r.xyz.push_back(static_cast<float>(rng.uniform(0, 4)));
    r.xyz.push_back(static_cast<float>(rng.uniform(0, depth)));
    r.xyz.push_back(static_cast<float>(ceiling ? rng.uniform(2.5, 3) : rng.uniform(0, 0.5)));
    for (int c = 0; c < 3; ++c) r.rgb.push_back(static_cast<uint8_t>(rng.uniform_int(256)));
    r.label.push_back(ceiling ? 0 : 1);
  }
  return r;
}

// A meta-trained-looking checkpoint of an eighth-width group-norm PointNet with random weights
// (`seed`), head over `classes`, 64-point 1 m blocks of the extent-normalised features.
inline Checkpoint tiny_prior(const std::vector<std::string>& classes, uint64_t seed = 3) {
  Checkpoint c;
  c.arch.width = 0.125;
  c.arch.classes = static_cast<int>(classes.size());
  c.arch.dropout = 0.0;
  c.arch.norm = Norm::kGroup;
  c.class_names = classes;
  c.groups["params"] = init_pointnet(c.arch, seed);
  c.features = {{"mode", "normalized"}, {"points", 64}, {"block_size", 1.0}};
  c.state = {{"kind", "maml"}};
  return c;
}

}  // namespace pointmaml::testing
