#pragma once
// The synthetic S3DIS-format dataset: procedurally furnished rooms of S3DIS's 11 types in areas
// with their own building style, scanned into labelled, coloured, noisy points (13 classes).
// It is the default dataset of `make demo` and of the learning tests.
//
// Determinism: an area's room types and floor plan come from streams derived from (seed, area),
// room r's layout and points from Rng::derive(seed, g), g = (a-1)·rooms_per_area + r; nothing
// depends on thread scheduling, so the files are byte-identical for a seed at any thread count.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"
#include "pointmaml/synth/scene.h"

namespace pointmaml {

struct SynthOptions {
  int areas = 6;
  int rooms_per_area = 8;
  double density = 350.0;  // mean points per m² of visible surface (S3DIS itself: ~8000)
  uint64_t seed = 0;
  int threads = 0;  // 0: all cores
  // Domain randomisation, 0..1 (0: each room as its area's style makes it): virtual scanning
  // (only what a scanner sees past the furniture, scanners at 0.45-0.9 of the ceiling height),
  // per-room exposure, white balance, colour and sensor noise spread wider, walls, floor and
  // ceiling bowed by up to 1.5 cm, missing patches (dropouts of 0.15-0.5 m), and building-site
  // clutter (ladders, toolboxes, buckets, cable reels, sacks, cables; bottles on tables) added on
  // free floor after the furniture. The rest of the layout does not depend on it.
  double randomize = 0;
};

/// Error naming the option, unless areas in 1..99, rooms_per_area in 1..999, density in
/// (0, 100000], threads >= 0.
void check_synth_options(const SynthOptions& options);

struct SynthReport {
  int areas = 0;
  int rooms = 0;
  int64_t points = 0;
  int64_t files = 0;
  int64_t bytes = 0;
  double seconds = 0;
  std::array<int64_t, kSynthClasses> class_points{};
  std::vector<int64_t> area_points;  // [areas]
  double points_per_second() const { return seconds > 0 ? static_cast<double>(points) / seconds : 0.0; }
};

/// The layout of every room of `area` (1-based): cheap, no points. Every one of the 13
/// classes has an object somewhere in the area: a class no room got is placed first in the
/// room best suited to it, which is laid out again (checked down to one room per area).
std::vector<SynthRoomSpec> plan_area(int area, const SynthOptions& options);

/// A sampled room with, per point, the object it belongs to.
struct SynthRoom {
  Room room;                    // name "Area_<a>_<room>", xyz in area coordinates (mm-rounded), rgb, label
  std::vector<int32_t> object;  // [P] index into the spec's objects; each object one run, runs
                                // ordered by (class name, object index) as the files' names
};
/// Samples a planned room at options.density (the layout does not depend on the density).
SynthRoom sample_room(const SynthRoomSpec& spec, const SynthOptions& options);

/// One room's labelled cloud, exactly the points `generate_dataset` writes for it.
Room generate_room(const SynthRoomSpec& spec, const SynthOptions& options);
Room generate_room(int area, int room_index, const SynthOptions& options = {});
/// All rooms of an area in memory (parallel over rooms).
std::vector<Room> generate_area(int area, const SynthOptions& options = {});

/// Writes out_dir/Area_1 … Area_<areas>/<room>/{Annotations/<class>_<i>.txt, <room>.txt} and
/// out_dir/synth_manifest.json (options, styles, rooms, files). out_dir must be empty, absent,
/// or an earlier synth output (whose files no longer produced are then removed).
SynthReport generate_dataset(const std::string& out_dir, const SynthOptions& options = {});

}  // namespace pointmaml
