#include "pointmaml/synth/writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"

namespace fs = std::filesystem;
using namespace pointmaml;

TEST(SynthWriter, FormatsMillimetresAndIntegerColours) {
  Room r;
  r.name = "t";
  r.xyz = {-0.0004f, 1.5f, -1.5f, 12.3456f, -0.0006f, 0.0f, -123.4565f, 0.0999f, 7.0f};
  r.rgb = {0, 128, 255, 7, 8, 9, 10, 100, 200};
  r.label = {0, 1, 2};
  std::string s;
  append_s3dis_lines(s, r, 0, 3);
  EXPECT_EQ(s, "0.000 1.500 -1.500 0 128 255\n12.346 -0.001 0.000 7 8 9\n-123.456 0.100 7.000 10 100 200\n");
  std::string part;
  append_s3dis_lines(part, r, 1, 2);
  EXPECT_EQ(part, "12.346 -0.001 0.000 7 8 9\n");
  EXPECT_THROW(append_s3dis_lines(part, r, 2, 4), Error);
  Room no_rgb = r;
  no_rgb.rgb.clear();
  EXPECT_THROW(append_s3dis_lines(part, no_rgb, 0, 1), Error);
}

TEST(SynthWriter, WritesOneFilePerObjectNumberedPerClass) {
  const fs::path dir = fs::temp_directory_path() / ("pm_synth_writer_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  Room r;
  r.name = "Area_1_office_1";
  for (int i = 0; i < 7; ++i) {
    r.xyz.insert(r.xyz.end(), {static_cast<float>(i), 0.5f, 1.0f});
    r.rgb.insert(r.rgb.end(), {static_cast<uint8_t>(i), 0, 0});
  }
  // Objects: 0 wall, 1 chair, 2 wall, 3 chair (no points).
  const std::vector<SynthObject> objects = {{kWall, "wall"}, {kChair, "chair"}, {kWall, "wall"}, {kChair, "chair"}};
  const std::vector<int32_t> object = {1, 1, 0, 0, 0, 2, 2};
  r.label = {kChair, kChair, kWall, kWall, kWall, kWall, kWall};
  const WrittenRoom w = write_s3dis_room(dir.string(), "office_1", r, object, objects);
  ASSERT_EQ(w.files.size(), 4u);
  EXPECT_EQ(w.files[0], "office_1/Annotations/chair_1.txt");
  EXPECT_EQ(w.files[1], "office_1/Annotations/wall_1.txt");
  EXPECT_EQ(w.files[2], "office_1/Annotations/wall_2.txt");
  EXPECT_EQ(w.files[3], "office_1/office_1.txt");
  EXPECT_EQ(read_file((dir / "office_1/Annotations/chair_1.txt").string()),
            "0.000 0.500 1.000 0 0 0\n1.000 0.500 1.000 1 0 0\n");
  EXPECT_EQ(read_file((dir / "office_1/Annotations/wall_2.txt").string()),
            "5.000 0.500 1.000 5 0 0\n6.000 0.500 1.000 6 0 0\n");
  std::string all;
  append_s3dis_lines(all, r, 0, r.size());
  EXPECT_EQ(read_file((dir / "office_1/office_1.txt").string()), all);
  EXPECT_EQ(w.bytes, static_cast<int64_t>(2 * all.size()));

  // An object split into two runs would give two files for one instance: refused.
  const std::vector<int32_t> split = {1, 1, 0, 0, 1, 2, 2};
  EXPECT_THROW(write_s3dis_room(dir.string(), "office_2", r, split, objects), Error);
  const std::vector<int32_t> bad = {1, 1, 0, 0, 0, 2, 9};
  EXPECT_THROW(write_s3dis_room(dir.string(), "office_3", r, bad, objects), Error);
  EXPECT_THROW(write_s3dis_room(dir.string(), "a/b", r, object, objects), Error);
  fs::remove_all(dir);
}
