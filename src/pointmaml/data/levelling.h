#pragma once
// Levelling: turn a scan whose up axis is not z (a depth camera's frame: y down, z forward) so
// that its up axis is z, as every block, feature and model of pointmaml assumes.
//
// The blocks are 1 m squares in x and y, the geometry features read |n_z| and the descriptors the
// height within a block: on a Kinect tabletop in its camera frame (the table 48–53° from level)
// none of them means what it meant in training. `auto` finds the scan's dominant plane (RANSAC)
// and turns it level when it is clearly tilted (20–70° from level and at least 10% of the points):
// a level floor, ground or table (a street's few degrees of slope) and a wall are left as they are.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

/// Which way is up in a scan: found from its dominant plane (kAuto), or a named axis of the file.
enum class UpAxis { kAuto, kX, kMinusX, kY, kMinusY, kZ, kMinusZ };
/// "auto", "x", "-x", "y", "-y", "z", "-z"; Error listing them otherwise.
UpAxis parse_up_axis(const std::string& name);
std::string up_axis_name(UpAxis up);
/// Every name parse_up_axis takes, "auto" first (a flag's choices).
std::vector<std::string> up_axis_names();
/// The choices, for a flag's help.
constexpr const char* kUpAxisHelp =
    "which way is up in the scan: auto (its dominant plane, when tilted 20-70 degrees from level, is turned "
    "level: a depth camera's frame), or the file's axis: z (as it is), -z, y, -y (a camera's up), x, -x";

struct Levelling {
  bool rotated = false;
  std::array<float, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major R: levelled = R · xyz
  std::array<double, 3> up{0, 0, 1};                         // the scan's up, in the file's frame
  double tilt_degrees = 0;  // between that up and the file's z; kept as it is (auto): the dominant plane's normal's
  double plane_share = 0;   // auto: the dominant plane's share of the points
  std::string why;          // what was measured and done, for the user
};

/// kAuto thresholds: the dominant plane is turned level when it is tilted within these degrees
/// from level and holds at least this share of the points (within kPlaneDistance metres).
constexpr double kMinTiltDegrees = 20.0, kMaxTiltDegrees = 70.0, kMinPlaneShare = 0.10;
constexpr double kPlaneDistance = 0.02;

/// How to level `room` (not changed): deterministic for a given room and up. kAuto: RANSAC on at
/// most 20,000 of its points (300 tries, a least-squares refit of the inliers); its normal points
/// to the side the sensor saw it from in the sensor's frame (Room::sensor_frame: an organised
/// depth-camera cloud); in a room (a second parallel
/// plane over 1.5 m away) from the floor (the plane nearer the other points) to the ceiling; else
/// to the side holding more of the points off the plane (what stands on a table or the ground). A
/// named axis: the rotation taking it to +z (kZ: none).
Levelling find_levelling(const Room& room, UpAxis up);

/// Turns room.xyz by l.rotation about the origin of its coordinates (nothing when !l.rotated). The
/// same rotation gives the same floats for the same point in any room.
void apply_levelling(Room& room, const Levelling& l);

/// find_levelling then apply_levelling; logs "level: WHAT: why" when the scan was turned, and then
/// gives `file_xyz` (when not null) the coordinates as the file had them (what outputs are written
/// with); else leaves it empty.
Levelling level_scan(Room& room, UpAxis up, const std::string& what, std::vector<float>* file_xyz = nullptr);

}  // namespace pointmaml
