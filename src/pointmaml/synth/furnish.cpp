// Room layouts per S3DIS room type: where doors, windows, structure and furniture go.
#include "pointmaml/synth/furnish.h"

#include <algorithm>
#include <cmath>

#include "pointmaml/synth/clutter.h"
#include "pointmaml/synth/furniture.h"
#include "pointmaml/synth/materials.h"

namespace pointmaml::synth {
namespace {

int scaled_count(double mean, double scale, Rng& rng) {
  const double m = std::max(0.0, mean * scale);
  int n = static_cast<int>(m);
  if (rng.uniform() < m - n) ++n;
  return n;
}

int long_wall(const RoomBuilder& b) { return b.W >= b.D ? 0 : 1; }  // walls 0/2 run along x

// A door on wall w at a free random position; false when none fits.
bool place_door(RoomBuilder& b, int w, double width, int tries = 20) {
  const double len = b.wall(w).length;
  const double height = b.rng.uniform(2.03, 2.15);
  if (len < width + 0.5 || b.H < height + 0.3) return false;
  for (int k = 0; k < tries; ++k) {
    const double u = b.rng.uniform(width / 2 + 0.2, len - width / 2 - 0.2);
    if (!b.wall_free(w, u - width / 2 - 0.15, u + width / 2 + 0.15, 0, height + 0.15)) continue;
    add_door(b, w, u, width, height);
    return true;
  }
  return false;
}

double door_width(Rng& rng, double double_rate) {
  return rng.bernoulli(double_rate) ? rng.uniform(1.5, 1.8) : rng.uniform(0.85, 1.0);
}

// Windows along wall w: 1..3 evenly spread, or one wide ribbon; `low` lets them reach lower.
int place_windows(RoomBuilder& b, int w, bool low = false) {
  Rng& rng = b.rng;
  const double len = b.wall(w).length;
  if (len < 1.4) return 0;
  const double z0 = low ? rng.uniform(0.3, 0.8) : rng.uniform(0.6, 0.95);
  const double z1 = std::min(b.H - 0.3, rng.uniform(2.1, 2.5));
  if (z1 - z0 < 0.6) return 0;
  const int n = rng.bernoulli(0.2)
                    ? 1
                    : static_cast<int>(std::clamp<int64_t>(rng.uniform_int(2, 3), 1,
                                                           std::max<int64_t>(1, static_cast<int64_t>(len / 1.6))));
  const double seg = len / n;
  int placed = 0;
  for (int i = 0; i < n; ++i) {
    const double width =
        n == 1 && rng.bernoulli(0.5) ? len * rng.uniform(0.55, 0.85) : std::min(seg - 0.4, rng.uniform(1.2, 2.4));
    if (width < 0.6) continue;
    const double u = (i + 0.5) * seg + rng.uniform(-0.1, 0.1) * (seg - width);
    if (!b.wall_free(w, u - width / 2 - 0.16, u + width / 2 + 0.16, z0 - 0.15, z1 + 0.16)) continue;
    add_window(b, w, u, width, z0, z1);
    ++placed;
    if (rng.bernoulli(0.4) && b.wall_free(w, u - width / 2, u + width / 2, 0.05, z0 - 0.15))
      add_radiator(b, w, u, std::min(width, rng.uniform(0.8, 1.6)));
  }
  return placed;
}

bool place_board(RoomBuilder& b, int only_wall, double width, BoardKind kind, int tries = 30) {
  Rng& rng = b.rng;
  for (int k = 0; k < tries; ++k) {
    const int w = only_wall >= 0 ? only_wall : static_cast<int>(rng.uniform_int(4));
    const double len = b.wall(w).length;
    const double bw = std::min(width, len - 0.6);
    if (bw < 0.6) continue;
    const double z0 = rng.uniform(0.8, 1.0), h = std::min(rng.uniform(0.9, 1.25), b.H - z0 - 0.4);
    if (h < 0.5) continue;
    const double u = rng.uniform(bw / 2 + 0.3, len - bw / 2 - 0.3);
    if (!b.wall_free(w, u - bw / 2 - 0.05, u + bw / 2 + 0.05, z0 - 0.1, z0 + h + 0.05)) continue;
    add_board(b, w, u, bw, z0, h, kind);
    return true;
  }
  return false;
}

// A wall item (picture, poster, clock, air conditioner, shelf, cupboard) on a free stretch of wall.
bool place_wall_clutter(RoomBuilder& b) {
  Rng& rng = b.rng;
  const double roll = rng.uniform();
  const WallClutter kind = roll < 0.35  ? WallClutter::kPicture
                           : roll < 0.6 ? WallClutter::kPoster
                           : roll < 0.7 ? WallClutter::kClock
                           : roll < 0.8 ? WallClutter::kAirConditioner
                           : roll < 0.9 ? WallClutter::kShelf
                                        : WallClutter::kCupboard;
  for (int k = 0; k < 15; ++k) {
    double width, height, z0;
    wall_clutter_size(kind, rng, width, height, z0);
    const int w = static_cast<int>(rng.uniform_int(4));
    const double len = b.wall(w).length;
    if (len < width + 0.6 || z0 + height > b.H - 0.1) continue;
    const double u = rng.uniform(width / 2 + 0.3, len - width / 2 - 0.3);
    if (!b.wall_free(w, u - width / 2 - 0.05, u + width / 2 + 0.05, z0 - 0.05, z0 + height + 0.05)) continue;
    add_wall_clutter(b, w, u, z0, width, height, kind);
    return true;
  }
  return false;
}

// A pipe running floor to ceiling in a corner.
bool place_pipe(RoomBuilder& b) {
  Rng& rng = b.rng;
  const int corner = static_cast<int>(rng.uniform_int(4));
  const double off = rng.uniform(0.08, 0.2);
  const double x = (corner & 1) ? b.W - off : off, y = (corner & 2) ? b.D - off : off;
  const Rect2 fp{x - 0.08, y - 0.08, x + 0.08, y + 0.08};
  if (!b.floor_free(fp)) return false;
  b.occupy_floor(fp);
  add_clutter(b, Pose{{x, y, 0}, 0}, ClutterKind::kPipe);
  return true;
}

bool place_beams(RoomBuilder& b, bool force) {
  Rng& rng = b.rng;
  const double max_depth = std::min(0.55, b.H - 2.45);
  if (max_depth < 0.18) return false;
  // Beams cross the short span, every few metres.
  const int axis = b.W <= b.D ? 0 : 1;
  const double span = axis == 0 ? b.D : b.W;
  const double pitch = rng.uniform(2.6, 4.2);
  const int n = std::max(force ? 1 : 0, static_cast<int>(span / pitch));
  const double width = rng.uniform(0.25, 0.45), depth = rng.uniform(0.18, max_depth);
  for (int i = 0; i < n; ++i) {
    const double pos = std::clamp((i + 0.5) * span / n + rng.uniform(-0.2, 0.2), width, span - width);
    add_beam(b, axis, pos, width, depth);
  }
  return n > 0;
}

bool place_wall_column(RoomBuilder& b) {
  Rng& rng = b.rng;
  const double w = rng.uniform(0.3, 0.55), d = rng.uniform(0.2, 0.45);
  // Corner columns half the time.
  if (rng.bernoulli(0.4)) {
    const int corner = static_cast<int>(rng.uniform_int(4));
    const double x = (corner & 1) ? b.W - w / 2 : w / 2, y = (corner & 2) ? b.D - d / 2 : d / 2;
    const Pose p{{x, y, 0}, 0};
    const Rect2 fp = footprint(p, w, d);
    const int wx = (corner & 1) ? 1 : 3, wy = (corner & 2) ? 2 : 0;
    const double ux0 = y - d / 2, uy0 = x - w / 2;
    if (b.floor_free(fp.grown(-0.001)) && b.wall_free(wx, ux0, ux0 + d, 0, b.H) &&
        b.wall_free(wy, uy0, uy0 + w, 0, b.H)) {
      b.occupy_floor(fp);
      b.occupy_wall(wx, ux0, ux0 + d, 0, b.H);
      b.occupy_wall(wy, uy0, uy0 + w, 0, b.H);
      add_column(b, p, w, d, ColumnShape::kBox);
      return true;
    }
  }
  const auto p = b.wall_spot(w, d, 0, b.H, 0.3);
  if (!p) return false;
  add_column(b, *p, w, d, ColumnShape::kBox);
  return true;
}

bool place_free_column(RoomBuilder& b) {
  Rng& rng = b.rng;
  const bool round = rng.bernoulli(0.4);
  const double w = rng.uniform(0.35, 0.6), d = round ? w : rng.uniform(0.35, 0.6);
  const auto p = b.floor_spot(w + 0.6, d + 0.6, 0.8, Yaw::kRightAngles);
  if (!p) return false;
  add_column(b, *p, w, d, round ? ColumnShape::kRound : ColumnShape::kBox);
  return true;
}

bool place_bookcase(RoomBuilder& b, bool closed_ok, bool tall = false) {
  Rng& rng = b.rng;
  const double fs = b.style.furniture_scale;
  const bool closed = closed_ok && rng.bernoulli(0.35);
  const double w = rng.uniform(0.8, 1.2) * fs, d = rng.uniform(0.3, 0.42);
  double h = tall || !closed ? rng.uniform(1.6, 2.15) : rng.uniform(0.72, 1.3);
  h = std::min(h, b.H - 0.4);
  const auto p = b.wall_spot(w, d, 0, h + 0.05, 0.7, -1, 60);
  if (!p) return false;
  add_bookcase(b, *p, w, d, h, closed ? ShelfKind::kCabinet : ShelfKind::kOpenShelves);
  // Boxes and binders on top of tall shelves.
  if (!closed && h < b.H - 0.6 && rng.bernoulli(0.5 * b.style.clutter)) {
    b.supports.push_back({p->compose({{0, 0, h}, 0}), w - 0.04, d - 0.04, {}, 0});
    const auto top = b.support_spot(static_cast<int>(b.supports.size()) - 1, std::min(0.6, w - 0.1), d - 0.08);
    if (top) add_clutter(b, *top, ClutterKind::kBox);
  }
  if (closed && h < 1.5 && rng.bernoulli(0.6 * b.style.clutter))
    clutter_on_support(b, static_cast<int>(b.supports.size()) - 1, 1 + static_cast<int>(rng.uniform_int(2)),
                       SupportItems::kGeneral);
  return true;
}

bool place_sofa(RoomBuilder& b, double width) {
  const auto p = b.wall_spot(width, 0.9 * b.style.furniture_scale, 0, 0.9, 0.6);
  if (!p) return false;
  add_sofa(b, *p, width);
  return true;
}

// A desk against a wall with its chair and desk clutter.
bool place_desk(RoomBuilder& b) {
  Rng& rng = b.rng;
  const double fs = b.style.furniture_scale;
  const double w = rng.uniform(1.2, 1.8) * fs, d = rng.uniform(0.6, 0.8) * fs;
  const double h = b.style.table_height + rng.uniform(-0.02, 0.02);
  const auto p = b.wall_spot(w, d, 0, h + 0.05, 1.0);
  if (!p) return false;
  add_table(b, *p, w, d, h, rng.bernoulli(0.6) ? TableKind::kDesk : TableKind::kLegs);
  const int support = static_cast<int>(b.supports.size()) - 1;
  // The chair faces the desk; sometimes pulled back or turned away.
  const double back = rng.uniform(0.05, 0.45);
  const Pose cp = p->compose({{rng.uniform(-w / 4, w / 4), d / 2 + back, 0}, kPi + rng.uniform(-0.5, 0.5)});
  add_chair(b, cp, rng.bernoulli(0.8) ? ChairKind::kOffice : ChairKind::kFourLeg);
  const double pedestal = b.supports[static_cast<size_t>(support)].pedestal;
  clutter_on_support(b, support, scaled_count(rng.uniform(4.0, 8.0), b.style.clutter, rng), SupportItems::kDesk);
  if (rng.bernoulli(0.65)) {
    // The computer stands under the desk, on the side without drawers.
    const double side = pedestal != 0 ? -pedestal : (rng.bernoulli(0.5) ? 1.0 : -1.0);
    add_clutter(b, p->compose({{side * (w / 2 - 0.17), rng.uniform(-0.05, 0.05), 0}, 0}), ClutterKind::kPcTower);
  }
  if (rng.bernoulli(0.25 * b.style.clutter)) {
    const Rect2 r = footprint(p->compose({{-w / 2 - 0.25, d / 2 + 0.1, 0}, 0}), 0.4, 0.4);
    if (b.floor_free(r, Clearance::kIgnore)) {
      b.occupy_floor(r);
      add_clutter(b, p->compose({{-w / 2 - 0.25, d / 2 + 0.1, 0}, rng.uniform(-0.5, 0.5)}), ClutterKind::kBag);
    }
  }
  return true;
}

bool place_table_with_chairs(RoomBuilder& b, double w, double d, TableKind kind, ChairKind chairs, double margin) {
  Rng& rng = b.rng;
  const double h = b.style.table_height + rng.uniform(-0.02, 0.02);
  const auto p = b.floor_spot(w, d, margin, Yaw::kRightAngles);
  if (!p) return false;
  add_table(b, *p, w, d, h, kind);
  const int support = static_cast<int>(b.supports.size()) - 1;
  add_chairs_around(b, *p, w, d, chairs,
                    kind == TableKind::kRound || rng.bernoulli(0.4) ? TableSides::kAllSides : TableSides::kLongSides,
                    rng.uniform(0.6, 1.0));
  clutter_on_support(b, support, scaled_count(rng.uniform(1.0, 3.0) * w, b.style.clutter, rng), SupportItems::kGeneral);
  return true;
}

const std::vector<ClutterKind> kOfficeFloor = {ClutterKind::kBin,       ClutterKind::kBin,   ClutterKind::kBox,
                                               ClutterKind::kBoxStack,  ClutterKind::kPlant, ClutterKind::kPrinter,
                                               ClutterKind::kCoatRack,  ClutterKind::kBag,   ClutterKind::kBoxStack,
                                               ClutterKind::kEquipment, ClutterKind::kCart,  ClutterKind::kFan};
const std::vector<ClutterKind> kHallFloor = {ClutterKind::kBin,   ClutterKind::kExtinguisher,
                                             ClutterKind::kPlant, ClutterKind::kWaterCooler,
                                             ClutterKind::kBox,   ClutterKind::kBoxStack};
const std::vector<ClutterKind> kStorageFloor = {ClutterKind::kBox,  ClutterKind::kBoxStack, ClutterKind::kBoxStack,
                                                ClutterKind::kBin,  ClutterKind::kPrinter,  ClutterKind::kEquipment,
                                                ClutterKind::kCart, ClutterKind::kEquipment};

// Doors first (they need free wall), then an exterior wall with windows.
void shell_openings(RoomBuilder& b, int doors, double double_rate, double window_p) {
  Rng& rng = b.rng;
  const int window_wall = static_cast<int>(rng.uniform_int(4));
  const bool windows = rng.bernoulli(window_p);
  for (int k = 0; k < doors; ++k) {
    for (int t = 0; t < 6; ++t) {
      int w = static_cast<int>(rng.uniform_int(4));
      if (windows && w == window_wall) w = (w + 2) % 4;
      if (place_door(b, w, door_width(rng, double_rate))) break;
    }
  }
  if (windows) place_windows(b, window_wall);
}

void structure(RoomBuilder& b, double beam_scale = 1.0, double column_scale = 1.0) {
  Rng& rng = b.rng;
  if (rng.bernoulli(std::min(1.0, b.style.beam_rate * beam_scale))) place_beams(b, false);
  if (rng.bernoulli(std::min(1.0, b.style.column_rate * column_scale))) {
    const int n = 1 + static_cast<int>(rng.uniform_int(3));
    for (int k = 0; k < n; ++k) place_wall_column(b);
  }
}

void walls_dressing(RoomBuilder& b, double items) {
  const int n = scaled_count(items, b.style.clutter, b.rng);
  for (int k = 0; k < n; ++k) place_wall_clutter(b);
  if (b.rng.bernoulli(0.25 * b.style.clutter)) place_pipe(b);
}

// --- room types ----------------------------------------------------------------------------
void office(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  shell_openings(b, rng.bernoulli(0.4) ? 2 : 1, 0.05, s.window_rate);
  structure(b);
  const int desks = std::clamp(static_cast<int>(std::lround(b.W * b.D / 7.0 + rng.uniform(-0.6, 0.6))), 1, 5);
  for (int k = 0; k < desks; ++k) place_desk(b);
  if (rng.bernoulli(s.bookcase_rate)) {
    const int n = 2 + static_cast<int>(rng.uniform_int(4));
    for (int k = 0; k < n; ++k) place_bookcase(b, true);
  }
  if (rng.bernoulli(s.board_rate))
    place_board(b, -1, rng.uniform(1.2, 2.4), rng.bernoulli(0.8) ? BoardKind::kWhiteboard : BoardKind::kCorkboard);
  if (rng.bernoulli(s.sofa_rate)) place_sofa(b, rng.uniform(1.5, 2.1));
  if (b.W * b.D > 18 && rng.bernoulli(0.35))
    place_table_with_chairs(b, rng.uniform(0.8, 1.1), 0, TableKind::kRound, ChairKind::kFourLeg, 0.6);
  const int visitors = rng.bernoulli(0.85) ? static_cast<int>(rng.uniform_int(1, 4)) : 0;
  for (int k = 0; k < visitors; ++k) {
    const auto p = b.floor_spot(0.55, 0.55, 0.4, Yaw::kAny);
    if (p) add_chair(b, *p, ChairKind::kFourLeg);
  }
  scatter_floor_clutter(b, scaled_count(rng.uniform(8.0, 14.0), s.clutter, rng), kOfficeFloor);
  walls_dressing(b, rng.uniform(3.0, 7.0));
}

void conference_room(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  shell_openings(b, rng.bernoulli(0.4) ? 2 : 1, 0.2, s.window_rate);
  structure(b);
  const bool along_x = b.W >= b.D;
  const double L = along_x ? b.W : b.D, S = along_x ? b.D : b.W;
  const double tw = std::clamp(L - rng.uniform(2.4, 3.4), 1.6, 5.5),
               td = std::clamp(rng.uniform(1.0, 1.45) * s.furniture_scale, 0.9, S - 2.2);
  const Pose tp{{b.W / 2 + rng.uniform(-0.2, 0.2), b.D / 2 + rng.uniform(-0.2, 0.2), 0}, along_x ? 0.0 : kPi / 2};
  const Rect2 fp = footprint(tp, tw, td);
  if (td > 0.7 && b.floor_free(fp)) {
    add_table(b, tp, tw, td, s.table_height + rng.uniform(-0.01, 0.02), TableKind::kLegs);
    b.occupy_floor(fp);
    add_chairs_around(b, tp, tw, td, rng.bernoulli(0.7) ? ChairKind::kOffice : ChairKind::kFourLeg,
                      rng.bernoulli(0.7) ? TableSides::kAllSides : TableSides::kLongSides, rng.uniform(0.9, 1.0));
    clutter_on_support(b, static_cast<int>(b.supports.size()) - 1, scaled_count(tw * 1.5, s.clutter, rng),
                       SupportItems::kGeneral);
  }
  // Boards on the end walls.
  const int end_wall = along_x ? (rng.bernoulli(0.5) ? 1 : 3) : (rng.bernoulli(0.5) ? 0 : 2);
  place_board(b, end_wall, rng.uniform(1.6, 3.0),
              rng.bernoulli(0.85) ? BoardKind::kWhiteboard : BoardKind::kBlackboard);
  if (rng.bernoulli(s.board_rate)) place_board(b, -1, rng.uniform(1.2, 2.4), BoardKind::kWhiteboard);
  const int shelves = static_cast<int>(rng.uniform_int(1, 3));
  for (int k = 0; k < shelves; ++k) place_bookcase(b, true);
  if (rng.bernoulli(s.sofa_rate * 1.5)) place_sofa(b, rng.uniform(1.6, 2.2));
  const int extra = static_cast<int>(rng.uniform_int(1, 4));
  for (int k = 0; k < extra; ++k) {
    const auto p = b.wall_spot(0.55, 0.55, 0, 0.9, 0.0);
    if (p) add_chair(b, p->compose({{0, 0.02, 0}, rng.uniform(-0.3, 0.3)}), ChairKind::kFourLeg);
  }
  scatter_floor_clutter(b, scaled_count(rng.uniform(6.0, 10.0), s.clutter, rng), kOfficeFloor);
  walls_dressing(b, rng.uniform(3.0, 6.0));
}

void hallway(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  const int lw = long_wall(b);  // 0: long walls are 0 and 2; 1: 1 and 3
  const double L = lw == 0 ? b.W : b.D;
  for (int side = 0; side < 2; ++side) {
    const int w = lw + 2 * side;
    const double pitch = rng.uniform(2.8, 5.0);
    for (double u = rng.uniform(0.8, 2.5); u < L - 1.0; u += pitch * rng.uniform(0.7, 1.3)) {
      if (!rng.bernoulli(0.85)) continue;
      const double width = door_width(rng, 0.1);
      const double height = rng.uniform(2.03, 2.15);
      if (u - width / 2 < 0.2 || u + width / 2 > L - 0.2) continue;
      if (b.wall_free(w, u - width / 2 - 0.15, u + width / 2 + 0.15, 0, height + 0.15))
        add_door(b, w, u, width, height);
    }
  }
  for (int end = 0; end < 2; ++end) {
    const int w = (lw + 1 + 2 * end) % 4;
    const double roll = rng.uniform();
    if (roll < 0.45) {
      place_door(b, w, door_width(rng, 0.5));
    } else if (roll < 0.45 + 0.5 * s.window_rate) {
      place_windows(b, w);
    }
  }
  if (rng.bernoulli(std::min(1.0, s.beam_rate * 1.2))) place_beams(b, false);
  if (rng.bernoulli(s.column_rate)) {
    // Pilasters in pairs at regular intervals along both long walls.
    const double pitch = rng.uniform(3.5, 6.0), cw = rng.uniform(0.3, 0.5), cd = rng.uniform(0.15, 0.3);
    for (double u = pitch / 2; u < L - cw; u += pitch)
      for (int side = 0; side < 2; ++side) {
        const int w = lw + 2 * side;
        if (!b.wall_free(w, u - cw / 2, u + cw / 2, 0, b.H)) continue;
        Pose p = b.wall_pose(w, u);
        p.origin = p.origin + b.wall(w).inward * (cd / 2);
        b.occupy_wall(w, u - cw / 2, u + cw / 2, 0, b.H);
        b.occupy_floor(footprint(p, cw, cd));
        add_column(b, p, cw, cd, ColumnShape::kBox);
      }
  }
  if (rng.bernoulli(s.board_rate)) {
    const int n = 1 + static_cast<int>(rng.uniform_int(2));
    for (int k = 0; k < n; ++k)
      place_board(b, lw + 2 * static_cast<int>(rng.uniform_int(2)), rng.uniform(0.9, 1.8),
                  rng.bernoulli(0.5) ? BoardKind::kCorkboard : BoardKind::kWhiteboard);
  }
  if (rng.bernoulli(0.25)) {
    const auto p = b.wall_spot(0.55, 0.55, 0, 0.9, 0.0);
    if (p) add_chair(b, *p, ChairKind::kFourLeg);
  }
  if (rng.bernoulli(0.15)) place_bookcase(b, true);
  if (rng.bernoulli(0.5)) place_bookcase(b, true);
  scatter_floor_clutter(b, scaled_count(L / 3.0 + rng.uniform(0, 2.0), s.clutter, rng), kHallFloor, 1.0);
  walls_dressing(b, L / 3.0);
}

void lobby(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  const int doors = static_cast<int>(rng.uniform_int(2, 4));
  for (int k = 0; k < doors; ++k) place_door(b, static_cast<int>(rng.uniform_int(4)), door_width(rng, 0.4));
  const int ww = static_cast<int>(rng.uniform_int(4));
  place_windows(b, ww, true);
  if (rng.bernoulli(0.4)) place_windows(b, (ww + 1) % 4, true);
  if (rng.bernoulli(s.beam_rate)) place_beams(b, false);
  const int columns = static_cast<int>(rng.uniform_int(1, 4));
  for (int k = 0; k < columns; ++k) place_free_column(b);
  const int sofas = static_cast<int>(rng.uniform_int(2, 4));
  for (int k = 0; k < sofas; ++k) place_sofa(b, rng.uniform(1.4, 2.4));
  place_table_with_chairs(b, rng.uniform(0.8, 1.2), rng.uniform(0.5, 0.8), TableKind::kLegs, ChairKind::kFourLeg, 1.0);
  const auto desk = b.floor_spot(2.4, 1.6, 1.0, Yaw::kRightAngles);
  if (desk) {
    add_table(b, *desk, rng.uniform(1.8, 2.4), 0.7, 1.0, TableKind::kCounter);
    add_chair(b, desk->compose({{0, -0.7, 0}, rng.uniform(-0.4, 0.4)}), ChairKind::kOffice);
    clutter_on_support(b, static_cast<int>(b.supports.size()) - 1, scaled_count(2.0, s.clutter, rng),
                       SupportItems::kDesk);
  }
  if (rng.bernoulli(0.6)) place_bookcase(b, true);
  if (rng.bernoulli(s.board_rate)) place_board(b, -1, rng.uniform(1.0, 2.0), BoardKind::kCorkboard);
  scatter_floor_clutter(b, scaled_count(rng.uniform(5.0, 9.0), s.clutter, rng), kHallFloor);
  walls_dressing(b, rng.uniform(2.0, 5.0));
}

void lounge(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  shell_openings(b, rng.bernoulli(0.3) ? 2 : 1, 0.1, std::min(1.0, s.window_rate + 0.2));
  structure(b);
  const int sofas = static_cast<int>(rng.uniform_int(2, 3));
  for (int k = 0; k < sofas; ++k) place_sofa(b, rng.uniform(1.5, 2.3));
  if (rng.bernoulli(0.6)) place_sofa(b, rng.uniform(0.85, 1.0));  // an armchair
  place_table_with_chairs(b, rng.uniform(0.9, 1.3), rng.uniform(0.5, 0.7), TableKind::kLegs, ChairKind::kFourLeg, 0.9);
  if (rng.bernoulli(0.6))
    place_table_with_chairs(b, rng.uniform(0.8, 1.0), 0, TableKind::kRound, ChairKind::kFourLeg, 0.7);
  const int shelves = static_cast<int>(rng.uniform_int(1, 2));
  for (int k = 0; k < shelves; ++k) place_bookcase(b, true);
  if (rng.bernoulli(s.board_rate * 0.6)) place_board(b, -1, rng.uniform(1.0, 1.8), BoardKind::kCorkboard);
  scatter_floor_clutter(b, scaled_count(rng.uniform(4.0, 7.0), s.clutter, rng),
                        {ClutterKind::kPlant, ClutterKind::kBin, ClutterKind::kWaterCooler, ClutterKind::kCoatRack,
                         ClutterKind::kBoxStack});
  walls_dressing(b, rng.uniform(2.0, 5.0));
}

void storage(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  shell_openings(b, 1, 0.2, s.window_rate * 0.3);
  structure(b, 0.7, 0.7);
  const int shelves = static_cast<int>(rng.uniform_int(2, 5));
  for (int k = 0; k < shelves; ++k) place_bookcase(b, rng.bernoulli(0.3), true);
  if (rng.bernoulli(0.35)) {
    const auto p = b.wall_spot(1.4, 0.7, 0, s.table_height + 0.05, 0.6);
    if (p) {
      add_table(b, *p, 1.4, 0.7, s.table_height, TableKind::kLegs);
      clutter_on_support(b, static_cast<int>(b.supports.size()) - 1, scaled_count(3.0, s.clutter, rng),
                         SupportItems::kGeneral);
    }
  }
  scatter_floor_clutter(b, scaled_count(rng.uniform(10.0, 18.0), s.clutter, rng), kStorageFloor);
  walls_dressing(b, rng.uniform(0.5, 2.0));
}

void wc(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  place_door(b, static_cast<int>(rng.uniform_int(4)), rng.uniform(0.85, 0.95));
  if (rng.bernoulli(0.4)) {
    const int w = static_cast<int>(rng.uniform_int(4));
    const double len = b.wall(w).length, u = len / 2, width = std::min(1.2, len - 0.8);
    const double z0 = rng.uniform(1.5, 1.8), z1 = std::min(b.H - 0.3, z0 + 0.6);
    if (width > 0.5 && z1 - z0 > 0.3 &&
        b.wall_free(w, u - width / 2 - 0.16, u + width / 2 + 0.16, z0 - 0.15, z1 + 0.16))
      add_window(b, w, u, width, z0, z1);
  }
  // Toilets along one wall, separated by partitions.
  const int tw = static_cast<int>(rng.uniform_int(4));
  const int toilets = std::max(1, static_cast<int>((b.wall(tw).length - 0.4) / 0.95));
  const double pitch = b.wall(tw).length / toilets;
  for (int k = 0; k < std::min(toilets, 3); ++k) {
    const double u = (k + 0.5) * pitch;
    if (!b.wall_free(tw, u - 0.25, u + 0.25, 0, 0.85)) continue;
    Pose p = b.wall_pose(tw, u);
    p.origin = p.origin + b.wall(tw).inward * 0.36;
    const Rect2 fp = footprint(p, 0.42, 0.72);
    if (!b.floor_free(fp.grown(-0.001))) continue;
    b.occupy_floor(fp);
    b.occupy_wall(tw, u - 0.25, u + 0.25, 0, 0.85);
    add_clutter(b, p, ClutterKind::kToilet);
    if (k + 1 < toilets && u + pitch / 2 < b.wall(tw).length - 0.1) {
      // A partition between stalls, perpendicular to the wall.
      const int obj = b.add_object(kClutter, "partition");
      Pose pp = b.wall_pose(tw, u + pitch / 2);
      const Material m = material(vary({170, 168, 160}, rng), Texture::kPlain, {}, 5.0);
      b.add_box(obj, pp, {0, 0.75, 1.05}, {0.015, 0.75, 0.9}, 0, m);
      b.occupy_wall(tw, u + pitch / 2 - 0.05, u + pitch / 2 + 0.05, 0, 2.0);
      pp.origin = pp.origin + b.wall(tw).inward * 0.75;
      b.occupy_floor(footprint(pp, 0.05, 1.5));
    }
  }
  // Sinks with a mirror on the opposite wall.
  const int sw = (tw + 2) % 4;
  const int sinks = std::clamp(static_cast<int>(b.wall(sw).length / 1.2), 1, 3);
  for (int k = 0; k < sinks; ++k) {
    const double u = (k + 0.5) * b.wall(sw).length / sinks;
    if (!b.wall_free(sw, u - 0.35, u + 0.35, 0.6, 1.9)) continue;
    const Pose p = b.wall_pose(sw, u);
    const int sink = b.add_object(kClutter, "sink");
    b.add_box(sink, p, {0, 0.22, 0.8}, {0.28, 0.22, 0.08}, 0,
              material(vary({224, 224, 220}, rng), Texture::kPlain, {}, 5.0));
    const int mirror = b.add_object(kClutter, "mirror");
    b.add_box(mirror, p, {0, 0.005, 1.45}, {0.3, 0.005, 0.4}, 0,
              material(vary({150, 160, 170}, rng), Texture::kSpeckle, {90, 96, 104}, 16.0));
    b.occupy_wall(sw, u - 0.35, u + 0.35, 0.6, 1.9);
  }
  scatter_floor_clutter(b, scaled_count(1.5, s.clutter, rng), {ClutterKind::kBin});
}

void pantry(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  shell_openings(b, 1, 0.0, s.window_rate * 0.6);
  const double cw = std::min(rng.uniform(1.8, 3.0), std::max(b.W, b.D) - 1.2);
  const auto p = b.wall_spot(cw, 0.62, 0, 2.3, 0.8, long_wall(b) + 2 * static_cast<int>(rng.uniform_int(2)));
  if (p) {
    add_table(b, *p, cw, 0.62, rng.uniform(0.88, 0.92), TableKind::kCounter);
    const int support = static_cast<int>(b.supports.size()) - 1;
    const auto mw = b.support_spot(support, 0.5, 0.36);
    if (mw) add_clutter(b, *mw, ClutterKind::kMicrowave);
    clutter_on_support(b, support, scaled_count(3.0, s.clutter, rng), SupportItems::kGeneral);
    // Wall cupboards above the counter.
    const int obj = b.add_object(kClutter, "wall cupboard");
    const Rgb c = vary(s.palette.bookcase, rng);
    Material front = material(c, Texture::kFrame, c * 0.7, 4.0);
    front.width = 0.015;
    b.add_box(obj, *p, {0, -0.31 + 0.17, 1.85}, {cw / 2 - 0.05, 0.17, 0.35}, 0, material(c, Texture::kPlain, {}, 4.0),
              &front);
  }
  const auto f = b.wall_spot(0.7, 0.7, 0, 1.8, 0.6);
  if (f) add_clutter(b, *f, ClutterKind::kFridge);
  if (rng.bernoulli(0.7))
    place_table_with_chairs(b, rng.uniform(0.8, 1.2), rng.uniform(0.7, 0.9), TableKind::kLegs, ChairKind::kFourLeg,
                            0.5);
  scatter_floor_clutter(b, scaled_count(rng.uniform(3.0, 5.0), s.clutter, rng),
                        {ClutterKind::kBin, ClutterKind::kWaterCooler, ClutterKind::kBox, ClutterKind::kCart});
}

void copy_room(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  shell_openings(b, 1, 0.1, s.window_rate * 0.5);
  structure(b, 0.8, 0.8);
  const int copiers = static_cast<int>(rng.uniform_int(1, 2));
  for (int k = 0; k < copiers; ++k) {
    const auto p = b.wall_spot(0.95, 0.62, 0, 1.1, 0.8);
    if (p) add_clutter(b, *p, ClutterKind::kCopier);
  }
  const auto t = b.wall_spot(1.4, 0.7, 0, s.table_height + 0.05, 0.8);
  if (t) {
    add_table(b, *t, 1.4, 0.7, s.table_height, TableKind::kLegs);
    clutter_on_support(b, static_cast<int>(b.supports.size()) - 1, scaled_count(3.0, s.clutter, rng),
                       SupportItems::kGeneral);
  }
  const int shelves = static_cast<int>(rng.uniform_int(1, 2));
  for (int k = 0; k < shelves; ++k) place_bookcase(b, true);
  if (rng.bernoulli(s.board_rate * 0.5)) place_board(b, -1, rng.uniform(0.9, 1.5), BoardKind::kCorkboard);
  scatter_floor_clutter(b, scaled_count(rng.uniform(4.0, 7.0), s.clutter, rng), kStorageFloor);
}

void openspace(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  shell_openings(b, 2, 0.3, std::min(1.0, s.window_rate + 0.2));
  structure(b, 1.0, 0.5);
  const int columns = static_cast<int>(rng.uniform_int(1, 3));
  for (int k = 0; k < columns; ++k) place_free_column(b);
  // Islands of four desks, two facing two.
  const int islands = std::clamp(static_cast<int>(b.W * b.D / 35.0), 1, 4);
  const double fs = s.furniture_scale;
  for (int k = 0; k < islands; ++k) {
    const double dw = rng.uniform(1.2, 1.6) * fs, dd = rng.uniform(0.7, 0.8) * fs;
    const auto p = b.floor_spot(2 * dw, 2 * dd + 1.4, 0.6, Yaw::kRightAngles);
    if (!p) continue;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        const double side = j == 0 ? -1.0 : 1.0;
        const Pose dp = p->compose({{(i - 0.5) * dw, side * dd / 2, 0}, side > 0 ? 0.0 : kPi});
        add_table(b, dp, dw - 0.01, dd - 0.01, s.table_height, TableKind::kDesk);
        const int support = static_cast<int>(b.supports.size()) - 1;
        if (rng.bernoulli(0.85))
          add_chair(
              b,
              dp.compose({{rng.uniform(-0.2, 0.2), dd / 2 + rng.uniform(0.1, 0.4), 0}, kPi + rng.uniform(-0.6, 0.6)}),
              ChairKind::kOffice);
        clutter_on_support(b, support, scaled_count(rng.uniform(2.0, 4.0), s.clutter, rng), SupportItems::kDesk);
      }
  }
  const int shelves = static_cast<int>(rng.uniform_int(1, 3));
  for (int k = 0; k < shelves; ++k) place_bookcase(b, true);
  if (rng.bernoulli(s.board_rate)) place_board(b, -1, rng.uniform(1.5, 2.4), BoardKind::kWhiteboard);
  if (rng.bernoulli(0.5)) place_sofa(b, rng.uniform(1.6, 2.2));
  scatter_floor_clutter(b, scaled_count(rng.uniform(8.0, 14.0), s.clutter, rng), kOfficeFloor);
  walls_dressing(b, rng.uniform(3.0, 6.0));
}

void auditorium(RoomBuilder& b) {
  Rng& rng = b.rng;
  const AreaStyle& s = b.style;
  const bool along_y = b.D >= b.W;  // rows face the front wall across the long axis
  const int front = along_y ? 0 : 3, back = (front + 2) % 4;
  place_door(b, back, door_width(rng, 0.7));
  place_door(b, back, door_width(rng, 0.7));
  if (rng.bernoulli(0.5)) place_door(b, (front + 1) % 4, door_width(rng, 0.3));
  if (rng.bernoulli(s.window_rate * 0.5)) place_windows(b, (front + 1) % 4);
  const double fw = b.wall(front).length;
  place_board(b, front, std::min(fw - 1.0, rng.uniform(3.0, 5.0)),
              rng.bernoulli(0.5) ? BoardKind::kWhiteboard : BoardKind::kBlackboard);
  if (rng.bernoulli(0.6)) place_board(b, front, rng.uniform(1.5, 2.5), BoardKind::kWhiteboard);
  if (rng.bernoulli(s.beam_rate + 0.2)) place_beams(b, false);
  // Lectern near the front.
  const Pose fpose = b.wall_pose(front, fw * rng.uniform(0.25, 0.4));
  const Pose lectern = fpose.compose({{0, 1.3, 0}, kPi + rng.uniform(-0.3, 0.3)});
  add_table(b, lectern, 0.6, 0.5, 1.05, TableKind::kCounter);
  b.occupy_floor(footprint(lectern, 0.6, 0.5));
  // Rows of fixed seats with a centre aisle.
  const double depth_len = b.wall((front + 1) % 4).length;
  const double aisle = rng.uniform(1.0, 1.4);
  const int per_half = std::max(1, static_cast<int>((fw - aisle - 1.2) / 2 / 0.6));
  for (double y = rng.uniform(2.6, 3.2); y < depth_len - 1.4; y += rng.uniform(0.9, 1.0)) {
    for (int half = -1; half <= 1; half += 2)
      for (int i = 0; i < per_half; ++i) {
        if (!rng.bernoulli(0.97)) continue;
        const double x = half * (aisle / 2 + 0.3 + i * 0.6);
        const Pose cp = b.wall_pose(front, fw / 2).compose({{x, y, 0}, kPi});
        if (!b.floor_free(footprint(cp, 0.56, 0.5))) continue;
        add_chair(b, cp, ChairKind::kAuditorium);
        b.occupy_floor(footprint(cp, 0.56, 0.5));
      }
  }
  scatter_floor_clutter(b, scaled_count(1.5, s.clutter, rng), {ClutterKind::kBin, ClutterKind::kExtinguisher});
}

}  // namespace

