#pragma once
// Colours and materials shared by the object builders: per-instance variation, plain and
// speckled finishes, wood grain, and palettes of small things (books, clutter).
#include <vector>

#include "pointmaml/core/rng.h"
#include "pointmaml/synth/styles.h"

namespace pointmaml::synth {

/// A colour varied per instance: overall brightness ± amount, hue a third of that.
Rgb vary(Rgb c, Rng& rng, double amount = 0.06);
Material plain(Rgb c, double noise = 5.0);
/// Per-point mix between c and c·dark (fabric, carpet, concrete).
Material speckled(Rgb c, double dark = 0.85, double noise = 6.0);
/// Brownish colours (red well above blue) read as wood.
bool woody(Rgb c);
/// Wood grain for woody colours, a faint speckle otherwise (laminate, metal, paint).
Material surface_of(Rgb c, Rgb alt, Rng& rng);
/// One of `colours` at random.
Rgb pick(Rng& rng, const std::vector<Rgb>& colours);
const std::vector<Rgb>& book_colours();
const std::vector<Rgb>& object_colours();

}  // namespace pointmaml::synth
