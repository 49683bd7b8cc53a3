#include "pointmaml/io/prepare.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/io/npy.h"
#include "pointmaml/io/s3dis_reader.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

void write_bytes(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << bytes;
}

// n points `x y z r g b` around (x0, y0, z0).
std::string points(int n, double x0, double y0, double z0) {
  std::string s;
  char buf[96];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.3f %.3f %.3f %d %d %d\n", x0 + 0.5 * i, y0 - 0.25 * i, z0 + 0.125 * i, i, 2 * i,
                  255 - i);
    s += buf;
  }
  return s;
}

struct CommandRun {
  int status = -1;
  std::string output;
};

CommandRun run_command(const std::string& command) {
  CommandRun r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

class PrepareTree : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("pm_prepare_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    src_ = root_ / "Stanford3dDataset_v1.2_Aligned_Version";
    out_ = root_ / "out";
    const fs::path o1 = src_ / "Area_1" / "office_1" / "Annotations";
    write_bytes(o1 / "ceiling_1.txt", points(4, 10, 20, 3));
    write_bytes(o1 / "wall_1.txt", points(3, -5, 22, 0.5));
    write_bytes(o1 / "stairs_1.txt", points(2, 12, 18, 1));
    std::string floor = points(4, 1, 2, 0);
    floor += "1.000 2.000 0.000 10";
    floor += '\0';
    floor += "20 30\n";
    write_bytes(src_ / "Area_1" / "office_2" / "Annotations" / "floor_1.txt", floor);
    write_bytes(broken_file(), "not a point\nat all\n");
  }
  void TearDown() override { fs::remove_all(root_); }

  fs::path broken_file() const { return src_ / "Area_2" / "hallway_1" / "Annotations" / "door_1.txt"; }
  std::string npy(const std::string& room) const { return (out_ / (room + ".npy")).string(); }

  fs::path root_, src_, out_;
};

}  // namespace