void furnish_room(RoomBuilder& b, RoomType type, const std::vector<int>& required) {
  // Those needing most free wall first.
  for (int label : {kBoard, kWindow, kBookcase, kSofa, kColumn, kBeam, kDoor, kTable, kChair, kClutter})
    if (std::find(required.begin(), required.end(), label) != required.end()) add_class_instance(b, label);
  switch (type) {
    case RoomType::kOffice:
      office(b);
      break;
    case RoomType::kConferenceRoom:
      conference_room(b);
      break;
    case RoomType::kHallway:
      hallway(b);
      break;
    case RoomType::kLobby:
      lobby(b);
      break;
    case RoomType::kLounge:
      lounge(b);
      break;
    case RoomType::kStorage:
      storage(b);
      break;
    case RoomType::kWC:
      wc(b);
      break;
    case RoomType::kPantry:
      pantry(b);
      break;
    case RoomType::kCopyRoom:
      copy_room(b);
      break;
    case RoomType::kOpenspace:
      openspace(b);
      break;
    case RoomType::kAuditorium:
      auditorium(b);
      break;
  }
}

bool add_class_instance(RoomBuilder& b, int label) {
  Rng& rng = b.rng;
  switch (label) {
    case kCeiling:
    case kFloor:
    case kWall:
      return true;  // every room has them
    case kBeam:
      return place_beams(b, true);
    case kColumn:
      return place_wall_column(b) || place_free_column(b);
    case kWindow:
      for (int k = 0; k < 4; ++k)
        if (place_windows(b, static_cast<int>(rng.uniform_int(4))) > 0) return true;
      return false;
    case kDoor:
      for (int k = 0; k < 4; ++k)
        if (place_door(b, static_cast<int>(rng.uniform_int(4)), 0.9)) return true;
      return false;
    case kTable:
      return place_table_with_chairs(b, 1.2, 0.7, TableKind::kLegs, ChairKind::kFourLeg, 0.4);
    case kChair: {
      const auto p = b.floor_spot(0.55, 0.55, 0.3, Yaw::kAny);
      if (!p) return false;
      add_chair(b, *p, ChairKind::kFourLeg);
      return true;
    }
    case kSofa: {
      if (place_sofa(b, rng.uniform(1.4, 2.0)) || place_sofa(b, 1.0)) return true;
      const auto p = b.floor_spot(1.0, 0.9 * b.style.furniture_scale, 0.4, Yaw::kRightAngles);
      if (!p) return false;
      add_sofa(b, *p, 1.0);  // an armchair in the open
      return true;
    }
    case kBookcase:
      return place_bookcase(b, false) || place_bookcase(b, true);
    case kBoard:
      return place_board(b, -1, rng.uniform(1.0, 2.0), BoardKind::kWhiteboard);
    case kClutter:
      return scatter_floor_clutter(b, 1, {ClutterKind::kBin}) > 0;
    default:
      return false;
  }
}

}  // namespace pointmaml::synth
