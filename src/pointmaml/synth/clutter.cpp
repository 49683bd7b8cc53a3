#include "pointmaml/synth/clutter.h"

#include <algorithm>
#include <cmath>

#include "pointmaml/synth/materials.h"

namespace pointmaml::synth {

namespace {

// Materials several kinds share. Drawn for every object whatever its kind, so
// that the room's random stream does not depend on which of them a kind uses.
struct SharedMaterials {
  Material any, dark, light, cardboard;
};

SharedMaterials shared_materials(Rng& rng) {
  SharedMaterials m;
  const Rgb any = vary(pick(rng, object_colours()), rng, 0.1);
  m.any = plain(any, 6.0);
  m.dark = plain(vary({34, 34, 38}, rng), 5.0);
  m.light = plain(vary({206, 206, 200}, rng), 5.0);
  m.cardboard = speckled(vary({162, 126, 86}, rng), 0.85, 7.0);
  return m;
}

// ---- on tables
// -------------------------------------------------------------------------------

void add_monitor(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  const double sw = rng.uniform(0.45, 0.62), sh = rng.uniform(0.28, 0.36);
  b.add_box(obj, pose, {0, 0, 0.008}, {0.1, 0.09, 0.008}, 0, m.dark);
  b.add_box(obj, pose, {0, -0.04, 0.14}, {0.025, 0.015, 0.125}, 0, m.dark);
  Material screen = plain(vary({24, 26, 30}, rng), 4.0);
  b.add_box(obj, pose, {0, -0.005, 0.1 + sh / 2}, {sw / 2, 0.02, sh / 2}, 0, m.dark, &screen);
}

void add_keyboard(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_box(obj, pose, {0, 0, 0.0125}, {0.22, 0.07, 0.0125}, 0, b.rng.bernoulli(0.7) ? m.dark : m.light);
}

void add_laptop(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_box(obj, pose, {0, 0, 0.01}, {0.165, 0.115, 0.01}, 0, m.any);
  b.add_box(obj, pose, {0, -0.11, 0.13}, {0.165, 0.006, 0.11}, -0.0, m.any, &m.dark);
}

void add_cup(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  b.add_cylinder(obj, pose, {0, 0, 0}, rng.uniform(0.035, 0.045), rng.uniform(0.08, 0.12), m.any);
}

void add_papers(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  b.add_box(obj, pose, {0, 0, 0.01}, {0.11, 0.15, 0.01}, rng.uniform(-0.5, 0.5),
            plain(vary({230, 228, 220}, rng), 8.0));
}

void add_books(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  double z = 0;
  const int n = static_cast<int>(rng.uniform_int(2, 4));
  for (int k = 0; k < n; ++k) {
    const double th = rng.uniform(0.02, 0.05);
    b.add_box(obj, pose, {0, 0, z + th / 2}, {0.1, 0.14, th / 2}, rng.uniform(-0.2, 0.2),
              plain(vary(pick(rng, book_colours()), rng, 0.1), 7.0));
    z += th;
  }
}

void add_lamp(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_cylinder(obj, pose, {0, 0, 0}, 0.08, 0.02, m.any);
  b.add_cylinder(obj, pose, {0, 0, 0.02}, 0.01, 0.38, m.any, false);
  b.add_box(obj, pose, {0, 0.04, 0.43}, {0.08, 0.07, 0.035}, 0, m.any);
}

void add_phone(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_box(obj, pose, {0, 0, 0.035}, {0.1, 0.09, 0.035}, 0, b.rng.bernoulli(0.6) ? m.dark : m.light);
}

void add_microwave(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Material front = material(vary({60, 60, 62}, b.rng), Texture::kFrame, {180, 180, 178}, 5.0);
  front.width = 0.04;
  b.add_box(obj, pose, {0, 0, 0.15}, {0.25, 0.18, 0.15}, 0, m.light, &front);
}

// ---- on the floor
// ----------------------------------------------------------------------------

void add_bin(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  b.add_cylinder(obj, pose, {0, 0, 0}, rng.uniform(0.13, 0.18), rng.uniform(0.3, 0.45), m.any);
}

void add_box(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  const double w = rng.uniform(0.35, 0.7), d = rng.uniform(0.3, 0.55), h = rng.uniform(0.25, 0.6);
  b.add_box(obj, pose, {0, 0, h / 2}, {w / 2, d / 2, h / 2}, 0, m.cardboard);
}

void add_box_stack(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  double z = 0, w = rng.uniform(0.5, 0.7), d = rng.uniform(0.4, 0.55);
  const int n = static_cast<int>(rng.uniform_int(2, 5));
  for (int k = 0; k < n; ++k) {
    const double h = rng.uniform(0.2, 0.4);
    b.add_box(obj, pose, {rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), z + h / 2}, {w / 2, d / 2, h / 2},
              rng.uniform(-0.15, 0.15), speckled(vary({162, 126, 86}, rng), 0.85, 7.0));
    z += h;
    w *= rng.uniform(0.8, 1.0);
    d *= rng.uniform(0.8, 1.0);
  }
}

void add_printer(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_box(obj, pose, {0, 0, 0.15}, {0.23, 0.2, 0.15}, 0, m.light);
  b.add_box(obj, pose, {0, 0.23, 0.08}, {0.14, 0.03, 0.01}, 0, m.light);
}

void add_plant(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  const double pr = rng.uniform(0.12, 0.18), ph = rng.uniform(0.25, 0.35);
  b.add_cylinder(obj, pose, {0, 0, 0}, pr, ph,
                 plain(vary(rng.bernoulli(0.5) ? Rgb{170, 90, 60} : Rgb{210, 210, 204}, rng)));
  const Material leaves = speckled(vary({64, 104, 52}, rng, 0.12), 0.6, 12.0);
  double z = ph;
  for (int k = 0; k < 3; ++k) {
    const double r = pr * rng.uniform(1.2, 2.0) * (k == 1 ? 1.2 : 0.9), h = rng.uniform(0.15, 0.3);
    b.add_cylinder(obj, pose, {rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), z}, r, h, leaves);
    z += h;
  }
}

