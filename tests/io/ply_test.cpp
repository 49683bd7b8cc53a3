#include "pointmaml/io/ply.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "io/io_fixture.h"
#include "pointmaml/core/check.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using ::testing::HasSubstr;

namespace {

class PlyTest : public pointmaml::testing::TempDirTest {};

template <typename T>
std::string be(T v) {  // big-endian bytes of v
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  std::reverse(b, b + sizeof(T));
  return std::string(b, sizeof(T));
}
template <typename T>
std::string le(T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  return std::string(b, sizeof(T));
}

TEST_F(PlyTest, BigEndianWrittenByHandWithDoubleXyzAndFaces) {
  std::string s =
      "ply\nformat binary_big_endian 1.0\ncomment by hand\nelement vertex 2\nproperty double x\n"
      "property double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty "
      "uchar blue\n"
      "property short label\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  s += be(1.5) + be(-2.25) + be(3.0) + "\x0a\x14\x1e" + be<int16_t>(7);
  s += be(0.125) + be(1e3) + be(-0.5) + std::string("\xff\x00\x01", 3) + std::string("\x00\x0c", 2);
  s += std::string("\x03", 1) + be<int32_t>(0) + be<int32_t>(1) + be<int32_t>(0);
  PlyReadReport report;
  const Room r = read_ply(put("be.ply", s), &report);
  EXPECT_EQ(report.format, "binary_big_endian");
  EXPECT_EQ(report.label_property, "label");
  ASSERT_EQ(r.size(), 2);
  EXPECT_EQ(r.xyz, (std::vector<float>{1.5f, -2.25f, 3.0f, 0.125f, 1000.0f, -0.5f}));
  EXPECT_EQ(r.rgb, (std::vector<uint8_t>{10, 20, 30, 255, 0, 1}));
  EXPECT_EQ(r.label, (std::vector<int32_t>{7, 12}));
}

TEST_F(PlyTest, AsciiWithExtraPropertiesElementsAndFloatLabel) {
  const std::string s =
      "ply\r\nformat ascii 1.0\r\nelement camera 1\r\nproperty float fov\r\nelement vertex 3\r\n"
      "property float nx\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nproperty "
      "float scalar_Label\r\n"
      "property list uchar float extra\r\nelement face 2\r\nproperty list uchar int "
      "vertex_indices\r\n"
      "property uchar flags\r\nend_header\r\n"
      "60\r\n"
      "9 1 2 3 4 2 0.5 0.5\r\n"
      "9 -1 -2 -3 0 0\r\n"
      "\r\n"
      "9 1e2 +2 3.5e-1 12.0 1 7\r\n"
      "3 0 1 2 1\r\n4 0 1 2 2 0\r\n";
  PlyReadReport report;
  const Room r = read_ply(put("a.ply", s), &report);
  EXPECT_EQ(report.format, "ascii");
  EXPECT_EQ(report.label_property, "scalar_Label");
  EXPECT_EQ(report.elements.size(), 3u);
  ASSERT_EQ(r.size(), 3);
  EXPECT_EQ(r.xyz, (std::vector<float>{1, 2, 3, -1, -2, -3, 100, 2, 0.35f}));
  EXPECT_TRUE(r.rgb.empty());
  EXPECT_EQ(r.label, (std::vector<int32_t>{4, 0, 12}));
}

TEST_F(PlyTest, ColourTypesAreScaled) {
  // float 0..1 → ×255; ushort → /257; `class` is a label alias.
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nproperty float red\nproperty float green\nproperty float blue\n"
      "property uint class\nend_header\n";
  s += le(0.f) + le(0.f) + le(0.f) + le(1.0f) + le(0.5f) + le(0.0f) + le<uint32_t>(3);
  s += le(1.f) + le(1.f) + le(1.f) + le(0.2f) + le(0.0f) + le(1.0f) + le<uint32_t>(4);
  const Room f = read_ply(put("f.ply", s));
  EXPECT_EQ(f.rgb, (std::vector<uint8_t>{255, 128, 0, 51, 0, 255}));
  EXPECT_EQ(f.label, (std::vector<int32_t>{3, 4}));

  std::string u =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nproperty ushort red\nproperty ushort green\nproperty ushort "
      "blue\nend_header\n";
  u += le(0.f) + le(0.f) + le(0.f) + le<uint16_t>(65535) + le<uint16_t>(257 * 100) + le<uint16_t>(0);
  EXPECT_EQ(read_ply(put("u.ply", u)).rgb, (std::vector<uint8_t>{255, 100, 0}));

  // Floats holding 0..255 are recognised instead of saturating.
  std::string g =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "property float red\nproperty float green\nproperty float blue\nend_header\n0 0 0 10 20 30\n"
      "0 0 0 255 0 1\n";
  EXPECT_EQ(read_ply(put("g.ply", g)).rgb, (std::vector<uint8_t>{10, 20, 30, 255, 0, 1}));
}

TEST_F(PlyTest, WriteConfidenceAndLabelBinaryAndAscii) {
  Room room;
  room.xyz = {0.1f, 0.2f, 0.3f, -1e30f, 4.f, 5.f};
  room.rgb = {1, 2, 3, 250, 251, 252};
  room.label = {-1, 2147483647};
  const std::vector<float> conf = {0.25f, 0.75f};
  for (bool ascii : {false, true}) {
    PlyWriteOptions o;
    o.ascii = ascii;
    o.confidence = &conf;
    const std::string p = path(ascii ? "c_a.ply" : "c_b.ply");
    write_ply(p, room, o);
    PlyReadReport report;
    const Room back = read_ply(p, &report);
    EXPECT_EQ(back.xyz, room.xyz);
    EXPECT_EQ(back.rgb, room.rgb);
    EXPECT_EQ(back.label, room.label);
    ASSERT_EQ(report.elements.size(), 1u);
    EXPECT_THAT(report.elements[0], HasSubstr("float confidence"));
  }
  // Binary layout: 12 + 3 + 4 + 4 bytes per vertex after the header.
  const auto size = fs::file_size(path("c_b.ply"));
  std::ifstream in(path("c_b.ply"), std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(size - (all.find("end_header\n") + 11), 2u * 23u);
  float c1;
  std::memcpy(&c1, all.data() + all.size() - 4, 4);
  EXPECT_EQ(c1, 0.75f);

  const std::vector<float> wrong = {1.f};
  PlyWriteOptions bad;
  bad.confidence = &wrong;
  EXPECT_THAT(error_of([&] { write_ply(path("x.ply"), room, bad); }), HasSubstr("confidence of size P = 2, got 1"));
}

TEST_F(PlyTest, NanAndHugeValuesAreKeptNotCrashed) {
  const Room r = read_ply(put("n.ply",
                              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                              "property float z\nend_header\nnan 0 0\n1e30 -1e30 0\n0 inf 1\n"));
  ASSERT_EQ(r.size(), 3);
  EXPECT_TRUE(std::isnan(r.xyz[0]));
  EXPECT_EQ(r.xyz[3], 1e30f);
  EXPECT_TRUE(std::isinf(r.xyz[7]));
  // A double beyond float32 is refused with its place, not turned into garbage.
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double "
      "y\n"
      "property double z\nend_header\n";
  const size_t body = s.size();
  s += le(0.0) + le(1e300) + le(0.0);
  const std::string msg = error_of([&] { read_ply(put("d.ply", s)); });
  EXPECT_THAT(msg, HasSubstr("byte " + std::to_string(body)));
  EXPECT_THAT(msg, HasSubstr("does not fit in float32"));
}

const char* kHeader3 =
    "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n";

TEST_F(PlyTest, BadInputsSayWhatAndWhere) {
  const std::string h3 = kHeader3;
  const std::string v = le(1.f) + le(2.f) + le(3.f);
  // Empty file.
  EXPECT_THAT(error_of([&] { read_ply(put("e.ply", "")); }), HasSubstr("empty file"));
  // Not a PLY.
  EXPECT_THAT(error_of([&] { read_ply(put("m.ply", "plyx\n")); }), HasSubstr("header line 1: expected 'ply'"));
  // Truncated binary body: 2 of 3 vertices; the message names the byte where data runs out.
  {
    const std::string msg = error_of([&] { read_ply(put("t.ply", h3 + v + v)); });
    EXPECT_THAT(msg, HasSubstr("byte " + std::to_string(h3.size())));
    EXPECT_THAT(msg, HasSubstr("truncated"));
  }
  // Header under-counting: 4 vertices of data for 3 declared.
  {
    const std::string msg = error_of([&] { read_ply(put("u.ply", h3 + v + v + v + v)); });
    EXPECT_THAT(msg, HasSubstr("byte " + std::to_string(h3.size() + 36)));
    EXPECT_THAT(msg, HasSubstr("element counts"));
  }
  // Trailing newline after the binary body is fine.
  EXPECT_EQ(read_ply(put("nl.ply", h3 + v + v + v + "\n")).size(), 3);
  // Truncated face list after the vertices.
  {
    std::string s =
        "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float "
        "y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    s += v + "\x03" + le<int32_t>(0);
    EXPECT_THAT(error_of([&] { read_ply(put("f.ply", s)); }), HasSubstr("face 0 of 1"));
  }
  // Ascii lying about the count both ways: path:line.
  {
    const std::string a =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n1 2 3\n4 5 6\n";
    EXPECT_THAT(error_of([&] { read_ply(put("a1.ply", a)); }), HasSubstr("expected 3 vertex lines"));
    EXPECT_THAT(error_of([&] { read_ply(put("a2.ply", a + "7 8 9\n1 1 1\n")); }),
                HasSubstr("a2.ply:11: expected the end of the file"));
    EXPECT_THAT(error_of([&] { read_ply(put("a3.ply", a + "7 8\n")); }),
                HasSubstr("a3.ply:10: vertex 2: expected a number for property 'z', got the end of the line"));
    EXPECT_THAT(error_of([&] { read_ply(put("a4.ply", a + "7 8 9 10\n")); }), HasSubstr("a4.ply:10"));
    // Non-numeric field.
    const std::string msg = error_of([&] { read_ply(put("a5.ply", a + "7 x8 9\n")); });
    EXPECT_THAT(msg, HasSubstr("a5.ply:10: vertex 2: expected a number for property 'y', got \"x8\""));
  }
  // Unknown type, missing x, x as a list, list of floats as count: header line numbers.
  EXPECT_THAT(error_of([&] {
                read_ply(put("ty.ply",
                             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty flaot y\n"
                             "property float z\nend_header\n1 2 3\n"));
              }),
              HasSubstr("header line 5: unknown property type \"flaot\""));
  EXPECT_THAT(error_of([&] {
                read_ply(put("nx.ply",
                             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nproperty float z\n"
                             "end_header\n1 2\n"));
              }),
              HasSubstr("header line 3: expected element 'vertex' to have a property 'x', got properties y z"));
  EXPECT_THAT(error_of([&] {
                read_ply(put("lx.ply",
                             "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\n"
                             "property float y\nproperty float z\nend_header\n1 1 2 3\n"));
              }),
              HasSubstr("'x' of element vertex to be a scalar, got a list"));
  EXPECT_THAT(
      error_of([&] {
        read_ply(put("lc.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\nend_header\n"));
      }),
      HasSubstr("header line 4: expected an integer list count type"));
  EXPECT_THAT(error_of([&] { read_ply(put("nf.ply", "ply\nelement vertex 0\nend_header\n")); }),
              HasSubstr("expected a 'format' line"));
  EXPECT_THAT(error_of([&] { read_ply(put("ne.ply", "ply\nformat ascii 1.0\nelement vertex 0\n")); }),
              HasSubstr("expected 'end_header'"));
  // A non-integer label.
  EXPECT_THAT(error_of([&] {
                read_ply(put("lb.ply",
                             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                             "property float z\nproperty float label\nend_header\n1 2 3 0.5\n"));
              }),
              HasSubstr("lb.ply:9: vertex 0: label: expected an integer label"));
  // A header declaring a billion vertices in a small file fails at once instead of allocating.
  EXPECT_THAT(error_of([&] {
                read_ply(put("big.ply",
                             "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\n"
                             "property float x\nproperty float y\nproperty float z\nend_header\n" +
                                 v));
              }),
              HasSubstr("declares 1000000000 vertex"));
}

TEST_F(PlyTest, OneMegabyteLineAndPathsThatAreNotFiles) {
  const std::string line(1 << 20, '7');
  const std::string msg = error_of([&] {
    read_ply(put("long.ply", std::string("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n") +
                                 "property float y\nproperty float z\nend_header\n" + line + "\n"));
  });
  EXPECT_THAT(msg, HasSubstr("long.ply:8"));
  EXPECT_LT(msg.size(), 400u);  // the line is quoted short, not copied whole
  // A 1 MB header line.
  EXPECT_THAT(error_of([&] { read_ply(put("longh.ply", "ply\n" + line + "\n")); }), HasSubstr("header line 2"));
  EXPECT_THAT(error_of([&] { read_ply(path("missing.ply")); }), HasSubstr("missing.ply: no such file"));
  EXPECT_THAT(error_of([&] { read_ply(dir_.string()); }), HasSubstr("expected a file, got a directory"));
  put("afile", "x");
  Room room;
  room.xyz = {1, 2, 3};
  EXPECT_THAT(error_of([&] { write_ply(path("afile") + "/out.ply", room); }), HasSubstr("to be a directory"));
}

}  // namespace
