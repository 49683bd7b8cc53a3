#include "pointmaml/synth/materials.h"

namespace pointmaml::synth {

bool woody(Rgb c) { return c.r > c.b + 25; }

Material surface_of(Rgb c, Rgb alt, Rng& rng) {
  if (woody(c)) {
    Material m = material(c, Texture::kGrain, alt, 5.0);
    m.period = rng.uniform(0.06, 0.2);
    return m;
  }
  return material(c, Texture::kSpeckle, c * 0.93, 4.0);
}

Rgb pick(Rng& rng, const std::vector<Rgb>& colours) {
  return colours[static_cast<size_t>(rng.uniform_int(static_cast<int64_t>(colours.size())))];
}

const std::vector<Rgb>& book_colours() {
  static const std::vector<Rgb> c = {{150, 32, 34}, {34, 62, 128}, {40, 108, 60},   {200, 176, 64}, {224, 222, 210},
                                     {40, 40, 42},  {160, 92, 42}, {116, 42, 108},  {228, 120, 44}, {90, 150, 180},
                                     {190, 60, 60}, {60, 60, 130}, {230, 210, 160}, {120, 130, 60}};
  return c;
}

const std::vector<Rgb>& object_colours() {
  static const std::vector<Rgb> c = {{36, 36, 40},  {200, 200, 196}, {120, 122, 126}, {160, 40, 40},
                                     {40, 70, 140}, {220, 220, 214}, {70, 120, 70},   {200, 150, 60},
                                     {90, 60, 40},  {150, 150, 160}, {230, 200, 60},  {60, 150, 160}};
  return c;
}

Material plain(Rgb c, double noise) { return material(c, Texture::kPlain, {}, noise); }

Material speckled(Rgb c, double dark, double noise) { return material(c, Texture::kSpeckle, c * dark, noise); }

Rgb vary(Rgb c, Rng& rng, double amount) {
  const double k = rng.uniform(1 - amount, 1 + amount);
  const double h = amount / 3;
  return {c.r * k * rng.uniform(1 - h, 1 + h), c.g * k * rng.uniform(1 - h, 1 + h),
          c.b * k * rng.uniform(1 - h, 1 + h)};
}

}  // namespace pointmaml::synth
