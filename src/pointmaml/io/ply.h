#pragma once
// PLY point clouds (ascii, binary_little_endian, binary_big_endian): the `vertex` element's
// x y z, optional colour and optional per-point label; every other property and element is skipped.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

/// What a PLY header declared, for `pointmaml info` and for callers that want to know.
struct PlyReadReport {
  std::string format;                 // "ascii", "binary_little_endian" or "binary_big_endian"
  std::vector<std::string> elements;  // e.g. "vertex 1000: float x, float y, ..., uchar red"
  int64_t vertices = 0;
  std::string colour_property_type;  // "uchar", "float", ... or empty without colour
  std::string label_property;        // the property read as the label, or empty
  std::vector<std::string> comments;
};

/// Reads the vertices of a PLY file. Property names accepted: x y z (any numeric type);
/// red green blue (also r g b, diffuse_red ...): uchar as is, ushort scaled by 1/257, float/double
/// in 0..1 scaled by 255 (0..255 floats are detected and kept, with a warning); label from the
/// first of `label`, `class`, `scalar_label`, `semantic`, `scalar_Label` (integer-valued, any
/// type). NaN/Inf coordinates are kept (read_cloud drops them). Error names path and header line,
/// body line (ascii) or byte offset (binary) when the file is malformed, truncated or longer than
/// declared. `confidence` (optional) receives the `confidence` property (as write_ply writes it),
/// or is cleared when the file has none.
// returns xyz: [P,3] float32, rgb: [P,3] uint8 or empty, label: [P] int32 or empty
Room read_ply(const std::string& path, PlyReadReport* report = nullptr, std::vector<float>* confidence = nullptr);

struct PlyWriteOptions {
  bool ascii = false;                              // binary_little_endian unless set
  bool write_label = true;                         // an `int label` property when the room has labels
  const std::vector<float>* confidence = nullptr;  // [P] written as `float confidence` when set
  std::string comment = "written by pointmaml";
};

/// Writes x y z (float), red green blue (uchar, when the room has colour), label (int) and
/// confidence (float) atomically. Error when the room's arrays disagree in size.
void write_ply(const std::string& path, const Room& room, const PlyWriteOptions& options = {});

}  // namespace pointmaml
