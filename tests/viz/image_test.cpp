#include "pointmaml/viz/image.h"

#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/viz/font.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

// Independent decoder: libpng's simplified API straight, not the library's decode_png.
Image libpng_decode(const std::string& bytes) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  EXPECT_NE(png_image_begin_read_from_memory(&png, bytes.data(), bytes.size()), 0) << png.message;
  png.format = PNG_FORMAT_RGB;
  Image img;
  img.width = static_cast<int>(png.width);
  img.height = static_cast<int>(png.height);
  img.pixels.resize(PNG_IMAGE_SIZE(png));
  EXPECT_NE(png_image_finish_read(&png, nullptr, img.pixels.data(), 0, nullptr), 0) << png.message;
  return img;
}

}  // namespace

TEST(VizImage, PngRoundTripKeepsEveryPixel) {
  Image img(7, 3);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 7; ++x) img.set(x, y, Rgb8{uint8_t(x * 37), uint8_t(y * 91), uint8_t(x * y * 13 + 5)});
  }
  const std::string bytes = encode_png(img);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.compare(0, 8, "\x89PNG\r\n\x1a\n"), 0);
  const Image back = libpng_decode(bytes);
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_EQ(decode_png(bytes).pixels, img.pixels);

  const fs::path dir = fs::temp_directory_path() / ("pm_viz_png_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "a.png").string();
  save_png(path, img);
  EXPECT_EQ(libpng_decode(read_file(path)).pixels, img.pixels);
  EXPECT_EQ(load_png(path).pixels, img.pixels);
  fs::remove_all(dir);
}

TEST(VizImage, BadPngAndEmptyImageAreErrors) {
  EXPECT_THROW(encode_png(Image()), Error);
  try {
    decode_png("not a png at all", "x.png");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.png"), std::string::npos) << e.what();
  }
  std::string truncated = encode_png(Image(20, 20, Rgb8{1, 2, 3}));
  truncated.resize(truncated.size() / 2);
  EXPECT_THROW(decode_png(truncated, "t.png"), Error);
}

TEST(VizImage, DrawingClipsAndCovers) {
  Image img(10, 8, Rgb8{0, 0, 0});
  fill_rect(img, -5, -5, 8, 7, Rgb8{255, 0, 0});  // clipped to [0,3) x [0,2)
  EXPECT_EQ(count_color(img, Rgb8{255, 0, 0}), 6);
  fill_rect(img, 8, 6, 100, 100, Rgb8{0, 255, 0});
  EXPECT_EQ(count_color(img, Rgb8{0, 255, 0}), 4);
  // A horizontal 1-px line through pixel centres covers its row exactly.
  Image l(20, 5, Rgb8{0, 0, 0});
  draw_line(l, 2.5, 2.5, 17.5, 2.5, Rgb8{255, 255, 255}, 1.0);
  for (int x = 3; x <= 17; ++x) EXPECT_EQ(l.at(x, 2), (Rgb8{255, 255, 255})) << x;
  EXPECT_EQ(l.at(10, 0), (Rgb8{0, 0, 0}));
  EXPECT_EQ(l.at(10, 4), (Rgb8{0, 0, 0}));
  draw_line(l, -100, -100, 100, 100, Rgb8{9, 9, 9}, 3.0);  // far outside: clipped, no fault
  Image dst(4, 4, Rgb8{0, 0, 0});
  blit(dst, Image(3, 3, Rgb8{5, 5, 5}), 2, -1);
  EXPECT_EQ(count_color(dst, Rgb8{5, 5, 5}), 4);
  EXPECT_EQ(dst.at(2, 0), (Rgb8{5, 5, 5}));
  EXPECT_EQ(dst.at(1, 0), (Rgb8{0, 0, 0}));
}

TEST(VizFont, GlyphsDrawTheirBitmapsAndMetricsAgree) {
  EXPECT_EQ(text_width("", 1), 0);
  EXPECT_EQ(text_width("A", 1), 5);
  EXPECT_EQ(text_width("AB", 2), 22);
  EXPECT_EQ(text_width("ab\nlonger", 1), 6 * 6 - 1);
  EXPECT_EQ(text_height("x", 1), kGlyphHeight);
  EXPECT_EQ(text_height("x\ny", 3), (kLineHeight + kGlyphHeight) * 3);
  EXPECT_EQ(text_width("\xC2\xB1", 1), 5);  // ± is one glyph
  // 'T': full top row, then the centre column only.
  Image img(7, 10, Rgb8{255, 255, 255});
  draw_text(img, 1, 1, "T", Rgb8{0, 0, 0}, 1);
  for (int x = 1; x <= 5; ++x) EXPECT_EQ(img.at(x, 1), (Rgb8{0, 0, 0})) << x;
  for (int y = 2; y <= 7; ++y) {
    EXPECT_EQ(img.at(3, y), (Rgb8{0, 0, 0})) << y;
    EXPECT_EQ(img.at(1, y), (Rgb8{255, 255, 255})) << y;
  }
  EXPECT_EQ(count_color(img, Rgb8{0, 0, 0}), 5 + 6);
  // Every printable character has ink except the space.
  for (int c = 33; c < 127; ++c) {
    Image g(8, 12, Rgb8{255, 255, 255});
    draw_text(g, 1, 1, std::string(1, static_cast<char>(c)), Rgb8{0, 0, 0}, 1);
    EXPECT_GT(count_color(g, Rgb8{0, 0, 0}), 0) << static_cast<char>(c);
  }
  // Vertical text has the same ink, transposed into a tall box.
  Image h(40, 12, Rgb8{255, 255, 255}), v(12, 40, Rgb8{255, 255, 255});
  draw_text(h, 0, 0, "Loss", Rgb8{0, 0, 0}, 1);
  draw_text_vertical(v, 0, 0, "Loss", Rgb8{0, 0, 0}, 1);
  EXPECT_EQ(count_color(h, Rgb8{0, 0, 0}), count_color(v, Rgb8{0, 0, 0}));
  EXPECT_EQ(fit_text("abcdefghij", text_width("abcd..", 1)), "abcd..");
  EXPECT_EQ(fit_text("abc", 100), "abc");
}
