#include "pointmaml/data/episode_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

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
    dir_ = fs::temp_directory_path() /
           ("pm_episode_file_" + std::to_string(::getpid()) + "_" +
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
  EXPECT_THAT(
      [&] { load_episodes(path("e.json"), relabelled); },
      ThrowsMessage<Error>(HasSubstr("the episodes were made from 300 blocks of 16 points")));
  const BlockSet fewer = subset_blocks(blocks_, {0, 1, 2});
  EXPECT_THAT([&] { load_episodes(path("e.json"), fewer); },
              ThrowsMessage<Error>(HasSubstr("same order")));
}

TEST_F(EpisodeFile, CorruptTruncatedOrForeignFiles) {
  save_episodes(path("e.json"), set_);
  std::string text = read_file(path("e.json"));
  // Edit one block id: still valid JSON, caught by the checksum.
  const size_t at = text.find("\"support\":[") + 11;
  text[at] = text[at] == '1' ? '2' : '1';
  write_file_atomic(path("edited.json"), text);
  EXPECT_THAT([&] { read_episodes(path("edited.json")); },
              ThrowsMessage<Error>(HasSubstr("edited or corrupted")));
  write_file_atomic(path("cut.json"), read_file(path("e.json")).substr(0, 200));
  EXPECT_THAT([&] { read_episodes(path("cut.json")); },
              ThrowsMessage<Error>(HasSubstr(path("cut.json") + ":1:")));
  write_file_atomic(path("other.json"), std::string("{\"lr\": 0.1}\n"));
  EXPECT_THAT([&] { read_episodes(path("other.json")); },
              ThrowsMessage<Error>(HasSubstr("expected an episode file")));
  write_file_atomic(path("partial.json"),
                    std::string("{\"format\": \"pointmaml-episodes\", \"version\": 1}\n"));
  EXPECT_THAT([&] { read_episodes(path("partial.json")); },
              ThrowsMessage<Error>(HasSubstr(path("partial.json"))));
}
