#pragma once
// PCL's PCD point clouds (v0.7; v0.6 headers without VERSION): DATA ascii, binary and
// binary_compressed (LZF, field-major after decompression); x y z, packed rgb/rgba, label.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

struct PcdReadOptions {
  // mOSD tabletop labels (0 invalid, 1..9 table, 10k..10k+9 object k) → 0 table, 1 object (the
  // room's class names); points labelled 0 are dropped. Off: the raw label is kept.
  bool mosd_two_class = false;
  // Off: points with NaN/Inf xyz are kept, so an organised cloud keeps all WIDTH x HEIGHT rows.
  bool drop_non_finite = true;
};

/// What the header declared and what reading did, for `pointmaml info` and for callers.
struct PcdReadReport {
  std::string version;  // "0.7", or empty for a header without VERSION
  std::string data;     // "ascii", "binary" or "binary_compressed"
  std::vector<std::string> fields, sizes, types, counts;
  int64_t width = 0, height = 0, points = 0;
  int64_t dropped_non_finite = 0;  // points with NaN/Inf x, y or z (invalid pixels when organised)
  int64_t dropped_unlabelled = 0;  // mosd_two_class: finite points labelled 0
  std::string colour_field;        // "rgb", "rgba" or empty
  std::string label_field;         // "label" or empty
};

/// Reads a PCD file. Points with a non-finite x, y or z are dropped unless options say otherwise
/// (an organised 640x480 cloud marks missing depth so): logged at info level for organised
/// clouds, as a warning otherwise.
/// Fields other than x y z rgb/rgba label are skipped, whatever their SIZE and COUNT.
/// Error names path and header line, body line (ascii) or byte offset (binary) when malformed.
// returns xyz: [P,3] float32, rgb: [P,3] uint8 or empty, label: [P] int32 or empty
Room read_pcd(const std::string& path, const PcdReadOptions& options = {}, PcdReadReport* report = nullptr);

struct PcdWriteOptions {
  bool ascii = false;  // DATA binary unless set
};

/// Writes FIELDS x y z [rgb] [label] (F F F, rgb packed in a float as PCL does, label U or I)
/// as an unorganised cloud (HEIGHT 1), atomically.
void write_pcd(const std::string& path, const Room& room, const PcdWriteOptions& options = {});

}  // namespace pointmaml