void add_extinguisher(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_cylinder(obj, pose, {0, 0, 0}, 0.08, 0.5, plain(vary({176, 30, 28}, b.rng)));
  b.add_cylinder(obj, pose, {0, 0, 0.5}, 0.03, 0.1, m.dark);
}

void add_copier(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_box(obj, pose, {0, 0, 0.47}, {0.33, 0.3, 0.47}, 0, m.light);
  b.add_box(obj, pose, {0, -0.03, 1.0}, {0.3, 0.24, 0.06}, 0, m.light);
  b.add_box(obj, pose, {0.4, 0, 0.75}, {0.07, 0.15, 0.01}, 0, m.light);
}

void add_fridge(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  const Rgb fc = vary(rng.bernoulli(0.5) ? Rgb{214, 214, 210} : Rgb{150, 152, 156}, rng, 0.04);
  Material front = material(fc, Texture::kFrame, fc * 0.7, 5.0);
  front.width = 0.02;
  b.add_box(obj, pose, {0, 0, 0.88}, {0.34, 0.34, 0.88}, 0, plain(fc), &front);
}

void add_toilet(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  const Material porcelain = plain(vary({226, 226, 222}, b.rng, 0.03), 5.0);
  b.add_box(obj, pose, {0, 0.05, 0.2}, {0.19, 0.25, 0.2}, 0, porcelain);
  b.add_box(obj, pose, {0, -0.26, 0.4}, {0.2, 0.09, 0.4}, 0, porcelain);
}

void add_coat_rack(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_cylinder(obj, pose, {0, 0, 0}, 0.22, 0.03, m.dark);
  b.add_cylinder(obj, pose, {0, 0, 0.03}, 0.02, 1.7, m.dark, false);
  b.add_cylinder(obj, pose, {0, 0, 1.73}, 0.12, 0.05, m.dark);
}

void add_water_cooler(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_box(obj, pose, {0, 0, 0.5}, {0.16, 0.16, 0.5}, 0, m.light);
  b.add_cylinder(obj, pose, {0, 0, 1.0}, 0.13, 0.42, plain(vary({120, 160, 200}, b.rng), 12.0));
}

void add_pc_tower(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  const double h = rng.uniform(0.36, 0.46);
  b.add_box(obj, pose, {0, 0, h / 2}, {0.095, 0.22, h / 2}, 0, rng.bernoulli(0.7) ? m.dark : m.light);
}

void add_bag(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  const double h = rng.uniform(0.25, 0.4);
  b.add_box(obj, pose, {0, 0, h / 2}, {0.18, 0.1, h / 2}, 0,
            speckled(vary(pick(rng, object_colours()), rng), 0.8, 8.0));
}

