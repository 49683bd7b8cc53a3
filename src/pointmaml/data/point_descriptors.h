#pragma once
// Hand-made per-point descriptors at the scale of the blocks, for a small classifier trained on the
// support's points beside the network (data/descriptor_classifier.h); measured in README "Real scans".
// The classic few-label recipe of outdoor LiDAR (Weinmann et al. 2015, eigenvalue features at
// several scales).
//
// With s the block side, at each radius r of s/4, s/2 and s (neighbours: the centroids of voxels
// of side r/8 within r, each weighed by its points, data/voxel_centroids.h), from the neighbours'
// covariance (eigenvalues λ1 ≥ λ2 ≥ λ3, normal n, principal axis e1):
//   linearity (λ1 − λ2)/λ1, planarity (λ2 − λ3)/λ1, scattering λ3/λ1, verticality 1 − |n_z|,
//   vertical line = linearity · |e1_z| (1 on a pole or trunk), and the neighbours' z range / 2r;
// and per point, in x–y cells of side s: height above the local ground (z minus the lowest
// centroid of the 3 × 3 cells around, / s), and the point's place in its cell's column ((z − the
// column's lowest z) / s, (its highest z − z) / s). Neighbourhoods of fewer than 3 centroids give
// zeros. All are invariant to rotation about z and to translation.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

constexpr int kDescriptorScales = 3;
constexpr int kDescriptorsPerScale = 6;
constexpr int kDescriptorDim = kDescriptorScales * kDescriptorsPerScale + 3;
/// Bytes per point of point_descriptors: the result, each scale's voxel index, and per voxel its
/// centroid, count, values and hash-map entry at the finest scale (every point its own voxel).
constexpr double kDescriptorBytesPerPoint = 4.0 * kDescriptorDim + 12 + 130;

struct DescriptorOptions {
  double scale = 1.0;  // m: s, the block side
  int threads = 0;     // 0: all cores
};

/// [N, kDescriptorDim] descriptors of every point of `room` (see above).
std::vector<float> point_descriptors(const Room& room, const DescriptorOptions& options = {});

/// The name of descriptor d, for tables and tests ("planarity@0.5m", "height above ground").
std::string descriptor_name(int d, double scale);

}  // namespace pointmaml
