#pragma once
// Per-point descriptors of the surface around each point, from the room's own geometry: what
// PointNet cannot compute itself (its per-point layers see one point at a time, its max-pool the
// whole block), and what means the same on a synthetic room, a forest plot, a street scan and a
// tabletop (no colour, no room extent, no absolute height).
//
// The room is voxelised at kVoxel (one centroid per occupied voxel); each centroid's neighbours are
// the centroids within kRadius, or its kMinNeighbours nearest when fewer lie there (sparse outdoor
// scans), never farther than kMaxRadius. From the neighbours' covariance, eigenvalues
// λ1 ≥ λ2 ≥ λ3 ≥ 0 and the normal n (eigenvector of λ3):
//   linearity  (λ1 − λ2) / λ1   1 on a pole, a trunk, a cable; 0 on a plane or in a bush
//   planarity  (λ2 − λ3) / λ1   1 on a floor, a wall, a table top
//   |n_z|                       1 on a horizontal surface (floor, ground, table), 0 on a wall or facade
// Every point takes its voxel's three values; a voxel with fewer than 3 neighbours (an isolated
// point) gets 0, 0, 0. All three are invariant to rotation about z, translation and scale
// augmentation of a block (a block's points keep the values of the room they came from).
#include <cstdint>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

constexpr int kGeometryDim = 3;
/// Most bytes local_geometry needs per point of the room (every point its own voxel): the
/// result (12), the point's voxel (4), and per voxel its centroid (24), count (4), values (12),
/// hash-map entry (~48) and k-d tree index (4).
constexpr double kLocalGeometryBytesPerPoint = 108;

struct LocalGeometryOptions {
  double voxel = 0.02;      // m, kVoxel
  double radius = 0.1;      // m, kRadius
  int min_neighbours = 8;   // kMinNeighbours
  double max_radius = 1.0;  // m, kMaxRadius
  int threads = 0;          // 0: all cores
};

/// [P, 3] linearity, planarity, |n_z| of every point of `room` (see above).
std::vector<float> local_geometry(const Room& room, const LocalGeometryOptions& options = {});

}  // namespace pointmaml