void add_pipe(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  b.add_cylinder(obj, pose, {0, 0, 0}, rng.uniform(0.03, 0.07), b.H, plain(vary({190, 188, 182}, rng)), false);
}

// A machine or a rack: a big box with a vented front.
void add_equipment(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  const double w = rng.uniform(0.5, 0.9), d = rng.uniform(0.45, 0.7), h = rng.uniform(0.8, 1.5);
  const Rgb c = vary(pick(rng, {{60, 62, 66}, {190, 190, 186}, {120, 124, 130}, {200, 196, 180}}), rng);
  Material front = material(c, Texture::kBlinds, c * 0.7, 5.0);
  front.period = rng.uniform(0.04, 0.12);
  front.width = 0.03;
  b.add_box(obj, pose, {0, 0, h / 2}, {w / 2, d / 2, h / 2}, 0, plain(c), &front);
}

void add_cart(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  const Material metal = plain(vary({150, 150, 154}, rng));
  const double h = rng.uniform(0.8, 1.0);
  for (int k = 0; k < 3; ++k) b.add_box(obj, pose, {0, 0, 0.15 + k * (h - 0.15) / 2}, {0.38, 0.24, 0.012}, 0, metal);
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      b.add_box(obj, pose, {sx * 0.37, sy * 0.23, (h + 0.02) / 2}, {0.012, 0.012, (h - 0.02) / 2}, 0, metal);
  for (int k = 0; k < 2; ++k)
    if (rng.bernoulli(0.7)) {
      const double bh = rng.uniform(0.1, 0.3);
      b.add_box(obj, pose, {rng.uniform(-0.1, 0.1), 0, 0.162 + k * (h - 0.15) / 2 + bh / 2},
                {rng.uniform(0.1, 0.25), 0.18, bh / 2}, 0, speckled(vary({162, 126, 86}, rng), 0.85, 7.0));
    }
}

void add_fan(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  b.add_cylinder(obj, pose, {0, 0, 0}, 0.2, 0.03, m.any);
  b.add_cylinder(obj, pose, {0, 0, 0.03}, 0.02, 0.9, m.any, false);
  b.add_box(obj, pose, {0, 0, 1.05}, {0.22, 0.08, 0.22}, 0, m.any);
}

// ---- a building site's clutter
// ------------------------------------------------------------------

// Two rails and rungs, upright (boxes have no tilt), and a platform on top.
void add_step_ladder(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  const Material metal = plain(vary(rng.bernoulli(0.5) ? Rgb{176, 176, 180} : Rgb{200, 160, 40}, rng), 5.0);
  const double h = rng.uniform(1.2, 2.0), w = rng.uniform(0.22, 0.3);
  for (int s = -1; s <= 1; s += 2)
    for (int f = -1; f <= 1; f += 2) b.add_box(obj, pose, {s * w, f * 0.25, h / 2}, {0.02, 0.012, h / 2}, 0, metal);
  const int rungs = static_cast<int>(h / 0.28);
  for (int k = 1; k <= rungs; ++k) b.add_box(obj, pose, {0, -0.25, k * h / (rungs + 1)}, {w, 0.04, 0.01}, 0, metal);
  b.add_box(obj, pose, {0, 0, h + 0.015}, {w + 0.02, 0.28, 0.015}, 0, metal);
}

void add_toolbox(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  const Rgb colours[] = {{190, 30, 30}, {30, 60, 150}, {40, 40, 40}, {220, 170, 20}};
  const Material body = plain(vary(colours[rng.uniform_int(4)], rng), 6.0);
  const double w = rng.uniform(0.22, 0.32), d = rng.uniform(0.1, 0.14), h = rng.uniform(0.12, 0.2);
  b.add_box(obj, pose, {0, 0, h / 2}, {w, d, h / 2}, 0, body);
  b.add_box(obj, pose, {0, 0, h + 0.04}, {w * 0.5, 0.015, 0.012}, 0, m.dark);  // the handle
}

// An open pail: its wall as a ring of thin boxes, so the inside shows.
void add_bucket(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  const double r = rng.uniform(0.13, 0.17), h = rng.uniform(0.28, 0.38);
  const int staves = 14;
  for (int k = 0; k < staves; ++k) {
    const double a = 2 * kPi * k / staves;
    b.add_box(obj, pose, {r * std::cos(a), r * std::sin(a), h / 2}, {0.006, r * kPi / staves + 0.004, h / 2}, a, m.any);
  }
  b.add_cylinder(obj, pose, {0, 0, 0}, r, 0.01, m.any);
}

