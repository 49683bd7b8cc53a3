#include "pointmaml/data/class_index.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "pointmaml/core/check.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/io/class_map.h"

namespace pointmaml {

const std::vector<int64_t>& ClassIndex::blocks_of(int c) const {
  PM_CHECK(c >= 0 && c < num_classes, "class index: expected a class in [0, ", num_classes, "), got ", c);
  return blocks[static_cast<size_t>(c)];
}

std::vector<int> ClassIndex::classes_with(int64_t min_blocks) const {
  std::vector<int> out;
  for (int c = 0; c < num_classes; ++c) {
    if (block_count(c) >= min_blocks) out.push_back(c);
  }
  return out;
}

ClassIndex build_class_index(const BlockSet& blocks, int num_classes, const ClassIndexOptions& options) {
  PM_CHECK(num_classes >= 1 && num_classes < kPadLabel, "build_class_index: expected 1 <= num_classes < ",
           int(kPadLabel), ", got ", num_classes);
  PM_CHECK(options.min_fraction >= 0 && options.min_fraction <= 1,
           "build_class_index: expected 0 <= min_fraction <= 1, got ", options.min_fraction);
  PM_CHECK(options.min_points >= 0, "build_class_index: expected min_points >= 0, got ", options.min_points);
  ClassIndex index;
  index.num_classes = num_classes;
  index.threshold = std::max(options.min_fraction * blocks.points, static_cast<double>(options.min_points));
  index.blocks.resize(static_cast<size_t>(num_classes));
  index.point_counts.assign(static_cast<size_t>(num_classes), 0);
  const int64_t n = blocks.size();
  if (n == 0) return index;
  PM_CHECK(index.threshold <= blocks.points, "build_class_index: a block needs ", index.threshold,
           " points of a class (min_fraction ", options.min_fraction, ", min_points ", options.min_points,
           ") but has only ", blocks.points, "; expected min_points <= points per block; lower min_points");
  std::array<int64_t, 256> hist{};
  for (int64_t b = 0; b < n; ++b) {
    hist.fill(0);
    const uint8_t* l = blocks.block_label(b);
    for (int p = 0; p < blocks.points; ++p) ++hist[l[p]];
    for (int v = num_classes; v < 256; ++v) {
      if (v == kUnlabeled || v == kPadLabel || hist[static_cast<size_t>(v)] == 0) continue;
      const uint8_t* first = std::find(l, l + blocks.points, static_cast<uint8_t>(v));
      fail(cat("build_class_index: block ", b, " point ", first - l, ": expected a label in [0, ", num_classes,
               "), got ", v, "; wrong class count or a foreign label set (use a class map)"));
    }
    // Padded blocks (Padding::kIgnored) hold fewer real points: the fraction is of those.
    const int64_t real = blocks.points - hist[kPadLabel];
    const double threshold =
        hist[kPadLabel] == 0 ? index.threshold
                             : std::max(options.min_fraction * static_cast<double>(real), double(options.min_points));
    for (int c = 0; c < num_classes; ++c) {
      const int64_t h = hist[static_cast<size_t>(c)];
      index.point_counts[static_cast<size_t>(c)] += h;
      if (h > 0 && static_cast<double>(h) >= threshold) index.blocks[static_cast<size_t>(c)].push_back(b);
    }
  }
  return index;
}

ClassIndexOptions class_index_options(int points) {
  ClassIndexOptions o;
  o.min_points = std::max(1, std::min(o.min_points, static_cast<int>(std::lround(points * 100.0 / 2048.0))));
  return o;
}

ClassIndex class_index_for(const BlockSet& blocks) {
  return build_class_index(blocks, static_cast<int>(s3dis_class_names().size()), class_index_options(blocks.points));
}

}  // namespace pointmaml
