#pragma once
// A built-in 5x9 bitmap font (printable ASCII and ± ° ×) so legends, captions and axes need no font
// library. Glyphs: 5 px wide, cap height 7 px, 2 px descender; cells advance 6 px, lines 11 px (×
// scale).
#include <string>

#include "pointmaml/viz/image.h"

namespace pointmaml {

constexpr int kGlyphWidth = 5;
constexpr int kGlyphHeight = 9;  // cap height 7 + descender 2
constexpr int kCapHeight = 7;
constexpr int kGlyphAdvance = 6;
constexpr int kLineHeight = 11;

/// Width in pixels of the widest line of `text` at `scale` (lines split at '\n').
int text_width(const std::string& text, int scale = 1);
/// Height in pixels of `text`'s lines at `scale` (the last line without its leading).
int text_height(const std::string& text, int scale = 1);
/// Draws `text` (UTF-8) with the top-left of its first cell at (x, y); clipped to the image.
/// Characters the font lacks draw as '?' (one per code point).
void draw_text(Image& img, int x, int y, const std::string& text, Rgb8 color, int scale = 1);
/// Draws `text` rotated 90° counter-clockwise (reading bottom to top, as a y-axis label);
/// (x, y) is the top-left of the rotated box, which is text_height wide and text_width tall.
void draw_text_vertical(Image& img, int x, int y, const std::string& text, Rgb8 color, int scale = 1);
/// Keeps at most max_width pixels of text at scale, ending in ".." when cut.
std::string fit_text(const std::string& text, int max_width, int scale = 1);

}  // namespace pointmaml
