#include "pointmaml/synth/styles.h"

#include <algorithm>

#include "pointmaml/core/check.h"
#include "pointmaml/core/rng.h"

namespace pointmaml::synth {
namespace {

// Room mix order: office conferenceRoom hallway lobby lounge storage WC pantry copyRoom
// openspace auditorium (the RoomType order). Loosely follows S3DIS's counts per area.
AreaStyle area1() {
  AreaStyle s;
  s.building = "building A, office floor";
  s.summary = "beige walls, blue-grey carpet, wooden desks, tiled 3.0 m ceilings, many beams";
  Palette& p = s.palette;
  p.wall = {168, 158, 132};
  p.wall_trim = {92, 80, 64};
  p.floor = {62, 65, 74};
  p.floor_alt = {86, 88, 96};
  p.ceiling = {150, 144, 128};
  p.ceiling_grid = {140, 134, 120};
  p.beam = {160, 152, 130};
  p.column = {156, 148, 126};
  p.door = {142, 102, 62};
  p.door_frame = {120, 112, 96};
  p.window_glass = {196, 214, 232};
  p.window_frame = {150, 150, 146};
  p.table = {150, 112, 72};
  p.table_alt = {122, 86, 52};
  p.chair = {48, 54, 80};
  p.chair_frame = {40, 40, 44};
  p.sofa = {74, 98, 82};
  p.bookcase = {126, 124, 124};
  p.board = {226, 226, 220};
  p.board_frame = {160, 160, 164};
  s.floor = FloorKind::kCarpet;
  s.ceiling = CeilingKind::kTiles;
  s.ceiling_height = 3.05;
  s.beam_rate = 0.35;
  s.column_rate = 0.45;
  s.clutter = 1.0;
  s.sensor_noise = 0.004;
  s.room_mix = {0.58, 0.06, 0.16, 0.0, 0.0, 0.04, 0.05, 0.05, 0.06, 0.0, 0.0};
  s.signature_room = RoomType::kConferenceRoom;
  return s;
}

AreaStyle area2() {
  AreaStyle s;
  s.building = "building B, auditorium and storage wing";
  s.summary =
      "cool grey walls, dark concrete floors, high plain 3.4 m ceilings, metal furniture, much "
      "clutter";
  Palette& p = s.palette;
  p.wall = {164, 168, 172};
  p.wall_trim = {70, 72, 76};
  p.floor = {72, 72, 74};
  p.floor_alt = {96, 95, 92};
  p.ceiling = {150, 152, 154};
  p.ceiling_grid = {120, 122, 124};
  p.beam = {138, 140, 144};
  p.column = {146, 148, 152};
  p.door = {108, 114, 122};
  p.door_frame = {84, 88, 94};
  p.window_glass = {186, 204, 226};
  p.window_frame = {96, 98, 102};
  p.table = {190, 190, 184};
  p.table_alt = {150, 150, 146};
  p.chair = {36, 36, 40};
  p.chair_frame = {120, 122, 126};
  p.sofa = {132, 46, 42};
  p.bookcase = {102, 106, 112};
  p.board = {214, 220, 226};
  p.board_frame = {110, 112, 118};
  s.floor = FloorKind::kConcrete;
  s.ceiling = CeilingKind::kPlain;
  s.ceiling_height = 3.4;
  s.ceiling_jitter = 0.15;
  s.beam_rate = 0.45;
  s.column_rate = 0.7;
  s.window_rate = 0.5;
  s.clutter = 1.8;
  s.bookcase_rate = 0.8;
  s.brightness = 0.9;
  s.white_balance = {0.97, 1.0, 1.04};
  s.colour_noise = 1.3;
  s.sensor_noise = 0.005;
  s.room_mix = {0.34, 0.04, 0.24, 0.0, 0.0, 0.24, 0.06, 0.0, 0.0, 0.0, 0.08};
  s.signature_room = RoomType::kStorage;
  return s;
}

AreaStyle area3() {
  AreaStyle s;
  s.building = "building A, lounge floor";
  s.summary = "cream walls, brown carpet, dark wood, tiled 2.95 m ceilings, lounges with sofas";
  Palette& p = s.palette;
  p.wall = {186, 172, 140};
  p.wall_trim = {110, 86, 60};
  p.floor = {96, 80, 66};
  p.floor_alt = {124, 104, 84};
  p.ceiling = {184, 176, 156};
  p.ceiling_grid = {146, 138, 120};
  p.beam = {176, 164, 136};
  p.column = {174, 160, 132};
  p.door = {112, 76, 46};
  p.door_frame = {150, 132, 104};
  p.window_glass = {204, 214, 222};
  p.window_frame = {170, 164, 150};
  p.table = {112, 80, 54};
  p.table_alt = {88, 60, 40};
  p.chair = {110, 44, 40};
  p.chair_frame = {60, 50, 44};
  p.sofa = {150, 118, 70};
  p.bookcase = {120, 88, 58};
  p.board = {222, 220, 210};
  p.board_frame = {140, 130, 112};
  s.floor = FloorKind::kCarpet;
  s.ceiling = CeilingKind::kTiles;
  s.ceiling_height = 2.95;
  s.beam_rate = 0.2;
  s.column_rate = 0.3;
  s.clutter = 0.9;
  s.sofa_rate = 0.15;
  s.white_balance = {1.04, 1.0, 0.94};
  s.sensor_noise = 0.0035;
  s.room_mix = {0.44, 0.06, 0.22, 0.0, 0.14, 0.07, 0.07, 0.0, 0.0, 0.0, 0.0};
  s.signature_room = RoomType::kLounge;
  return s;
}

AreaStyle area4() {
  AreaStyle s;
  s.building = "building B, lobby and corridor floor";
  s.summary =
      "grey-green walls, light floor tiles, low tiled 2.75 m ceilings, white desks, red chairs, "
      "long corridors";
  Palette& p = s.palette;
  p.wall = {150, 160, 150};
  p.wall_trim = {64, 70, 66};
  p.floor = {176, 170, 158};
  p.floor_alt = {120, 116, 108};
  p.ceiling = {192, 194, 188};
  p.ceiling_grid = {150, 152, 146};
  p.beam = {160, 166, 160};
  p.column = {136, 146, 138};
  p.door = {88, 104, 126};
  p.door_frame = {70, 80, 90};
  p.window_glass = {190, 210, 230};
  p.window_frame = {120, 126, 122};
  p.table = {206, 206, 200};
  p.table_alt = {170, 170, 166};
  p.chair = {142, 50, 46};
  p.chair_frame = {70, 70, 74};
  p.sofa = {52, 72, 122};
  p.bookcase = {170, 168, 160};
  p.board = {230, 232, 230};
  p.board_frame = {120, 124, 120};
  s.floor = FloorKind::kTiles;
  s.ceiling = CeilingKind::kTiles;
  s.ceiling_height = 2.75;
  s.ceiling_jitter = 0.05;
  s.room_scale = 0.95;
  s.beam_rate = 0.2;
  s.column_rate = 0.6;
  s.clutter = 1.0;
  s.white_balance = {0.98, 1.02, 1.0};
  s.sensor_noise = 0.0045;
  s.room_mix = {0.42, 0.07, 0.30, 0.07, 0.0, 0.08, 0.06, 0.0, 0.0, 0.0, 0.0};
  s.signature_room = RoomType::kLobby;
  return s;
}

AreaStyle area5() {
  AreaStyle s;
  s.building = "building C, renovated offices";
  s.summary =
      "white walls, light wood floors, plain white 2.85 m ceilings, black desks, large furniture, "
      "little clutter";
  Palette& p = s.palette;
  p.wall = {196, 196, 190};
  p.wall_trim = {180, 178, 170};
  p.floor = {176, 140, 100};
  p.floor_alt = {146, 110, 74};
  p.ceiling = {212, 212, 206};
  p.ceiling_grid = {190, 190, 186};
  p.beam = {200, 200, 194};
  p.column = {196, 196, 190};
  p.door = {214, 212, 204};
  p.door_frame = {60, 60, 62};
  p.window_glass = {210, 224, 238};
  p.window_frame = {50, 52, 56};
  p.table = {52, 50, 48};
  p.table_alt = {74, 72, 70};
  p.chair = {152, 152, 158};
  p.chair_frame = {200, 200, 204};
  p.sofa = {182, 102, 52};
  p.bookcase = {210, 204, 194};
  p.board = {236, 238, 240};
  p.board_frame = {60, 60, 64};
  s.floor = FloorKind::kWood;
  s.ceiling = CeilingKind::kPlain;
  s.ceiling_height = 2.85;
  s.room_scale = 1.1;
  s.furniture_scale = 1.15;
  s.table_height = 0.76;
  s.seat_height = 0.47;
  s.beam_rate = 0.1;
  s.column_rate = 0.3;
  s.window_rate = 0.85;
  s.blinds_rate = 0.5;
  s.clutter = 0.45;
  s.brightness = 1.02;
  s.colour_noise = 0.8;
  s.sensor_noise = 0.003;
  s.room_mix = {0.55, 0.09, 0.20, 0.03, 0.0, 0.05, 0.04, 0.04, 0.0, 0.0, 0.0};
  s.signature_room = RoomType::kConferenceRoom;
  return s;
}

AreaStyle area6() {
  AreaStyle s;
  s.building = "building A, open-plan wing";
  s.summary = "taupe walls, dark carpet, light wood desks, grey chairs, tiled 3.1 m ceilings, open spaces";
  Palette& p = s.palette;
  p.wall = {160, 154, 140};
  p.wall_trim = {80, 74, 66};
  p.floor = {66, 68, 74};
  p.floor_alt = {92, 94, 100};
  p.ceiling = {174, 170, 160};
  p.ceiling_grid = {136, 132, 124};
  p.beam = {154, 148, 134};
  p.column = {150, 144, 130};
  p.door = {150, 116, 80};
  p.door_frame = {110, 104, 94};
  p.window_glass = {200, 216, 230};
  p.window_frame = {140, 140, 138};
  p.table = {178, 142, 98};
  p.table_alt = {150, 116, 76};
  p.chair = {92, 94, 98};
  p.chair_frame = {50, 50, 54};
  p.sofa = {62, 82, 110};
  p.bookcase = {140, 136, 130};
  p.board = {224, 224, 218};
  p.board_frame = {150, 150, 150};
  s.floor = FloorKind::kCarpet;
  s.ceiling = CeilingKind::kTiles;
  s.ceiling_height = 3.1;
  s.beam_rate = 0.3;
  s.column_rate = 0.5;
  s.clutter = 1.15;
  s.sensor_noise = 0.004;
  s.room_mix = {0.52, 0.06, 0.14, 0.0, 0.05, 0.0, 0.0, 0.06, 0.06, 0.11, 0.0};
  s.signature_room = RoomType::kOpenspace;
  return s;
}

Rgb blend(Rgb a, Rgb b, double t) { return mix(a, b, t); }

Rgb jitter(Rgb c, Rng& rng, double amount) {
  return {c.r * rng.uniform(1 - amount, 1 + amount), c.g * rng.uniform(1 - amount, 1 + amount),
          c.b * rng.uniform(1 - amount, 1 + amount)};
}

AreaStyle preset(int i) {
  switch (i) {
    case 0:
      return area1();
    case 1:
      return area2();
    case 2:
      return area3();
    case 3:
      return area4();
    case 4:
      return area5();
    default:
      return area6();
  }
}

}  // namespace

const char* room_type_name(RoomType type) {
  switch (type) {
    case RoomType::kOffice:
      return "office";
    case RoomType::kConferenceRoom:
      return "conferenceRoom";
    case RoomType::kHallway:
      return "hallway";
    case RoomType::kLobby:
      return "lobby";
    case RoomType::kLounge:
      return "lounge";
    case RoomType::kStorage:
      return "storage";
    case RoomType::kWC:
      return "WC";
    case RoomType::kPantry:
      return "pantry";
    case RoomType::kCopyRoom:
      return "copyRoom";
    case RoomType::kOpenspace:
      return "openspace";
    case RoomType::kAuditorium:
      return "auditorium";
  }
  return "office";
}

Material material(Rgb base, Texture texture, Rgb alt, double noise) {
  Material m;
  m.base = base;
  m.alt = alt;
  m.texture = texture;
  m.noise = noise;
  return m;
}

AreaStyle area_style(int area) {
  PM_CHECK(area >= 1, "area_style: expected an area number >= 1, got ", area);
  if (area <= 6) return preset(area - 1);
  // Further areas: a blend of two presets, perturbed, so each is new but plausible.
  Rng rng = Rng::derive(0x5EEDA4EAULL, static_cast<uint64_t>(area));
  const int a = static_cast<int>(rng.uniform_int(6));
  const int b = static_cast<int>((a + 1 + rng.uniform_int(5)) % 6);
  const double t = rng.uniform(0.2, 0.8);
  AreaStyle s = preset(a);
  const AreaStyle o = preset(b);
  s.building = "blend of areas " + std::to_string(a + 1) + " and " + std::to_string(b + 1);
  s.summary = "procedural blend of two area styles with perturbed colours and sizes";
  Palette& p = s.palette;
  const Palette& q = o.palette;
  Rgb* mine[] = {&p.wall,         &p.wall_trim,    &p.floor,    &p.floor_alt, &p.ceiling,
                 &p.ceiling_grid, &p.beam,         &p.column,   &p.door,      &p.door_frame,
                 &p.window_glass, &p.window_frame, &p.table,    &p.table_alt, &p.chair,
                 &p.chair_frame,  &p.sofa,         &p.bookcase, &p.board,     &p.board_frame};
  const Rgb* theirs[] = {&q.wall,         &q.wall_trim,    &q.floor,    &q.floor_alt, &q.ceiling,
                         &q.ceiling_grid, &q.beam,         &q.column,   &q.door,      &q.door_frame,
                         &q.window_glass, &q.window_frame, &q.table,    &q.table_alt, &q.chair,
                         &q.chair_frame,  &q.sofa,         &q.bookcase, &q.board,     &q.board_frame};
  for (size_t i = 0; i < sizeof(mine) / sizeof(mine[0]); ++i)
    *mine[i] = jitter(blend(*mine[i], *theirs[i], t), rng, 0.08);
  auto lerp = [t](double x, double y) { return x + (y - x) * t; };
  s.ceiling_height = std::clamp(lerp(s.ceiling_height, o.ceiling_height) + rng.uniform(-0.1, 0.1), 2.7, 3.5);
  s.room_scale = lerp(s.room_scale, o.room_scale) * rng.uniform(0.92, 1.08);
  s.furniture_scale = lerp(s.furniture_scale, o.furniture_scale) * rng.uniform(0.95, 1.05);
  s.table_height = lerp(s.table_height, o.table_height);
  s.seat_height = lerp(s.seat_height, o.seat_height);
  s.clutter = lerp(s.clutter, o.clutter) * rng.uniform(0.8, 1.2);
  s.beam_rate = lerp(s.beam_rate, o.beam_rate);
  s.column_rate = lerp(s.column_rate, o.column_rate);
  s.window_rate = lerp(s.window_rate, o.window_rate);
  s.brightness = lerp(s.brightness, o.brightness) * rng.uniform(0.95, 1.05);
  s.sensor_noise = lerp(s.sensor_noise, o.sensor_noise);
  for (int i = 0; i < kRoomTypes; ++i) s.room_mix[i] = lerp(s.room_mix[i], o.room_mix[i]);
  if (t > 0.5) {
    s.floor = o.floor;
    s.ceiling = o.ceiling;
    s.signature_room = o.signature_room;
  }
  return s;
}

}  // namespace pointmaml::synth
