#include "pointmaml/data/local_geometry.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "pointmaml/core/check.h"
#include "pointmaml/core/thread_pool.h"
#include "pointmaml/data/voxel_centroids.h"

namespace pointmaml {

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
  CentroidTree tree(3, c, nanoflann::KDTreeSingleIndexAdaptorParams(16));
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
