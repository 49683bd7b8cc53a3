#pragma once
// An RGB8 raster with the few drawing operations pictures need, and PNG encode/decode (libpng).
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/viz/palette.h"

namespace pointmaml {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // [height, width, 3] row-major RGB

  Image() = default;
  Image(int w, int h, Rgb8 fill = kBackgroundColor);

  bool empty() const { return width <= 0 || height <= 0; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  Rgb8 at(int x, int y) const {
    const uint8_t* p = pixels.data() + (static_cast<size_t>(y) * width + x) * 3;
    return {p[0], p[1], p[2]};
  }
  /// Sets one pixel; outside the image it does nothing (drawing clips, never faults).
  void set(int x, int y, Rgb8 c) {
    if (!contains(x, y)) return;
    uint8_t* p = pixels.data() + (static_cast<size_t>(y) * width + x) * 3;
    p[0] = c.r, p[1] = c.g, p[2] = c.b;
  }
  /// Mixes c over the pixel with opacity alpha in [0, 1].
  void blend(int x, int y, Rgb8 c, float alpha);
};

/// Fills [x, x+w) × [y, y+h), clipped to the image.
void fill_rect(Image& img, int x, int y, int w, int h, Rgb8 c);
/// One-pixel outline of the same rectangle.
void draw_rect(Image& img, int x, int y, int w, int h, Rgb8 c);
/// Anti-aliased line from (x0, y0) to (x1, y1) in pixel coordinates (pixel centres at +0.5),
/// `width` pixels thick with round caps.
void draw_line(Image& img, double x0, double y0, double x1, double y1, Rgb8 c, double width = 1.0);
/// Filled anti-aliased disc.
void fill_circle(Image& img, double cx, double cy, double radius, Rgb8 c);
/// Copies `src` with its top-left corner at (x, y), clipped.
void blit(Image& dst, const Image& src, int x, int y);
/// Number of pixels equal to c (tests and sanity checks).
int64_t count_color(const Image& img, Rgb8 c);

/// PNG bytes of the image (8-bit RGB). Error if the image is empty.
std::string encode_png(const Image& img);
/// Writes the PNG atomically (temp file + rename).
void save_png(const std::string& path, const Image& img);
/// Decodes PNG bytes (any colour type, converted to 8-bit RGB on white); `where` names the source
/// in errors.
Image decode_png(const std::string& bytes, const std::string& where = "png");
Image load_png(const std::string& path);

}  // namespace pointmaml
