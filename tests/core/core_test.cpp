#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/core/thread_pool.h"

namespace fs = std::filesystem;
using namespace pointmaml;

TEST(Check, MessageConcatenatesArguments) {
  try {
    PM_CHECK(1 == 2, "f: expected ", 1, ", got ", 2.5);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "f: expected 1, got 2.5");
  }
}

TEST(Rng, SameSeedSameStreamAndStateRoundTrips) {
  Rng a(7), b(7), c(8);
  std::vector<int64_t> va, vb, vc;
  for (int i = 0; i < 50; ++i) {
    va.push_back(a.uniform_int(1000));
    vb.push_back(b.uniform_int(1000));
    vc.push_back(c.uniform_int(1000));
  }
  EXPECT_EQ(va, vb);
  EXPECT_NE(va, vc);
  const std::string s = a.state();
  const int64_t next = a.uniform_int(1 << 30);
  Rng d(0);
  d.set_state(s);
  EXPECT_EQ(d.uniform_int(1 << 30), next);
  EXPECT_THROW(d.set_state("garbage"), Error);
}

TEST(Rng, ChooseGivesDistinctIndicesInRange) {
  Rng r(3);
  for (int64_t k : {0, 1, 3, 7, 10}) {
    auto v = r.choose(10, k);
    ASSERT_EQ(static_cast<int64_t>(v.size()), k);
    std::sort(v.begin(), v.end());
    EXPECT_EQ(std::unique(v.begin(), v.end()), v.end());
    for (auto x : v) EXPECT_TRUE(x >= 0 && x < 10);
  }
  EXPECT_THROW(r.choose(3, 4), Error);
}

TEST(ThreadPool, VisitsEveryItemOnceAndRethrows) {
  std::vector<int> hits(101, 0);
  parallel_for(101, 4, [&](int64_t i) { hits[static_cast<size_t>(i)]++; });
  for (int h : hits) EXPECT_EQ(h, 1);
  EXPECT_THROW(parallel_for(10, 2, [](int64_t i) { PM_CHECK(i != 5, "boom"); }), Error);
}

TEST(AtomicFile, FailedWriteKeepsPreviousContent) {
  const fs::path dir = fs::temp_directory_path() / "pm_atomic_test";
  fs::remove_all(dir);
  const std::string path = (dir / "a.txt").string();
  write_file_atomic(path, "first");
  EXPECT_EQ(read_file(path), "first");
  EXPECT_THROW(write_file_atomic(path,
                                 [](std::ostream& o) {
                                   o << "half";
                                   fail("interrupted");
                                 }),
               Error);
  EXPECT_EQ(read_file(path), "first");
  for (auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "a.txt");
  // A folder that is a file.
  EXPECT_THROW(write_file_atomic((dir / "a.txt" / "b").string(), "x"), Error);
  EXPECT_THROW(ensure_directory(path), Error);
  fs::remove_all(dir);
}

TEST(AtomicFile, BackgroundCommitsPutEveryFileInPlaceAndReportAFailedMove) {
  const fs::path dir = fs::temp_directory_path() / ("pm_commits_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "taken" / "inside");  // a non-empty folder: a file cannot be moved over it
  {
    BackgroundCommits commits;
    for (int i = 0; i < 20; ++i)
      commits.write((dir / ("f" + std::to_string(i) + ".txt")).string(), [&](std::ostream& o) { o << "file " << i; });
    commits.write((dir / "taken").string(), [](std::ostream& o) { o << "lost"; });
    // A writer that fails leaves nothing and does not stop the others.
    EXPECT_THROW(commits.write((dir / "half.txt").string(),
                               [](std::ostream& o) {
                                 o << "half";
                                 fail("interrupted");
                               }),
                 Error);
    commits.write((dir / "last.txt").string(), [](std::ostream& o) { o << "last"; });
    try {
      commits.finish();
      ADD_FAILURE() << "moving a file over a non-empty folder succeeded";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find((dir / "taken").string()), std::string::npos) << e.what();
    }
    commits.finish();  // the failure was reported once
  }
  for (int i = 0; i < 20; ++i)
    EXPECT_EQ(read_file((dir / ("f" + std::to_string(i) + ".txt")).string()), "file " + std::to_string(i));
  EXPECT_EQ(read_file((dir / "last.txt").string()), "last");
  EXPECT_TRUE(fs::is_directory(dir / "taken" / "inside"));
  size_t files = 0;
  for (auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp."), std::string::npos) << "temp file left: " << name;
    EXPECT_NE(name, "half.txt");
    ++files;
  }
  EXPECT_EQ(files, 22u);  // f0..f19, last.txt, taken/
  fs::remove_all(dir);
}

