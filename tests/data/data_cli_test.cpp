// End to end: `pointmaml blocks` and `pointmaml episodes` on rooms written in the test.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "data/data_fixtures.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/episode_file.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using ::testing::HasSubstr;

namespace {

// A prepared room as `pointmaml prepare` writes it: float32 [P,7] x y z r g b label.
void write_npy(const std::string& path, const Room& room) {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(room.size()) + ", 7), }";
  header.append(64 - (10 + header.size() + 1) % 64, ' ');
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  const uint16_t len = static_cast<uint16_t>(header.size());
  out.write(reinterpret_cast<const char*>(&len), 2);
  out << header;
  for (int64_t i = 0; i < room.size(); ++i) {
    const float row[7] = {room.xyz[3 * i],        room.xyz[3 * i + 1],        room.xyz[3 * i + 2],
                          float(room.rgb[3 * i]), float(room.rgb[3 * i + 1]), float(room.rgb[3 * i + 2]),
                          float(room.label[i])};
    out.write(reinterpret_cast<const char*>(row), sizeof row);
  }
}

struct CliResult {
  int code;
  std::string output;
};

CliResult run_cli(const std::string& args) {
  const std::string cmd = std::string(PM_CLI) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  CliResult r{-1, ""};
  if (!pipe) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class DataCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pm_data_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "rooms");
    const double ext[3] = {2.6, 2.1, 2.0}, origin[3] = {0, 0, 0};
    const char* names[] = {"Area_1_office_1", "Area_1_office_2", "Area_2_hallway_1"};
    for (int i = 0; i < 3; ++i) {
      rooms_.push_back(fixtures::random_room(names[i], 1500 + 300 * i, ext, origin, 13, uint64_t(i)));
      write_npy((dir_ / "rooms" / (std::string(names[i]) + ".npy")).string(), rooms_.back());
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  std::vector<Room> rooms_;
};

}  // namespace

TEST_F(DataCli, BlocksPerAreaAndEpisodes) {
  const std::string opts = " --points 128 --min-points 50 --seed 3";
  CliResult r =
      run_cli("--quiet --threads 2 blocks --prepared " + path("rooms") + " --out-dir " + path("blocks") + opts);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("chair"));
  // The table counts episode-able blocks by the experiments' rule for 128-point blocks:
  // max(5% of 128, 100·128/2048) = 6.4 points, not 100.
  EXPECT_THAT(r.output, HasSubstr("(episode-able: at least 6 points of the class in the block)"));
  BlockOptions o;
  o.points = 128;
  o.min_points = 50;
  o.seed = 3;
  BlockSet want1 = make_blocks(rooms_[0], o);
  append_blocks(want1, make_blocks(rooms_[1], o));
  const BlockSet area1 = load_blocks(path("blocks/Area_1.h5"));
  EXPECT_EQ(area1.data, want1.data) << "same blocks as the library, whatever the thread count";
  EXPECT_EQ(area1.room_names, (std::vector<std::string>{"Area_1_office_1", "Area_1_office_2"}));
  const BlockSet area2 = load_blocks(path("blocks/Area_2.h5"));
  EXPECT_EQ(area2.point_index, make_blocks(rooms_[2], o).point_index);

  r = run_cli("--quiet blocks --rooms " + path("rooms") + " --area Area_2 --out " + path("a2.h5") + opts);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(load_blocks(path("a2.h5")).data, area2.data);

  const std::string files = path("blocks/Area_1.h5") + " " + path("blocks/Area_2.h5");
  r = run_cli("--quiet episodes make --blocks " + files +
              " --protocol cross-class --fold 1 --n-way 2 --k-shot 1 --per-combination 2 "
              "--min-class-points 5 --out " +
              path("e.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  const EpisodeSet set =
      load_episodes(path("e.json"), load_blocks_many({path("blocks/Area_1.h5"), path("blocks/Area_2.h5")}));
  EXPECT_EQ(set.episodes.size(), 30u);
  EXPECT_EQ(set.meta.at("fold"), 1);

  r = run_cli("episodes show " + path("e.json") + " --blocks " + files + " --first 2");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("30 episodes"));
  EXPECT_THAT(r.output, HasSubstr("episode 1: classes [floor, wall]"));
  r = run_cli("episodes show " + path("e.json") + " --blocks " + path("blocks/Area_2.h5"));
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.output, HasSubstr("error: "));
  EXPECT_THAT(r.output, HasSubstr("same order"));
}

TEST_F(DataCli, UsageErrors) {
  CliResult r = run_cli("blocks --rooms " + path("rooms") + " --area Area_9 --out " + path("x.h5"));
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.output, HasSubstr("Area_9_"));
  r = run_cli("blocks --rooms " + path("rooms"));
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.output, HasSubstr("--out"));
  r = run_cli("blocks --prepared " + path("rooms") + " --out-dir " + path("o") + " --features fancy");
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.output, HasSubstr("pointnet, normalized"));
  r = run_cli("blocks --rooms " + path("rooms") + " --out " + path("x.h5") + " --min-points 100000");
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.output, HasSubstr("lower --min-points"));
  EXPECT_FALSE(fs::exists(path("x.h5")));
}