void add_cable_reel(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  const double r = rng.uniform(0.15, 0.25);
  const Material cable = plain(vary(rng.bernoulli(0.5) ? Rgb{230, 120, 20} : Rgb{30, 30, 30}, rng), 4.0);
  b.add_cylinder(obj, pose, {0, 0, 0}, r, 0.03, m.dark);
  const double core = rng.uniform(0.15, 0.3);
  b.add_cylinder(obj, pose, {0, 0, 0.03}, r * 0.8, core, cable);
  b.add_cylinder(obj, pose, {0, 0, 0.03 + core}, r, 0.03, m.dark);
}

// A heap of sacks or cloth: boxes of random sizes and turns piled unevenly.
void add_sacks(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  const Material cloth = speckled(vary(rng.bernoulli(0.5) ? Rgb{196, 184, 150} : Rgb{110, 116, 96}, rng), 0.8, 10.0);
  const int n = 3 + static_cast<int>(rng.uniform_int(4));
  for (int k = 0; k < n; ++k) {
    const double hz = rng.uniform(0.06, 0.12);
    b.add_box(obj, pose, {rng.uniform(-0.2, 0.2), rng.uniform(-0.15, 0.15), hz + (k >= 3 ? 0.16 : 0.0)},
              {rng.uniform(0.12, 0.25), rng.uniform(0.1, 0.18), hz}, rng.uniform(-1.5, 1.5), cloth);
  }
}

// Loose cables on the floor: a random walk of thin segments.
void add_cables(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials&) {
  Rng& rng = b.rng;
  const Material cable = plain(vary(rng.bernoulli(0.6) ? Rgb{28, 28, 30} : Rgb{220, 100, 20}, rng), 4.0);
  double x = 0, y = 0, heading = rng.uniform(0, 2 * kPi);
  const int n = 4 + static_cast<int>(rng.uniform_int(5));
  for (int k = 0; k < n; ++k) {
    const double len = rng.uniform(0.1, 0.3);
    const double cx = x + std::cos(heading) * len / 2, cy = y + std::sin(heading) * len / 2;
    b.add_box(obj, pose, {cx, cy, 0.008}, {len / 2, 0.008, 0.008}, heading, cable);
    x += std::cos(heading) * len;
    y += std::sin(heading) * len;
    heading += rng.uniform(-0.9, 0.9);
  }
}

void add_bottle(RoomBuilder& b, int obj, const Pose& pose, const SharedMaterials& m) {
  Rng& rng = b.rng;
  const double r = rng.uniform(0.03, 0.045), h = rng.uniform(0.15, 0.24);
  b.add_cylinder(obj, pose, {0, 0, 0}, r, h * 0.7, m.any);
  b.add_cylinder(obj, pose, {0, 0, h * 0.7}, r * 0.4, h * 0.3, m.any);
}

using ClutterBuilder = void (*)(RoomBuilder&, int, const Pose&, const SharedMaterials&);

// A switch, not a table indexed by the enum: the compiler then flags a kind
// left out.
ClutterBuilder builder_for(ClutterKind kind) {
  switch (kind) {
    case ClutterKind::kMonitor:
      return add_monitor;
    case ClutterKind::kKeyboard:
      return add_keyboard;
    case ClutterKind::kLaptop:
      return add_laptop;
    case ClutterKind::kCup:
      return add_cup;
    case ClutterKind::kPapers:
      return add_papers;
    case ClutterKind::kBooks:
      return add_books;
    case ClutterKind::kLamp:
      return add_lamp;
    case ClutterKind::kPhone:
      return add_phone;
    case ClutterKind::kMicrowave:
      return add_microwave;
    case ClutterKind::kBin:
      return add_bin;
    case ClutterKind::kBox:
      return add_box;
    case ClutterKind::kBoxStack:
      return add_box_stack;
    case ClutterKind::kPrinter:
      return add_printer;
    case ClutterKind::kPlant:
      return add_plant;
    case ClutterKind::kExtinguisher:
      return add_extinguisher;
    case ClutterKind::kCopier:
      return add_copier;
    case ClutterKind::kFridge:
      return add_fridge;
    case ClutterKind::kToilet:
      return add_toilet;
    case ClutterKind::kCoatRack:
      return add_coat_rack;
    case ClutterKind::kWaterCooler:
      return add_water_cooler;
    case ClutterKind::kPcTower:
      return add_pc_tower;
    case ClutterKind::kBag:
      return add_bag;
    case ClutterKind::kPipe:
      return add_pipe;
    case ClutterKind::kEquipment:
      return add_equipment;
    case ClutterKind::kCart:
      return add_cart;
    case ClutterKind::kFan:
      return add_fan;
    case ClutterKind::kStepLadder:
      return add_step_ladder;
    case ClutterKind::kToolbox:
      return add_toolbox;
    case ClutterKind::kBucket:
      return add_bucket;
    case ClutterKind::kCableReel:
      return add_cable_reel;
    case ClutterKind::kSacks:
      return add_sacks;
    case ClutterKind::kCables:
      return add_cables;
    case ClutterKind::kBottle:
      return add_bottle;
  }
  return nullptr;
}

}  // namespace

