#include "pointmaml/viz/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/viz/legend.h"

using namespace pointmaml;

namespace {

constexpr Rgb8 kRed{255, 0, 0}, kBlue{0, 0, 255}, kGrey{128, 128, 128};

void add(Room& r, float x, float y, float z, Rgb8 c, int32_t label = 0) {
  r.xyz.insert(r.xyz.end(), {x, y, z});
  r.rgb.insert(r.rgb.end(), {c.r, c.g, c.b});
  r.label.push_back(label);
}

// Flat colours, exact pixels: no shading, no hole filling, no legend, 1-px splats, orthographic.
RenderOptions exact(View view) {
  RenderOptions o;
  o.width = 200, o.height = 100, o.margin = 10;
  o.view = view;
  o.perspective = false;
  o.point_size = 1;
  o.shading = false;
  o.fill_holes = false;
  o.legend = false;
  o.cutaway = false;
  return o;
}

// Where every pixel of `c` is (asserting there is exactly one).
std::pair<int, int> only_pixel(const Image& img, Rgb8 c) {
  std::pair<int, int> at{-1, -1};
  int n = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      if (img.at(x, y) == c) at = {x, y}, ++n;
    }
  }
  EXPECT_EQ(n, 1);
  return at;
}

const std::vector<std::string>& names() { return s3dis_class_names(); }

}  // namespace

TEST(VizRender, PointLandsAtItsOrthographicTopViewPixel) {
  Room r;
  add(r, 0, 0, 0, kGrey);
  add(r, 4, 3, 0, kGrey);
  add(r, 1, 2, 0, kRed);
  const Image img = render_cloud(r, nullptr, names(), exact(View::kTop));
  ASSERT_EQ(img.width, 200);
  ASSERT_EQ(img.height, 100);
  // Independent fit: the 4 x 3 m box fills 180 x 80 px, centred; +x right, +y up.
  const double s = std::min(180.0 / 4.0, 80.0 / 3.0);
  const int px = static_cast<int>(std::floor(100 + (1 - 2.0) * s));
  const int py = static_cast<int>(std::floor(50 - (2 - 1.5) * s));
  EXPECT_EQ(only_pixel(img, kRed), std::make_pair(px, py));
  EXPECT_EQ(count_color(img, kGrey), 2);
  // Bigger splats cover point_size² pixels (square).
  RenderOptions o = exact(View::kTop);
  o.point_size = 3;
  o.splat = SplatShape::kSquare;
  const Image big = render_cloud(r, nullptr, names(), o);
  EXPECT_EQ(count_color(big, kRed), 9);
  EXPECT_EQ(big.at(px - 1, py - 1), kRed);
  EXPECT_EQ(big.at(px + 1, py + 1), kRed);
}

TEST(VizRender, FrontAndSideViewsMapTheDocumentedAxes) {
  Room r;
  add(r, 0, 0, 0, kGrey);
  add(r, 4, 4, 2, kGrey);
  add(r, 3, 1, 1.5f, kRed);
  // front: +x right, +z up. Box 4 (x) by 2 (z): s = min(180/4, 80/2) = 40.
  auto p = only_pixel(render_cloud(r, nullptr, names(), exact(View::kFront)), kRed);
  EXPECT_EQ(p, std::make_pair(static_cast<int>(std::floor(100 + (3 - 2) * 40.0)),
                              static_cast<int>(std::floor(50 - (1.5 - 1) * 40.0))));
  // side: +y right, +z up (camera on the +x side).
  p = only_pixel(render_cloud(r, nullptr, names(), exact(View::kSide)), kRed);
  EXPECT_EQ(p, std::make_pair(static_cast<int>(std::floor(100 + (1 - 2) * 40.0)),
                              static_cast<int>(std::floor(50 - (1.5 - 1) * 40.0))));
}

TEST(VizRender, ZBufferKeepsTheNearestPointWhateverTheOrder) {
  for (const bool perspective : {false, true}) {
    for (const bool red_first : {false, true}) {
      Room r;
      add(r, 0, 0, 0, kGrey);
      add(r, 2, 2, 1, kGrey);
      // Same x, y at the centre of the box: from above, z = 1 is nearer than z = 0.
      if (red_first)
        add(r, 1, 1, 0.9f, kRed), add(r, 1, 1, 0.1f, kBlue);
      else
        add(r, 1, 1, 0.1f, kBlue), add(r, 1, 1, 0.9f, kRed);
      RenderOptions o = exact(View::kTop);
      o.perspective = perspective;
      o.point_size = 4;
      const Image img = render_cloud(r, nullptr, names(), o);
      EXPECT_EQ(count_color(img, kBlue), 0) << perspective << red_first;
      EXPECT_GT(count_color(img, kRed), 0) << perspective << red_first;
    }
  }
}

