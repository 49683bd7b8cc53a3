// The README's commands that the pipeline test does not run: every command of its table exists,
// the benchmarks print their key=value lines, and the demo runs on an S3DIS-layout tree.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <regex>
#include <set>

#include "cli/cli_fixture.h"
#include "pointmaml/core/atomic_file.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using namespace pointmaml::testing;

namespace {

// The value of `key=` in a bench line, or NaN.
double value_of(const std::string& line, const std::string& key) {
  const std::regex re("(^| )" + key + "=([0-9.eE+-]+)");
  std::smatch m;
  return std::regex_search(line, m, re) ? std::stod(m[2]) : std::nan("");
}

}  // namespace

TEST(Commands, EveryCommandOfTheReadmeTableExists) {
  const std::string readme = read_file(std::string(PM_SOURCE_DIR) + "/README.md");
  const auto table = readme.find("| command | what it does | example |");
  ASSERT_NE(table, std::string::npos);
  const std::string rows = readme.substr(table, readme.find("\n\n", table) - table);
  // First column: `name`, `name`, ... (e.g. "`convert`, `info`" or "`bench meta-step`").
  std::set<std::string> names;
  std::istringstream in(rows);
  std::string row;
  while (std::getline(in, row)) {
    if (row.rfind("| `", 0) != 0) continue;
    const std::string first = row.substr(2, row.find(" |", 2) - 2);
    const std::regex tick("`([a-z -]+)`");
    for (auto it = std::sregex_iterator(first.begin(), first.end(), tick); it != std::sregex_iterator(); ++it) {
      names.insert((*it)[1]);
    }
  }
  EXPECT_GE(names.size(), 20u);
  for (const std::string& name : names) {
    std::string out;
    EXPECT_EQ(sh(name + " --help", &out), 0) << "README names `" << name << "`: " << out;
  }
  // And every example in the table starts with a command the table names.
  const std::regex example("\\| `pointmaml ([a-z-]+)");
  for (auto it = std::sregex_iterator(rows.begin(), rows.end(), example); it != std::sregex_iterator(); ++it) {
    const std::string cmd = (*it)[1];
    bool named = false;
    for (const auto& n : names) named = named || n == cmd || n.rfind(cmd + " ", 0) == 0;
    EXPECT_TRUE(named) << cmd;
  }
}

TEST(Commands, BenchMetaStepAndInferPrintTheReferenceKeys) {
  std::string out;
  ASSERT_EQ(sh("bench meta-step --points 64 --width 0.0625 --blocks 1 --steps 1 --order 2", &out), 0) << out;
  for (const char* key : {"ms_per_step", "gflop_per_step", "peak_rss_mb", "gflops"}) {
    EXPECT_FALSE(std::isnan(value_of(out, key))) << key << " in: " << out;
  }
  EXPECT_GT(value_of(out, "ms_per_step"), 0);
  EXPECT_GT(value_of(out, "loss"), 0);
  ASSERT_EQ(sh("bench infer --points-total 5000 --points 256 --width 0.0625", &out), 0) << out;
  EXPECT_GT(value_of(out, "points_per_s"), 0) << out;
  EXPECT_EQ(value_of(out, "labelled"), 5000) << out;  // every point of the scan got a label
  EXPECT_NE(sh("bench meta-step --order 3", &out), 0);
}

TEST(Commands, DemoRunsOnAnS3disLayoutTree) {
  // `make demo` runs the synthetic path; here the same demo on a tree given with --s3dis (the
  // synthetic rooms are in S3DIS's raw layout), with the tiny preset.
  std::string out;
  ASSERT_EQ(sh("demo --s3dis raw --out demo_s3dis --config " + kTiny + " --device cpu", &out), 0) << out;
  EXPECT_NE(out.find("real S3DIS"), std::string::npos) << out;
  EXPECT_NE(out.find("whole room"), std::string::npos) << out;
  for (const char* f : {"demo_s3dis/report.html", "demo_s3dis/results/methods.md", "demo_s3dis/segment/figure.png"}) {
    EXPECT_TRUE(fs::exists(path(f))) << f;
  }
  // A second run reuses every finished stage.
  ASSERT_EQ(sh("demo --s3dis raw --out demo_s3dis --config " + kTiny + " --device cpu", &out), 0) << out;
  EXPECT_NE(out.find("reusing"), std::string::npos) << out;
}
