#pragma once
// One centroid per occupied voxel of a room, and a k-d tree over the centroids: the neighbourhoods
// of data/local_geometry and data/point_descriptors are searched among centroids, so that a dense
// scan costs what its surface area does, not its point count.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <nanoflann.hpp>
#include <unordered_map>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/io/room.h"

namespace pointmaml {

struct Centroids {
  std::vector<double> xyz;      // [V, 3]
  std::vector<uint32_t> count;  // [V] points per voxel
  size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  double kdtree_get_pt(size_t i, size_t d) const { return xyz[i * 3 + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using CentroidTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Centroids>, Centroids, 3, uint32_t>;

// Voxel of every point and the centroid of every voxel (voxels numbered in order of first point).
inline void voxelise(const Room& room, double voxel, std::vector<uint32_t>& of_point, Centroids& c) {
  const int64_t n = room.size();
  std::unordered_map<uint64_t, uint32_t> index;
  index.reserve(static_cast<size_t>(n / 2 + 1));
  std::vector<uint32_t>& count = c.count;
  of_point.resize(static_cast<size_t>(n));
  double lo[3] = {1e300, 1e300, 1e300};
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], static_cast<double>(room.xyz[static_cast<size_t>(3 * i + a)]));
  for (int64_t i = 0; i < n; ++i) {
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double v = (static_cast<double>(room.xyz[static_cast<size_t>(3 * i + a)]) - lo[a]) / voxel;
      PM_CHECK(std::isfinite(v) && v < 2097151.0, "voxel grid: room ", room.name, " point ", i,
               ": expected finite coordinates within 2^21 voxels (", voxel, " m) of the minimum corner");
      key = key << 21 | static_cast<uint64_t>(v);
    }
    auto [it, fresh] = index.emplace(key, static_cast<uint32_t>(count.size()));
    if (fresh) {
      count.push_back(0);
      c.xyz.insert(c.xyz.end(), {0.0, 0.0, 0.0});
    }
    const uint32_t v = it->second;
    of_point[static_cast<size_t>(i)] = v;
    ++count[v];
    for (int a = 0; a < 3; ++a) c.xyz[3 * v + a] += room.xyz[static_cast<size_t>(3 * i + a)];
  }
  for (size_t v = 0; v < count.size(); ++v)
    for (int a = 0; a < 3; ++a) c.xyz[3 * v + a] /= count[v];
}

}  // namespace pointmaml
