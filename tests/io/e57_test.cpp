#include "pointmaml/io/e57.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "io/io_fixture.h"
#include "io/survey_truth.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/config.h"
#include "pointmaml/io/cloud_io.h"

using namespace pointmaml;
using ::testing::HasSubstr;

namespace {

class E57Test : public pointmaml::testing::TempDirTest {};

// truth.json names extension fields in Clark notation ("{namespace-uri}normalX"); the reader
// gives the local name.
std::string local_name(const std::string& s) {
  return s.substr(s.find('}') == std::string::npos ? 0 : s.find('}') + 1);
}
const Json& by_local_name(const Json& object, const std::string& name) {
  for (auto it = object.begin(); it != object.end(); ++it)
    if (local_name(it.key()) == name) return it.value();
  static const Json none;
  ADD_FAILURE() << "no " << name << " in " << object.dump();
  return none;
}

// A one-scan E57 file made here byte by byte (the spec's layout, independent of the reader):
// x y z as doubles, colorRed as an 8-bit Integer, intensity as a 10-bit ScaledInteger and
// cartesianInvalidState as a 2-bit Integer (bit-packed values cross byte boundaries), a pose.
struct TinyE57 {
  std::vector<double> x, y, z;
  std::vector<int> red, intensity, state;
  std::string pose =
      "<pose type=\"Structure\"><rotation type=\"Structure\"><w type=\"Float\">0.7071067811865476</w>"
      "<x type=\"Float\">0</x><y type=\"Float\">0</y><z type=\"Float\">0.7071067811865476</z></rotation>"
      "<translation type=\"Structure\"><x type=\"Float\">10</x><y type=\"Float\">20</y>"
      "<z type=\"Float\">30</z></translation></pose>";
  int64_t declared_records = -1;  // recordCount in the XML (-1: the true count)

