#pragma once
// Builders of the objects of an indoor scene, one per S3DIS class (and the kinds of clutter).
// Each adds one annotated object (its solids and visible faces) to a RoomBuilder and returns
// its object index. Poses: footprint centre on the support, local +y = the object's front.
#include "pointmaml/synth/scene.h"

namespace pointmaml::synth {

/// A colour varied per instance: overall brightness ± amount, hue a third of that.
Rgb vary(Rgb c, Rng& rng, double amount = 0.06);

// --- in walls (u_center: along the wall from its start) ----------------------------------
/// A closed door standing a few cm proud of the wall, with casing and handle; two leaves when
/// wider than 1.4 m. Cuts the opening and keeps the floor in front of it clear.
int add_door(RoomBuilder& b, int wall, double u_center, double width, double height);
/// A window recessed a few cm behind the wall plane: glass (or blinds), frame, reveals, sill.
int add_window(RoomBuilder& b, int wall, double u_center, double width, double z0, double z1);
enum class BoardKind { kWhiteboard, kCorkboard, kBlackboard };
/// A thin board on the wall with a frame (whiteboards also get a marker tray).
int add_board(RoomBuilder& b, int wall, double u_center, double width, double z0, double height, BoardKind kind);

// --- structure ---------------------------------------------------------------------------
/// A beam under the ceiling spanning the room: along x (axis 0) at y = pos, or along y.
int add_beam(RoomBuilder& b, int axis, double pos, double width, double depth);
/// A floor-to-ceiling column (box, or cylinder of diameter `width` when round).
int add_column(RoomBuilder& b, const Pose& pose, double width, double depth, bool round);

// --- furniture ---------------------------------------------------------------------------
enum class TableKind { kLegs, kDesk, kRound, kCounter };
/// A table of top w × d at height h; its top becomes a support for clutter.
int add_table(RoomBuilder& b, const Pose& pose, double w, double d, double h, TableKind kind);
enum class ChairKind { kOffice, kFourLeg, kAuditorium };
int add_chair(RoomBuilder& b, const Pose& pose, ChairKind kind);
int add_sofa(RoomBuilder& b, const Pose& pose, double width);
/// Open shelves filled with books and binders, or (closed) a cabinet; its top is a support
/// when low enough.
int add_bookcase(RoomBuilder& b, const Pose& pose, double w, double d, double h, bool closed);
/// Chairs facing a table at `table` (w × d), along its long sides (and ends when `ends`);
/// `fill` is the fraction of places taken. Chairs are turned and pushed in a little at random.
void add_chairs_around(RoomBuilder& b, const Pose& table, double w, double d, ChairKind kind, bool ends, double fill);

// --- clutter -----------------------------------------------------------------------------
enum class ClutterKind {
  // on tables
  kMonitor, kKeyboard, kLaptop, kCup, kPapers, kBooks, kLamp, kPhone, kMicrowave,
  // on the floor
  kBin, kBox, kBoxStack, kPrinter, kPlant, kExtinguisher, kCopier, kFridge, kToilet, kCoatRack,
  kWaterCooler, kPcTower, kBag, kPipe, kEquipment, kCart, kFan,
};
/// One clutter object at `pose` (floor or a support's top).
int add_clutter(RoomBuilder& b, const Pose& pose, ClutterKind kind);
/// Small objects on support s (desk items when `desk`, else cups, papers, books).
void clutter_on_support(RoomBuilder& b, int support, int count, bool desk);
/// Things hung on walls (all clutter in S3DIS).
enum class WallClutter { kPicture, kPoster, kClock, kAirConditioner, kShelf, kCupboard };
/// A random size (width, height) and bottom height z0 for a wall item.
void wall_clutter_size(WallClutter kind, Rng& rng, double& width, double& height, double& z0);
/// A width × height wall item centred at u_center with its bottom at z0 (reserves the wall).
int add_wall_clutter(RoomBuilder& b, int wall, double u_center, double z0, double width, double height,
                     WallClutter kind);
/// A radiator under a window.
int add_radiator(RoomBuilder& b, int wall, double u_center, double width);
/// Floor clutter (kinds chosen at random among `kinds`), against a wall with probability
/// `by_wall`, else anywhere free; returns how many were placed.
int scatter_floor_clutter(RoomBuilder& b, int count, const std::vector<ClutterKind>& kinds, double by_wall = 0.65);

}  // namespace pointmaml::synth
