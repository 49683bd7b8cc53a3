// `pointmaml prepare` killed (SIGKILL) mid-dataset and run again gives the files an uninterrupted
// run gives; a read-only output folder is refused before anything is written.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/io/npy.h"
#include "pointmaml/io/prepare.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

constexpr uid_t kNobody = 65534;  // root ignores permissions: the read-only test runs as nobody

struct Started {
  pid_t pid = -1;
  std::string log;
};

// Starts PM_CLI with `args` (no shell, so the pid is pointmaml's own), output to `log`; as `uid`
// when given (the child exits 126 when it cannot become that user).
Started start_cli(const std::vector<std::string>& args, const std::string& log, uid_t uid = 0) {
  std::vector<std::string> argv_s = {PM_CLI, "-q"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    if (uid != 0 && (::setgid(uid) != 0 || ::setuid(uid) != 0)) ::_exit(126);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return {pid, log};
}

// Waits at most timeout_s for the process; its wait status (killed and reaped on timeout).
int wait_status(pid_t pid, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > end) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      ADD_FAILURE() << "pointmaml did not finish in " << timeout_s << " s";
      return status;
    }
    ::usleep(2000);
  }
  return status;
}

// Runs PM_CLI to the end; exit code (-1 when killed by a signal), output in *out.
int run_cli(const std::vector<std::string>& args, const std::string& log, std::string* out = nullptr, uid_t uid = 0) {
  const Started s = start_cli(args, log, uid);
  const int status = wait_status(s.pid, 60);
  if (out != nullptr) *out = read_file(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The room files of a folder: exactly `*.npy` (a temp file is `<room>.npy.tmp.<pid>`).
std::set<std::string> npy_files(const fs::path& dir) {
  std::set<std::string> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".npy") out.insert(it->path().filename().string());
  return out;
}

std::set<std::string> all_files(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

class PrepareKill : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pm_prepare_kill_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(dir_, ec))
      if (e.is_directory()) fs::permissions(e.path(), fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  std::string p(const std::string& name) const { return (dir_ / name).string(); }
  // The synthetic S3DIS release, as `synth` writes it.
  void synth(const std::string& areas, const std::string& rooms, const std::string& density) {
    std::string out;
    ASSERT_EQ(run_cli({"synth", "--out", p("raw"), "--areas", areas, "--rooms-per-area", rooms, "--density", density,
                       "--seed", "5"},
                      p("synth.log"), &out),
              0)
        << out;
  }
  fs::path dir_;
};

}  // namespace