TEST_F(PrepareTree, WritesShiftedRoomsManifestAndResumes) {
  PrepareOptions o;
  o.threads = 2;
  const PrepareReport r = prepare_s3dis(root_.string(), out_.string(), o);
  EXPECT_EQ(r.rooms, 3);
  EXPECT_EQ(r.written, 2);
  EXPECT_EQ(r.kept, 0);
  EXPECT_EQ(r.points, 14);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0].rfind("Area_2_hallway_1: ", 0), 0u) << r.failed[0];
  EXPECT_NE(r.failed[0].find("door_1.txt: expected lines of 6 numbers"), std::string::npos);
  EXPECT_EQ(r.warning_counts.at("repaired_lines"), 1);
  EXPECT_EQ(r.warning_counts.at("unknown_classes"), 1);
  EXPECT_FALSE(fs::exists(npy("Area_2_hallway_1")));

  // The file equals the raw room with its minimum corner moved to the origin.
  const auto rooms = list_s3dis_rooms(src_.string());
  const Room raw = read_s3dis_room(rooms[0]);
  const NpyArray a = read_npy(npy("Area_1_office_1"));
  EXPECT_EQ(a.dtype, "<f4");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{9, 7}));
  const Room got = read_npy_cloud(npy("Area_1_office_1"));
  float lo[3] = {1e9f, 1e9f, 1e9f};
  for (int64_t i = 0; i < raw.size(); ++i)
    for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], raw.xyz[static_cast<size_t>(3 * i + c)]);
  ASSERT_EQ(got.size(), raw.size());
  for (size_t k = 0; k < raw.xyz.size(); ++k) EXPECT_EQ(got.xyz[k], raw.xyz[k] - lo[k % 3]) << k;
  EXPECT_EQ(got.rgb, raw.rgb);
  EXPECT_EQ(got.label, raw.label);
  EXPECT_EQ(*std::min_element(got.xyz.begin(), got.xyz.end()), 0.0f);

  const Json m = load_manifest(out_.string());
  EXPECT_EQ(m["classes"].size(), 13u);
  ASSERT_EQ(m["rooms"].size(), 2u);
  const Json& e = m["rooms"][0];
  EXPECT_EQ(e["name"], "Area_1_office_1");
  EXPECT_EQ(e["file"], "Area_1_office_1.npy");
  EXPECT_EQ(e["points"], 9);
  const auto hist = e["class_points"].get<std::vector<int64_t>>();
  ASSERT_EQ(hist.size(), 13u);
  EXPECT_EQ(hist[0], 4);   // ceiling
  EXPECT_EQ(hist[2], 3);   // wall
  EXPECT_EQ(hist[12], 2);  // stairs → clutter
  EXPECT_FLOAT_EQ(e["offset"][0].get<float>(), lo[0]);
  EXPECT_EQ(m["rooms"][1]["warning_counts"]["repaired_lines"], 1);
  EXPECT_NE(m["rooms"][1]["warnings"][0].get<std::string>().find("floor_1.txt:5: repaired"), std::string::npos);
  EXPECT_EQ(m["totals"]["points"], 14);
  EXPECT_EQ(m["totals"]["failed"], 1);
  EXPECT_EQ(m["failed"][0]["name"], "Area_2_hallway_1");
  EXPECT_EQ(m["areas"][0]["points"], 14);

  // Second run: nothing is rewritten, the manifest keeps its entries.
  const std::string before = read_file(npy("Area_1_office_1"));
  const auto mtime = fs::last_write_time(npy("Area_1_office_1"));
  const PrepareReport again = prepare_s3dis(src_.string(), out_.string(), o);
  EXPECT_EQ(again.written, 0);
  EXPECT_EQ(again.kept, 2);
  EXPECT_EQ(again.failed.size(), 1u);
  EXPECT_EQ(read_file(npy("Area_1_office_1")), before);
  EXPECT_EQ(fs::last_write_time(npy("Area_1_office_1")), mtime);
  EXPECT_EQ(load_manifest(out_.string())["rooms"], m["rooms"]);

  // The broken room fixed: only it is prepared now.
  write_bytes(broken_file(), points(3, 0, 0, 0));
  const PrepareReport fixed = prepare_s3dis(src_.string(), out_.string(), o);
  EXPECT_EQ(fixed.written, 1);
  EXPECT_EQ(fixed.kept, 2);
  EXPECT_TRUE(fixed.failed.empty());

  // Without a manifest, kept rooms are described again from their files.
  fs::remove(out_ / "manifest.json");
  const PrepareReport rebuilt = prepare_s3dis(src_.string(), out_.string(), o);
  EXPECT_EQ(rebuilt.kept, 3);
  EXPECT_EQ(rebuilt.points, 17);
  const Json m2 = load_manifest(out_.string());
  EXPECT_EQ(m2["rooms"][0]["class_points"], m["rooms"][0]["class_points"]);
  EXPECT_TRUE(m2["rooms"][0]["offset"].is_null());

  // A damaged room file is prepared again; --overwrite rewrites everything.
  write_bytes(npy("Area_1_office_2"), "truncated");
  EXPECT_EQ(prepare_s3dis(src_.string(), out_.string(), o).written, 1);
  EXPECT_EQ(read_npy_cloud(npy("Area_1_office_2")).size(), 5);
  o.overwrite = true;
  EXPECT_EQ(prepare_s3dis(src_.string(), out_.string(), o).written, 3);
  EXPECT_EQ(read_file(npy("Area_1_office_1")), before);
}