int add_clutter(RoomBuilder& b, const Pose& pose, ClutterKind kind) {
  const int obj = b.add_object(kClutter, "clutter");
  const SharedMaterials shared = shared_materials(b.rng);
  if (const ClutterBuilder build = builder_for(kind)) build(b, obj, pose, shared);
  return obj;
}

namespace {

// Approximate footprint (width, depth) of each clutter kind, for placement.
struct Footprint {
  ClutterKind kind;
  double w, d;
};
constexpr Footprint kFootprints[] = {
    {ClutterKind::kMonitor, 0.64, 0.2},     {ClutterKind::kKeyboard, 0.46, 0.16},
    {ClutterKind::kLaptop, 0.35, 0.26},     {ClutterKind::kCup, 0.1, 0.1},
    {ClutterKind::kPapers, 0.3, 0.34},      {ClutterKind::kBooks, 0.28, 0.32},
    {ClutterKind::kLamp, 0.2, 0.24},        {ClutterKind::kPhone, 0.2, 0.18},
    {ClutterKind::kMicrowave, 0.5, 0.36},   {ClutterKind::kBin, 0.36, 0.36},
    {ClutterKind::kBox, 0.72, 0.58},        {ClutterKind::kBoxStack, 0.8, 0.65},
    {ClutterKind::kPrinter, 0.46, 0.5},     {ClutterKind::kPlant, 0.8, 0.8},
    {ClutterKind::kExtinguisher, 0.2, 0.2}, {ClutterKind::kCopier, 0.95, 0.62},
    {ClutterKind::kFridge, 0.7, 0.7},       {ClutterKind::kToilet, 0.42, 0.72},
    {ClutterKind::kCoatRack, 0.46, 0.46},   {ClutterKind::kWaterCooler, 0.34, 0.34},
    {ClutterKind::kPcTower, 0.2, 0.46},     {ClutterKind::kBag, 0.4, 0.4},
    {ClutterKind::kPipe, 0.15, 0.15},       {ClutterKind::kEquipment, 0.9, 0.7},
    {ClutterKind::kCart, 0.8, 0.5},         {ClutterKind::kFan, 0.44, 0.44},
    {ClutterKind::kStepLadder, 0.66, 0.6},  {ClutterKind::kToolbox, 0.64, 0.28},
    {ClutterKind::kBucket, 0.36, 0.36},     {ClutterKind::kCableReel, 0.5, 0.5},
    {ClutterKind::kSacks, 0.9, 0.7},        {ClutterKind::kCables, 1.2, 1.2},
    {ClutterKind::kBottle, 0.1, 0.1},
};

void clutter_footprint(ClutterKind k, double& w, double& d) {
  w = d = 0.5;
  for (const Footprint& f : kFootprints)
    if (f.kind == k) {
      w = f.w;
      d = f.d;
    }
}

}  // namespace

