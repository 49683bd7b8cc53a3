#pragma once
// The raw S3DIS release (Stanford3dDataset_v1.2_Aligned_Version): Area_N/<room>/Annotations/
// <class>_<i>.txt, one `x y z r g b` line per point. A room is read from its annotation files
// (the class comes from the file name), surviving the release's known defects with warnings.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "pointmaml/io/class_map.h"
#include "pointmaml/io/room.h"
#include "pointmaml/io/text_parse.h"

namespace pointmaml {

struct S3disRoomEntry {
  int area = 0;      // N of Area_N
  std::string room;  // folder name, e.g. "office_1"
  std::string dir;   // path of the room folder
  /// "Area_1_office_1": the name of the prepared file and of the Room.
  std::string name() const;
};

/// Room folders under `root` (the dataset folder holding Area_1..Area_6, or its parent holding
/// Stanford3dDataset_v1.2_Aligned_Version), sorted by area, then room in natural order
/// (office_2 before office_10). Error when no Area_N folder is found.
std::vector<S3disRoomEntry> list_s3dis_rooms(const std::string& root);

/// What reading a room met; the keys of `counts` are warning kinds: repaired_lines,
/// skipped_lines, duplicate_files, ignored_files, unknown_classes.
struct S3disReadReport {
  int64_t points = 0;
  int64_t files = 0;  // annotation files read
  std::map<std::string, int64_t> counts;
  std::vector<std::string> warnings;  // every warning, also printed once

  void add(const S3disReadReport& other);
};

/// Reads every Annotations/<class>_<i>.txt of the room, in natural file order; label per point
/// from the class map. Copies such as `wall_3 (1).txt` are skipped when `wall_3.txt` exists,
/// non-.txt files (macOS `Icon\r`, .DS_Store, ._*) and names not of the form <name>_<int>.txt
/// are ignored, all with a warning. xyz stays in area coordinates. Error (never half a room)
/// when the Annotations folder is missing or empty or a file cannot be parsed.
// returns xyz: [P,3] float32 metres, rgb: [P,3] uint8, label: [P] class index
Room read_s3dis_room(const S3disRoomEntry& entry, const ClassMap& classes = ClassMap(),
                     S3disReadReport* report = nullptr);

/// The room as read_s3dis_room reads it, before it is assembled: each annotation file's
/// [rows, 6] numbers (x y z r g b, rgb checked in 0..255) and its class index, in the room's
/// point order; `prepare` writes its .npy straight from them.
struct S3disRoomTables {
  std::vector<NumericTable> tables;
  std::vector<int> labels;  // per table
  int64_t total = 0;        // rows over all tables
};
S3disRoomTables read_s3dis_tables(const S3disRoomEntry& entry, const ClassMap& classes = ClassMap(),
                                  S3disReadReport* report = nullptr);

/// A room's colour value as read (0..255, checked) as the uint8 the room stores: rounded.
inline uint8_t s3dis_channel(float v) { return static_cast<uint8_t>(v + 0.5f); }

}  // namespace pointmaml