TEST(VizRender, LegendShowsOnlyThePresentClasses) {
  const auto& pal = s3dis_palette();
  Room r;
  for (int i = 0; i < 30; ++i) add(r, static_cast<float>(i % 6), static_cast<float>(i / 6), 0, kGrey, i % 2 ? 1 : 8);
  RenderOptions o = exact(View::kTop);
  o.width = 400, o.height = 300;
  o.color = ColorMode::kLabel;
  o.legend = true;
  const Image img = render_cloud(r, nullptr, names(), o);
  const auto entries = legend_for_labels(r.label, names(), pal);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].name, "floor");
  EXPECT_EQ(entries[1].name, "chair");
  // The legend column sits at the right edge, vertically centred: its swatches' insides.
  const Image legend = draw_legend(entries);
  const int x0 = o.width - legend.width, y0 = (o.height - legend.height) / 2;
  auto swatch_centre = [&](int row) {
    // Layout from legend.cpp: padding 4, rows of 14 px, swatch 11 px centred in its row.
    return img.at(x0 + 4 + kLegendSwatch / 2, y0 + 4 + row * 14 + 1 + kLegendSwatch / 2);
  };
  EXPECT_EQ(swatch_centre(0), pal[1]);
  EXPECT_EQ(swatch_centre(1), pal[8]);
  // No other class colour anywhere in the picture.
  for (int c = 0; c < 13; ++c) {
    if (c == 1 || c == 8) continue;
    EXPECT_EQ(count_color(img, pal[c]), 0) << names()[c];
  }
  // Without the legend, the floor colour appears exactly once per floor point (1-px splats).
  o.legend = false;
  EXPECT_EQ(count_color(render_cloud(r, nullptr, names(), o), pal[1]), 15);
}

TEST(VizRender, ErrorModeColoursCorrectGreyAndWrongRed) {
  Room r;
  add(r, 0, 0, 0, kGrey, 2);
  add(r, 4, 3, 0, kGrey, 2);
  add(r, 1, 1, 0, kGrey, 7);
  add(r, 3, 2, 0, kGrey, 8);
  const std::vector<int32_t> pred = {2, 2, 7, 0};  // last one wrong
  RenderOptions o = exact(View::kTop);
  o.color = ColorMode::kError;
  const Image img = render_cloud(r, &pred, names(), o);
  EXPECT_EQ(count_color(img, kCorrectColor), 3);
  const auto wrong = only_pixel(img, kWrongColor);
  const double s = std::min(180.0 / 4.0, 80.0 / 3.0);
  EXPECT_EQ(wrong, std::make_pair(static_cast<int>(std::floor(100 + (3 - 2.0) * s)),
                                  static_cast<int>(std::floor(50 - (2 - 1.5) * s))));
  // Pred mode paints the prediction's classes.
  o.color = ColorMode::kPred;
  EXPECT_EQ(count_color(render_cloud(r, &pred, names(), o), s3dis_palette()[0]), 1);
}

TEST(VizRender, EmptyAndNonFiniteCloudsDoNotCrash) {
  const Room empty;
  RenderOptions o;
  o.width = 300, o.height = 120;
  const Image img = render_cloud(empty, nullptr, names(), o);
  ASSERT_EQ(img.width, 300);
  ASSERT_EQ(img.height, 120);
  // The note is written: dark text pixels on the white page.
  EXPECT_GT(count_color(img, kTextColor), 20);
  // Label mode on an empty cloud is fine too (nothing to colour).
  o.color = ColorMode::kLabel;
  EXPECT_NO_THROW(render_cloud(empty, nullptr, names(), o));

  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  Room r;
  add(r, nan, 0, 0, kBlue);
  add(r, 0, inf, 0, kBlue);
  add(r, 0, 0, 0, kGrey);
  add(r, 1, 1, 0, kRed);
  RenderOptions e = exact(View::kTop);
  const Image ok = render_cloud(r, nullptr, names(), e);
  EXPECT_EQ(count_color(ok, kBlue), 0);
  EXPECT_EQ(count_color(ok, kRed), 1);
  // Only non-finite points: a blank picture with a note.
  Room bad;
  add(bad, nan, nan, nan, kBlue);
  const Image note = render_cloud(bad, nullptr, names(), RenderOptions{});
  EXPECT_EQ(count_color(note, kBlue), 0);
  EXPECT_GT(count_color(note, kTextColor), 20);
}

