#include "pointmaml/io/pcd.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <lzf.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>

#include "io/io_fixture.h"
#include "pointmaml/core/check.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using ::testing::HasSubstr;

namespace {

class PcdTest : public pointmaml::testing::TempDirTest {};

template <typename T>
std::string le(T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  return std::string(b, sizeof(T));
}

std::string data_dir() { return std::string(PM_SHARED_DIR) + "/data/"; }

// Expected values from an independent reader: /usr/bin/python3 with numpy and a pure-Python LZF
// decompressor (field-major layout), counting points whose x, y and z are all finite, splitting the
// mOSD labels into 1..9 (table) and >= 10 (objects), and summing the red byte ((rgba >> 16) & 255)
// and x of the kept points.
struct RealPcd {
  const char* file;
  int64_t points, finite, table, object, red_sum;
  double x_sum;
};
const RealPcd kMosd[] = {
    {"test43.pcd", 170986, 170986, 123873, 47113, 28573244, -8599.229},
    {"test44.pcd", 307200, 172274, 128494, 43780, 29923227, -7239.308},
    {"test45.pcd", 307200, 173769, 131214, 42555, 30740208, -9507.535},
    {"test46.pcd", 307200, 161099, 109159, 51940, 25068991, -13913.333},
    {"test47.pcd", 307200, 172207, 125369, 46838, 31637141, -7396.494},
    {"test48.pcd", 307200, 172940, 118785, 54155, 29422000, -10213.080},
    {"test49.pcd", 307200, 192061, 139079, 52982, 26604247, -2647.015},
    {"test50.pcd", 307200, 184757, 129814, 54943, 29028391, -5797.312},
};

TEST_F(PcdTest, MosdTabletopScenesExactCounts) {
  PM_SKIP_WITHOUT_SHARED(shared_, "mosd_tabletop");
  for (const RealPcd& e : kMosd) {
    SCOPED_TRACE(e.file);
    PcdReadReport report;
    const Room r = read_pcd(data_dir() + "mosd_tabletop/" + e.file, {}, &report);
    EXPECT_EQ(report.data, "binary_compressed");
    EXPECT_EQ(report.points, e.points);
    EXPECT_EQ(report.height, e.points == 307200 ? 480 : 1);
    EXPECT_EQ(report.dropped_non_finite, e.points - e.finite);
    ASSERT_EQ(r.size(), e.finite);
    ASSERT_EQ(r.label.size(), static_cast<size_t>(e.finite));
    ASSERT_EQ(r.rgb.size(), static_cast<size_t>(3 * e.finite));
    int64_t table = 0, object = 0, red = 0;
    double xs = 0;
    for (int64_t i = 0; i < r.size(); ++i) {
      table += r.label[i] >= 1 && r.label[i] <= 9;
      object += r.label[i] >= 10;
      red += r.rgb[3 * i];
      xs += r.xyz[3 * i];
    }
    EXPECT_EQ(table, e.table);  // raw labels kept by default
    EXPECT_EQ(object, e.object);
    EXPECT_EQ(red, e.red_sum);
    EXPECT_NEAR(xs, e.x_sum, 0.01);
  }
}

TEST_F(PcdTest, MosdTwoClassOption) {
  PM_SKIP_WITHOUT_SHARED(shared_, "mosd_tabletop/test44.pcd");
  PcdReadOptions o;
  o.mosd_two_class = true;
  const Room r = read_pcd(data_dir() + "mosd_tabletop/test44.pcd", o);
  ASSERT_EQ(r.size(), 172274);
  EXPECT_EQ(std::count(r.label.begin(), r.label.end(), 0), 128494);
  EXPECT_EQ(std::count(r.label.begin(), r.label.end(), 1), 43780);
}

// The same option on a PCD written here (covered where ../shared is absent): 0 invalid (dropped),
// 1..9 the table, 10·k.. object k.
TEST_F(PcdTest, MosdTwoClassOptionOnAFileMadeHere) {
  const std::string body = "0 0 0 0\n3 1 0 0\n9 2 0 0\n10 3 0 0\n47 4 0 0\n";
  const std::string f = put("m.pcd",
                            "VERSION 0.7\nFIELDS label x y z\nSIZE 4 4 4 4\nTYPE U F F F\nCOUNT 1 1 1 1\n"
                            "WIDTH 5\nHEIGHT 1\nPOINTS 5\nDATA ascii\n" +
                                body);
  PcdReadOptions o;
  o.mosd_two_class = true;
  PcdReadReport report;
  const Room r = read_pcd(f, o, &report);
  EXPECT_EQ(r.label, (std::vector<int32_t>{0, 0, 1, 1}));
  EXPECT_EQ(report.dropped_unlabelled, 1);
  EXPECT_EQ(read_pcd(f).label, (std::vector<int32_t>{0, 3, 9, 10, 47}));
}

TEST_F(PcdTest, OrganisedCloudKeepsItsPixelsWhenAsked) {
  PM_SKIP_WITHOUT_SHARED(shared_, "mosd_tabletop/test44.pcd");
  PcdReadOptions keep;
  keep.drop_non_finite = false;
  PcdReadReport report;
  const Room r = read_pcd(data_dir() + "mosd_tabletop/test44.pcd", keep, &report);
  ASSERT_EQ(r.size(), 640 * 480);
  EXPECT_EQ(report.dropped_non_finite, 0);
  int64_t nan = 0;
  for (int64_t i = 0; i < r.size(); ++i) nan += std::isnan(r.xyz[3 * i]) ? 1 : 0;
  EXPECT_EQ(nan, 307200 - 172274);
}

TEST_F(PcdTest, UnlabelledRealScans) {
  PM_SKIP_WITHOUT_SHARED(shared_, "unlabeled_real");
  // Same independent reader as above.
  const Room a = read_pcd(data_dir() + "unlabeled_real/room_scan1.pcd");
  EXPECT_EQ(a.size(), 112586);
  EXPECT_FALSE(a.has_rgb());
  EXPECT_FALSE(a.has_label());
  EXPECT_FLOAT_EQ(*std::min_element(a.xyz.begin(), a.xyz.end()), -13.79978f);
  EXPECT_EQ(read_pcd(data_dir() + "unlabeled_real/room_scan2.pcd").size(), 112624);
  PcdReadReport report;
  const Room t = read_pcd(data_dir() + "unlabeled_real/table_scene_mug_stereo_textured.pcd", {}, &report);
  EXPECT_EQ(report.colour_field, "rgb");
  EXPECT_EQ(report.width * report.height, 307200);
  ASSERT_EQ(t.size(), 209280);
  int64_t sums[3] = {0, 0, 0};
  for (size_t i = 0; i < t.rgb.size(); ++i) sums[i % 3] += t.rgb[i];
  EXPECT_EQ(sums[0], 35454973);
  EXPECT_EQ(sums[1], 35504128);
  EXPECT_EQ(sums[2], 24300682);
}

TEST_F(PcdTest, AsciiOrganisedWithCountFieldsAndBothRgbSpellings) {
  // 2x2 organised cloud: one NaN pixel; a COUNT 3 field skipped; rgb as PCL's integer bits and
  // as the float value older writers print; a 0.6 header without VERSION.
  float packed;
  const uint32_t bits = (10u << 16) | (20u << 8) | 30u;
  std::memcpy(&packed, &bits, 4);
  const std::string s =
      "# .PCD v.6\nFIELDS x y z n rgb label\nSIZE 4 4 4 4 4 4\nTYPE F F F F F I\n"
      "COUNT 1 1 1 3 1 1\nWIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
      "1 2 3 0 0 1 " +
      std::to_string((1u << 16) | (2u << 8) | 3u) +
      " -4\r\n"
      "nan nan nan 0 0 0 0 0\n"
      "\n"
      "4 5 6 1 1 1 " +
      fmt::format("{}", packed) +
      " 7\n"
      "7 8 9 1 1 1 0 8\n";
  PcdReadReport report;
  const Room r = read_pcd(put("o.pcd", s), {}, &report);
  EXPECT_TRUE(report.version.empty());
  EXPECT_EQ(report.dropped_non_finite, 1);
  ASSERT_EQ(r.size(), 3);
  EXPECT_EQ(r.xyz, (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(r.rgb, (std::vector<uint8_t>{1, 2, 3, 10, 20, 30, 0, 0, 0}));
  EXPECT_EQ(r.label, (std::vector<int32_t>{-4, 7, 8}));
}

// Builds a binary_compressed body for fields x y z (F4) and label (U2), field-major.
std::string compressed_pcd(const std::vector<float>& xyz, const std::vector<uint16_t>& label) {
  const size_t n = label.size();
  std::string raw;
  for (int a = 0; a < 3; ++a)
    for (size_t i = 0; i < n; ++i) raw += le(xyz[3 * i + a]);
  for (size_t i = 0; i < n; ++i) raw += le(label[i]);
  std::string out(raw.size() * 2 + 16, '\0');
  const unsigned c =
      lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), &out[0], static_cast<unsigned>(out.size()));
  out.resize(c);
  return "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 2\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH " + std::to_string(n) +
         "\nHEIGHT 1\nPOINTS " + std::to_string(n) + "\nDATA binary_compressed\n" + le<uint32_t>(c) +
         le<uint32_t>(static_cast<uint32_t>(raw.size())) + out;
}

TEST_F(PcdTest, CompressedFieldMajorAndCorruption) {
  std::vector<float> xyz;
  std::vector<uint16_t> label;
  for (int i = 0; i < 200; ++i) {
    xyz.insert(xyz.end(), {i * 0.5f, -i * 1.f, 2.f});
    label.push_back(static_cast<uint16_t>(i % 5));
  }
  const std::string s = compressed_pcd(xyz, label);
  const Room r = read_pcd(put("c.pcd", s));
  EXPECT_EQ(r.xyz, xyz);
  EXPECT_EQ(r.label, std::vector<int32_t>(label.begin(), label.end()));
  // Truncated compressed data.
  EXPECT_THAT(error_of([&] { read_pcd(put("t.pcd", s.substr(0, s.size() - 10))); }), HasSubstr("truncated"));
  // Raw size disagreeing with POINTS.
  std::string lie = s;
  const size_t data_at = lie.find("binary_compressed\n") + 18;
  const std::string wrong = le<uint32_t>(1234);
  lie.replace(data_at + 4, 4, wrong);
  EXPECT_THAT(error_of([&] { read_pcd(put("l.pcd", lie)); }),
              HasSubstr("byte " + std::to_string(data_at + 4) + ": expected an uncompressed size of 200 points x 14"));
  // Garbage instead of LZF data.
  std::string bad = s;
  for (size_t k = data_at + 8; k < bad.size(); ++k) bad[k] = static_cast<char>(0xe0);
  EXPECT_THAT(error_of([&] { read_pcd(put("g.pcd", bad)); }), HasSubstr("LZF decompression"));
}

TEST_F(PcdTest, WriteReadBinaryAndAscii) {
  Room room;
  room.xyz = {0.1f, 0.2f, 0.3f, 1e30f, -4.f, 5.f, 7.f, 8.f, 9.f};
  room.rgb = {255, 128, 0, 1, 2, 3, 200, 201, 202};
  room.label = {0, 12, 3};
  for (bool ascii : {false, true}) {
    PcdWriteOptions o;
    o.ascii = ascii;
    const std::string p = path(ascii ? "a.pcd" : "b.pcd");
    write_pcd(p, room, o);
    PcdReadReport report;
    const Room back = read_pcd(p, {}, &report);
    EXPECT_EQ(back.xyz, room.xyz);
    EXPECT_EQ(back.rgb, room.rgb);
    EXPECT_EQ(back.label, room.label);
    EXPECT_EQ(report.fields, (std::vector<std::string>{"x", "y", "z", "rgb", "label"}));
    EXPECT_EQ(report.types, (std::vector<std::string>{"F", "F", "F", "F", "U"}));
  }
  room.label[0] = -1;  // needs a signed field
  write_pcd(path("s.pcd"), room);
  EXPECT_EQ(read_pcd(path("s.pcd")).label, room.label);
}

TEST_F(PcdTest, BadInputsSayWhatAndWhere) {
  const std::string head =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
      "POINTS 3\nDATA binary\n";
  const std::string v = le(1.f) + le(2.f) + le(3.f);
  EXPECT_THAT(error_of([&] { read_pcd(put("e.pcd", "")); }), HasSubstr("empty file"));
  {
    const std::string msg = error_of([&] { read_pcd(put("t.pcd", head + v + v)); });
    EXPECT_THAT(msg, HasSubstr("byte " + std::to_string(head.size())));
    EXPECT_THAT(msg, HasSubstr("expected 3 points x 12 bytes = 36 bytes of binary data, got 24"));
  }
  EXPECT_THAT(error_of([&] {
                read_pcd(put("wh.pcd",
                             "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 640\nHEIGHT 480\nPOINTS 1000\n"
                             "DATA ascii\n"));
              }),
              HasSubstr("expected POINTS = WIDTH x HEIGHT = 640 x 480 = 307200, got POINTS 1000"));
  EXPECT_THAT(
      error_of([&] { read_pcd(put("ty.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F D\nWIDTH 1\nDATA ascii\n1 2 3\n")); }),
      HasSubstr("header line 3: field 'z': expected TYPE F, U or I, got \"D\""));
  EXPECT_THAT(
      error_of([&] { read_pcd(put("sz.pcd", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n")); }),
      HasSubstr("header line 2: expected SIZE with 3 values"));
  EXPECT_THAT(
      error_of([&] { read_pcd(put("f2.pcd", "FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n")); }),
      HasSubstr("expected a float (TYPE F) of SIZE 4 or 8, got SIZE 2"));
  EXPECT_THAT(error_of([&] { read_pcd(put("nx.pcd", "FIELDS y z\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n2 3\n")); }),
              HasSubstr("header line 1: expected a field 'x' in FIELDS, got y z"));
  EXPECT_THAT(error_of([&] { read_pcd(put("kw.pcd", "ply\nformat ascii 1.0\n")); }),
              HasSubstr("header line 1: expected a PCD header keyword"));
  EXPECT_THAT(error_of([&] { read_pcd(put("nd.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n")); }),
              HasSubstr("expected a 'DATA ascii|binary|binary_compressed' line"));
  const std::string ah = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n";
  EXPECT_THAT(error_of([&] { read_pcd(put("a1.pcd", ah + "1 2 3\n")); }),
              HasSubstr("expected 2 point lines (POINTS), got the end of the file after 1"));
  EXPECT_THAT(error_of([&] { read_pcd(put("a2.pcd", ah + "1 2 3\n4 5 6\n7 8 9\n")); }),
              HasSubstr("a2.pcd:8: expected the end of the file after the 2 points"));
  EXPECT_THAT(error_of([&] { read_pcd(put("a3.pcd", ah + "1 2 3\n4 five 6\n")); }),
              HasSubstr("a3.pcd:7: field 'y': expected a number, got \"five\""));
  EXPECT_THAT(error_of([&] { read_pcd(put("a4.pcd", ah + "1 2 3\n4 5\n")); }),
              HasSubstr("a4.pcd:7: expected 3 values per point"));
  // A double beyond float32 and a 1 MB line.
  EXPECT_THAT(error_of([&] {
                read_pcd(put("big.pcd", "FIELDS x y z\nSIZE 8 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1e300 0 0\n"));
              }),
              HasSubstr("big.pcd:6: point 0: x = 1e+300 does not fit in float32"));
  const std::string msg = error_of([&] { read_pcd(put("long.pcd", ah + std::string(1 << 20, '1') + "\n")); });
  EXPECT_THAT(msg, HasSubstr("long.pcd:6: expected 3 values per point"));
  EXPECT_THAT(error_of([&] { read_pcd(path("none.pcd")); }), HasSubstr("none.pcd: no such file"));
  EXPECT_THAT(error_of([&] { read_pcd(dir_.string()); }), HasSubstr("expected a file, got a directory"));
  put("afile", "x");
  Room room;
  room.xyz = {1, 2, 3};
  EXPECT_THAT(error_of([&] { write_pcd(path("afile") + "/o.pcd", room); }), HasSubstr("to be a directory"));
}

}  // namespace
