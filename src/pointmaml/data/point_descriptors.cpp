#include "pointmaml/data/point_descriptors.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "pointmaml/core/check.h"
#include "pointmaml/core/thread_pool.h"
#include "pointmaml/data/voxel_centroids.h"

namespace pointmaml {
namespace {

constexpr double kRadii[kDescriptorScales] = {0.25, 0.5, 1.0};  // × s
// Voxels of r/8: a neighbourhood on a surface holds ~200 centroids, so that the eigenvalue ratios
// of a plane do not move with where the voxel grid falls (at r/4, 50 centroids: ±0.15).
constexpr double kVoxelsPerRadius = 8;

// The six descriptors of every voxel at radius r, its neighbours weighed by their points.
std::vector<float> scale_descriptors(const Centroids& c, double r, int threads) {
  const int64_t V = static_cast<int64_t>(c.kdtree_get_point_count());
  CentroidTree tree(3, c, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  std::vector<float> out(static_cast<size_t>(V * kDescriptorsPerScale), 0.0f);
  constexpr int64_t kChunk = 2048;
  parallel_for((V + kChunk - 1) / kChunk, threads, [&](int64_t chunk) {
    std::vector<std::pair<uint32_t, double>> within;
    for (int64_t v = chunk * kChunk; v < std::min(V, (chunk + 1) * kChunk); ++v) {
      const double* q = &c.xyz[static_cast<size_t>(3 * v)];
      tree.radiusSearch(q, r * r, within, nanoflann::SearchParams(32, 0, false));
      if (within.size() < 3) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      double weight = 0, zlo = std::numeric_limits<double>::max(), zhi = -zlo;
      for (const auto& w : within) {
        const double* p = &c.xyz[3 * w.first];
        const double k = c.count[w.first];
        mean += k * Eigen::Vector3d(p[0], p[1], p[2]);
        weight += k;
        zlo = std::min(zlo, p[2]);
        zhi = std::max(zhi, p[2]);
      }
      mean /= weight;
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& w : within) {
        const double* p = &c.xyz[3 * w.first];
        const Eigen::Vector3d d = Eigen::Vector3d(p[0], p[1], p[2]) - mean;
        cov += c.count[w.first] * (d * d.transpose());
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
      eig.computeDirect(cov / weight);
      const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0.0);  // ascending: λ3, λ2, λ1
      if (!(l(2) > 0)) continue;
      float* g = &out[static_cast<size_t>(v * kDescriptorsPerScale)];
      g[0] = static_cast<float>((l(2) - l(1)) / l(2));
      g[1] = static_cast<float>((l(1) - l(0)) / l(2));
      g[2] = static_cast<float>(l(0) / l(2));
      g[3] = static_cast<float>(1.0 - std::min(1.0, std::abs(eig.eigenvectors()(2, 0))));
      g[4] = g[0] * static_cast<float>(std::min(1.0, std::abs(eig.eigenvectors()(2, 2))));
      g[5] = static_cast<float>((zhi - zlo) / (2 * r));
    }
  });
  return out;
}

// Per x–y cell of side s: the cell of every point, and its points' lowest and highest z.
struct Columns {
  std::vector<int64_t> cell;                               // [N] key of the point's cell
  std::unordered_map<int64_t, std::pair<float, float>> z;  // cell → (lowest z, highest z)
  static int64_t key(int64_t cx, int64_t cy) { return cx * 4194304 + cy; }
};

}  // namespace

std::vector<float> point_descriptors(const Room& room, const DescriptorOptions& o) {
  PM_CHECK(o.scale > 0 && std::isfinite(o.scale), "point descriptors: expected a block side > 0 m, got ", o.scale);
  const int64_t n = room.size();
  std::vector<float> out(static_cast<size_t>(n * kDescriptorDim), 0.0f);
  if (n == 0) return out;
  // Per scale: voxels of side r/4, their descriptors, each point's voxel's copied to it.
  std::vector<float> finest_z;  // the finest scale's centroid z per voxel, for the ground
  std::vector<uint32_t> finest_of_point;
  for (int k = 0; k < kDescriptorScales; ++k) {
    const double r = kRadii[k] * o.scale;
    std::vector<uint32_t> of_point;
    Centroids c;
    voxelise(room, r / kVoxelsPerRadius, of_point, c);
    const std::vector<float> per_voxel = scale_descriptors(c, r, o.threads);
    for (int64_t i = 0; i < n; ++i)
      std::copy_n(&per_voxel[static_cast<size_t>(of_point[static_cast<size_t>(i)]) * kDescriptorsPerScale],
                  kDescriptorsPerScale, &out[static_cast<size_t>(i * kDescriptorDim + k * kDescriptorsPerScale)]);
    if (k == 0) {
      finest_z.resize(c.count.size());
      for (size_t v = 0; v < finest_z.size(); ++v) finest_z[v] = static_cast<float>(c.xyz[3 * v + 2]);
      finest_of_point = std::move(of_point);
    }
  }
  // Columns of side s: the ground is the lowest finest-scale centroid of the 3 × 3 cells around
  // (a centroid, not a point: one stray low return does not sink it).
  float lo[2] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
  for (int64_t i = 0; i < n; ++i)
    for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], room.xyz[static_cast<size_t>(3 * i + a)]);
  Columns col;
  col.cell.resize(static_cast<size_t>(n));
  std::unordered_map<int64_t, float> ground;
  for (int64_t i = 0; i < n; ++i) {
    const float* p = &room.xyz[static_cast<size_t>(3 * i)];
    const int64_t key =
        Columns::key(static_cast<int64_t>((p[0] - lo[0]) / o.scale), static_cast<int64_t>((p[1] - lo[1]) / o.scale));
    col.cell[static_cast<size_t>(i)] = key;
    auto [it, fresh] = col.z.emplace(key, std::make_pair(p[2], p[2]));
    if (!fresh) it->second = {std::min(it->second.first, p[2]), std::max(it->second.second, p[2])};
    const float g = finest_z[finest_of_point[static_cast<size_t>(i)]];
    auto [gt, gfresh] = ground.emplace(key, g);
    if (!gfresh) gt->second = std::min(gt->second, g);
  }
  std::unordered_map<int64_t, float> local_ground;
  local_ground.reserve(ground.size());
  for (const auto& [key, g] : ground) {
    const int64_t cx = key / 4194304, cy = key % 4194304;
    float m = g;
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy) {
        const auto it = ground.find(Columns::key(cx + dx, cy + dy));
        if (it != ground.end()) m = std::min(m, it->second);
      }
    local_ground[key] = m;
  }
  const float inv_s = static_cast<float>(1.0 / o.scale);
  for (int64_t i = 0; i < n; ++i) {
    const float z = room.xyz[static_cast<size_t>(3 * i + 2)];
    const int64_t key = col.cell[static_cast<size_t>(i)];
    const auto& zz = col.z.at(key);
    float* d = &out[static_cast<size_t>(i * kDescriptorDim + kDescriptorScales * kDescriptorsPerScale)];
    d[0] = (z - local_ground.at(key)) * inv_s;
    d[1] = (z - zz.first) * inv_s;
    d[2] = (zz.second - z) * inv_s;
  }
  return out;
}

std::string descriptor_name(int d, double scale) {
  static const char* const kPerScale[kDescriptorsPerScale] = {"linearity",   "planarity",     "scattering",
                                                              "verticality", "vertical line", "z range"};
  static const char* const kPerPoint[3] = {"height above ground", "height in column", "depth in column"};
  PM_CHECK(d >= 0 && d < kDescriptorDim, "point descriptors: no descriptor ", d);
  if (d >= kDescriptorScales * kDescriptorsPerScale) return kPerPoint[d - kDescriptorScales * kDescriptorsPerScale];
  char r[32];
  std::snprintf(r, sizeof r, "@%.2gm", kRadii[d / kDescriptorsPerScale] * scale);
  return std::string(kPerScale[d % kDescriptorsPerScale]) + r;
}

}  // namespace pointmaml
