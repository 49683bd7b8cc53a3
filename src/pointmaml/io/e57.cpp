#include "pointmaml/io/e57.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "pointmaml/core/check.h"
#include "pointmaml/core/formats_module.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/e57_xml.h"
#include "pointmaml/io/mapped_file.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

constexpr size_t kHeaderBytes = 48, kSectionHeader = 32, kPacketHeader = 6;
// The XML section's parser, in the formats module (loaded on first use).
const E57Xml& e57_xml() { return PM_FORMATS_TABLE(E57Xml, pointmaml_e57_xml); }

constexpr uint64_t kMaxZeroBitRecords = uint64_t{1} << 20;  // records a scan of 0-bit fields may claim

template <typename T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

uint32_t crc_table_entry(uint32_t i) {
  for (int k = 0; k < 8; ++k) i = (i >> 1) ^ ((i & 1) ? 0x82F63B78u : 0u);
  return i;
}

uint32_t crc32c_table(const uint8_t* p, size_t n) {
  static const auto table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) t[i] = crc_table_entry(i);
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

#if defined(__x86_64__)
__attribute__((target("sse4.2"))) uint32_t crc32c_sse42(const uint8_t* p, size_t n) {
  uint64_t c = 0xFFFFFFFFu;
  size_t i = 0;
  for (; i + 8 <= n; i += 8) c = __builtin_ia32_crc32di(c, load<uint64_t>(p + i));
  uint32_t c32 = static_cast<uint32_t>(c);
  for (; i < n; ++i) c32 = __builtin_ia32_crc32qi(c32, p[i]);
  return c32 ^ 0xFFFFFFFFu;
}
#endif

// Bit-unpacks `count` values of `bits` bits (LSB first) from a padded stream.
void unpack(const std::vector<uint8_t>& s, const E57Field& f, uint64_t count, std::vector<double>& out) {
  out.resize(count);
  if (f.type == E57Field::Type::kFloat) {
    if (f.single)
      for (uint64_t i = 0; i < count; ++i) out[i] = load<float>(s.data() + 4 * i);
    else
      for (uint64_t i = 0; i < count; ++i) out[i] = load<double>(s.data() + 8 * i);
    return;
  }
  const double scale = f.type == E57Field::Type::kScaledInteger ? f.scale : 1.0;
  const double offset = f.type == E57Field::Type::kScaledInteger ? f.offset : 0.0;
  const int b = f.bits;
  const uint64_t mask = b == 64 ? ~uint64_t{0} : (uint64_t{1} << b) - 1;
  uint64_t bit = 0;
  for (uint64_t i = 0; i < count; ++i, bit += static_cast<uint64_t>(b)) {
    uint64_t raw = 0;
    if (b > 0) {
      const uint64_t at = bit >> 3;
      const unsigned sh = static_cast<unsigned>(bit & 7);
      raw = load<uint64_t>(s.data() + at) >> sh;
      if (sh != 0 && b + static_cast<int>(sh) > 64) raw |= static_cast<uint64_t>(s[at + 8]) << (64 - sh);
      raw &= mask;
    }
    const int64_t v = static_cast<int64_t>(raw + static_cast<uint64_t>(f.int_min));
    out[i] = static_cast<double>(v) * scale + offset;
  }
}

}  // namespace

uint32_t crc32c(const uint8_t* data, size_t n) {
#if defined(__x86_64__)
  static const bool sse42 = __builtin_cpu_supports("sse4.2");
  if (sse42) return crc32c_sse42(data, n);
#endif
  return crc32c_table(data, n);
}

int E57Scan::field(const std::string& name) const {
  for (size_t i = 0; i < prototype.size(); ++i)
    if (prototype[i].name == name) return static_cast<int>(i);
  return -1;
}

struct E57Reader::Impl {
  std::string path;
  std::vector<uint8_t> logical;  // the file without its CRC bytes
  uint64_t page = 1024;

  // Logical offset of a physical one (pages of `page` bytes, the last 4 a checksum).
  uint64_t to_logical(uint64_t physical) const { return physical / page * (page - 4) + physical % page; }
};