  std::string bytes() const {
    const size_t n = x.size();
    auto le = [](auto v) { return std::string(reinterpret_cast<const char*>(&v), sizeof(v)); };
    auto pack = [&](const std::vector<int>& v, int bits) {
      std::string s((n * static_cast<size_t>(bits) + 7) / 8, '\0');
      for (size_t i = 0; i < n; ++i)
        for (int b = 0; b < bits; ++b)
          if (v[i] >> b & 1) {
            const size_t bit = i * static_cast<size_t>(bits) + static_cast<size_t>(b);
            s[bit / 8] = static_cast<char>(s[bit / 8] | (1 << (bit % 8)));
          }
      return s;
    };
    std::vector<std::string> streams(6);
    for (size_t i = 0; i < n; ++i) {
      streams[0] += le(x[i]);
      streams[1] += le(y[i]);
      streams[2] += le(z[i]);
    }
    streams[3] = pack(red, 8);
    streams[4] = pack(intensity, 10);
    streams[5] = pack(state, 2);
    std::string packet(6 + 2 * streams.size(), '\0');
    for (const auto& s : streams) packet += s;
    while (packet.size() % 4) packet += '\0';
    packet[0] = 1;
    const uint16_t len1 = static_cast<uint16_t>(packet.size() - 1), count = static_cast<uint16_t>(streams.size());
    std::memcpy(&packet[2], &len1, 2);
    std::memcpy(&packet[4], &count, 2);
    for (size_t k = 0; k < streams.size(); ++k) {
      const uint16_t l = static_cast<uint16_t>(streams[k].size());
      std::memcpy(&packet[6 + 2 * k], &l, 2);
    }
    auto physical = [](uint64_t logical) { return logical / 1020 * 1024 + logical % 1020; };
    std::string section = std::string(1, '\x01') + std::string(7, '\0') + le(uint64_t{32 + packet.size()}) +
                          le(uint64_t{physical(80)}) + le(uint64_t{0});
    const uint64_t xml_logical = 48 + section.size() + packet.size();
    const std::string xml = fmt::format(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<e57Root type=\"Structure\" "
        "xmlns=\"http://www.astm.org/COMMIT/E57/2010-e57-v1.0\"><guid type=\"String\">file-guid</guid>"
        "<data3D type=\"Vector\" allowHeterogeneousChildren=\"1\"><vectorChild type=\"Structure\">"
        "<guid type=\"String\">scan-guid</guid><name type=\"String\">tiny</name>{}"
        "<colorLimits type=\"Structure\"><colorRedMinimum type=\"Integer\">0</colorRedMinimum>"
        "<colorRedMaximum type=\"Integer\">200</colorRedMaximum></colorLimits>"
        "<points type=\"CompressedVector\" fileOffset=\"48\" recordCount=\"{}\"><prototype type=\"Structure\">"
        "<cartesianX type=\"Float\"/><cartesianY type=\"Float\" precision=\"double\"/><cartesianZ type=\"Float\"/>"
        "<colorRed type=\"Integer\" minimum=\"0\" maximum=\"255\"/>"
        "<intensity type=\"ScaledInteger\" minimum=\"0\" maximum=\"1023\" scale=\"0.001\" offset=\"0.5\"/>"
        "<cartesianInvalidState type=\"Integer\" minimum=\"0\" maximum=\"2\"/></prototype>"
        "<codecs type=\"Vector\"/></points></vectorChild></data3D></e57Root>\n",
        pose, declared_records >= 0 ? declared_records : static_cast<int64_t>(n));
    std::string logical(48, '\0');
    logical += section + packet + xml;
    while (logical.size() % 1020) logical += '\0';
    const uint64_t pages = logical.size() / 1020;
    std::memcpy(&logical[0], "ASTM-E57", 8);
    const uint32_t major = 1, minor = 0;
    std::memcpy(&logical[8], &major, 4);
    std::memcpy(&logical[12], &minor, 4);
    const uint64_t head[4] = {pages * 1024, physical(xml_logical), xml.size(), 1024};
    std::memcpy(&logical[16], head, 32);
    std::string file;
    for (uint64_t p = 0; p < pages; ++p) {
      const std::string page = logical.substr(p * 1020, 1020);
      const uint32_t c = crc32c(reinterpret_cast<const uint8_t*>(page.data()), page.size());
      file += page;
      for (int s = 24; s >= 0; s -= 8) file += static_cast<char>(c >> s & 0xFF);
    }
    return file;
  }
};

TinyE57 tiny() {
  TinyE57 t;
  t.x = {0, 1, 2, 3.5, -1, 0.25, 7};
  t.y = {0, 0, 1, -2, 4, 0.5, 7};
  t.z = {0, 1, 0, 2, 3, 0.75, 7};
  t.red = {0, 100, 200, 255, 50, 1, 9};
  t.intensity = {0, 1023, 512, 3, 700, 1, 9};
  t.state = {0, 0, 0, 0, 0, 0, 2};  // the last point is invalid
  return t;
}

TEST(Crc32c, KnownVectorAndLengths) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32c(reinterpret_cast<const uint8_t*>(s.data()), s.size()), 0xE3069283u);
  EXPECT_EQ(crc32c(nullptr, 0), 0u);
  std::string zeros(32, '\0');
  EXPECT_EQ(crc32c(reinterpret_cast<const uint8_t*>(zeros.data()), 32), 0x8A9136AAu);  // RFC 3720 B.4
}

TEST_F(E57Test, TinyFileMadeHereDecodesExactly) {
  const TinyE57 t = tiny();
  const std::string f = put("tiny.e57", t.bytes());
  const E57Reader r(f);
  ASSERT_EQ(r.info().scans.size(), 1u);
  const E57Scan& s = r.info().scans[0];
  EXPECT_EQ(s.name, "tiny");
  EXPECT_EQ(s.guid, "scan-guid");
  EXPECT_EQ(r.info().guid, "file-guid");
  EXPECT_EQ(s.record_count, 7u);
  ASSERT_EQ(s.prototype.size(), 6u);
  EXPECT_EQ(s.prototype[4].bits, 10);
  const E57ScanData d = r.read_scan(0);
  EXPECT_EQ(d.data_packets, 1);
  for (size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(d.values[0][i], t.x[i]);
    EXPECT_EQ(d.values[3][i], t.red[i]);
    EXPECT_NEAR(d.values[4][i], t.intensity[i] * 0.001 + 0.5, 1e-12);
    EXPECT_EQ(d.values[5][i], t.state[i]);
  }
  // As a Room: the invalid point dropped, the pose (90° about z, then +10 +20 +30) applied,
  // colour scaled by colorLimits (0..200 → 0..255).
  const Room room = read_cloud(f);
  ASSERT_EQ(room.size(), 6);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR(room.xyz[3 * i] + room.origin[0], -t.y[i] + 10, 1e-5);
    EXPECT_NEAR(room.xyz[3 * i + 1] + room.origin[1], t.x[i] + 20, 1e-5);
    EXPECT_NEAR(room.xyz[3 * i + 2] + room.origin[2], t.z[i] + 30, 1e-5);
    EXPECT_EQ(room.rgb[3 * i], std::min(255L, std::lround(t.red[i] / 200.0 * 255)));
  }
  EXPECT_NEAR(room.origin[0], 6.0, 1e-9);
  EXPECT_FALSE(room.has_label());
  EXPECT_THAT(describe_cloud(f), HasSubstr("7 records, 6 kept, 1 invalid"));
}