TEST_F(PrepareKill, KilledMidDatasetResumesToTheSameFiles) {
  // 12 rooms prepared one at a time: the kill lands after the first room and before the last.
  synth("2", "6", "120");
  std::string out;
  ASSERT_EQ(run_cli({"prepare", "--s3dis", p("raw"), "--out", p("ref"), "--threads", "1"}, p("ref.log"), &out), 0)
      << out;
  const std::set<std::string> ref_files = npy_files(dir_ / "ref");
  ASSERT_EQ(ref_files.size(), 12u);

  const Started s =
      start_cli({"prepare", "--s3dis", p("raw"), "--out", p("killed"), "--threads", "1"}, p("killed.log"));
  ASSERT_GT(s.pid, 0);
  // As soon as the first room file appears (bounded: prepare of the reference took well under 10 s).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (npy_files(dir_ / "killed").empty() && std::chrono::steady_clock::now() < deadline) ::usleep(500);
  ::kill(s.pid, SIGKILL);
  int status = 0;
  ::waitpid(s.pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "prepare finished before it could be killed; make the dataset bigger. " << read_file(s.log);

  // What the kill left: complete room files only, each the same as the uninterrupted run's, and
  // no manifest, so no consumer takes the folder for a prepared dataset.
  const std::set<std::string> left = npy_files(dir_ / "killed");
  ASSERT_GE(left.size(), 1u);
  ASSERT_LT(left.size(), ref_files.size()) << "the kill came after the last room";
  for (const auto& f : left) EXPECT_EQ(read_file(p("killed/" + f)), read_file(p("ref/" + f))) << f;
  EXPECT_FALSE(fs::exists(dir_ / "killed" / "manifest.json"));
  EXPECT_THROW(load_manifest(p("killed")), Error);
  const std::string temp_suffix = ".tmp." + std::to_string(s.pid);
  for (const auto& f : all_files(dir_ / "killed")) {
    if (left.count(f) != 0) continue;
    EXPECT_TRUE(f.size() > temp_suffix.size() &&
                f.compare(f.size() - temp_suffix.size(), std::string::npos, temp_suffix) == 0)
        << "unexpected file after the kill: " << f;
  }

  // Where the kill lands inside a write (a window too short to hit on purpose), the half-written
  // room is a temp file of the dead process: one is put there as it would be.
  const auto next =
      std::find_if(ref_files.begin(), ref_files.end(), [&](const std::string& f) { return left.count(f) == 0; });
  ASSERT_NE(next, ref_files.end());
  const std::string unwritten = *next;
  const std::string ref_bytes = read_file(p("ref/" + unwritten));
  write_file_atomic(p("killed/" + unwritten + temp_suffix), ref_bytes.substr(0, ref_bytes.size() / 2));
  EXPECT_EQ(npy_files(dir_ / "killed"), left);  // not a room file

  // Run again to the end: the kept rooms are not rewritten, the rest are written now, and the
  // dead run's temp files are cleared away.
  ASSERT_EQ(run_cli({"prepare", "--s3dis", p("raw"), "--out", p("killed"), "--threads", "1"}, p("resume.log"), &out), 0)
      << out;
  EXPECT_NE(out.find("(" + std::to_string(ref_files.size() - left.size()) + " written now, " +
                     std::to_string(left.size()) + " already there)"),
            std::string::npos)
      << out;
  EXPECT_EQ(all_files(dir_ / "killed"), all_files(dir_ / "ref")) << "stale temp files or missing rooms";
  EXPECT_EQ(npy_files(dir_ / "killed"), ref_files);
  for (const auto& f : ref_files) EXPECT_EQ(read_file(p("killed/" + f)), read_file(p("ref/" + f))) << f;

  // The manifest lists every room as the uninterrupted run does. Rooms finished by the killed run
  // have no recorded shift (it lives only in the manifest that run never wrote): offset null.
  const Json ref = load_manifest(p("ref"));
  const Json got = load_manifest(p("killed"));
  ASSERT_EQ(got["rooms"].size(), ref["rooms"].size());
  for (size_t i = 0; i < ref["rooms"].size(); ++i) {
    const Json& r = ref["rooms"][i];
    const Json& g = got["rooms"][i];
    for (const char* key : {"name", "area", "room", "file", "points", "class_points"})
      EXPECT_EQ(g[key], r[key]) << key << " of " << r["name"];
    const bool kept = left.count(r["file"].get<std::string>()) != 0;
    if (kept) {
      EXPECT_TRUE(g["offset"].is_null()) << r["name"];
    } else {
      EXPECT_EQ(g["offset"], r["offset"]) << r["name"];
    }
    // Every listed room file reads back with the listed point count.
    EXPECT_EQ(read_npy_cloud(p("killed/" + r["file"].get<std::string>())).size(), r["points"].get<int64_t>());
  }
  for (const char* key : {"rooms", "points", "class_points", "failed"})
    EXPECT_EQ(got["totals"][key], ref["totals"][key]) << key;
  EXPECT_EQ(got["classes"], ref["classes"]);
  EXPECT_EQ(got["areas"], ref["areas"]);
}

TEST_F(PrepareKill, ReadOnlyOutputFolderFailsClearlyAndWritesNothing) {
  synth("1", "1", "40");
  const fs::path ro = dir_ / "readonly";
  fs::create_directories(ro);
  fs::permissions(ro, fs::perms(0555));
  // As root, the child runs as nobody, for whom the mode holds; the input must be readable to it.
  const uid_t uid = ::geteuid() == 0 ? kNobody : 0;
  if (uid != 0) {
    const auto readable = fs::perms::others_read | fs::perms::others_exec;
    fs::permissions(dir_, readable, fs::perm_options::add);
    for (const auto& e : fs::recursive_directory_iterator(dir_ / "raw"))
      fs::permissions(e.path(), e.is_directory() ? readable : fs::perms::others_read, fs::perm_options::add);
  }

  std::string out;
  int rc = run_cli({"prepare", "--s3dis", p("raw"), "--out", ro.string()}, p("ro.log"), &out, uid);
  if (uid != 0 && (rc == 126 || rc == 127))
    GTEST_SKIP() << "running as root and cannot run " << PM_CLI << " as uid " << kNobody << ": " << out;
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("error: " + ro.string() + ": the folder is not writable"), std::string::npos) << out;
  EXPECT_TRUE(fs::is_empty(ro));

  // A folder to create inside a read-only one.
  rc = run_cli({"prepare", "--s3dis", p("raw"), "--out", (ro / "sub").string()}, p("ro_sub.log"), &out, uid);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("error: " + (ro / "sub").string() + ": could not create the folder (Permission denied)"),
            std::string::npos)
      << out;
  EXPECT_TRUE(fs::is_empty(ro));
}
