#pragma once
// Whole-scan segmentation: every input point gets a label.
// Sliding blocks (size × size in x–y, over the whole height) with a stride; inside each block the
// points are shuffled and cut into chunks of P (the last chunk topped up with repeats), so every
// point of the block is seen once per block; softmax outputs are averaged over all blocks that saw
// a point. Points in blocks too small to run (fewer than min_block_points) take the label of their
// nearest predicted neighbour (a k-d tree, nanoflann).
#include <string>
#include <vector>

#include "pointmaml/data/block_set.h"
#include "pointmaml/io/room.h"
#include "pointmaml/model/params.h"
#include "pointmaml/model/pointnet.h"

namespace pointmaml {

struct SegmentOptions {
  double block_size = 1.0;
  double stride = 1.0;          // < block_size: overlapping blocks, several votes per point
  int points = 4096;            // P per forward chunk (the model's training P is best)
  int batch = 8;                // chunks per forward (batch-statistics models need several)
  int min_block_points = 16;    // smaller blocks are filled from neighbours
  FeatureMode features = FeatureMode::kPointNet;
  uint64_t seed = 0;
  bool use_running_stats = false;  // supervised checkpoints: running statistics
  bool progress = true;
  /// Refuse (with the reason) a scan whose segmentation would need more memory than this, in GB;
  /// 0: the memory the system has available (MemAvailable).
  double max_memory_gb = 0;
};

/// Bytes segment_room needs beyond the scan itself: per point the class probabilities, the
/// block memberships (one per overlapping block), the outputs and the fill's k-d tree.
double segment_memory_bytes(int64_t points, int64_t classes, const SegmentOptions& opts);

struct Segmentation {
  std::vector<int32_t> label;     // [N] head index
  std::vector<float> confidence;  // [N] mean softmax probability of the label
  int64_t predicted = 0;          // points labelled by the network
  int64_t filled = 0;             // points labelled from their nearest neighbour
  int64_t chunks = 0;             // forward chunks of P points
  double seconds = 0;
};

Segmentation segment_room(const Room& room, const Params& params, const PointNetOptions& arch, const Params* running,
                          const SegmentOptions& opts, const at::Device& device);

/// Nearest-neighbour fill: points with have[i] == 0 take the label of the nearest point with have[j] != 0.
void fill_from_neighbours(const std::vector<float>& xyz, const std::vector<uint8_t>& have, std::vector<int32_t>& label,
                          std::vector<float>& confidence);

}  // namespace pointmaml
