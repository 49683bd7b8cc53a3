#include "pointmaml/io/s3dis_reader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "pointmaml/core/check.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

void write_bytes(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << bytes;
}

// `n` lines `x y z r g b` from a seed: x = base + i, y = 2 * base, z = -i / 8, rgb from i.
std::string lines(int n, int base) {
  std::string s;
  for (int i = 0; i < n; ++i)
    s += std::to_string(base + i) + ".250 " + std::to_string(2 * base) + ".5 -" + std::to_string(i) + ".125 " +
         std::to_string(i % 256) + " " + std::to_string((i * 7) % 256) + " 200\n";
  return s;
}

// A small S3DIS-format release with the real one's defects planted.
class S3disTree : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("pm_s3dis_" + std::to_string(::getpid()));
    data_ = root_ / "Stanford3dDataset_v1.2_Aligned_Version";
    const fs::path office = data_ / "Area_1" / "office_1";
    const fs::path ann = office / "Annotations";
    write_bytes(ann / "ceiling_1.txt", lines(5, 10));
    write_bytes(ann / "wall_1.txt", lines(7, 20));
    write_bytes(ann / "wall_1 (1).txt", lines(3, 99));  // a copy: skipped
    write_bytes(ann / "stairs_1.txt", lines(3, 30));    // not an S3DIS class: clutter
    std::string chair = lines(2, 40);
    chair += "1.000 2.000 3.000 185";
    chair += '\0';
    chair += "187 100\n";  // a NUL joins two rgb values
    chair +=
        "4.000 5.\x01"
        "500 6.000 1 2 3\n";  // a control character inside y
    write_bytes(ann / "chair_2.txt", chair);
    write_bytes(ann / "clutter_1.txt", lines(3, 50) + "1 2 3\n");  // one bad line
    write_bytes(ann / "Icon\r", "\x00\x01binary");
    write_bytes(ann / "notes.md", "hello");
    write_bytes(ann / "readme.txt", "hello");
    write_bytes(ann / "._wall_1.txt", "\x00\x05\x16\x07");
    write_bytes(office / "office_1.txt", "not read");
    write_bytes(data_ / "Area_1" / "office_10" / "Annotations" / "floor_1.txt", lines(2, 1));
    write_bytes(data_ / "Area_1" / "office_2" / "Annotations" / "floor_1.txt", lines(2, 2));
    write_bytes(data_ / "Area_1" / ".DS_Store", "x");
    write_bytes(data_ / "Area_6" / "copyRoom_1" / "Annotations" / "table_1.txt", lines(4, 3));
    write_bytes(data_ / "Area_6" / "copyRoom_1" / "copy_Room_1.txt", lines(4, 3));
    write_bytes(data_ / "Area_2" / "hallway_1" / "Annotations" / "door_3 (1).txt", lines(2, 4));
    fs::create_directories(data_ / "Area_3" / "empty_1" / "Annotations");
    fs::create_directories(data_ / "Area_3" / "no_annotations_1");
    write_bytes(data_ / "Area_4" / "broken_1" / "Annotations" / "wall_1.txt", "garbage\nmore garbage\n");
    fs::create_directories(data_ / "Area_X" / "room_1");
    fs::create_directories(data_ / "notes");
  }
  void TearDown() override { fs::remove_all(root_); }

  S3disRoomEntry entry(const std::string& name) const {
    for (const auto& e : list_s3dis_rooms(data_.string()))
      if (e.name() == name) return e;
    throw Error("no room " + name);
  }
  static std::string error_of(const S3disRoomEntry& e, const ClassMap& m = ClassMap()) {
    try {
      read_s3dis_room(e, m);
    } catch (const Error& err) {
      return err.what();
    }
    return "no error";
  }

  fs::path root_, data_;
};

}  // namespace

TEST_F(S3disTree, ListsRoomsByAreaThenNaturalOrderFromEitherFolder) {
  const auto rooms = list_s3dis_rooms(data_.string());
  std::vector<std::string> names;
  for (const auto& r : rooms) names.push_back(r.name());
  const std::vector<std::string> want = {"Area_1_office_1",  "Area_1_office_2",  "Area_1_office_10",
                                         "Area_2_hallway_1", "Area_3_empty_1",   "Area_3_no_annotations_1",
                                         "Area_4_broken_1",  "Area_6_copyRoom_1"};
  EXPECT_EQ(names, want);
  EXPECT_EQ(rooms[0].area, 1);
  EXPECT_EQ(rooms[0].room, "office_1");
  const auto from_parent = list_s3dis_rooms(root_.string());
  ASSERT_EQ(from_parent.size(), rooms.size());
  EXPECT_EQ(from_parent[2].dir, rooms[2].dir);
}