// A real full disk: a 64 KiB tmpfs (needs mount rights, i.e. root; skipped otherwise).
class FullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pm_full_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const std::string cmd = "mount -t tmpfs -o size=64k tmpfs " + dir_.string() + " 2>/dev/null";
    if (std::system(cmd.c_str()) != 0) {
      fs::remove_all(dir_);
      GTEST_SKIP() << "cannot mount a small tmpfs here (not root)";
    }
    mounted_ = true;
  }
  void TearDown() override {
    if (mounted_) std::system(("umount " + dir_.string()).c_str());
    fs::remove_all(dir_);
  }
  fs::path dir_;
  bool mounted_ = false;
};

TEST_F(FullDisk, AtomicWriteFailsClearlyAndKeepsThePreviousFile) {
  const std::string path = (dir_ / "a.txt").string();
  write_file_atomic(path, "first");
  try {
    write_file_atomic(path, std::string(200 * 1024, 'x'));
    ADD_FAILURE() << "a 200 KB write to a 64 KB disk succeeded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("disk full?"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file(path), "first");
  for (auto& e : fs::directory_iterator(dir_)) EXPECT_EQ(e.path().filename(), "a.txt");  // no temp file left
}

TEST_F(FullDisk, SynthIntoAFullDiskExitsWithAMessageAndIsNotMarkedComplete) {
  const std::string out = (dir_ / "raw").string();
  const std::string cmd = std::string(PM_CLI) + " -q synth --areas 1 --rooms-per-area 2 --out " + out + " > " +
                          (fs::temp_directory_path() / "pm_full_out.txt").string() + " 2>&1";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  const std::string msg = read_file((fs::temp_directory_path() / "pm_full_out.txt").string());
  EXPECT_NE(msg.find("No space left on device"), std::string::npos) << msg;
  // The folder is not presented as complete: its manifest, if any, is the "incomplete" one.
  const std::string manifest = out + "/synth_manifest.json";
  if (fs::exists(manifest)) EXPECT_FALSE(load_json(manifest).value("complete", false)) << read_file(manifest);
}

TEST(Config, TypedFieldsRefuseWhatACastWouldHide) {
  const Json j =
      Json::parse(R"({"n": 4096, "f": 4096.0, "half": 1.5, "big": 1e10, "neg": -1, "huge": 18446744073709551615,
                                 "s": "x", "b": true, "lr": 1, "arr": [1, 2]})");
  EXPECT_EQ(json_value(j, "n", 0), 4096);
  EXPECT_EQ(json_value(j, "f", 0), 4096);  // a whole number written as a float
  EXPECT_EQ(json_value(j, "absent", 7), 7);
  EXPECT_EQ(json_value(j, "lr", 0.5), 1.0);  // an integer where a number is expected
  EXPECT_EQ(json_value(j, "s", "d"), "x");
  EXPECT_TRUE(json_value(j, "b", false));
  EXPECT_EQ(json_value(j, "neg", int64_t{0}), -1);
  EXPECT_EQ(json_value(j, "arr", std::vector<int>{}), (std::vector<int>{1, 2}));
  EXPECT_THROW(json_value(j, "half", 0), Error);  // nlohmann's value() gives 1
  EXPECT_THROW(json_value(j, "big", 0), Error);   // beyond int
  EXPECT_THROW(json_value(j, "huge", int64_t{0}), Error);
  EXPECT_THROW(json_value(j, "neg", uint64_t{0}), Error);
  EXPECT_THROW(json_value(j, "s", 0), Error);
  EXPECT_THROW(json_value(j, "n", false), Error);
  EXPECT_THROW(json_value(j, "b", std::string()), Error);
  try {
    json_value(j, "half", 0);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'half': expected an integer"), std::string::npos) << e.what();
  }
  // Nested deeper than the limit: refused with where it is, not a stack overflow later.
  EXPECT_THROW(parse_json(std::string(300, '[') + std::string(300, ']'), "deep.json"), Error);
}

TEST(Config, ParseErrorNamesTheLine) {
  const fs::path p = fs::temp_directory_path() / "pm_bad.json";
  { std::ofstream(p) << "{\n  \"a\": 1,\n  \"b\": ]\n}"; }
  try {
    load_json(p.string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pm_bad.json:3"), std::string::npos) << e.what();
  }
  Json base = {{"a", 1}, {"n", {{"x", 1}, {"y", 2}}}};
  merge_json(base, Json{{"n", {{"y", 3}}}});
  EXPECT_EQ(base["n"]["x"], 1);
  EXPECT_EQ(base["n"]["y"], 3);
  fs::remove(p);
}
