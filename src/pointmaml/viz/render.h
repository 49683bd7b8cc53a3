#pragma once
// Point-splat rendering of a cloud with a z-buffer: rgb, ground truth, prediction or error colours.
//
// Camera (z is up): top looks down -z with +x right and +y up in the picture; front looks along +y
// (+x right, +z up); side looks along -x (+y right, +z up); oblique looks down `elevation_deg` from
// the azimuth `azimuth_deg` (default: from the min-x/min-y corner). Fit: the projected bounding box
// of the drawn points is scaled uniformly to fill the drawing area less `margin` pixels per side
// and centred; pixel (i, j) covers [i, i+1) × [j, j+1) and screen y grows downwards.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"
#include "pointmaml/viz/image.h"

namespace pointmaml {

enum class View { kTop, kOblique, kFront, kSide };
enum class ColorMode { kRgb, kLabel, kPred, kError };
enum class SplatShape { kSquare, kRound };

struct RenderOptions {
  int width = 800, height = 600;  // whole picture, legend and caption included
  View view = View::kOblique;
  bool perspective = true;
  int point_size = 0;  // splat side in pixels; 0: from the point density (2..8)
  SplatShape splat = SplatShape::kRound;
  ColorMode color = ColorMode::kRgb;
  bool legend = true;   // classes present (label/pred), correct/wrong (error)
  std::string caption;  // drawn under the picture when not empty
  bool shading = true;  // darken depth discontinuities (eye-dome style) for shape
  // A "dollhouse" view of rooms: drop points of class ceiling (top, oblique) and of the walls
  // facing the camera (oblique, front, side: classes wall, window, door, board within 8% of the
  // room's extent from a bounding-box side that faces the camera). Classes are taken from the
  // ground truth, else the prediction; clouds without either are drawn whole.
  bool cutaway = true;
  bool fill_holes = true;       // a pixel seen through a gap in a nearer surface takes its colour
  double azimuth_deg = 235.0;   // oblique: direction of the camera from the centre
  double elevation_deg = 40.0;  // oblique: angle looking down
  double fov_deg = 40.0;        // perspective: vertical field of view
  int margin = 12;              // pixels between the cloud's box and the drawing area edge
  int font_scale = 0;           // legend/caption text scale; 0: from the picture size
  int threads = 1;              // 0: all cores
  Rgb8 background = kBackgroundColor;
};

/// Renders the cloud. xyz: [P,3]; room.rgb [P,3] (rgb mode; without colour the points are coloured
/// by height); room.label [P] (label, error); pred [P] class index (pred, error). Points with a
/// non-finite coordinate are skipped; an empty cloud gives a blank picture saying so. class_names
/// give the palette (palette_for) and the legend. Error on a missing or mis-sized input for the
/// colour mode, or a picture size outside [16, 16384].
Image render_cloud(const Room& room, const std::vector<int32_t>* pred, const std::vector<std::string>& class_names,
                   const RenderOptions& options = {});

/// Parsing for the CLI and configs; Error lists the valid choices.
View parse_view(const std::string& s);
ColorMode parse_color_mode(const std::string& s);
std::string to_string(View v);
std::string to_string(ColorMode m);

}  // namespace pointmaml
