// The dataset on disk: S3DIS layout and text format, determinism, re-runs, the reader, the CLI.
#include "pointmaml/synth/generator.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <string>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/s3dis_reader.h"
#include "pointmaml/synth/writer.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

fs::path temp_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("pm_synth_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

SynthOptions small(uint64_t seed, int threads) {
  SynthOptions o;
  o.areas = 2;
  o.rooms_per_area = 3;
  o.density = 40;
  o.seed = seed;
  o.threads = threads;
  return o;
}

std::map<std::string, std::string> all_files(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = read_file(e.path().string());
  return out;
}

std::string run(const std::string& args, int* status) {
  const std::string cmd = std::string(PM_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while (p && (n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = p ? pclose(p) : -1;
  *status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

// The small dataset, written once for the tests that only read it; removed at exit.
struct SmallDataset {
  fs::path dir = temp_dir("small");
  SmallDataset() { generate_dataset(dir.string(), small(5, 1)); }
  ~SmallDataset() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const fs::path& small_dataset() {
  static const SmallDataset data;
  return data.dir;
}

}  // namespace

TEST(SynthDataset, SameSeedGivesIdenticalFilesWhateverTheThreads) {
  const fs::path b = temp_dir("b"), c = temp_dir("c");
  const SynthReport rb = generate_dataset(b.string(), small(5, 2));
  generate_dataset(c.string(), small(6, 2));
  const auto fa = all_files(small_dataset()), fb = all_files(b), fc = all_files(c);
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    EXPECT_TRUE(fb.at(name) == bytes) << name << " differs between runs with 1 and 2 threads";
  }
  EXPECT_EQ(rb.rooms, 6);
  EXPECT_EQ(rb.files, static_cast<int64_t>(fb.size()) - 1);  // all but the manifest
  // Another seed: other rooms.
  int same = 0;
  for (const auto& [name, bytes] : fa)
    if (fc.count(name) && fc.at(name) == bytes && name != "synth_manifest.json") ++same;
  EXPECT_EQ(same, 0);
  fs::remove_all(b);
  fs::remove_all(c);
}

TEST(SynthDataset, FilesFollowTheS3disLayoutAndTextFormat) {
  const fs::path& root = small_dataset();
  const std::regex line(
      R"((-?[0-9]+\.[0-9]{3}) (-?[0-9]+\.[0-9]{3}) (-?[0-9]+\.[0-9]{3}) ([0-9]{1,3}) ([0-9]{1,3}) ([0-9]{1,3}))");
  const std::regex annotation(R"(([a-z]+)_([1-9][0-9]*)\.txt)");
  const auto& names = synth_class_names();
  const SynthOptions options = small(5, 1);
  int rooms = 0;
  for (int a = 1; a <= 2; ++a) {
    const auto specs = plan_area(a, options);
    for (const SynthRoomSpec& spec : specs) {
      ++rooms;
      const fs::path dir = root / ("Area_" + std::to_string(a)) / spec.name;
      ASSERT_TRUE(fs::is_directory(dir / "Annotations")) << dir;
      const std::string room_text = read_file((dir / (spec.name + ".txt")).string());
      // Annotation files: <class>_<i>.txt, i = 1..n per class, every line `x y z r g b`.
      std::map<std::string, std::set<int>> instances;
      for (const auto& e : fs::directory_iterator(dir / "Annotations")) {
        std::smatch m;
        const std::string fname = e.path().filename().string();
        ASSERT_TRUE(std::regex_match(fname, m, annotation)) << fname;
        ASSERT_NE(std::find(names.begin(), names.end(), m[1].str()), names.end()) << fname;
        instances[m[1]].insert(std::stoi(m[2]));
        const std::string text = read_file(e.path().string());
        ASSERT_FALSE(text.empty()) << fname;
        ASSERT_EQ(text.back(), '\n');
        size_t start = 0;
        while (start < text.size()) {
          const size_t end = text.find('\n', start);
          const std::string l = text.substr(start, end - start);
          std::smatch lm;
          ASSERT_TRUE(std::regex_match(l, lm, line)) << fname << ": '" << l << "'";
          for (int k = 4; k <= 6; ++k) ASSERT_LE(std::stoi(lm[k]), 255);
          start = end + 1;
        }
      }
      for (const auto& [cls, ids] : instances) EXPECT_EQ(*ids.rbegin(), static_cast<int>(ids.size())) << cls;
      for (const char* c : {"ceiling", "floor", "wall", "door"})
        EXPECT_TRUE(instances.count(c)) << spec.name << " has no " << c;
      // The room file is the in-memory room, to the byte.
      const Room mem = generate_room(spec, options);
      std::string expected;
      append_s3dis_lines(expected, mem, 0, mem.size());
      ASSERT_TRUE(room_text == expected) << spec.name;
      EXPECT_EQ(mem.name, "Area_" + std::to_string(a) + "_" + spec.name);
    }
  }
  EXPECT_EQ(rooms, 6);
  const Json manifest = load_json((root / "synth_manifest.json").string());
  EXPECT_EQ(manifest["options"]["rooms_per_area"], 3);
  EXPECT_EQ(manifest["areas"].size(), 2u);
  EXPECT_GT(manifest["files"].size(), 6u * 8u);
}

TEST(SynthDataset, TheS3disReaderReadsItWithoutWarnings) {
  const fs::path& root = small_dataset();
  const long before = log::warning_count();
  const auto entries = list_s3dis_rooms(root.string());
  ASSERT_EQ(entries.size(), 6u);
  const SynthOptions options = small(5, 1);
  for (const S3disRoomEntry& e : entries) {
    S3disReadReport report;
    const Room read = read_s3dis_room(e, ClassMap(), &report);
    EXPECT_TRUE(report.warnings.empty()) << e.name() << ": " << (report.warnings.empty() ? "" : report.warnings[0]);
    const auto specs = plan_area(e.area, options);
    const auto spec =
        std::find_if(specs.begin(), specs.end(), [&](const SynthRoomSpec& s) { return s.name == e.room; });
    ASSERT_NE(spec, specs.end()) << e.room;
    // Annotation files in natural order list the points as the in-memory room does.
    const Room mem = generate_room(*spec, options);
    ASSERT_EQ(read.size(), mem.size()) << e.name();
    EXPECT_EQ(read.rgb, mem.rgb) << e.name();
    EXPECT_EQ(read.label, mem.label) << e.name();
    float worst = 0;
    for (size_t i = 0; i < mem.xyz.size(); ++i) worst = std::max(worst, std::abs(read.xyz[i] - mem.xyz[i]));
    EXPECT_LT(worst, 1e-5f) << e.name();
  }
  EXPECT_EQ(log::warning_count(), before);
}

TEST(SynthDataset, RerunReplacesItsOwnOutputAndRefusesForeignFolders) {
  const fs::path d = temp_dir("rerun");
  SynthOptions o = small(3, 2);
  generate_dataset(d.string(), o);
  ASSERT_TRUE(fs::exists(d / "synth_manifest.json"));
  const auto first = plan_area(1, o);
  o.rooms_per_area = 2;
  generate_dataset(d.string(), o);
  const auto second = plan_area(1, o);
  std::set<std::string> now;
  for (const auto& e : fs::directory_iterator(d / "Area_1")) now.insert(e.path().filename().string());
  std::set<std::string> expected;
  for (const auto& s : second) expected.insert(s.name);
  EXPECT_EQ(now, expected);  // rooms only the first run had are gone
  for (const auto& e : fs::recursive_directory_iterator(d))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();

  const fs::path foreign = temp_dir("foreign");
  fs::create_directories(foreign);
  write_file_atomic((foreign / "notes.txt").string(), std::string("mine"));
  try {
    generate_dataset(foreign.string(), o);
    FAIL() << "wrote into a folder with other files";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected an empty folder"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file((foreign / "notes.txt").string()), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(foreign), fs::directory_iterator()), 1);
  fs::remove_all(d);
  fs::remove_all(foreign);
}

TEST(SynthDataset, OptionsAreChecked) {
  SynthOptions o;
  o.density = 0;
  EXPECT_THROW(check_synth_options(o), Error);
  o = SynthOptions{};
  o.rooms_per_area = 0;
  EXPECT_THROW(check_synth_options(o), Error);
  o = SynthOptions{};
  o.areas = 0;
  EXPECT_THROW(check_synth_options(o), Error);
  EXPECT_THROW(generate_room(1, 8, SynthOptions{}), Error);
  EXPECT_THROW(plan_area(0, SynthOptions{}), Error);
  // Areas beyond S3DIS's six get blended styles of their own.
  o = SynthOptions{};
  o.areas = 8;
  const auto specs = plan_area(8, o);
  EXPECT_EQ(specs.size(), 8u);
}

TEST(SynthDataset, CommandLineWritesTheDatasetAndReportsSpeed) {
  const fs::path d = temp_dir("cli");
  int status = 0;
  std::string out =
      run("-q synth --out " + d.string() + " --areas 1 --rooms-per-area 2 --density 30 --seed 4", &status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("wrote 1 areas, 2 rooms"), std::string::npos) << out;
  EXPECT_TRUE(fs::is_directory(d / "Area_1"));
  out = run("synth --out " + d.string() + " --density -3", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("density"), std::string::npos) << out;
  out = run("bench synth --areas 1 --rooms-per-area 1 --density 30 --no-write", &status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_TRUE(
      std::regex_search(out, std::regex(R"(pointmaml synth points_per_s=[0-9]+ seconds=[0-9.]+ points=[0-9]+)")))
      << out;
  fs::remove_all(d);
}
