#pragma once
// Class legends: a colour swatch and a name per entry, as a column (beside a render) or wrapped
// rows.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/viz/image.h"

namespace pointmaml {

struct LegendEntry {
  std::string name;
  Rgb8 color;
};

enum class LegendLayout { kColumn, kRows };

struct LegendOptions {
  LegendLayout layout = LegendLayout::kColumn;
  int max_width = 0;  // kRows: wrap entries at this width (0: one row)
  int scale = 1;      // font and swatch scale
  Rgb8 background = kBackgroundColor;
};

/// Swatch side in pixels at scale 1; swatches have a 1-px dark outline so pale colours show.
constexpr int kLegendSwatch = 11;

/// Entries for the classes that occur in `labels` (in class order), plus "unknown" when some
/// label lies outside [0, class_names.size()). labels: [P] class index.
std::vector<LegendEntry> legend_for_labels(const std::vector<int32_t>& labels,
                                           const std::vector<std::string>& class_names,
                                           const std::vector<Rgb8>& palette);
/// The same from per-class presence flags ([C], plus one trailing flag for "unknown").
std::vector<LegendEntry> legend_for_present(const std::vector<uint8_t>& present,
                                            const std::vector<std::string>& class_names,
                                            const std::vector<Rgb8>& palette);

/// The legend as its own picture (tightly sized, with a small padding); empty entries give an
/// empty image.
Image draw_legend(const std::vector<LegendEntry>& entries, const LegendOptions& options = {});

}  // namespace pointmaml
