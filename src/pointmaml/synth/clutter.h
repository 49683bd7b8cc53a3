#pragma once
// Clutter, S3DIS's catch-all class: things on tables, on the floor and on the walls. Each
// builder adds one annotated object to a RoomBuilder and returns its index.
#include <vector>

#include "pointmaml/synth/scene.h"

namespace pointmaml::synth {

enum class ClutterKind {
  // on tables
  kMonitor,
  kKeyboard,
  kLaptop,
  kCup,
  kPapers,
  kBooks,
  kLamp,
  kPhone,
  kMicrowave,
  // on the floor
  kBin,
  kBox,
  kBoxStack,
  kPrinter,
  kPlant,
  kExtinguisher,
  kCopier,
  kFridge,
  kToilet,
  kCoatRack,
  kWaterCooler,
  kPcTower,
  kBag,
  kPipe,
  kEquipment,
  kCart,
  kFan,
  // what a construction robot meets besides the office's: irregular, thin or open shapes
  kStepLadder,
  kToolbox,
  kBucket,
  kCableReel,
  kSacks,
  kCables,
  // on tables, again
  kBottle,
};
/// One clutter object at `pose` (floor or a support's top).
int add_clutter(RoomBuilder& b, const Pose& pose, ClutterKind kind);
enum class SupportItems { kGeneral, kDesk };
/// Small objects on support s (desk items: keyboards, laptops, ...; general: cups, papers, books).
void clutter_on_support(RoomBuilder& b, int support, int count, SupportItems items);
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

/// Domain randomisation's extra clutter: up to 4·amount building-site items (ladders, toolboxes,
/// buckets, cable reels, sacks, cables) on free floor and up to 2·amount bottles on supports;
/// returns how many were placed.
int add_site_clutter(RoomBuilder& b, double amount);

}  // namespace pointmaml::synth
