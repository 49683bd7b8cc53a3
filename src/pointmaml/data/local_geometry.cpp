#include "pointmaml/data/local_geometry.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>
#include <unordered_map>

#include "pointmaml/core/check.h"
#include "pointmaml/core/thread_pool.h"

namespace pointmaml {
namespace {

struct Centroids {
  std::vector<double> xyz;  // [V, 3]
  size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  double kdtree_get_pt(size_t i, size_t d) const { return xyz[i * 3 + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using Tree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Centroids>, Centroids, 3, uint32_t>;

// Voxel of every point and the centroid of every voxel (voxels numbered in order of first point).
void voxelise(const Room& room, double voxel, std::vector<uint32_t>& of_point, Centroids& c) {
  const int64_t n = room.size();
  std::unordered_map<uint64_t, uint32_t> index;
  index.reserve(static_cast<size_t>(n / 2 + 1));
  std::vector<uint32_t> count;
  of_point.resize(static_cast<size_t>(n));
  double lo[3] = {1e300, 1e300, 1e300};
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], static_cast<double>(room.xyz[static_cast<size_t>(3 * i + a)]));
  for (int64_t i = 0; i < n; ++i) {
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double v = (static_cast<double>(room.xyz[static_cast<size_t>(3 * i + a)]) - lo[a]) / voxel;
      PM_CHECK(std::isfinite(v) && v < 2097151.0, "local geometry: room ", room.name, " point ", i,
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

}  // namespace

std::vector<float> local_geometry(const Room& room, const LocalGeometryOptions& o) {
  PM_CHECK(o.voxel > 0 && o.radius > 0 && o.max_radius >= o.radius && o.min_neighbours >= 3,
           "local geometry: expected voxel > 0, 0 < radius <= max_radius and min_neighbours >= 3");
  const int64_t n = room.size();
  std::vector<float> out(static_cast<size_t>(n * kGeometryDim), 0.0f);
  if (n == 0) return out;
  std::vector<uint32_t> of_point;
  Centroids c;
  voxelise(room, o.voxel, of_point, c);
  const int64_t V = static_cast<int64_t>(c.kdtree_get_point_count());
  Tree tree(3, c, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  std::vector<float> per_voxel(static_cast<size_t>(V * kGeometryDim), 0.0f);
  constexpr int64_t kChunk = 4096;
  const double r2 = o.radius * o.radius, max_r2 = o.max_radius * o.max_radius;
  parallel_for((V + kChunk - 1) / kChunk, o.threads, [&](int64_t chunk) {
    std::vector<std::pair<uint32_t, double>> within;
    std::vector<uint32_t> knn(static_cast<size_t>(o.min_neighbours));
    std::vector<double> knn_d2(static_cast<size_t>(o.min_neighbours));
    std::vector<uint32_t> rows;
    for (int64_t v = chunk * kChunk; v < std::min(V, (chunk + 1) * kChunk); ++v) {
      const double* q = &c.xyz[static_cast<size_t>(3 * v)];
      rows.clear();
      tree.radiusSearch(q, r2, within, nanoflann::SearchParams(32, 0, false));
      if (static_cast<int>(within.size()) >= o.min_neighbours) {
        for (const auto& w : within) rows.push_back(w.first);
      } else {
        const size_t k = tree.knnSearch(q, knn.size(), knn.data(), knn_d2.data());
        for (size_t j = 0; j < k; ++j)
          if (knn_d2[j] <= max_r2) rows.push_back(knn[j]);
      }
      if (rows.size() < 3) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (uint32_t r : rows) mean += Eigen::Vector3d(c.xyz[3 * r], c.xyz[3 * r + 1], c.xyz[3 * r + 2]);
      mean /= static_cast<double>(rows.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (uint32_t r : rows) {
        const Eigen::Vector3d d = Eigen::Vector3d(c.xyz[3 * r], c.xyz[3 * r + 1], c.xyz[3 * r + 2]) - mean;
        cov += d * d.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
      eig.computeDirect(cov / static_cast<double>(rows.size()));
      const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0.0);  // ascending: λ3, λ2, λ1
      if (!(l(2) > 0)) continue;
      float* g = &per_voxel[static_cast<size_t>(v * kGeometryDim)];
      g[0] = static_cast<float>((l(2) - l(1)) / l(2));
      g[1] = static_cast<float>((l(1) - l(0)) / l(2));
      g[2] = static_cast<float>(std::min(1.0, std::abs(eig.eigenvectors()(2, 0))));
    }
  });
  for (int64_t i = 0; i < n; ++i)
    std::copy_n(&per_voxel[static_cast<size_t>(of_point[static_cast<size_t>(i)]) * kGeometryDim], kGeometryDim,
                &out[static_cast<size_t>(i * kGeometryDim)]);
  return out;
}

}  // namespace pointmaml
