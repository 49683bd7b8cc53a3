#include "pointmaml/viz/figure.h"

#include <gtest/gtest.h>

#include "pointmaml/core/check.h"
#include "pointmaml/viz/font.h"
#include "pointmaml/viz/legend.h"

using namespace pointmaml;

namespace {
constexpr Rgb8 kA{200, 10, 10}, kB{10, 200, 10}, kC{10, 10, 200}, kD{200, 200, 10};

// Bounding box of the pixels of colour c: {x0, y0, x1, y1} inclusive, or all -1.
std::vector<int> box_of(const Image& img, Rgb8 c) {
  std::vector<int> b = {img.width, img.height, -1, -1};
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      if (img.at(x, y) != c) continue;
      b[0] = std::min(b[0], x), b[1] = std::min(b[1], y), b[2] = std::max(b[2], x), b[3] = std::max(b[3], y);
    }
  }
  if (b[2] < 0) return {-1, -1, -1, -1};
  return b;
}
}  // namespace

TEST(VizFigure, CellsKeepTheirPlaceRowsByColumns) {
  // 2 rows x 2 columns; cells of different sizes.
  std::vector<std::vector<Image>> cells = {{Image(40, 30, kA), Image(20, 30, kB)},
                                           {Image(40, 20, kC), Image(30, 25, kD)}};
  const Image g =
      make_grid(cells, {"original", "prediction"}, {"room_1", "room_2"}, "Fig. 4",
                GridOptions{{{"floor", Rgb8{40, 70, 230}}, {"chair", Rgb8{230, 25, 25}}}, 1, 6, kBackgroundColor});
  const auto a = box_of(g, kA), b = box_of(g, kB), c = box_of(g, kC), d = box_of(g, kD);
  // Whole cells copied.
  EXPECT_EQ(a[2] - a[0] + 1, 40);
  EXPECT_EQ(a[3] - a[1] + 1, 30);
  EXPECT_EQ(d[2] - d[0] + 1, 30);
  EXPECT_EQ(d[3] - d[1] + 1, 25);
  // Columns: a and c share a column (left of b and d); rows: a and b share a row (above c, d).
  EXPECT_LT(a[2], b[0]);
  EXPECT_LT(c[2], d[0]);
  EXPECT_LT(a[3], c[1]);
  EXPECT_LT(b[3], d[1]);
  // Centred in their slots: column 2 is 30 wide, so the 20-wide cell is inset by 5.
  EXPECT_EQ(b[0], d[0] + 5);
  // Labels and title are drawn; the legend swatches too.
  EXPECT_GT(count_color(g, kTextColor), 100);
  EXPECT_GT(count_color(g, Rgb8{230, 25, 25}), 50);
  // Row labels sit left of the cells.
  EXPECT_GT(a[0], text_width("prediction", 1));
}

TEST(VizFigure, RaggedRowsAndBadLabelsCounts) {
  std::vector<std::vector<Image>> ragged = {{Image(10, 10, kA), Image(10, 10, kB)}, {Image(10, 10, kC)}};
  const Image g = make_grid(ragged, {}, {}, "");
  EXPECT_EQ(count_color(g, kC), 100);
  EXPECT_THROW(make_grid(ragged, {"only one"}, {}, ""), Error);
  EXPECT_THROW(make_grid(ragged, {}, {"a", "b", "c"}, ""), Error);
  EXPECT_THROW(make_grid({}, {}, {}, ""), Error);
}