E57Reader::E57Reader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  const MappedFile f(path);
  const uint8_t* b = f.data();
  const size_t size = f.size();
  PM_CHECK(size >= kHeaderBytes && std::memcmp(b, "ASTM-E57", 8) == 0, path,
           ": expected an E57 file starting with \"ASTM-E57\", got ",
           size < 8 ? "fewer than 8 bytes" : "another signature");
  info_.version_major = static_cast<int>(load<uint32_t>(b + 8));
  info_.version_minor = static_cast<int>(load<uint32_t>(b + 12));
  info_.physical_length = load<uint64_t>(b + 16);
  info_.xml_offset = load<uint64_t>(b + 24);
  info_.xml_length = load<uint64_t>(b + 32);
  info_.page_size = load<uint64_t>(b + 40);
  PM_CHECK(info_.version_major == 1, path, ": expected E57 version 1.x, got ", info_.version_major, ".",
           info_.version_minor);
  PM_CHECK(info_.page_size >= 64 && info_.page_size <= (uint64_t{1} << 24), path,
           ": expected an E57 page size of 64 B to 16 MiB, got ", info_.page_size);
  PM_CHECK(info_.physical_length == size, path, ": the header gives a file length of ", info_.physical_length,
           " bytes, the file has ", size, " (truncated or appended to)");
  const uint64_t page = info_.page_size;
  PM_CHECK(size % page == 0, path, ": expected whole pages of ", page, " bytes, got ", size, " bytes");
  impl_->page = page;
  // Every page's CRC-32C (big-endian in its last 4 bytes), and the logical stream without them.
  const uint64_t pages = size / page;
  impl_->logical.resize(pages * (page - 4) + 16, 0);  // 16 zero bytes: padding for the bit readers
  for (uint64_t p = 0; p < pages; ++p) {
    const uint8_t* pg = b + p * page;
    const uint32_t want = crc32c(pg, page - 4);
    const uint32_t got = (uint32_t{pg[page - 4]} << 24) | (uint32_t{pg[page - 3]} << 16) |
                         (uint32_t{pg[page - 2]} << 8) | uint32_t{pg[page - 1]};
    PM_CHECK(want == got, path, ": page ", p, " (bytes ", p * page, "..", (p + 1) * page - 1,
             "): CRC-32C check failed (stored ", fmt::format("{:08x}", got), ", computed ", fmt::format("{:08x}", want),
             "): the file is damaged");
    std::memcpy(impl_->logical.data() + p * (page - 4), pg, page - 4);
  }
  const uint64_t logical_size = pages * (page - 4);
  const uint64_t xml_at = impl_->to_logical(info_.xml_offset);
  PM_CHECK(info_.xml_offset < size && info_.xml_length <= logical_size - xml_at && info_.xml_length > 0, path,
           ": expected the XML section (", info_.xml_length, " bytes at byte ", info_.xml_offset, ") within the file");
  const E57Xml& xml = e57_xml();
  const std::string error = xml.parse(impl_->logical.data() + xml_at, info_.xml_length, path, info_);
  if (!error.empty()) fail(error);
}

E57Reader::~E57Reader() = default;

