#include "pointmaml/viz/legend.h"

#include <algorithm>

#include "pointmaml/viz/font.h"

namespace pointmaml {
namespace {

constexpr Rgb8 kSwatchOutline{60, 60, 60};

struct Layout {
  int pad, swatch, gap, row_h, item_gap;
};

Layout layout_for(int scale) {
  return {4 * scale, kLegendSwatch * scale, 5 * scale, std::max(kLegendSwatch, kLineHeight + 3) * scale, 14 * scale};
}

int entry_width(const LegendEntry& e, const Layout& l, int scale) {
  return l.swatch + l.gap + text_width(e.name, scale);
}

void draw_entry(Image& img, int x, int y, const LegendEntry& e, const Layout& l, int scale) {
  const int sy = y + (l.row_h - l.swatch) / 2;
  fill_rect(img, x, sy, l.swatch, l.swatch, e.color);
  draw_rect(img, x, sy, l.swatch, l.swatch, kSwatchOutline);
  // Cap height centred on the swatch.
  const int ty = y + (l.row_h - kCapHeight * scale) / 2;
  draw_text(img, x + l.swatch + l.gap, ty, e.name, kTextColor, scale);
}

}  // namespace

std::vector<LegendEntry> legend_for_present(const std::vector<uint8_t>& present,
                                            const std::vector<std::string>& class_names,
                                            const std::vector<Rgb8>& palette) {
  std::vector<LegendEntry> out;
  const size_t c = class_names.size();
  for (size_t i = 0; i < c && i < present.size(); ++i) {
    if (present[i]) out.push_back({class_names[i], class_color(palette, static_cast<int64_t>(i))});
  }
  if (present.size() > c && present[c]) out.push_back({"unknown", kUnknownColor});
  return out;
}

std::vector<LegendEntry> legend_for_labels(const std::vector<int32_t>& labels,
                                           const std::vector<std::string>& class_names,
                                           const std::vector<Rgb8>& palette) {
  const size_t c = class_names.size();
  std::vector<uint8_t> present(c + 1, 0);
  for (const int32_t l : labels) present[l >= 0 && static_cast<size_t>(l) < c ? static_cast<size_t>(l) : c] = 1;
  return legend_for_present(present, class_names, palette);
}

Image draw_legend(const std::vector<LegendEntry>& entries, const LegendOptions& options) {
  if (entries.empty()) return Image();
  const int scale = std::max(options.scale, 1);
  const Layout l = layout_for(scale);
  if (options.layout == LegendLayout::kColumn) {
    int w = 0;
    for (const auto& e : entries) w = std::max(w, entry_width(e, l, scale));
    Image img(w + 2 * l.pad, static_cast<int>(entries.size()) * l.row_h + 2 * l.pad, options.background);
    for (size_t i = 0; i < entries.size(); ++i)
      draw_entry(img, l.pad, l.pad + static_cast<int>(i) * l.row_h, entries[i], l, scale);
    return img;
  }
  // Rows: place entries left to right, wrapping before max_width.
  const int limit = options.max_width > 0 ? options.max_width - 2 * l.pad : 1 << 30;
  std::vector<std::pair<int, int>> pos;
  int x = 0, row = 0, w = 0;
  for (const auto& e : entries) {
    const int ew = entry_width(e, l, scale);
    if (x > 0 && x + ew > limit) x = 0, ++row;
    pos.emplace_back(x, row);
    w = std::max(w, x + ew);
    x += ew + l.item_gap;
  }
  Image img(w + 2 * l.pad, (row + 1) * l.row_h + 2 * l.pad, options.background);
  for (size_t i = 0; i < entries.size(); ++i) {
    draw_entry(img, l.pad + pos[i].first, l.pad + pos[i].second * l.row_h, entries[i], l, scale);
  }
  return img;
}

}  // namespace pointmaml
