#pragma once
// Figure grids like the paper's Fig. 4: rooms in columns; rows = original / ground truth / each
// model's prediction; row and column captions, a title and one shared legend.
#include <string>
#include <vector>

#include "pointmaml/viz/image.h"
#include "pointmaml/viz/legend.h"

namespace pointmaml {

struct GridOptions {
  std::vector<LegendEntry> legend;  // shared legend under the grid; empty: none
  int font_scale = 0;               // 0: from the cell size
  int gap = 6;                      // pixels between cells
  Rgb8 background = kBackgroundColor;
};

/// cells[row][col]; rows may be ragged (missing cells stay blank) and cells may differ in size
/// (each column is as wide as its widest cell, each row as tall as its tallest; cells centred).
/// row_labels: empty or one per row; col_labels: empty or one per column. Error otherwise, or when
/// the grid is empty or larger than 2^28 pixels.
Image make_grid(const std::vector<std::vector<Image>>& cells, const std::vector<std::string>& row_labels,
                const std::vector<std::string>& col_labels, const std::string& title, const GridOptions& options = {});

}  // namespace pointmaml
