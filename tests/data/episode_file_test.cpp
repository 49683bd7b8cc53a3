#include "pointmaml/data/episode_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "data/data_fixtures.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/data/protocols.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

namespace {

class EpisodeFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pm_episode_file_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    blocks_ = fixtures::synthetic_blocks(300, 16, 13, 21);
    index_ = build_class_index(blocks_, 13, {0.2, 2});
    TestEpisodeOptions o;
    o.episodes_per_combination = 3;
    o.k_shot = 2;
    set_.blocks = blocks_identity(blocks_, "blocks.h5");
    set_.meta = {{"protocol", "cross-class"}, {"fold", 0}};
    set_.episodes = make_test_episode_specs(blocks_, index_, cross_class_fold(0), o);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  BlockSet blocks_;
  ClassIndex index_;
  EpisodeSet set_;
};

// An episode file as the format in episode_file.h says: the checksum is the fnv1a64 (hex) of
// the compact dump of everything else. For files that pass the checksum but lie inside.
std::string with_checksum(Json j) {
  j.erase("checksum");
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : j.dump()) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  j["checksum"] = hex;
  return j.dump();
}

}  // namespace

TEST_F(EpisodeFile, RoundTrip) {
  save_episodes(path("e.json"), set_);
  const EpisodeSet back = load_episodes(path("e.json"), blocks_);
  ASSERT_EQ(back.episodes.size(), set_.episodes.size());
  for (size_t i = 0; i < back.episodes.size(); ++i) {
    EXPECT_EQ(back.episodes[i].classes, set_.episodes[i].classes);
    EXPECT_EQ(back.episodes[i].support, set_.episodes[i].support);
    EXPECT_EQ(back.episodes[i].query, set_.episodes[i].query);
  }
  EXPECT_EQ(back.meta, set_.meta);
  EXPECT_EQ(back.blocks.path, "blocks.h5");
  // Tasks made from the file equal tasks made from the specs directly.
  const Task a = make_task(blocks_, back.episodes[5]), b = make_task(blocks_, set_.episodes[5]);
  EXPECT_EQ(a.query.y, b.query.y);
  EXPECT_EQ(specs_of({a})[0].support, set_.episodes[5].support);
}

TEST_F(EpisodeFile, OtherBlocksAreRefused) {
  save_episodes(path("e.json"), set_);
  BlockSet relabelled = blocks_;
  relabelled.label[100] = uint8_t((relabelled.label[100] + 1) % 13);
  EXPECT_THAT([&] { load_episodes(path("e.json"), relabelled); },
              ThrowsMessage<Error>(HasSubstr("the episodes were made from 300 blocks of 16 points")));
  const BlockSet fewer = subset_blocks(blocks_, {0, 1, 2});
  EXPECT_THAT([&] { load_episodes(path("e.json"), fewer); }, ThrowsMessage<Error>(HasSubstr("same order")));
}

TEST_F(EpisodeFile, CorruptTruncatedOrForeignFiles) {
  save_episodes(path("e.json"), set_);
  std::string text = read_file(path("e.json"));
  // Edit one block id: still valid JSON, caught by the checksum.
  const size_t at = text.find("\"support\":[") + 11;
  text[at] = text[at] == '1' ? '2' : '1';
  write_file_atomic(path("edited.json"), text);
  EXPECT_THAT([&] { read_episodes(path("edited.json")); }, ThrowsMessage<Error>(HasSubstr("edited or corrupted")));
  write_file_atomic(path("cut.json"), read_file(path("e.json")).substr(0, 200));
  EXPECT_THAT([&] { read_episodes(path("cut.json")); }, ThrowsMessage<Error>(HasSubstr(path("cut.json") + ":1:")));
  write_file_atomic(path("other.json"), std::string("{\"lr\": 0.1}\n"));
  EXPECT_THAT([&] { read_episodes(path("other.json")); }, ThrowsMessage<Error>(HasSubstr("expected an episode file")));
  write_file_atomic(path("partial.json"), std::string("{\"format\": \"pointmaml-episodes\", \"version\": 1}\n"));
  EXPECT_THAT([&] { read_episodes(path("partial.json")); }, ThrowsMessage<Error>(HasSubstr(path("partial.json"))));
}

TEST_F(EpisodeFile, NonIntegerOrOutOfRangeIdsAreRefusedNotCast) {
  // Found by fuzz/episode_file_fuzz: "classes": [4E10] was cast to int (undefined behaviour);
  // 1.5 or 4294967296 became wrong ids silently.
  const std::string head =
      R"({"blocks": {"blocks": 12, "label_checksum": "0", "path": "t.h5", "points": 3}, "episodes": [{"classes": [)";
  const std::string tail =
      R"(], "query": [1], "support": [0]}], "format": "pointmaml-episodes", "meta": {}, "version": 1})";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"4E10", "episode 0: classes[0]: expected an integer in [0, 2147483647], got 40000000000.0"},
      {"1.5", "episode 0: classes[0]: expected an integer in [0, 2147483647], got 1.5"},
      {"4294967296", "episode 0: classes[0]: expected an integer in [0, 2147483647], got 4294967296"},
      {"1, -2", "episode 0: classes[1]: expected an integer in [0, 2147483647], got -2"},
      {"\"2\"", "episode 0: classes[0]: expected an integer in [0, 2147483647], got string"},
  };
  for (const auto& [classes, want] : cases) {
    write_file_atomic(path("lying.json"), with_checksum(Json::parse(head + classes + tail)));
    EXPECT_THAT([&] { read_episodes(path("lying.json")); },
                ThrowsMessage<Error>(HasSubstr(path("lying.json") + ": " + want)))
        << classes;
  }
  Json j = Json::parse(head + "1" + tail);
  j["episodes"][0]["support"] = Json::array({1e19});
  write_file_atomic(path("support.json"), with_checksum(j));
  EXPECT_THAT([&] { read_episodes(path("support.json")); },
              ThrowsMessage<Error>(HasSubstr("episode 0: support[0]: expected an integer in [0, ")));
  j = Json::parse(head + "1" + tail);
  j["blocks"]["points"] = 3.5;
  write_file_atomic(path("points.json"), with_checksum(j));
  EXPECT_THAT([&] { read_episodes(path("points.json")); },
              ThrowsMessage<Error>(HasSubstr("blocks.points: expected an integer in [0, 2147483647], got 3.5")));
  // The same file with honest numbers reads.
  write_file_atomic(path("good.json"), with_checksum(Json::parse(head + "1" + tail)));
  EXPECT_EQ(read_episodes(path("good.json")).episodes.at(0).classes, std::vector<int>{1});
}

TEST_F(EpisodeFile, DeeplyNestedJsonIsRefusedNotRecursedInto) {
  // 100,000 nested lists in "meta": nlohmann parses them iteratively, but copying the document
  // (as the checksum does) recursed once per level and overflowed the stack.
  const int depth = 100000;
  write_file_atomic(path("deep.json"), R"({"format": "pointmaml-episodes", "meta": )" + std::string(depth, '[') +
                                           std::string(depth, ']') + "}\n");
  EXPECT_THAT([&] { read_episodes(path("deep.json")); },
              ThrowsMessage<Error>(HasSubstr(
                  path("deep.json") + ":1: expected JSON nested at most 256 levels deep, got deeper (byte 296)")));
}
