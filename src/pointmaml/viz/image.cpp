#include "pointmaml/viz/image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"

namespace pointmaml {

Image::Image(int w, int h, Rgb8 fill) : width(std::max(w, 0)), height(std::max(h, 0)) {
  pixels.resize(static_cast<size_t>(width) * height * 3);
  for (size_t i = 0; i < pixels.size(); i += 3) {
    pixels[i] = fill.r, pixels[i + 1] = fill.g, pixels[i + 2] = fill.b;
  }
}

void Image::blend(int x, int y, Rgb8 c, float alpha) {
  if (!contains(x, y) || !(alpha > 0.f)) return;
  if (alpha >= 1.f) return set(x, y, c);
  uint8_t* p = pixels.data() + (static_cast<size_t>(y) * width + x) * 3;
  auto mix = [alpha](uint8_t under, uint8_t over) {
    return static_cast<uint8_t>(std::lround(under + (static_cast<float>(over) - under) * alpha));
  };
  p[0] = mix(p[0], c.r), p[1] = mix(p[1], c.g), p[2] = mix(p[2], c.b);
}

void fill_rect(Image& img, int x, int y, int w, int h, Rgb8 c) {
  const int x0 = std::max(x, 0), y0 = std::max(y, 0);
  const int x1 = std::min(x + w, img.width), y1 = std::min(y + h, img.height);
  for (int yy = y0; yy < y1; ++yy) {
    uint8_t* p = img.pixels.data() + (static_cast<size_t>(yy) * img.width + x0) * 3;
    for (int xx = x0; xx < x1; ++xx, p += 3) p[0] = c.r, p[1] = c.g, p[2] = c.b;
  }
}

void draw_rect(Image& img, int x, int y, int w, int h, Rgb8 c) {
  if (w <= 0 || h <= 0) return;
  fill_rect(img, x, y, w, 1, c);
  fill_rect(img, x, y + h - 1, w, 1, c);
  fill_rect(img, x, y, 1, h, c);
  fill_rect(img, x + w - 1, y, 1, h, c);
}

void draw_line(Image& img, double x0, double y0, double x1, double y1, Rgb8 c, double width) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
  const double half = std::max(width, 0.5) / 2.0;
  // Coverage from the distance of each pixel centre to the segment: simple, any width, no gaps.
  const double pad = half + 1.0;
  const int bx0 = std::max(0, static_cast<int>(std::floor(std::min(x0, x1) - pad)));
  const int by0 = std::max(0, static_cast<int>(std::floor(std::min(y0, y1) - pad)));
  const int bx1 = std::min(img.width - 1, static_cast<int>(std::ceil(std::max(x0, x1) + pad)));
  const int by1 = std::min(img.height - 1, static_cast<int>(std::ceil(std::max(y0, y1) + pad)));
  const double dx = x1 - x0, dy = y1 - y0;
  const double len2 = dx * dx + dy * dy;
  for (int y = by0; y <= by1; ++y) {
    for (int x = bx0; x <= bx1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      double t = len2 > 0 ? ((px - x0) * dx + (py - y0) * dy) / len2 : 0.0;
      t = std::clamp(t, 0.0, 1.0);
      const double ex = px - (x0 + t * dx), ey = py - (y0 + t * dy);
      const double d = std::sqrt(ex * ex + ey * ey);
      const double cover = std::clamp(half + 0.5 - d, 0.0, 1.0);
      if (cover > 0) img.blend(x, y, c, static_cast<float>(cover));
    }
  }
}

void fill_circle(Image& img, double cx, double cy, double radius, Rgb8 c) {
  draw_line(img, cx, cy, cx, cy, c, 2.0 * radius);
}

void blit(Image& dst, const Image& src, int x, int y) {
  const int sx0 = std::max(0, -x), sy0 = std::max(0, -y);
  const int sx1 = std::min(src.width, dst.width - x), sy1 = std::min(src.height, dst.height - y);
  if (sx1 <= sx0) return;
  for (int sy = sy0; sy < sy1; ++sy) {
    std::memcpy(dst.pixels.data() + (static_cast<size_t>(sy + y) * dst.width + sx0 + x) * 3,
                src.pixels.data() + (static_cast<size_t>(sy) * src.width + sx0) * 3,
                static_cast<size_t>(sx1 - sx0) * 3);
  }
}

int64_t count_color(const Image& img, Rgb8 c) {
  int64_t n = 0;
  for (size_t i = 0; i + 2 < img.pixels.size(); i += 3) {
    n += img.pixels[i] == c.r && img.pixels[i + 1] == c.g && img.pixels[i + 2] == c.b;
  }
  return n;
}

std::string encode_png(const Image& img) {
  PM_CHECK(!img.empty(), "encode_png: expected a non-empty image, got ", img.width, "x", img.height);
  PM_CHECK(img.pixels.size() == static_cast<size_t>(img.width) * img.height * 3, "encode_png: expected ",
           static_cast<size_t>(img.width) * img.height * 3, " bytes of pixels for ", img.width, "x", img.height,
           ", got ", img.pixels.size());
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(img.width);
  png.height = static_cast<png_uint_32>(img.height);
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  // First call measures, second writes.
  const bool measured = png_image_write_to_memory(&png, nullptr, &size, 0, img.pixels.data(), 0, nullptr) != 0;
  PM_CHECK(measured, "encode_png: libpng failed: ", png.message);
  std::string out(size, '\0');
  const bool ok = png_image_write_to_memory(&png, out.data(), &size, 0, img.pixels.data(), 0, nullptr) != 0;
  PM_CHECK(ok, "encode_png: libpng failed: ", png.message);
  out.resize(size);
  png_image_free(&png);
  return out;
}

void save_png(const std::string& path, const Image& img) { write_file_atomic(path, encode_png(img)); }

Image decode_png(const std::string& bytes, const std::string& where) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  PM_CHECK(png_image_begin_read_from_memory(&png, bytes.data(), bytes.size()) != 0, where,
           ": expected a PNG file, got a decoding error (", png.message, ")");
  png.format = PNG_FORMAT_RGB;
  Image img;
  img.width = static_cast<int>(png.width);
  img.height = static_cast<int>(png.height);
  img.pixels.resize(PNG_IMAGE_SIZE(png));
  png_color white{255, 255, 255};
  const bool ok = png_image_finish_read(&png, &white, img.pixels.data(), 0, nullptr) != 0;
  const std::string message = png.message;
  png_image_free(&png);
  PM_CHECK(ok, where, ": PNG decoding failed (", message, ")");
  return img;
}

Image load_png(const std::string& path) { return decode_png(read_file(path), path); }

}  // namespace pointmaml
