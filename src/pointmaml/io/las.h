#pragma once
// ASPRS LAS 1.0–1.4 point clouds, point data record formats 0–10 (the survey format of mobile and
// aerial LiDAR). Exact and small: the header is checked against the file size before any record is
// read, scale and offset are applied in double precision, VLRs/EVLRs are listed (their bytes kept
// on request) and the Extra Bytes VLR is honoured. Compressed LAS (LAZ) is refused with one line.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

/// A variable-length record (VLR, or EVLR when `extended`).
struct LasVlr {
  std::string user_id;
  uint16_t record_id = 0;
  uint64_t length = 0;  // bytes after the record header
  std::string description;
  bool extended = false;
  std::vector<uint8_t> data;  // the payload, when LasReadOptions::keep_vlr_data
};

/// One dimension of the Extra Bytes VLR (LASF_Spec/4): stored bytes after the standard record.
struct LasExtraDim {
  std::string name, description;
  int data_type = 0;  // 1..10: uchar char ushort short ulong long ulonglong longlong float double; 0: opaque
  int options = 0;    // bit 3: scale valid, bit 4: offset valid
  int size = 0;       // bytes per point
  double scale = 1.0, offset = 0.0;
};

struct LasHeader {
  int version_major = 1, version_minor = 2;
  uint16_t file_source_id = 0, global_encoding = 0;
  std::string system_identifier, generating_software;
  int creation_day = 0, creation_year = 0;
  uint16_t header_size = 0;
  uint32_t offset_to_point_data = 0;
  int point_format = 0;  // 0..10 (bits 6-7 of the stored byte, LAZ's mark, removed)
  uint16_t record_length = 0;
  uint64_t point_count = 0;  // the 1.4 64-bit count where there is one, else the legacy one
  uint32_t legacy_point_count = 0;
  std::array<uint64_t, 15> points_by_return{};
  std::array<double, 3> scale{1, 1, 1}, offset{}, min{}, max{};
  uint64_t start_of_waveform_data = 0, start_of_first_evlr = 0;
  std::vector<LasVlr> vlrs, evlrs;
  std::vector<LasExtraDim> extra_dims;
  int extra_bytes = 0;  // record_length minus the format's standard size

  std::string version() const { return std::to_string(version_major) + "." + std::to_string(version_minor); }
};

/// Bytes of a point record of `format` without extra bytes (20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67).
int las_record_size(int format);
bool las_format_has_rgb(int format);
bool las_format_has_gps(int format);
/// ASPRS name of a classification code ("ground", "low vegetation", ..., "class 77" when unassigned).
std::string asprs_class_name(int code);
/// The ASPRS names of codes 0..18 in order (a class list for labelled LAS files).
std::vector<std::string> asprs_class_names();

/// Every field of every record, as stored (xyz scaled). Empty vectors for fields the format lacks.
struct LasPoints {
  std::vector<double> xyz;       // [P,3] raw · scale + offset
  std::vector<int32_t> raw_xyz;  // [P,3] the stored integers
  std::vector<uint16_t> intensity, point_source_id;
  std::vector<uint8_t> return_number, number_of_returns, classification, user_data;
  std::vector<uint8_t> class_flags;  // bit 0 synthetic, 1 key-point, 2 withheld, 3 overlap (6-10)
  std::vector<uint8_t> scan_direction, edge_of_flight_line, scanner_channel;
  std::vector<int16_t> scan_angle;  // int8 degrees (0-5) or int16 in 0.006° (6-10), as stored
  std::vector<double> gps_time;
  std::vector<uint16_t> rgb;  // [P,3] as stored (16-bit)
  std::vector<uint16_t> nir;
  std::vector<uint8_t> wave_descriptor_index;
  std::vector<std::vector<double>> extra;  // per LasExtraDim: value · scale + offset

  int64_t size() const { return static_cast<int64_t>(xyz.size() / 3); }
};

struct LasReadOptions {
  bool all_fields = false;     // fill LasPoints beyond xyz/rgb/classification (returns, intensity, …)
  bool keep_vlr_data = false;  // keep VLR/EVLR payloads
};

struct LasCloud {
  LasHeader header;
  LasPoints points;
};

/// Reads and checks the header, VLRs and EVLRs only (`info`, and every reader below).
/// Error for a LAZ file, a bad signature, a record length below the format's size, a point count
/// the file cannot hold (legacy and 64-bit counts both checked), VLRs running past the points.
LasHeader read_las_header(const std::string& path);

/// Reads every record. Error as read_las_header; never reads past the end of the file.
LasCloud read_las(const std::string& path, const LasReadOptions& options = {});

/// A Room from a LAS file: xyz minus the cloud's minimum corner (subtracted in double, kept in
/// room.origin), rgb scaled to 0..255 (÷256 when any channel exceeds 255, else as stored),
/// label = classification (0..31 for formats 0-5, 0..255 for 6-10).
// returns xyz: [P,3] float32, rgb: [P,3] uint8 or empty, label: [P] int32
Room read_las_room(const std::string& path, std::string* summary = nullptr);

struct LasWriteOptions {
  int version_minor = 2;  // 1.0 .. 1.4
  int point_format = 3;   // 0..10; formats 6-10 need 1.4
  std::array<double, 3> scale{0.001, 0.001, 0.001};
};

/// Writes every field `points` has (xyz, and where present intensity, returns, classification,
/// flags, scan angle, user data, point source id, GPS time, rgb, nir, extra dims with an Extra
/// Bytes VLR) in the chosen version and format; offset = the minimum corner. Atomic. Error when the
/// format and version disagree, or a value does not fit its field.
void write_las(const std::string& path, const LasCloud& cloud, const LasWriteOptions& options = {});

/// A LAS Room (origin added back) written as LAS: xyz, rgb ×257, label as classification.
void write_las_room(const std::string& path, const Room& room, const LasWriteOptions& options = {});

/// A copy of the LAS file `input` at `output` with each record's classification replaced by
/// `labels[i]` (same header, VLRs, points and every other byte); formats 0-5 keep their flag bits.
/// Error when the count differs from the file's or a label does not fit (0..31, or 0..255 in 6-10).
void write_las_labels(const std::string& input, const std::string& output, const std::vector<int32_t>& labels);

}  // namespace pointmaml