TEST_F(E57Test, DamagedFilesAreRefusedClearly) {
  const TinyE57 t = tiny();
  std::string good = t.bytes();
  std::string flipped = good;
  flipped[200] = static_cast<char>(flipped[200] ^ 1);
  EXPECT_THAT(error_of([&] { E57Reader(put("crc.e57", flipped)); }), HasSubstr("page 0 (bytes 0..1023): CRC-32C"));
  EXPECT_THAT(error_of([&] { E57Reader(put("cut.e57", good.substr(0, 1024))); }), HasSubstr("truncated or appended"));
  EXPECT_THAT(error_of([&] { E57Reader(put("sig.e57", "ASTM-E58" + good.substr(8))); }), HasSubstr("ASTM-E57"));
  TinyE57 lying = t;
  lying.declared_records = 1000000;
  EXPECT_THAT(error_of([&] { read_cloud(put("count.e57", lying.bytes())); }), HasSubstr("wrong recordCount"));
  lying.declared_records = int64_t{1} << 62;  // found by fuzzing: the message itself overflowed
  EXPECT_THAT(error_of([&] { read_cloud(put("huge.e57", lying.bytes())); }), HasSubstr("wrong recordCount"));
  TinyE57 bad_pose = t;
  bad_pose.pose = "<pose type=\"Structure\"><rotation type=\"Structure\"><w type=\"Float\">zero</w></rotation></pose>";
  EXPECT_THAT(error_of([&] { E57Reader(put("pose.e57", bad_pose.bytes())); }), HasSubstr("expected a number"));
}

