#pragma once
// Class colours: one fixed palette for S3DIS's 13 classes, a generated one for other datasets.
//
// S3DIS palette (canonical class order; close to PointNet's indoor3d_util colours, so figures
// read like the field's, with board and clutter changed to stay visible on a white page):
//
//   | index | class    | RGB           |
//   |-------|----------|---------------|
//   | 0     | ceiling  | 0, 200, 0     |  green
//   | 1     | floor    | 40, 70, 230   |  blue
//   | 2     | wall     | 0, 190, 215   |  cyan
//   | 3     | beam     | 235, 200, 0   |  yellow
//   | 4     | column   | 220, 0, 220   |  magenta
//   | 5     | window   | 120, 150, 255 |  light blue
//   | 6     | door     | 175, 140, 60  |  ochre
//   | 7     | table    | 160, 100, 210 |  violet
//   | 8     | chair    | 230, 25, 25   |  red
//   | 9     | sofa     | 240, 130, 140 |  pink
//   | 10    | bookcase | 20, 140, 80   |  dark green
//   | 11    | board    | 255, 140, 0   |  orange
//   | 12    | clutter  | 90, 90, 90    |  dark grey
//
// Other colours: background (white page) 255,255,255; unknown / out-of-range label 190,190,190;
// error mode: correct 175,175,175, wrong 225,30,30.
#include <cstdint>
#include <string>
#include <vector>

namespace pointmaml {

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8& a, const Rgb8& b) { return a.r == b.r && a.g == b.g && a.b == b.b; }
  friend bool operator!=(const Rgb8& a, const Rgb8& b) { return !(a == b); }
};

constexpr Rgb8 kBackgroundColor{255, 255, 255};
constexpr Rgb8 kUnknownColor{190, 190, 190};
constexpr Rgb8 kCorrectColor{175, 175, 175};
constexpr Rgb8 kWrongColor{225, 30, 30};
constexpr Rgb8 kTextColor{30, 30, 30};

/// The fixed S3DIS palette above, [13] in canonical order (io/class_map.h s3dis_class_names()).
const std::vector<Rgb8>& s3dis_palette();

/// n distinct colours for a dataset without a fixed palette: a hand-picked list of 20
/// well-separated colours first, then golden-angle hues with alternating lightness.
std::vector<Rgb8> generated_palette(int n);

/// The palette for a class list: the S3DIS colours when every name is an S3DIS class name
/// (looked up by name, so a subset or reordering keeps each class's colour), else generated.
/// "background" and "unknown" get kUnknownColor (episodic tasks' label 0).
std::vector<Rgb8> palette_for(const std::vector<std::string>& class_names);

/// A perceptually ordered colour ramp (viridis-like) for t in [0, 1] (clamped); colours clouds
/// without rgb by height.
Rgb8 ramp_color(double t);

/// Colour of class `label` in `palette`; kUnknownColor when label is outside [0, size).
inline Rgb8 class_color(const std::vector<Rgb8>& palette, int64_t label) {
  return label >= 0 && label < static_cast<int64_t>(palette.size()) ? palette[static_cast<size_t>(label)]
                                                                    : kUnknownColor;
}

}  // namespace pointmaml