void clutter_on_support(RoomBuilder& b, int support, int count, SupportItems items) {
  const bool desk = items == SupportItems::kDesk;
  Rng& rng = b.rng;
  static const ClutterKind desk_kinds[] = {ClutterKind::kKeyboard, ClutterKind::kLaptop, ClutterKind::kCup,
                                           ClutterKind::kPapers,   ClutterKind::kBooks,  ClutterKind::kLamp,
                                           ClutterKind::kPhone,    ClutterKind::kCup,    ClutterKind::kPapers};
  static const ClutterKind table_kinds[] = {ClutterKind::kCup,    ClutterKind::kPapers, ClutterKind::kBooks,
                                            ClutterKind::kLaptop, ClutterKind::kCup,    ClutterKind::kPhone};
  for (int k = 0; k < count; ++k) {
    ClutterKind kind;
    if (desk && k == 0) {
      kind = ClutterKind::kMonitor;
    } else if (desk) {
      kind = desk_kinds[rng.uniform_int(9)];
    } else {
      kind = table_kinds[rng.uniform_int(6)];
    }
    double w, d;
    clutter_footprint(kind, w, d);
    const auto spot = b.support_spot(support, w, d);
    if (!spot) continue;
    Pose pose = *spot;
    if (kind != ClutterKind::kMonitor && kind != ClutterKind::kKeyboard) pose.yaw += rng.uniform(-0.4, 0.4);
    add_clutter(b, pose, kind);
  }
}

void wall_clutter_size(WallClutter kind, Rng& rng, double& width, double& height, double& z0) {
  switch (kind) {
    case WallClutter::kPicture:
      width = rng.uniform(0.3, 0.9);
      height = rng.uniform(0.3, 0.8);
      z0 = rng.uniform(1.2, 1.6);
      return;
    case WallClutter::kPoster:
      width = rng.uniform(0.21, 0.6);
      height = rng.uniform(0.3, 0.85);
      z0 = rng.uniform(1.1, 1.5);
      return;
    case WallClutter::kClock:
      width = height = rng.uniform(0.25, 0.35);
      z0 = rng.uniform(1.9, 2.2);
      return;
    case WallClutter::kAirConditioner:
      width = rng.uniform(0.8, 1.0);
      height = rng.uniform(0.25, 0.32);
      z0 = rng.uniform(2.2, 2.4);
      return;
    case WallClutter::kShelf:
      width = rng.uniform(0.6, 1.2);
      height = rng.uniform(0.2, 0.3);
      z0 = rng.uniform(1.4, 1.8);
      return;
    case WallClutter::kCupboard:
      width = rng.uniform(0.6, 1.2);
      height = rng.uniform(0.5, 0.7);
      z0 = rng.uniform(1.5, 1.7);
      return;
  }
  width = height = 0.5;
  z0 = 1.5;
}

int add_wall_clutter(RoomBuilder& b, int wall, double uc, double z0, double width, double height, WallClutter kind) {
  Rng& rng = b.rng;
  const char* names[] = {"picture", "poster", "clock", "air conditioner", "wall shelf", "wall cupboard"};
  const int obj = b.add_object(kClutter, names[static_cast<int>(kind)]);
  const Pose wp = b.wall_pose(wall, uc);
  const Material edge = plain(vary({60, 50, 40}, rng));
  switch (kind) {
    case WallClutter::kPicture: {
      const Rgb a = vary(pick(rng, object_colours()), rng, 0.15), c = vary(pick(rng, book_colours()), rng, 0.15);
      const Material face = material(a, Texture::kSpeckle, c, 14.0);
      const double th = rng.uniform(0.01, 0.03);
      b.add_box(obj, wp, {0, th / 2, z0 + height / 2}, {width / 2, th / 2, height / 2}, 0, edge, &face);
      break;
    }
    case WallClutter::kPoster: {
      const Rgb a = vary(pick(rng, book_colours()), rng, 0.15);
      const Material face = material({226, 224, 216}, Texture::kSpeckle, a, 12.0);
      b.add_box(obj, wp, {0, 0.002, z0 + height / 2}, {width / 2, 0.002, height / 2}, 0, face, &face);
      break;
    }
    case WallClutter::kClock: {
      Material face = material(vary({228, 228, 222}, rng), Texture::kFrame, {40, 40, 44}, 6.0);
      face.width = 0.02;
      b.add_box(obj, wp, {0, 0.025, z0 + height / 2}, {width / 2, 0.025, height / 2}, 0, plain({40, 40, 44}), &face);
      break;
    }
    case WallClutter::kAirConditioner: {
      const Rgb c = vary({222, 222, 216}, rng, 0.03);
      Material grille = material(c, Texture::kBlinds, c * 0.75, 5.0);
      grille.period = 0.05;
      grille.width = 0.02;
      b.add_box(obj, wp, {0, 0.11, z0 + height / 2}, {width / 2, 0.11, height / 2}, 0, plain(c), &grille);
      break;
    }
    case WallClutter::kShelf: {
      const Material wood = surface_of(vary({150, 112, 72}, rng), {120, 86, 52}, rng);
      const double depth = rng.uniform(0.2, 0.3);
      b.add_box(obj, wp, {0, depth / 2, z0 + 0.01}, {width / 2, depth / 2, 0.01}, 0, wood);
      // A few things on it.
      for (double x = -width / 2 + 0.05; x < width / 2 - 0.15; x += rng.uniform(0.12, 0.3)) {
        const double w = rng.uniform(0.06, 0.14), h = std::min(height - 0.03, rng.uniform(0.08, 0.25));
        b.add_box(obj, wp, {x + w / 2, depth / 2, z0 + 0.02 + h / 2}, {w / 2, std::min(0.09, depth / 2 - 0.01), h / 2},
                  0, plain(vary(pick(rng, book_colours()), rng, 0.1)));
      }
      break;
    }
    case WallClutter::kCupboard: {
      const Rgb c = vary(b.style.palette.bookcase, rng);
      Material front = material(c, Texture::kFrame, c * 0.7, 4.0);
      front.width = 0.015;
      b.add_box(obj, wp, {0, 0.17, z0 + height / 2}, {width / 2, 0.17, height / 2}, 0, plain(c), &front);
      break;
    }
  }
  b.occupy_wall(wall, uc - width / 2 - 0.05, uc + width / 2 + 0.05, z0 - 0.05, z0 + height + 0.05);
  return obj;
}

