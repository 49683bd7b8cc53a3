#pragma once
// A point cloud as every reader returns it: one room of S3DIS, or one scan of a user's site.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace pointmaml {

struct Room {
  std::string name;            // e.g. "Area_1_office_1", or the scan's file stem
  std::vector<float> xyz;      // [P, 3] metres
  std::vector<uint8_t> rgb;    // [P, 3] 0..255, or empty when the source has no colour
  std::vector<int32_t> label;  // [P] class index, or empty when the source has no labels
  // The scan's own coordinates are xyz + origin: georeferenced formats (LAS, E57) hold
  // coordinates that float32 cannot keep to the millimetre, so their readers subtract the minimum
  // corner in double precision and keep it here (and in the sidecar of a written cloud).
  std::array<double, 3> origin{};
  // The names of the label values (label i is class_names[i]) when the source says them (a
  // prepared room's manifest, the cloud's sidecar); empty: unknown (S3DIS's 13 are assumed).
  std::vector<std::string> class_names;
  // The coordinates are the sensor's own frame, the sensor at their origin (an organised
  // depth-camera cloud: a PCD with HEIGHT > 1); data/levelling.h reads which side it looked from.
  bool sensor_frame = false;

  int64_t size() const { return static_cast<int64_t>(xyz.size() / 3); }
  bool has_rgb() const { return !rgb.empty(); }
  bool has_label() const { return !label.empty(); }
};

}  // namespace pointmaml