// Every figure of truth.json for every E57 sample: header, scans, prototypes, poses, decoded ranges,
// first/last records, integer sums and histograms, valid points and their bounds.
TEST_F(E57Test, EveryRealSampleMatchesTheIndependentDecode) {
  PM_SKIP_WITHOUT_SHARED(dir, "survey_formats/truth.json");
  int checked = 0;
  for (const auto& [full, file, t] : pointmaml::testing::survey_truth(dir, "e57/")) {
    SCOPED_TRACE(file);
    if (!t["bad_crc_pages"].empty()) {
      EXPECT_THAT(error_of([&] { read_cloud(full); }), HasSubstr("CRC-32C check failed"));
      ++checked;
      continue;
    }
    const E57Reader r(full);
    const E57Info& info = r.info();
    EXPECT_EQ(info.physical_length, t["filePhysicalLength"].get<uint64_t>());
    EXPECT_EQ(info.xml_offset, t["xmlPhysicalOffset"].get<uint64_t>());
    EXPECT_EQ(info.xml_length, t["xmlLogicalLength"].get<uint64_t>());
    EXPECT_EQ(info.page_size, t["pageSize"].get<uint64_t>());
    EXPECT_EQ(info.guid, t["root"]["guid"].get<std::string>());
    EXPECT_EQ(info.images, static_cast<int>(t["images2D"].size()));
    ASSERT_EQ(info.scans.size(), t["data3D"].size());
    int64_t valid_total = 0;
    for (size_t k = 0; k < info.scans.size(); ++k) {
      const E57Scan& s = info.scans[k];
      const Json& ts = t["data3D"][k];
      SCOPED_TRACE(k);
      EXPECT_EQ(s.guid, ts["guid"].get<std::string>());
      EXPECT_EQ(s.name, ts["name"].is_null() ? "" : ts["name"].get<std::string>());
      EXPECT_EQ(s.record_count, ts["recordCount"].get<uint64_t>());
      EXPECT_EQ(s.file_offset, ts["fileOffset"].get<uint64_t>());
      ASSERT_EQ(s.prototype.size(), ts["prototype"].size());
      for (size_t f = 0; f < s.prototype.size(); ++f) {
        const Json& tf = ts["prototype"][f];
        EXPECT_EQ(s.prototype[f].name, local_name(tf["name"].get<std::string>()));
        const char* type[] = {"Float", "Integer", "ScaledInteger"};
        EXPECT_EQ(type[static_cast<int>(s.prototype[f].type)], tf["type"].get<std::string>());
        if (tf.contains("precision")) EXPECT_EQ(s.prototype[f].single, tf["precision"] == "single");
        if (tf["type"] != "Float" && tf.contains("minimum"))
          EXPECT_EQ(s.prototype[f].int_min, tf["minimum"].get<int64_t>());
        if (tf.contains("scale")) EXPECT_DOUBLE_EQ(s.prototype[f].scale, tf["scale"].get<double>());
      }
      EXPECT_EQ(s.has_pose, !ts["pose"].is_null());
      if (!ts["pose"].is_null()) {
        if (ts["pose"].contains("translation_xyz"))
          for (size_t a = 0; a < 3; ++a)
            EXPECT_DOUBLE_EQ(s.translation[a], ts["pose"]["translation_xyz"][a].get<double>());
        if (ts["pose"].contains("rotation_wxyz"))
          for (size_t a = 0; a < 4; ++a)
            EXPECT_NEAR(s.rotation[a], ts["pose"]["rotation_wxyz"][a].get<double>(), 1e-12);
        else
          EXPECT_EQ(s.rotation, (std::array<double, 4>{1, 0, 0, 0}));
      }
      const Json& b = ts["binary"];
      const E57ScanData d = r.read_scan(k);
      EXPECT_EQ(d.data_packets, b["packets"]["data"].get<int64_t>());
      EXPECT_EQ(d.index_packets, b["packets"]["index"].get<int64_t>());
      for (size_t f = 0; f < s.prototype.size(); ++f) {
        const std::string& name = s.prototype[f].name;
        const auto [lo, hi] = std::minmax_element(d.values[f].begin(), d.values[f].end());
        EXPECT_NEAR(*lo, by_local_name(b["field_ranges"], name)["min"].get<double>(), 1e-12) << name;
        EXPECT_NEAR(*hi, by_local_name(b["field_ranges"], name)["max"].get<double>(), 1e-12) << name;
        if (b["integer_sums"].contains(name)) {
          double sum = 0;
          for (double v : d.values[f]) sum += v;
          EXPECT_EQ(sum, b["integer_sums"][name].get<double>()) << name;
        }
      }
      for (const Json& rec : b["first_and_last_records"]) {
        const size_t i = rec["record"].get<size_t>();
        for (size_t f = 0; f < s.prototype.size(); ++f)
          EXPECT_NEAR(d.values[f][i], by_local_name(rec, s.prototype[f].name).get<double>(), 1e-12)
              << s.prototype[f].name << " " << i;
      }
      for (auto it = b["small_integer_histograms"].begin(); it != b["small_integer_histograms"].end(); ++it) {
        const int f = s.field(it.key());
        std::map<std::string, int64_t> h, want;
        for (double v : d.values[static_cast<size_t>(f)]) ++h[std::to_string(static_cast<int64_t>(v))];
        for (auto jt = it.value().begin(); jt != it.value().end(); ++jt) want[jt.key()] = jt.value().get<int64_t>();
        EXPECT_EQ(h, want) << it.key();
      }
      valid_total += b.contains("valid_cartesian_points") ? b["valid_cartesian_points"].get<int64_t>()
                                                          : b["valid_spherical_points"].get<int64_t>();
    }
    // The Room: valid points of every scan, in one frame.
    const Room room = read_cloud(full);
    EXPECT_EQ(room.size(), valid_total);
    if (t["data3D"].size() == 1) {
      const Json& b = t["data3D"][0]["binary"];
      const Json bounds =
          b.contains("valid_cartesian_bounds") ? b["valid_cartesian_bounds"] : b["valid_spherical_as_cartesian_bounds"];
      const Json& pose = t["data3D"][0]["pose"];
      for (size_t a = 0; a < 3; ++a) {
        const double shift = pose.is_null() ? 0.0 : pose["translation_xyz"][a].get<double>();
        EXPECT_NEAR(room.origin[a], bounds[a][0].get<double>() + shift, 1e-9);
        float hi = -1e30f;
        for (int64_t i = 0; i < room.size(); ++i) hi = std::max(hi, room.xyz[static_cast<size_t>(3 * i) + a]);
        EXPECT_NEAR(hi, bounds[a][1].get<double>() - bounds[a][0].get<double>(), 1e-5);
      }
    }
    ++checked;
  }
  EXPECT_EQ(checked, 10);
}

}  // namespace