E57ScanData E57Reader::read_scan(size_t index) const {
  PM_CHECK(index < info_.scans.size(), impl_->path, ": expected a scan index below ", info_.scans.size(), ", got ",
           index);
  const E57Scan& s = info_.scans[index];
  const std::string where = fmt::format("{}: data3D[{}] \"{}\"", impl_->path, index, s.name);
  const std::vector<uint8_t>& L = impl_->logical;
  const uint64_t logical_size = L.size() - 16;
  const size_t nf = s.prototype.size();
  E57ScanData out;
  out.values.resize(nf);
  if (s.record_count == 0) return out;
  PM_CHECK(s.file_offset < info_.physical_length, where, ": expected the binary section within the file, got byte ",
           s.file_offset);
  const uint64_t sec = impl_->to_logical(s.file_offset);
  PM_CHECK(sec + kSectionHeader <= logical_size && L[sec] == 1, where,
           ": expected a CompressedVector section (id 1) at byte ", s.file_offset, ", got ",
           sec + kSectionHeader <= logical_size ? "id " + std::to_string(L[sec]) : "the end of the file");
  const uint64_t sec_len = load<uint64_t>(L.data() + sec + 8);
  const uint64_t data_phys = load<uint64_t>(L.data() + sec + 16);
  PM_CHECK(sec_len <= logical_size - sec && data_phys < info_.physical_length, where, ": the section header (", sec_len,
           " bytes, data at byte ", data_phys, ") runs past the file");
  const uint64_t index_phys = load<uint64_t>(L.data() + sec + 24);
  uint64_t sec_end = sec + sec_len;
  // The index packets (at indexPhysicalOffset, after the data) only help seeking: not walked.
  if (index_phys != 0 && index_phys < info_.physical_length)
    sec_end = std::min(sec_end, std::max(impl_->to_logical(index_phys), sec + kSectionHeader));
  uint64_t at = impl_->to_logical(data_phys);
  PM_CHECK(at >= sec + kSectionHeader && at <= sec_end, where, ": expected the data packets inside the section");
  // Each field's bytestream, concatenated over the data packets.
  std::vector<std::vector<uint8_t>> streams(nf);
  while (at + 4 <= sec_end) {
    const uint8_t type = L[at];
    const uint64_t len = uint64_t{load<uint16_t>(L.data() + at + 2)} + 1;
    PM_CHECK(at + len <= sec_end, where, ": packet at logical byte ", at, " (", len,
             " bytes) runs past the end of its section");
    if (type == 0) {
      ++out.index_packets;
    } else if (type == 2) {
      ++out.empty_packets;
    } else if (type == 1) {
      ++out.data_packets;
      PM_CHECK(len >= kPacketHeader, where, ": data packet at logical byte ", at, ": too short (", len, " bytes)");
      const uint16_t count = load<uint16_t>(L.data() + at + 4);
      PM_CHECK(count == nf, where, ": data packet at logical byte ", at, ": expected ", nf,
               " bytestreams (one per prototype field), got ", count);
      uint64_t buf = at + kPacketHeader + 2 * uint64_t{count};
      PM_CHECK(buf <= at + len, where, ": data packet at logical byte ", at, ": bytestream lengths run past it");
      for (size_t k = 0; k < nf; ++k) {
        const uint16_t blen = load<uint16_t>(L.data() + at + kPacketHeader + 2 * k);
        PM_CHECK(buf + blen <= at + len, where, ": data packet at logical byte ", at, ": bytestream ", k,
                 " runs past the packet");
        streams[k].insert(streams[k].end(), L.data() + buf, L.data() + buf + blen);
        buf += blen;
      }
    } else {
      fail(cat(where, ": packet at logical byte ", at, ": expected type 0 (index), 1 (data) or 2 (empty), got ",
               int{type}));
    }
    at += len;
  }
  int bits_per_record = 0;
  for (size_t k = 0; k < nf; ++k) {
    const E57Field& f = s.prototype[k];
    bits_per_record += f.bits;
    const double need = static_cast<double>(s.record_count) * f.bits;
    PM_CHECK(need <= 8.0 * static_cast<double>(streams[k].size()), where, ": field ", f.name, ": ", s.record_count,
             " records of ", f.bits, " bits need ", fmt::format("{:.0f}", std::ceil(need / 8)), " bytes, the file has ",
             streams[k].size(), " (truncated scan or wrong recordCount)");
  }
  PM_CHECK(bits_per_record > 0 || s.record_count <= kMaxZeroBitRecords, where, ": ", s.record_count,
           " records with no stored bits: expected at most ", kMaxZeroBitRecords);
  for (size_t k = 0; k < nf; ++k) {
    streams[k].resize(streams[k].size() + 16, 0);
    unpack(streams[k], s.prototype[k], s.record_count, out.values[k]);
  }
  return out;
}

