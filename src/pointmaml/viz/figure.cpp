#include "pointmaml/viz/figure.h"

#include <algorithm>

#include "pointmaml/core/check.h"
#include "pointmaml/viz/font.h"

namespace pointmaml {
namespace {
constexpr Rgb8 kCellBorder{215, 215, 215};
}  // namespace

Image make_grid(const std::vector<std::vector<Image>>& cells, const std::vector<std::string>& row_labels,
                const std::vector<std::string>& col_labels, const std::string& title, const GridOptions& o) {
  const size_t rows = cells.size();
  size_t cols = 0;
  for (const auto& r : cells) cols = std::max(cols, r.size());
  PM_CHECK(rows > 0 && cols > 0, "make_grid: expected at least one cell, got ", rows, " rows and ", cols, " columns");
  PM_CHECK(row_labels.empty() || row_labels.size() == rows, "make_grid: expected ", rows, " row labels (or none), got ",
           row_labels.size());
  PM_CHECK(col_labels.empty() || col_labels.size() == cols, "make_grid: expected ", cols,
           " column labels (or none), got ", col_labels.size());
  PM_CHECK(o.gap >= 0 && o.gap <= 1000, "make_grid: expected a gap in [0, 1000] pixels, got ", o.gap);

  std::vector<int> col_w(cols, 0), row_h(rows, 0);
  for (size_t r = 0; r < rows; ++r) {
    for (size_t c = 0; c < cells[r].size(); ++c) {
      col_w[c] = std::max(col_w[c], cells[r][c].width);
      row_h[r] = std::max(row_h[r], cells[r][c].height);
    }
  }
  int typical = 0;
  for (const int w : col_w) typical = std::max(typical, w);
  const int fs = o.font_scale > 0 ? o.font_scale : std::max(1, typical / 450);
  const int gap = o.gap;

  int label_w = 0;
  for (const auto& l : row_labels) label_w = std::max(label_w, text_width(l, fs));
  if (label_w > 0) label_w += 4 * gap;
  int col_label_h = 0;
  for (const auto& l : col_labels) col_label_h = std::max(col_label_h, text_height(l, fs));
  if (col_label_h > 0) col_label_h += 2 * gap;
  const int title_scale = fs + 1;
  const int title_h = title.empty() ? 0 : text_height(title, title_scale) + 3 * gap;

  int64_t grid_w = gap, grid_h = gap;
  for (const int w : col_w) grid_w += w + gap;
  for (const int h : row_h) grid_h += h + gap;
  const int64_t width0 = label_w + grid_w;

  Image legend;
  if (!o.legend.empty()) {
    LegendOptions lo;
    lo.layout = LegendLayout::kRows;
    lo.max_width = static_cast<int>(std::min<int64_t>(width0, 1 << 20));
    lo.scale = fs;
    lo.background = o.background;
    legend = draw_legend(o.legend, lo);
  }
  const int64_t width = std::max<int64_t>(width0, legend.width + 2 * gap);
  const int64_t height = title_h + col_label_h + grid_h + (legend.empty() ? 0 : legend.height + gap);
  PM_CHECK(width * height <= (int64_t{1} << 28) && width <= 65535 && height <= 65535,
           "make_grid: expected a figure of at most 2^28 pixels, got ", width, "x", height, "; render smaller cells");

  Image img(static_cast<int>(width), static_cast<int>(height), o.background);
  if (!title.empty()) {
    draw_text(img, static_cast<int>((width - text_width(title, title_scale)) / 2), 2 * gap, title, kTextColor,
              title_scale);
  }
  const int top = title_h + col_label_h;
  int x = label_w + gap;
  for (size_t c = 0; c < cols; ++c) {
    if (!col_labels.empty()) {
      const std::string l = fit_text(col_labels[c], col_w[c], fs);
      draw_text(img, x + (col_w[c] - text_width(l, fs)) / 2, title_h + gap, l, kTextColor, fs);
    }
    int y = top + gap;
    for (size_t r = 0; r < rows; ++r) {
      if (c < cells[r].size() && !cells[r][c].empty()) {
        const Image& cell = cells[r][c];
        const int cx = x + (col_w[c] - cell.width) / 2, cy = y + (row_h[r] - cell.height) / 2;
        blit(img, cell, cx, cy);
        draw_rect(img, cx - 1, cy - 1, cell.width + 2, cell.height + 2, kCellBorder);
      }
      y += row_h[r] + gap;
    }
    x += col_w[c] + gap;
  }
  if (!row_labels.empty()) {
    int y = top + gap;
    for (size_t r = 0; r < rows; ++r) {
      const int th = text_height(row_labels[r], fs);
      draw_text(img, label_w - 2 * gap - text_width(row_labels[r], fs) + gap, y + (row_h[r] - th) / 2, row_labels[r],
                kTextColor, fs);
      y += row_h[r] + gap;
    }
  }
  if (!legend.empty()) blit(img, legend, static_cast<int>((width - legend.width) / 2), static_cast<int>(top + grid_h));
  return img;
}

}  // namespace pointmaml
