// Class lists for `label`: a comma list, a checkpoint's header (no LibTorch), a sidecar, a class
// map.
#include "pointmaml/io/class_list.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(ClassList, FromTextAndFiles) {
  EXPECT_THAT(parse_class_list("wall, floor ,chair"), ElementsAre("wall", "floor", "chair"));
  EXPECT_THROW(parse_class_list("a,,b"), Error);
  const fs::path d = fs::temp_directory_path() / ("pm_class_list_" + std::to_string(::getpid()));
  fs::create_directories(d);
  // A checkpoint's layout: magic, u64 header length, header JSON, (weights), CRC.
  const std::string header = R"({"version":1,"class_names":["ground","tree"],"arch":{}})";
  std::string ck = "PMCKPT01";
  const uint64_t n = header.size();
  ck.append(reinterpret_cast<const char*>(&n), 8);
  ck += header + std::string(4, '\0');
  write_file_atomic((d / "m.ckpt").string(), ck);
  EXPECT_THAT(read_class_names((d / "m.ckpt").string()), ElementsAre("ground", "tree"));
  write_file_atomic((d / "bad.ckpt").string(), "not a checkpoint at all");
  EXPECT_THAT(
      [&] {
        try {
          read_class_names((d / "bad.ckpt").string());
        } catch (const Error& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      HasSubstr("expected a pointmaml checkpoint"));
  write_file_atomic((d / "s.json").string(), R"({"class_names": ["a", "b"]})");
  EXPECT_THAT(read_class_names((d / "s.json").string()), ElementsAre("a", "b"));
  write_file_atomic((d / "map.txt").string(), "classes ground tree building\n");
  EXPECT_THAT(read_class_names((d / "map.txt").string()), ElementsAre("ground", "tree", "building"));
  EXPECT_THROW(read_class_names((d / "none.txt").string()), Error);
  fs::remove_all(d);
}