namespace {

// Where a scan's coordinates, invalid state and colours are among its prototype fields (-1: absent).
struct ScanFields {
  int cx, cy, cz, sr, sa, se;
  bool cartesian;
  int state;
  int colour[3];
};

ScanFields scan_fields(const std::string& path, size_t k, const E57Scan& s) {
  ScanFields f;
  f.cx = s.field("cartesianX"), f.cy = s.field("cartesianY"), f.cz = s.field("cartesianZ");
  f.sr = s.field("sphericalRange"), f.sa = s.field("sphericalAzimuth"), f.se = s.field("sphericalElevation");
  f.cartesian = f.cx >= 0 && f.cy >= 0 && f.cz >= 0;
  const bool spherical = f.sr >= 0 && f.sa >= 0 && f.se >= 0;
  PM_CHECK(f.cartesian || spherical, path, ": data3D[", k, "] \"", s.name,
           "\": expected cartesianX/Y/Z or sphericalRange/Azimuth/Elevation fields, got neither");
  f.state = f.cartesian ? s.field("cartesianInvalidState") : s.field("sphericalInvalidState");
  f.colour[0] = s.field("colorRed"), f.colour[1] = s.field("colorGreen"), f.colour[2] = s.field("colorBlue");
  return f;
}

// Each colour channel's range, from the scan's limits or else its field's integer range.
struct ColourRange {
  double lo[3], span[3];
};

ColourRange colour_range(const E57Scan& s, const ScanFields& fields) {
  const char* cname[3] = {"Red", "Green", "Blue"};
  ColourRange r;
  for (int c = 0; c < 3; ++c) {
    const E57Field* f = fields.colour[c] >= 0 ? &s.prototype[static_cast<size_t>(fields.colour[c])] : nullptr;
    const auto mn = s.color_limits.find(std::string("color") + cname[c] + "Minimum");
    const auto mx = s.color_limits.find(std::string("color") + cname[c] + "Maximum");
    r.lo[c] = mn != s.color_limits.end()               ? mn->second
              : f && f->type != E57Field::Type::kFloat ? static_cast<double>(f->int_min)
                                                       : 0.0;
    const double hi = mx != s.color_limits.end()               ? mx->second
                      : f && f->type != E57Field::Type::kFloat ? static_cast<double>(f->int_max)
                                                               : 1.0;
    r.span[c] = hi > r.lo[c] ? hi - r.lo[c] : 1.0;
  }
  return r;
}

using Matrix3 = std::array<std::array<double, 3>, 3>;

// Rotation matrix of the unit quaternion (w, x, y, z).
Matrix3 rotation_matrix(const std::array<double, 4>& q) {
  return {{{1 - 2 * (q[2] * q[2] + q[3] * q[3]), 2 * (q[1] * q[2] - q[0] * q[3]), 2 * (q[1] * q[3] + q[0] * q[2])},
           {2 * (q[1] * q[2] + q[0] * q[3]), 1 - 2 * (q[1] * q[1] + q[3] * q[3]), 2 * (q[2] * q[3] - q[0] * q[1])},
           {2 * (q[1] * q[3] - q[0] * q[2]), 2 * (q[2] * q[3] + q[0] * q[1]), 1 - 2 * (q[1] * q[1] + q[2] * q[2])}}};
}

struct ScanCounts {
  int64_t kept = 0, invalid = 0;
};

// The scan's valid records, posed, appended to xyz (and to rgb, grey where the scan has no colour,
// when any scan has colour).
ScanCounts append_scan_points(const E57Scan& s, const E57ScanData& d, const ScanFields& f, bool any_colour,
                              std::vector<double>& xyz, std::vector<uint8_t>& rgb) {
  const ColourRange cr = colour_range(s, f);
  const Matrix3 R = rotation_matrix(s.rotation);
  ScanCounts counts;
  for (uint64_t i = 0; i < s.record_count; ++i) {
    if (f.state >= 0 && d.values[static_cast<size_t>(f.state)][i] != 0) {
      ++counts.invalid;
      continue;
    }
    double p[3];
    if (f.cartesian) {
      p[0] = d.values[static_cast<size_t>(f.cx)][i];
      p[1] = d.values[static_cast<size_t>(f.cy)][i];
      p[2] = d.values[static_cast<size_t>(f.cz)][i];
    } else {
      const double r = d.values[static_cast<size_t>(f.sr)][i], az = d.values[static_cast<size_t>(f.sa)][i],
                   el = d.values[static_cast<size_t>(f.se)][i];
      p[0] = r * std::cos(el) * std::cos(az);
      p[1] = r * std::cos(el) * std::sin(az);
      p[2] = r * std::sin(el);
    }
    for (size_t a = 0; a < 3; ++a) xyz.push_back(R[a][0] * p[0] + R[a][1] * p[1] + R[a][2] * p[2] + s.translation[a]);
    if (any_colour)
      for (int c = 0; c < 3; ++c) {
        const double v = f.colour[c] >= 0
                             ? (d.values[static_cast<size_t>(f.colour[c])][i] - cr.lo[c]) / cr.span[c] * 255.0
                             : 0.5 * 255.0;
        rgb.push_back(static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L)));
      }
    ++counts.kept;
  }
  return counts;
}