TEST_F(PrepareTree, RefusesFilesAsFoldersAndOtherClassLists) {
  write_bytes(root_ / "a_file", "x");
  try {
    prepare_s3dis(src_.string(), (root_ / "a_file").string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a_file: expected an output folder, got an existing file"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(prepare_s3dis((root_ / "missing").string(), out_.string()), Error);
  EXPECT_THROW(load_manifest(out_.string()), Error);

  prepare_s3dis(src_.string(), out_.string());
  write_bytes(root_ / "map.txt", "classes structure furniture\nunknown structure\nchair furniture\n");
  PrepareOptions o;
  o.class_map = (root_ / "map.txt").string();
  try {
    prepare_s3dis(src_.string(), out_.string(), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected a folder prepared with the classes [structure furniture], got one "
                                         "prepared with [ceiling floor"),
              std::string::npos)
        << e.what();
  }
  o.overwrite = true;
  const PrepareReport r = prepare_s3dis(src_.string(), out_.string(), o);
  EXPECT_EQ(r.written, 2);
  EXPECT_EQ(load_manifest(out_.string())["classes"], Json({"structure", "furniture"}));
  EXPECT_EQ(read_npy_cloud(npy("Area_1_office_1")).label, std::vector<int32_t>(9, 0));
}

TEST_F(PrepareTree, OldManifestWithNonIntegerCountsIsDescribedAgain) {
  PrepareOptions o;
  o.threads = 1;
  prepare_s3dis(src_.string(), out_.string(), o);
  const Json good = load_manifest(out_.string());
  // An edited manifest: counts that are not integers must not be cast (1e300 to int64 is
  // undefined behaviour, 2.5 would become 2) but the room described again from its file.
  Json edited = good;
  edited["rooms"][0]["points"] = 1e300;
  for (auto& c : edited["rooms"][1]["class_points"]) c = c.get<double>() + 0.5;
  edited["rooms"][1]["warning_counts"]["repaired_lines"] = 1.5;
  save_json((out_ / "manifest.json").string(), edited);
  const PrepareReport again = prepare_s3dis(src_.string(), out_.string(), o);
  EXPECT_EQ(again.kept, 2);
  EXPECT_EQ(again.points, 14);
  const Json m = load_manifest(out_.string());
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(m["rooms"][i]["points"], good["rooms"][i]["points"]) << i;
    EXPECT_EQ(m["rooms"][i]["class_points"], good["rooms"][i]["class_points"]) << i;
  }
  EXPECT_EQ(m["totals"]["class_points"], good["totals"]["class_points"]);
}

TEST_F(PrepareTree, CommandLineSummaryAndExitStatus) {
  const std::string cli = PM_CLI;
  const std::string base = cli + " --quiet prepare --s3dis " + src_.string() + " --out " + out_.string();
  const CommandRun first = run_command(base);
  EXPECT_EQ(first.status, 1) << first.output;
  EXPECT_NE(
      first.output.find("prepared 2 of 3 rooms into " + out_.string() + " (2 written now, 0 already there): 14 points"),
      std::string::npos)
      << first.output;
  EXPECT_NE(first.output.find("repaired_lines 1"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("unknown_classes 1"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("failed: Area_2_hallway_1"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("error: prepare: 1 of 3 rooms failed"), std::string::npos) << first.output;

  write_bytes(broken_file(), points(3, 0, 0, 0));
  const CommandRun second = run_command(base);
  EXPECT_EQ(second.status, 0) << second.output;
  EXPECT_NE(second.output.find("(1 written now, 2 already there): 17 points"), std::string::npos) << second.output;

  write_bytes(root_ / "a_file", "x");
  const CommandRun bad =
      run_command(cli + " prepare --s3dis " + src_.string() + " --out " + (root_ / "a_file").string());
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.output.find("expected an output folder, got an existing file"), std::string::npos) << bad.output;
  EXPECT_NE(run_command(cli + " prepare --out " + out_.string()).status, 0);  // --s3dis is required

  const std::string text = (root_ / "bench.txt").string();
  const CommandRun bench = run_command(cli + " bench parse " + text + " --make-mb 1 --repeat 1 --threads 2");
  EXPECT_EQ(bench.status, 0) << bench.output;
  EXPECT_NE(bench.output.find("pointmaml reader=text_parse mb_per_s="), std::string::npos) << bench.output;
  EXPECT_NE(bench.output.find("pointmaml reader=text_parse_parallel mb_per_s="), std::string::npos) << bench.output;
  EXPECT_GT(fs::file_size(text), 1000000u);
  EXPECT_NE(run_command(cli + " bench parse " + (root_ / "none.txt").string()).status, 0);  // missing, no --make-mb
}
