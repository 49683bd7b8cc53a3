#include "pointmaml/viz/palette.h"

#include <algorithm>
#include <cmath>

namespace pointmaml {
namespace {

Rgb8 hsv_to_rgb(double h, double s, double v) {
  h = std::fmod(h, 360.0);
  if (h < 0) h += 360.0;
  const double c = v * s;
  const double x = c * (1.0 - std::fabs(std::fmod(h / 60.0, 2.0) - 1.0));
  const double m = v - c;
  double r = 0, g = 0, b = 0;
  if (h < 60) {
    r = c, g = x;
  } else if (h < 120) {
    r = x, g = c;
  } else if (h < 180) {
    g = c, b = x;
  } else if (h < 240) {
    g = x, b = c;
  } else if (h < 300) {
    r = x, b = c;
  } else {
    r = c, b = x;
  }
  auto to8 = [&](double t) { return static_cast<uint8_t>(std::lround(std::clamp((t + m) * 255.0, 0.0, 255.0))); };
  return {to8(r), to8(g), to8(b)};
}

// S3DIS's canonical order, kept here so the palette stays usable without the io module.
const std::vector<std::string>& s3dis_names() {
  static const std::vector<std::string> names = {"ceiling", "floor", "wall", "beam",     "column", "window", "door",
                                                 "table",   "chair", "sofa", "bookcase", "board",  "clutter"};
  return names;
}

}  // namespace

const std::vector<Rgb8>& s3dis_palette() {
  static const std::vector<Rgb8> colors = {
      {0, 200, 0},     {40, 70, 230}, {0, 190, 215},   {235, 200, 0}, {220, 0, 220}, {120, 150, 255}, {175, 140, 60},
      {160, 100, 210}, {230, 25, 25}, {240, 130, 140}, {20, 140, 80}, {255, 140, 0}, {90, 90, 90}};
  return colors;
}

std::vector<Rgb8> generated_palette(int n) {
  // Hand-picked first so small label sets (ground/tree/building ...) get clearly different colours.
  static const Rgb8 kFirst[] = {{31, 119, 180}, {255, 127, 14},  {44, 160, 44},   {214, 39, 40},  {148, 103, 189},
                                {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207},
                                {0, 0, 128},    {128, 128, 0},   {0, 128, 128},   {128, 0, 0},    {255, 215, 0},
                                {0, 255, 127},  {70, 130, 255},  {255, 0, 255},   {160, 82, 45},  {0, 0, 0}};
  constexpr int kFirstCount = static_cast<int>(sizeof(kFirst) / sizeof(kFirst[0]));
  std::vector<Rgb8> out;
  out.reserve(static_cast<size_t>(std::max(n, 0)));
  for (int i = 0; i < n; ++i) {
    if (i < kFirstCount) {
      out.push_back(kFirst[i]);
    } else {
      const int k = i - kFirstCount;
      const double hue = 17.0 + 137.50776 * k;  // golden angle: successive hues stay far apart
      const double sat = (k % 3 == 0) ? 0.85 : (k % 3 == 1 ? 0.6 : 0.95);
      const double val = (k % 2 == 0) ? 0.9 : 0.65;
      out.push_back(hsv_to_rgb(hue, sat, val));
    }
  }
  return out;
}

Rgb8 ramp_color(double t) {
  // Viridis at 5 stops, linearly interpolated.
  static const double kStops[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  if (!(t > 0)) t = 0;  // also NaN
  if (t > 1) t = 1;
  const double f = t * 4.0;
  const int i = std::min(static_cast<int>(f), 3);
  const double w = f - i;
  auto mix = [&](int c) {
    return static_cast<uint8_t>(std::lround(kStops[i][c] + (kStops[i + 1][c] - kStops[i][c]) * w));
  };
  return {mix(0), mix(1), mix(2)};
}

std::vector<Rgb8> palette_for(const std::vector<std::string>& class_names) {
  const auto& names = s3dis_names();
  const auto& colors = s3dis_palette();
  std::vector<Rgb8> out;
  out.reserve(class_names.size());
  for (const auto& n : class_names) {
    // Episodic tasks label "everything else" as background: neutral, and no reason to leave S3DIS
    // colours.
    if (n == "background" || n == "unknown") {
      out.push_back(kUnknownColor);
      continue;
    }
    const auto it = std::find(names.begin(), names.end(), n);
    if (it == names.end()) return generated_palette(static_cast<int>(class_names.size()));
    out.push_back(colors[static_cast<size_t>(it - names.begin())]);
  }
  return out;
}

}  // namespace pointmaml