TEST(VizRender, SameImageForAnyThreadCount) {
  Rng rng(7);
  Room r;
  const int n = 600000;  // several chunks
  r.xyz.resize(3 * n);
  r.rgb.resize(3 * n);
  r.label.resize(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) r.xyz[3 * i + k] = static_cast<float>(rng.uniform(0, 3));
    // Coarse coordinates make many exact depth ties, which must resolve the same way.
    r.xyz[3 * i + 2] = std::round(r.xyz[3 * i + 2] * 4) / 4;
    r.label[i] = static_cast<int32_t>(rng.uniform_int(13));
    for (int k = 0; k < 3; ++k) r.rgb[3 * i + k] = static_cast<uint8_t>(rng.uniform_int(256));
  }
  RenderOptions o;
  o.width = 320, o.height = 240;
  o.color = ColorMode::kLabel;
  o.threads = 1;
  const Image one = render_cloud(r, nullptr, names(), o);
  o.threads = 4;
  const Image four = render_cloud(r, nullptr, names(), o);
  EXPECT_EQ(one.pixels, four.pixels);
}

TEST(VizRender, CutawayHidesCeilingFromAbove) {
  Room r;
  add(r, 0, 0, 0, kGrey, 1);
  add(r, 2, 2, 0, kGrey, 1);
  add(r, 1, 1, 0, kBlue, 1);
  add(r, 1, 1, 3, kRed, 0);  // ceiling, straight above the blue floor point
  RenderOptions o = exact(View::kTop);
  o.point_size = 3;
  o.cutaway = true;
  Image img = render_cloud(r, nullptr, names(), o);
  EXPECT_EQ(count_color(img, kRed), 0);
  EXPECT_GT(count_color(img, kBlue), 0);
  o.cutaway = false;
  img = render_cloud(r, nullptr, names(), o);
  EXPECT_GT(count_color(img, kRed), 0);
  EXPECT_EQ(count_color(img, kBlue), 0);
}

TEST(VizRender, BadInputsAreErrorsThatSayWhy) {
  Room r;
  add(r, 0, 0, 0, kGrey, 1);
  add(r, 1, 1, 1, kGrey, 2);
  RenderOptions o;
  o.color = ColorMode::kPred;
  EXPECT_THROW(render_cloud(r, nullptr, names(), o), Error);
  const std::vector<int32_t> short_pred = {1};
  try {
    render_cloud(r, &short_pred, names(), o);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected a prediction per point (2)"), std::string::npos) << e.what();
  }
  Room unlabelled = r;
  unlabelled.label.clear();
  o.color = ColorMode::kLabel;
  EXPECT_THROW(render_cloud(unlabelled, nullptr, names(), o), Error);
  o.color = ColorMode::kRgb;
  o.width = 5;
  EXPECT_THROW(render_cloud(r, nullptr, names(), o), Error);
  try {
    parse_view("diagonal");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("top, oblique, front, side"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_color_mode("labels"), Error);
  EXPECT_EQ(parse_color_mode(to_string(ColorMode::kError)), ColorMode::kError);
  EXPECT_EQ(parse_view(to_string(View::kSide)), View::kSide);
}

TEST(VizRender, AutoPointSizeGrowsForSparseClouds) {
  Room r;
  add(r, 0, 0, 0, kGrey);
  add(r, 4, 3, 0, kGrey);
  add(r, 1, 2, 0, kRed);
  RenderOptions o = exact(View::kTop);
  o.point_size = 0;  // 3 points on 180 x 80 px: the largest splats
  const int64_t sparse = count_color(render_cloud(r, nullptr, names(), o), kRed);
  EXPECT_GT(sparse, 16);
  EXPECT_LE(sparse, 64);
  Rng rng(3);
  Room dense;
  for (int i = 0; i < 200000; ++i) add(dense, float(rng.uniform(0, 4)), float(rng.uniform(0, 3)), 0, kGrey);
  add(dense, 1, 2, 0.5f, kRed);
  EXPECT_LE(count_color(render_cloud(dense, nullptr, names(), o), kRed), 4);
}

TEST(VizRender, StrayPointsDoNotShrinkTheFit) {
  Rng rng(5);
  Room r;
  for (int i = 0; i < 5000; ++i) add(r, float(rng.uniform(0, 1)), float(rng.uniform(0, 1)), 0, kRed);
  add(r, 1000, 1000, 0, kBlue);  // a reflection far away
  RenderOptions o = exact(View::kTop);
  o.width = o.height = 200;
  const Image img = render_cloud(r, nullptr, names(), o);
  int x0 = img.width, x1 = -1;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      if (img.at(x, y) == kRed) x0 = std::min(x0, x), x1 = std::max(x1, x);
    }
  }
  EXPECT_GT(x1 - x0, 150);  // the cluster fills the picture, not a dot in a corner
}
