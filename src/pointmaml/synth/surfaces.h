#pragma once
// What a scanner sees of a scene: solids it cannot see into, the visible surface patches of
// those solids (and of the room's shell), and the sampler that turns patches into coloured,
// noisy points whose density falls off with the distance to the scanner positions.
#include <array>
#include <cstdint>
#include <vector>

#include "pointmaml/core/rng.h"
#include "pointmaml/synth/geometry.h"

namespace pointmaml::synth {

/// How a material's colour varies over a patch; s, t are metres along the patch's u and v edges.
enum class Texture {
  kPlain,
  kSpeckle,    // per-point mix of base and alt (carpet, concrete, fabric)
  kGrain,      // stripes of alt along u (wood)
  kTiles,      // alt grid lines of pitch `period` in room x/y (floor and ceiling tiles)
  kFrame,      // alt band of `width` along the patch border (whiteboards, cabinets, doors)
  kWindow,     // alt frame and vertical mullions every `period` around bright glass
  kBlinds,     // alt horizontal slats of pitch `period` (windows with blinds)
  kBaseboard,  // alt band of `width` at the bottom of the patch (walls)
};

struct Material {
  Rgb base;
  Rgb alt;
  Texture texture = Texture::kPlain;
  double period = 0.6;    // m: tile pitch, mullion spacing, slat pitch, grain wavelength
  double width = 0.03;    // m: frame band, grid line, baseboard height
  double noise = 6.0;     // per-point colour noise (0..255 scale)
  bool emissive = false;  // lights and glass: colour is not shaded
  double returns = 1.0;   // fraction of scanner returns kept (glass returns few points)
};

/// A volume no point may lie in: an oriented box (yaw about z) or a vertical cylinder.
struct Solid {
  enum class Shape { kBox, kCylinder };
  Shape shape = Shape::kBox;
  Vec3 center;
  Vec3 half;  // box: half extents in its own frame; cylinder: (radius, radius, half height)
  double yaw = 0;
  int object = -1;  // index into the room's objects

  /// True when p lies inside the solid grown by `margin` (negative: shrunk).
  bool contains(Vec3 p, double margin) const;
  /// Axis-aligned bounds in room coordinates.
  void bounds(Vec3& lo, Vec3& hi) const;
};

/// A visible surface patch. kRect: origin + s·u + t·v, s,t ∈ [0,1] (normal = the side it is
/// seen from). kDisk: centre origin, radius |u|, in the plane of u, v. kCylinder: side of a
/// vertical cylinder with base centre origin, radius |u| and height axis.z.
struct Surface {
  enum class Shape { kRect, kDisk, kCylinder };
  Shape shape = Shape::kRect;
  Vec3 origin, u, v, axis, normal;
  std::vector<std::array<double, 4>> holes;  // kRect only: [s0, s1, t0, t1] in metres
  Material material;
  int object = -1;
  int solid = -1;  // the solid this patch bounds (never occludes its own points); -1 for shells

  double area() const;
  void translate(Vec3 d);
};

/// Scanner positions, lights and exposure of one room: what shapes density and colour.
struct ScanSetup {
  std::vector<Vec3> scanners;
  std::vector<Vec3> lights;
  double density = 0;       // mean points per m² of surface
  double sensor_noise = 0;  // m, std of the gaussian position noise
  double exposure = 1.0;
  Rgb white_balance{1, 1, 1};
  double colour_noise = 1.0;  // multiplies each material's noise
  bool occlusion = false;     // keep only what some scanner sees past the solids (virtual scanning)
  // Imperfect shells: walls, floor and ceiling bow along their normal by up to `wave` metres,
  // wave·(sin(k·x + φx) + sin(k·y + φy) + sin(k·z + φz))/3 with k = 2π / wave_length.
  double wave = 0, wave_length = 3.0;
  Vec3 wave_phase;
};

/// One sampled point (room or area coordinates, whichever the surfaces are in).
struct SampledPoint {
  Vec3 p;
  uint8_t r = 0, g = 0, b = 0;
  int32_t object = -1;
};

/// Samples every surface: candidate points at the density the closest scanners would give,
/// dropping points that fall inside any solid other than the patch's own (hidden by contact),
/// then noise and shaded colour. Deterministic for a given rng state.
std::vector<SampledPoint> sample_surfaces(const std::vector<Surface>& surfaces, const std::vector<Solid>& solids,
                                          const ScanSetup& setup, Rng& rng);

}  // namespace pointmaml::synth
