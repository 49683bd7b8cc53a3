#include "pointmaml/io/text_points.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "io/io_fixture.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using ::testing::HasSubstr;

namespace {

class TextPointsTest : public pointmaml::testing::TempDirTest {};

std::string fixtures() { return std::string(PM_SHARED_DIR) + "/data/mmdet3d_fixtures/"; }

TEST_F(TextPointsTest, LayoutsByColumnCount) {
  const Room r3 = read_text_points(put("a.xyz", "1 2 3\n4 5 6\n"));
  EXPECT_EQ(r3.xyz, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_FALSE(r3.has_rgb());
  EXPECT_FALSE(r3.has_label());
  const Room r4 = read_text_points(put("b.txt", "1 2 3 4\n"));
  EXPECT_EQ(r4.label, (std::vector<int32_t>{4}));
  EXPECT_FALSE(r4.has_rgb());
  const Room r6 = read_text_points(put("c.txt", "1 2 3 10 20 30.4\n"));
  EXPECT_EQ(r6.rgb, (std::vector<uint8_t>{10, 20, 30}));
  EXPECT_FALSE(r6.has_label());
  const Room r7 = read_text_points(put("d.txt", "1 2 3 10 20 30 -2\n"));
  EXPECT_EQ(r7.rgb, (std::vector<uint8_t>{10, 20, 30}));
  EXPECT_EQ(r7.label, (std::vector<int32_t>{-2}));
}

TEST_F(TextPointsTest, SeparatorsCommentsHeaderCrlfAndPtsCount) {
  const std::string s =
      "# a comment\r\n// another\r\n//X,Y,Z,R,G,B\r\nx,y,z,red,green,blue,label\r\n\r\n"
      "1.5,\t2,3 ,1,2,3,4\r\n  +4e0 5 6\t7 8 9 10\r\n";
  TextReadReport report;
  const Room r = read_text_points(put("s.csv", s), {}, &report);
  EXPECT_EQ(report.header, "x,y,z,red,green,blue,label");
  EXPECT_EQ(report.columns, 7);
  EXPECT_EQ(report.label_column, 6);
  EXPECT_EQ(r.xyz, (std::vector<float>{1.5f, 2, 3, 4, 5, 6}));
  EXPECT_EQ(r.rgb, (std::vector<uint8_t>{1, 2, 3, 7, 8, 9}));
  EXPECT_EQ(r.label, (std::vector<int32_t>{4, 10}));
  // Leica .pts: a count line first.
  EXPECT_EQ(read_text_points(put("p.pts", "2\n1 2 3\n4 5 6\n")).size(), 2);
}

TEST_F(TextPointsTest, EightColumnFixtureWithLabelColumn) {
  PM_SKIP_WITHOUT_SHARED(shared_, "mmdet3d_fixtures");
  const std::string p = fixtures() + "s3dis_Area_1_office_2_xyzrgb_sem_ins.txt";
  const std::string msg = error_of([&] { read_text_points(p); });
  EXPECT_THAT(msg, HasSubstr(":1: expected 3, 4, 6 or 7 columns"));
  EXPECT_THAT(msg, HasSubstr("--label-column"));
  TextReadOptions o;
  o.label_column = 6;
  const Room r = read_text_points(p, o);
  ASSERT_EQ(r.size(), 100);
  EXPECT_TRUE(r.has_rgb());
  // Same points and labels as the .bin fixture and its semantic mask (the text was converted from
  // them).
  const Room b = read_bin_points(fixtures() + "s3dis/points/Area_1_office_2.bin");
  const auto mask = read_label_file(fixtures() + "s3dis/semantic_mask/Area_1_office_2.bin", 100);
  EXPECT_EQ(r.label, mask);
  EXPECT_EQ(r.rgb, b.rgb);
  for (size_t k = 0; k < r.xyz.size(); ++k) ASSERT_NEAR(r.xyz[k], b.xyz[k], 1e-6) << k;
  EXPECT_FLOAT_EQ(r.xyz[0], 0.151f);
  EXPECT_EQ(r.label[0], 2);
  // Instance ids instead, from column 7.
  o.label_column = 7;
  EXPECT_EQ(read_text_points(p, o).label, read_label_file(fixtures() + "s3dis/instance_mask/Area_1_office_2.bin", 100));
}

TEST_F(TextPointsTest, BinPointsAndLabelFiles) {
  PM_SKIP_WITHOUT_SHARED(shared_, "unlabeled_real/scannet_scene0000_00.bin");
  // 40,684 points: the file is 976,416 bytes = 40,684 x 6 float32 (README and numpy.fromfile
  // agree).
  const Room s = read_bin_points(std::string(PM_SHARED_DIR) + "/data/unlabeled_real/scannet_scene0000_00.bin");
  ASSERT_EQ(s.size(), 40684);
  EXPECT_TRUE(s.has_rgb());
  EXPECT_FLOAT_EQ(s.xyz[0], 3.0132768f);
  EXPECT_EQ(s.rgb[0], 123);
  // SemanticKITTI: x y z remission, labels in the low 16 bits (present: 0, 50, 52, 70, 71, 80).
  BinReadOptions kitti;
  kitti.columns = 4;
  const Room k = read_bin_points(fixtures() + "semantickitti/sequences/00/velodyne/000000.bin", kitti);
  ASSERT_EQ(k.size(), 50);
  EXPECT_FALSE(k.has_rgb());
  const auto kl = read_label_file(fixtures() + "semantickitti/sequences/00/labels/000000.label", 50);
  for (int32_t l : kl) EXPECT_TRUE(l == 0 || l == 50 || l == 52 || l == 70 || l == 71 || l == 80) << l;
  // Wrong column counts.
  EXPECT_THAT(error_of([&] { read_bin_points(put("odd.bin", std::string(28, '\0'))); }),
              HasSubstr("multiple of 6 float32 columns = 24 bytes per point, got 28 bytes"));
  BinReadOptions four;
  four.columns = 6;
  std::string wrong;
  for (float v : {1.f, 2.f, 3.f, 0.5f, 1.f, 2.f, 3.f, 0.7f, 1.f, 2.f, 3.f, 1e5f}) {
    char b[4];
    std::memcpy(b, &v, 4);
    wrong.append(b, 4);
  }
  EXPECT_THAT(error_of([&] { read_bin_points(put("w.bin", wrong), four); }),
              HasSubstr("point 1: expected a colour 0..255 in column 5, got 100000"));
  EXPECT_THAT(error_of([&] { read_bin_points(put("e.bin", "")); }), HasSubstr("empty file"));
  EXPECT_THAT(error_of([&] { read_label_file(fixtures() + "s3dis/semantic_mask/Area_1_office_2.bin", 99); }),
              HasSubstr("expected 99 labels (one per point of the cloud), got 100"));
  EXPECT_THAT(error_of([&] { read_label_file(put("l.npy", "x"), 1); }), HasSubstr("expected a label file ending in"));
  EXPECT_EQ(read_label_file(put("l.txt", "3\n# c\n-1\r\n"), 2), (std::vector<int32_t>{3, -1}));
  EXPECT_THAT(error_of([&] { read_label_file(put("m.txt", "3\n1.5\n"), 2); }),
              HasSubstr("m.txt:2: expected one integer label per line, got \"1.5\""));
}

TEST_F(TextPointsTest, WriteThreeDecimalsAndCsv) {
  Room room;
  room.xyz = {0.12345f, -1.0f, 2.5f};
  room.rgb = {1, 2, 3};
  room.label = {12};
  write_text_points(path("o.txt"), room);
  std::ifstream in(path("o.txt"));
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(all, "# x y z r g b label\n0.123 -1.000 2.500 1 2 3 12\n");
  TextWriteOptions csv;
  csv.separator = ',';
  write_text_points(path("o.csv"), room, csv);
  const Room back = read_text_points(path("o.csv"));
  EXPECT_EQ(back.rgb, room.rgb);
  EXPECT_EQ(back.label, room.label);
  EXPECT_FLOAT_EQ(back.xyz[0], 0.123f);
}

TEST_F(TextPointsTest, BadLinesFailWithPathLineOrAreSkipped) {
  static const char kBad[] =
      "1 2 3 1 2 3 0\n4 5 6 7 8 9 1\n1 2 oops 1 2 3 0\n1 2 3 1 2\n1 2 3 1 2 300 0\n"
      "1 2 3 1 2 3 0.5\n7 8 9 1 1 1 2\n1 2 1e39 1 2 3 0\n185\0"
      "187 1 2 3 1 2 0\n";
  const std::string p = put("bad.txt", std::string(kBad, sizeof(kBad) - 1));
  EXPECT_THAT(error_of([&] { read_text_points(p); }),
              HasSubstr("bad.txt:3: column 2 (z): expected a number, got \"oops\""));
  TextReadOptions skip;
  skip.skip_bad_lines = true;
  TextReadReport report;
  const long warnings = log::warning_count();
  const Room r = read_text_points(p, skip, &report);
  EXPECT_EQ(report.skipped_lines, 6);
  EXPECT_EQ(log::warning_count(), warnings + 1);  // one summary, not one per line
  EXPECT_EQ(r.label, (std::vector<int32_t>{0, 1, 2}));
  // Each kind of bad line on its own says what and where.
  const std::string g = "1 2 3 1 2 3 0\n";
  EXPECT_THAT(error_of([&] { read_text_points(put("c.txt", g + "1 2 3 1 2\n")); }),
              HasSubstr("c.txt:2: expected 7 columns like line 1, got 5"));
  EXPECT_THAT(error_of([&] { read_text_points(put("r.txt", g + "1 2 3 1 2 300 0\n")); }),
              HasSubstr("r.txt:2: column 5 (b): expected a colour 0..255, got \"300\""));
  EXPECT_THAT(error_of([&] { read_text_points(put("l.txt", g + "1 2 3 1 2 3 0.5\n")); }),
              HasSubstr("l.txt:2: column 6 (label): expected an integer label, got \"0.5\""));
  EXPECT_THAT(error_of([&] { read_text_points(put("f.txt", g + "1 2 1e39 1 2 3 0\n")); }),
              HasSubstr("f.txt:2: column 2 (z): \"1e39\" does not fit in float32"));
  EXPECT_THAT(error_of([&] {
                read_text_points(put("n.txt", g + std::string("185\0"
                                                              "187 1 2 3 1 2 0\n",
                                                              20)));
              }),
              HasSubstr("n.txt:2: column 0 (x): expected a number, got \"185\\x00187\""));
  TextReadOptions lc;
  lc.label_column = 9;
  EXPECT_THAT(error_of([&] { read_text_points(put("k.txt", g), lc); }),
              HasSubstr("k.txt:1: expected a label in column 9 (0-based), got a line of only 7 columns"));
}

TEST_F(TextPointsTest, NanHugeLongLineEmptyAndPaths) {
  const Room r = read_text_points(put("n.txt", "nan 0 0\n1e30 -1e30 0\ninf 1 1\n"));
  ASSERT_EQ(r.size(), 3);  // kept here; read_cloud drops non-finite points
  EXPECT_TRUE(std::isnan(r.xyz[0]));
  EXPECT_EQ(r.xyz[3], 1e30f);
  // A 1 MB line of digits and one of separated numbers: refused quickly, quoted short.
  std::string nums;
  for (int i = 0; i < (1 << 19); ++i) nums += "1 ";
  for (const std::string& line : {std::string(1 << 20, '9') + " 1 1", nums}) {
    const std::string msg = error_of([&] { read_text_points(put("long.txt", "1 2 3\n" + line + "\n")); });
    EXPECT_THAT(msg, HasSubstr("long.txt:2"));
    EXPECT_LT(msg.size(), 400u);
  }
  EXPECT_THAT(error_of([&] { read_text_points(put("e.txt", "")); }), HasSubstr("e.txt: expected lines of x y z"));
  EXPECT_THAT(error_of([&] { read_text_points(put("w.txt", " \n\r\n")); }), HasSubstr("empty file"));
  EXPECT_EQ(read_text_points(put("h.txt", "# x y z\n")).size(), 0);  // a header alone: zero points
  EXPECT_THAT(error_of([&] { read_text_points(path("nope.txt")); }), HasSubstr("nope.txt: no such file"));
  EXPECT_THAT(error_of([&] { read_text_points(dir_.string()); }), HasSubstr("expected a file, got a directory"));
  put("afile", "x");
  Room room;
  room.xyz = {1, 2, 3};
  EXPECT_THAT(error_of([&] { write_text_points(path("afile") + "/o.txt", room); }), HasSubstr("to be a directory"));
}

}  // namespace