TEST_F(S3disTree, ListingErrorsSayWhatWasExpected) {
  try {
    list_s3dis_rooms((root_ / "nothing").string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no such folder"), std::string::npos) << e.what();
  }
  try {
    list_s3dis_rooms((data_ / "Area_1").string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected Area_1 ... Area_6 folders"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("office_1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(list_s3dis_rooms((data_ / "Area_1" / "office_1" / "office_1.txt").string()), Error);
}

TEST_F(S3disTree, ReadsARoomThroughItsDefects) {
  S3disReadReport report;
  const Room room = read_s3dis_room(entry("Area_1_office_1"), ClassMap(), &report);
  EXPECT_EQ(room.name, "Area_1_office_1");
  // ceiling_1 (5), chair_2 (4, two repaired), clutter_1 (3 + 1 skipped), stairs_1 (3), wall_1 (7).
  ASSERT_EQ(room.size(), 22);
  ASSERT_EQ(room.rgb.size(), 66u);
  ASSERT_EQ(room.label.size(), 22u);
  EXPECT_EQ(report.points, 22);
  EXPECT_EQ(report.files, 5);
  std::vector<int32_t> want;
  for (auto [label, n] : std::vector<std::pair<int, int>>{{0, 5}, {8, 4}, {12, 3}, {12, 3}, {2, 7}})
    want.insert(want.end(), static_cast<size_t>(n), label);
  EXPECT_EQ(room.label, want);
  // The repaired chair lines: rgb 185 187 100, then y = 5.5.
  EXPECT_EQ(room.rgb[3 * 7], 185);
  EXPECT_EQ(room.rgb[3 * 7 + 1], 187);
  EXPECT_EQ(room.rgb[3 * 7 + 2], 100);
  EXPECT_FLOAT_EQ(room.xyz[3 * 8 + 1], 5.5f);
  // First ceiling point: 10.250 20.5 -0.125, rgb 0 0 200.
  EXPECT_FLOAT_EQ(room.xyz[0], 10.25f);
  EXPECT_FLOAT_EQ(room.xyz[1], 20.5f);
  EXPECT_FLOAT_EQ(room.xyz[2], -0.125f);
  EXPECT_EQ(room.rgb[2], 200);

  EXPECT_EQ(report.counts["repaired_lines"], 2);
  EXPECT_EQ(report.counts["skipped_lines"], 1);
  EXPECT_EQ(report.counts["duplicate_files"], 1);
  EXPECT_EQ(report.counts["ignored_files"], 4);  // Icon\r, notes.md, readme.txt, ._wall_1.txt
  EXPECT_EQ(report.counts["unknown_classes"], 1);
  auto has = [&](const std::string& s) {
    return std::any_of(report.warnings.begin(), report.warnings.end(),
                       [&](const std::string& w) { return w.find(s) != std::string::npos; });
  };
  EXPECT_TRUE(has("wall_1 (1).txt: a copy of wall_1.txt; skipped"));
  EXPECT_TRUE(has("Icon\\x0d: not a .txt annotation file; ignored"));
  EXPECT_TRUE(has("readme.txt: expected a name <class>_<index>.txt; ignored"));
  EXPECT_TRUE(has("stairs_1.txt: class 'stairs' mapped to clutter"));
  EXPECT_TRUE(has("chair_2.txt:3: repaired"));
  EXPECT_TRUE(has("chair_2.txt:4: repaired"));
  EXPECT_TRUE(has("clutter_1.txt:4: skipped: expected 6 numbers, got 3"));
}

TEST_F(S3disTree, MismatchedRoomFileAndLoneCopyAreFine) {
  const Room copy_room = read_s3dis_room(entry("Area_6_copyRoom_1"));
  EXPECT_EQ(copy_room.name, "Area_6_copyRoom_1");
  EXPECT_EQ(copy_room.size(), 4);
  EXPECT_EQ(copy_room.label, std::vector<int32_t>(4, 7));
  S3disReadReport r;
  const Room hall = read_s3dis_room(entry("Area_2_hallway_1"), ClassMap(), &r);
  EXPECT_EQ(hall.size(), 2);
  EXPECT_EQ(hall.label, std::vector<int32_t>(2, 6));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("a copy of door_3.txt, which is missing; read in its place"), std::string::npos);
}

TEST_F(S3disTree, BrokenRoomsAreErrorsNeverHalfRooms) {
  EXPECT_NE(
      error_of(entry("Area_3_empty_1")).find("Annotations: expected <class>_<index>.txt annotation files, got none"),
      std::string::npos);
  EXPECT_NE(error_of(entry("Area_3_no_annotations_1")).find("expected the room's Annotations folder"),
            std::string::npos);
  const std::string broken = error_of(entry("Area_4_broken_1"));
  EXPECT_NE(broken.find("broken_1/Annotations/wall_1.txt: expected lines of 6 numbers, got no valid line among 2"),
            std::string::npos)
      << broken;
  const fs::path map = root_ / "strict.txt";
  write_bytes(map, "unknown error\n");
  const std::string strict = error_of(entry("Area_1_office_1"), ClassMap::load(map.string()));
  EXPECT_NE(strict.find("stairs_1.txt: class 'stairs': expected one of [ceiling"), std::string::npos) << strict;
}
