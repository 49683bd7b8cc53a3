#pragma once
// Plain-text point lists (`x y z [r g b [label]]`, S3DIS style) and mmdetection3d-style
// float32 `.bin` point files, plus per-point label files that come beside them.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

struct TextReadOptions {
  // 0-based column holding the label. -1: by the column count: 3 x y z, 4 x y z label,
  // 6 x y z r g b, 7 x y z r g b label; other counts need it set (extra columns are then ignored,
  // r g b read from columns 3..5 when the line has 6+ columns and the label is not among them).
  int label_column = -1;
  bool skip_bad_lines = false;  // skip malformed lines with one summary warning instead of failing
};

struct TextReadReport {
  int64_t lines = 0;          // lines in the file
  int64_t columns = 0;        // values per data line
  int64_t skipped_lines = 0;  // bad lines skipped (skip_bad_lines)
  int label_column = -1;      // the column read as the label, or -1
  std::string header;         // the header line of names that was skipped, if any
};

/// Reads whitespace-, tab- or comma-separated points. `#` and `//` comment lines, blank lines,
/// one header line of names before the data and a leading point-count line (.pts) are skipped;
/// CRLF is fine. Colours are numbers in 0..255 (rounded); labels integers. NaN/Inf are kept
/// (read_cloud drops them); a value outside float32's range is an error. Error says path:line,
/// the column and what was expected.
// returns xyz: [P,3] float32, rgb: [P,3] uint8 or empty, label: [P] int32 or empty
Room read_text_points(const std::string& path, const TextReadOptions& options = {}, TextReadReport* report = nullptr);

struct TextWriteOptions {
  char separator = ' ';  // ',' for .csv
  int decimals = 3;      // S3DIS writes millimetres
};

/// Writes one line per point: x y z [r g b] [label] (colour and label when the room has them).
void write_text_points(const std::string& path, const Room& room, const TextWriteOptions& options = {});

struct BinReadOptions {
  // float32 values per point: 3 x y z; 4 x y z intensity (SemanticKITTI, intensity ignored);
  // 6 x y z r g b (mmdetection3d's S3DIS/ScanNet points, rgb 0..255); more: extra columns ignored.
  int columns = 6;
};

/// Reads a headerless little-endian float32 [N, columns] file. Error when the size is not a
/// multiple of the row size or colours leave 0..255 (the usual sign of a wrong column count).
Room read_bin_points(const std::string& path, const BinReadOptions& options = {});

/// Writes x y z r g b as float32 [N,6] (the room must have colour).
void write_bin_points(const std::string& path, const Room& room);

/// Per-point labels from a separate file: `.bin` int64 (mmdetection3d semantic_mask),
/// `.label` uint32 with the class in the low 16 bits (SemanticKITTI), `.txt` one integer per line.
/// Error when the count differs from `expected_points` (pass -1 to accept any count).
std::vector<int32_t> read_label_file(const std::string& path, int64_t expected_points);

}  // namespace pointmaml
