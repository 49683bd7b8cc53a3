#pragma once
// A plot described as data (JSON), so that what computes the numbers (the experiments) does not
// draw: they write the spec, the command draws it.
//   {"kind": "bars", "title", "x_label", "y_label", "width", "height", "svg": false,
//    "groups": ["Area 2", ...], "series": [{"name", "value": [...], "error": [...]}, ...]}
//   {"kind": "lines", ..., "series": [{"name", "x": [...], "y": [...]}, ...]}
#include <string>
#include <vector>

#include "pointmaml/core/config.h"

namespace pointmaml {

/// Draws `spec` to stem.png (and stem.svg when "svg" is true); returns the files written. Error
/// naming the field for a spec that is not one of the two kinds above.
std::vector<std::string> draw_plot_spec(const Json& spec, const std::string& stem);

}  // namespace pointmaml
