#include "pointmaml/viz/palette.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>

#include "pointmaml/io/class_map.h"

using namespace pointmaml;

namespace {
std::tuple<int, int, int> key(Rgb8 c) { return {c.r, c.g, c.b}; }
int distance2(Rgb8 a, Rgb8 b) {
  const int dr = a.r - b.r, dg = a.g - b.g, db = a.b - b.b;
  return dr * dr + dg * dg + db * db;
}
}  // namespace

TEST(VizPalette, S3disColoursAreDistinctAndDifferFromSpecialColours) {
  const auto& p = s3dis_palette();
  ASSERT_EQ(p.size(), 13u);
  ASSERT_EQ(s3dis_class_names().size(), 13u);
  for (size_t i = 0; i < p.size(); ++i) {
    for (size_t j = i + 1; j < p.size(); ++j) EXPECT_GT(distance2(p[i], p[j]), 40 * 40) << i << " vs " << j;
    EXPECT_GT(distance2(p[i], kBackgroundColor), 40 * 40) << i;  // visible on the white page
    EXPECT_NE(p[i], kUnknownColor);
  }
  EXPECT_EQ(p[0], (Rgb8{0, 200, 0}));    // ceiling, as documented in palette.h
  EXPECT_EQ(p[8], (Rgb8{230, 25, 25}));  // chair
}

TEST(VizPalette, PaletteForLooksUpS3disNamesAndGeneratesOtherwise) {
  const auto full = palette_for(s3dis_class_names());
  EXPECT_EQ(full, s3dis_palette());
  // A reordered subset keeps each class's colour; background is neutral.
  const auto sub = palette_for({"background", "chair", "ceiling"});
  ASSERT_EQ(sub.size(), 3u);
  EXPECT_EQ(sub[0], kUnknownColor);
  EXPECT_EQ(sub[1], s3dis_palette()[8]);
  EXPECT_EQ(sub[2], s3dis_palette()[0]);
  // Other datasets: generated, as many as asked.
  const auto other = palette_for({"ground", "tree", "building"});
  EXPECT_EQ(other, generated_palette(3));
}

TEST(VizPalette, GeneratedPaletteHasDistinctColours) {
  const auto g = generated_palette(60);
  ASSERT_EQ(g.size(), 60u);
  std::set<std::tuple<int, int, int>> seen;
  for (const auto& c : g) seen.insert(key(c));
  EXPECT_EQ(seen.size(), 60u);
  EXPECT_TRUE(generated_palette(0).empty());
  EXPECT_EQ(class_color(g, -1), kUnknownColor);
  EXPECT_EQ(class_color(g, 60), kUnknownColor);
  EXPECT_EQ(class_color(g, 5), g[5]);
}

TEST(VizPalette, RampIsMonotoneInLightnessAndClamped) {
  EXPECT_EQ(ramp_color(-1.0), ramp_color(0.0));
  EXPECT_EQ(ramp_color(2.0), ramp_color(1.0));
  EXPECT_EQ(ramp_color(std::nan("")), ramp_color(0.0));
  auto luma = [](Rgb8 c) { return 0.3 * c.r + 0.59 * c.g + 0.11 * c.b; };
  for (int i = 0; i < 10; ++i) EXPECT_LT(luma(ramp_color(i / 10.0)), luma(ramp_color((i + 1) / 10.0)));
}
