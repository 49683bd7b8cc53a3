#pragma once
// ASTM E2807 (E57) files, the exchange format of terrestrial laser scanners (Leica, FARO, Trimble):
// the 48-byte header, 1024-byte pages each checked with its CRC-32C, the XML section (libxml2), and
// every data3D scan's CompressedVector binary section (bit-packed Integer and ScaledInteger fields,
// single and double Float fields). Cartesian or spherical coordinates, invalid-point states, colour,
// intensity, row/column indices, several scans each with its pose (applied: the scans register).
// Reading only: pointmaml writes labelled output as PLY, LAS, PCD, text or npy, not E57.
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"

namespace pointmaml {

struct E57Field {
  enum class Type { kFloat, kInteger, kScaledInteger };
  std::string name;  // local name: cartesianX, colorRed, rowIndex, normalX (extensions' prefix dropped)
  Type type = Type::kFloat;
  bool single = false;               // Float: precision="single"
  int64_t int_min = 0, int_max = 0;  // Integer, ScaledInteger: the stored range
  double scale = 1.0, offset = 0.0;  // ScaledInteger
  int bits = 0;                      // bits per value in the bytestream
};

struct E57Scan {
  std::string name, guid, description;
  uint64_t record_count = 0;
  uint64_t file_offset = 0;  // physical offset of the binary section
  std::vector<E57Field> prototype;
  bool has_pose = false;
  std::array<double, 4> rotation{1, 0, 0, 0};  // quaternion w x y z
  std::array<double, 3> translation{};
  std::map<std::string, double> color_limits, intensity_limits, index_bounds;  // as the XML gives them
  bool grouped_by_line = false;

  /// Index of a prototype field by name, or -1.
  int field(const std::string& name) const;
};

struct E57Info {
  int version_major = 0, version_minor = 0;
  uint64_t physical_length = 0, xml_offset = 0, xml_length = 0, page_size = 0;
  std::string guid, library_version;
  std::vector<E57Scan> scans;
  int images = 0;
};

/// One scan's records, decoded: values[f][i] is field f (prototype order) of record i, with
/// ScaledInteger fields already scaled.
struct E57ScanData {
  std::vector<std::vector<double>> values;
  int64_t data_packets = 0, index_packets = 0, empty_packets = 0;
};

/// An open E57 file: mapped, every page's CRC-32C checked, the XML parsed. Error naming the file
/// and the page, byte or element when anything is malformed; never reads past the end.
class E57Reader {
 public:
  explicit E57Reader(const std::string& path);
  ~E57Reader();
  E57Reader(const E57Reader&) = delete;
  E57Reader& operator=(const E57Reader&) = delete;

  const E57Info& info() const { return info_; }
  /// Decodes scan `index` (0-based).
  E57ScanData read_scan(size_t index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  E57Info info_;
};

/// A Room from every scan of the file: poses applied, invalid points (a non-zero
/// cartesianInvalidState / sphericalInvalidState) dropped, spherical coordinates converted, colour
/// scaled to 0..255 by the scan's colorLimits, xyz minus the minimum corner (kept in room.origin).
/// No labels (E57 has no classification field).
// returns xyz: [P,3] float32, rgb: [P,3] uint8 or empty, label: empty
Room read_e57_room(const std::string& path, std::string* summary = nullptr);

/// CRC-32C (Castagnoli) of `n` bytes, as E57 pages carry it (SSE4.2 where the CPU has it).
uint32_t crc32c(const uint8_t* data, size_t n);

}  // namespace pointmaml