int add_radiator(RoomBuilder& b, int wall, double uc, double width) {
  Rng& rng = b.rng;
  const int obj = b.add_object(kClutter, "radiator");
  const Pose wp = b.wall_pose(wall, uc);
  const Rgb c = vary({214, 212, 204}, rng, 0.04);
  Material fins = material(c, Texture::kGrain, c * 0.7, 5.0);
  fins.period = 0.05;
  const double z0 = rng.uniform(0.1, 0.16), h = rng.uniform(0.4, 0.55), d = rng.uniform(0.06, 0.1);
  b.add_box(obj, wp, {0, d / 2, z0 + h / 2}, {width / 2, d / 2, h / 2}, 0, plain(c), &fins);
  b.occupy_wall(wall, uc - width / 2, uc + width / 2, 0, z0 + h + 0.05);
  return obj;
}

int scatter_floor_clutter(RoomBuilder& b, int count, const std::vector<ClutterKind>& kinds, double by_wall) {
  Rng& rng = b.rng;
  int placed = 0;
  for (int k = 0; k < count && !kinds.empty(); ++k) {
    const ClutterKind kind = kinds[static_cast<size_t>(rng.uniform_int(static_cast<int64_t>(kinds.size())))];
    double w, d;
    clutter_footprint(kind, w, d);
    std::optional<Pose> pose;
    const bool wall = rng.bernoulli(by_wall);
    if (wall) {
      pose = b.wall_spot(w, d, 0, 0.6, 0.0);
      if (pose) pose->origin = pose->origin + pose->axis_y() * rng.uniform(0.0, 0.05);
    }
    if (!pose && by_wall < 1.0) pose = b.floor_spot(w, d, 0.1, Yaw::kAny, 20);
    if (!pose) continue;
    add_clutter(b, *pose, kind);
    ++placed;
  }
  return placed;
}

int add_site_clutter(RoomBuilder& b, double amount) {
  static const std::vector<ClutterKind> floor_kinds = {ClutterKind::kStepLadder, ClutterKind::kToolbox,
                                                       ClutterKind::kBucket,     ClutterKind::kCableReel,
                                                       ClutterKind::kSacks,      ClutterKind::kCables};
  Rng& rng = b.rng;
  const int on_floor = static_cast<int>(std::lround(amount * rng.uniform(0.0, 4.0)));
  int placed = scatter_floor_clutter(b, on_floor, floor_kinds, 0.5);
  // A bottle or two on the room's tables and shelves.
  const int bottles = static_cast<int>(std::lround(amount * rng.uniform(0.0, 2.0)));
  for (int k = 0; k < bottles && !b.supports.empty(); ++k) {
    const int s = static_cast<int>(rng.uniform_int(static_cast<int64_t>(b.supports.size())));
    if (const auto pose = b.support_spot(s, 0.1, 0.1)) {
      add_clutter(b, *pose, ClutterKind::kBottle);
      ++placed;
    }
  }
  return placed;
}

}  // namespace pointmaml::synth
