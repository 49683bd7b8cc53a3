#pragma once
// Whole-scan segmentation: every input point gets a label, in memory that does not grow with
// the overlap. Sliding blocks (size × size in x–y, over the whole height) with a stride; a block
// of n points is cut into ⌈n/P⌉ shuffled chunks of nearly equal size (no repeats, no padding);
// softmax outputs are averaged over all blocks that saw a point. The scan is swept column by
// column of blocks: class sums are kept only for the points of the columns still open, and a
// point's label is final once its last column is done. Points in blocks too small to run (fewer
// than min_block_points) take the label of their nearest predicted neighbour (nanoflann k-d tree).
//
// Batch-statistics models (MAML's) are normalised with the statistics of one batch of blocks
// drawn across the scan, then run with those fixed (folded into the weights, model/folded_pointnet.h),
// so a point's label does not depend on which blocks shared its batch.
#include <functional>
#include <string>
#include <vector>

#include "pointmaml/data/block_set.h"
#include "pointmaml/io/room.h"
#include "pointmaml/model/params.h"
#include "pointmaml/model/pointnet.h"

namespace pointmaml {

struct SegmentOptions {
  double block_size = 1.0;
  double stride = 1.0;             // < block_size: overlapping blocks, several votes per point
  int points = 4096;               // P: most points per chunk (the model's training P is best)
  int batch = 8;                   // chunks per forward; also the blocks whose statistics a batch-norm model uses
  std::string precision = "auto";  // auto | fp32 | bf16 (auto: bf16 on CPUs with AVX-512 BF16)
  int min_block_points = 16;       // smaller blocks are filled from neighbours
  FeatureMode features = FeatureMode::kPointNet;
  uint64_t seed = 0;
  bool use_running_stats = false;  // supervised checkpoints: running statistics
  bool progress = true;
  /// Refuse (with the reason) a scan whose segmentation would need more memory than this, in GB;
  /// 0: the memory the system has available (MemAvailable).
  double max_memory_gb = 0;
  /// Called with every chunk's points (rows of the room) and the features the network gets
  /// ([count, 9]): for tests and debugging; empty by default.
  std::function<void(int64_t bx, int64_t by, const int64_t* rows, int64_t count, const float* features)> on_chunk;
  /// Per head class, a factor on a point's mean softmax probabilities before its label is chosen
  /// (infer/label_shift.h); empty: none.
  std::vector<float> class_weights;
  /// Called with each point the network labelled (row of the room) and its mean softmax
  /// probabilities over the head's classes (normalised), first of all: may change them in place,
  /// keeping them normalised (the descriptor classifier's fusion, infer/site_head.h); empty by default.
  std::function<void(int64_t row, float* probabilities)> adjust_point;
  /// Called with each point the network labelled (row of the room) and its mean softmax
  /// probabilities over the head's classes (after adjust_point, before class_weights); empty by default.
  std::function<void(int64_t row, const float* probabilities)> on_point;
  /// kGeometry: the scan's local geometry, kept by a caller that segments the same scan several
  /// times (filled by the first call after its memory check, reused by the next); null: computed
  /// by each call.
  std::vector<float>* geometry_cache = nullptr;
  /// Further networks of the same architecture (adapted from other seeds, infer/site_adapt.h
  /// ensemble_members): each runs on every chunk, normalised as the first is (with use_running_stats
  /// its own `running`, else its own statistics of the same batch of the scan's blocks), and the
  /// softmax outputs of all are averaged (an ensemble); empty: the one network.
  struct Member {
    const Params* params = nullptr;
    const Params* running = nullptr;  // with use_running_stats
  };
  std::vector<Member> ensemble;
};

/// MemAvailable of /proc/meminfo in bytes, or 0 when unknown.
double available_memory_bytes();

/// Bytes segment_room needs beyond the scan itself: per point the sweep order, the outputs and the
/// fill's k-d tree; class sums and block memberships for the `window_points` of the open columns.
double segment_memory_bytes(int64_t points, int64_t window_points, int64_t classes, const SegmentOptions& opts);

struct Segmentation {
  std::vector<int32_t> label;     // [N] head index
  std::vector<float> confidence;  // [N] mean softmax probability of the label
  int64_t predicted = 0;          // points labelled by the network
  int64_t filled = 0;             // points labelled from their nearest neighbour
  int64_t chunks = 0;             // forward chunks (at most P points each)
  int64_t forwarded = 0;          // points through the network (each point once per block that holds it)
  std::string precision;          // what the network ran in: fp32 or bf16
  double seconds = 0;
};

Segmentation segment_room(const Room& room, const Params& params, const PointNetOptions& arch, const Params* running,
                          const SegmentOptions& opts, const at::Device& device);

/// A point's label and confidence from its probabilities `pr` (`classes` values summing to `sum`),
/// weighed by `class_weights` when not empty (pr is scaled in place): the argmax and its share.
/// False, with nothing written, when the weighted probabilities sum to no positive value.
bool label_point(float* pr, int64_t classes, float sum, const std::vector<float>& class_weights, int32_t& label,
                 float& confidence);

/// Nearest-neighbour fill: points with have[i] == 0 take the label of the nearest point with have[j] != 0.
void fill_from_neighbours(const std::vector<float>& xyz, const std::vector<uint8_t>& have, std::vector<int32_t>& label,
                          std::vector<float>& confidence);

}  // namespace pointmaml