// The summary's line for scan k.
std::string scan_summary(size_t k, const E57Scan& s, bool cartesian, const ScanCounts& counts) {
  const auto& q = s.rotation;
  std::string line =
      fmt::format("scan {} \"{}\" {}: {} records, {} kept, {} invalid; {} coordinates; fields", k, s.name, s.guid,
                  s.record_count, counts.kept, counts.invalid, cartesian ? "cartesian" : "spherical");
  for (const auto& f : s.prototype) line += " " + f.name;
  line += s.has_pose ? fmt::format("; pose rotation ({:g} {:g} {:g} {:g}) translation ({:g} {:g} {:g})", q[0], q[1],
                                   q[2], q[3], s.translation[0], s.translation[1], s.translation[2])
                     : "; no pose";
  if (s.index_bounds.count("rowMaximum") && s.index_bounds.count("columnMaximum"))
    line += fmt::format("; grid {} rows x {} columns{}", s.index_bounds.at("rowMaximum") + 1,
                        s.index_bounds.at("columnMaximum") + 1, s.grouped_by_line ? " (grouped by line)" : "");
  return line + "\n";
}

// A room of the points in double, shifted so that their minimum corner is the origin.
Room room_at_min_corner(const std::string& path, const std::vector<double>& xyz, std::vector<uint8_t> rgb) {
  Room room;
  room.name = fs::path(path).stem().string();
  const size_t n = xyz.size() / 3;
  for (size_t a = 0; a < 3 && n > 0; ++a) {
    double m = std::numeric_limits<double>::max();
    for (size_t i = 0; i < n; ++i) m = std::min(m, xyz[3 * i + a]);
    room.origin[a] = m;
  }
  room.xyz.resize(3 * n);
  for (size_t i = 0; i < 3 * n; ++i) room.xyz[i] = static_cast<float>(xyz[i] - room.origin[i % 3]);
  room.rgb = std::move(rgb);
  return room;
}

}  // namespace

Room read_e57_room(const std::string& path, std::string* summary) {
  const E57Reader reader(path);
  const E57Info& info = reader.info();
  std::vector<double> xyz;
  std::vector<uint8_t> rgb;
  bool any_colour = false;
  for (const E57Scan& s : info.scans) any_colour |= s.field("colorRed") >= 0;
  std::string report =
      fmt::format("E57 {}.{}, {} scan(s), {} image(s), page size {}, every page's CRC-32C checked\n",
                  info.version_major, info.version_minor, info.scans.size(), info.images, info.page_size);
  if (!info.library_version.empty()) report += "written by " + info.library_version + "\n";
  for (size_t k = 0; k < info.scans.size(); ++k) {
    const E57Scan& s = info.scans[k];
    const E57ScanData d = reader.read_scan(k);
    const ScanFields f = scan_fields(path, k, s);
    const ScanCounts counts = append_scan_points(s, d, f, any_colour, xyz, rgb);
    report += scan_summary(k, s, f.cartesian, counts);
    if (any_colour && f.colour[0] < 0)
      log::warn("{}: scan {} \"{}\" has no colour while others have: its points are grey", path, k, s.name);
  }
  Room room = room_at_min_corner(path, xyz, std::move(rgb));
  report += fmt::format("origin subtracted (scan coordinates = xyz + origin): {:.3f} {:.3f} {:.3f}\n", room.origin[0],
                        room.origin[1], room.origin[2]);
  if (summary) *summary = report;
  return room;
}

}  // namespace pointmaml
