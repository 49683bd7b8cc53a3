#pragma once
// Labelling the support blocks of an unlabelled scan (`pointmaml label`): the k blocks that
// suggest-blocks proposes, the labels a user paints on their points, and the support file made of
// them, which `adapt --support` and `segment --support` read as any labelled scan.
//
// The support file holds the painted points only (the scan's coordinates, origin and colour, the
// painted class index as `label`, the class names in its sidecar): a point left unpainted is not
// in it, so no point of the support carries a label the user did not give. The painted labels are
// also kept as a labels file (JSON: the scan's fingerprint, the classes, and the painted rows and
// labels as base64 of uint32 / uint16 arrays), the state a page restores and `--apply` reads.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/core/config.h"
#include "pointmaml/data/block_choice.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/io/room.h"

namespace pointmaml {

/// Classes a label page paints at most (its per-point state is one byte; 255 is "unpainted").
constexpr int kMaxLabelClasses = 254;

struct LabelTaskOptions {
  int shots = 5;  // k: blocks to label
  BlockOptions blocks = [] {
    BlockOptions b;
    b.points = 512;  // as suggest-blocks: enough points to describe a block's geometry and colour
    return b;
  }();
};

/// The scan, its k suggested blocks and the classes to paint.
struct LabelTask {
  Room scan;
  std::vector<std::string> classes;
  double block_size = 1.0;
  std::vector<int64_t> chosen;                // [k] ids among the scan's disjoint blocks, in pick order
  std::vector<std::array<int64_t, 2>> cells;  // [k] grid cell (bx, by) of each chosen block
  std::vector<int32_t> member;                // [P] position in `chosen` of the block holding the point, or -1
  int64_t candidates = 0;                     // disjoint blocks of the scan with enough points
  std::string fingerprint;                    // of the scan's points and the task: labels of another scan are refused
  /// The file's coordinates when `scan` was levelled (data/levelling.h) before the task was made:
  /// the support is written with them, as the file has its points; empty: scan.xyz.
  std::vector<float> file_xyz;
};

/// Suggests the blocks (suggest_blocks on support_candidates, labels never read). Error when the
/// scan is empty, k is out of range, or the classes are fewer than 2, more than kMaxLabelClasses or
/// repeated.
LabelTask make_label_task(Room scan, std::vector<std::string> classes, const LabelTaskOptions& options);

/// Painted points: rows of the scan and their class indices, in any order, each row once.
struct PaintedLabels {
  std::vector<uint32_t> rows;
  std::vector<uint16_t> labels;
};

/// Error naming `where` and the entry when a row is not a point of a chosen block, appears twice,
/// or a label is not a class index; the painted rows and labels as they are, otherwise.
void check_painted(const LabelTask& task, const PaintedLabels& painted, const std::string& where);

/// {"rows": base64 uint32, "labels": base64 uint16} (what the page sends) → checked PaintedLabels.
PaintedLabels painted_from_json(const LabelTask& task, const Json& j, const std::string& where);
Json painted_to_json(const PaintedLabels& painted);

/// The labels file: header (format, scan, fingerprint, classes, block size, blocks) + painted.
Json labels_file_json(const LabelTask& task, const PaintedLabels& painted);
/// Reads a labels file written for `task`; Error when it is not one, or was made for another scan,
/// other blocks or other classes (saying which), or its entries fail check_painted.
PaintedLabels read_labels_file(const LabelTask& task, const std::string& path);

/// The support: the painted points of the scan, ascending rows, with their labels and the classes.
Room support_room(const LabelTask& task, const PaintedLabels& painted);

/// Writes the support file (write_cloud: atomic, class names and origin in its sidecar) and the
/// labels file beside it (atomic).
void save_support(const LabelTask& task, const PaintedLabels& painted, const std::string& support_path,
                  const std::string& labels_path);

}  // namespace pointmaml
