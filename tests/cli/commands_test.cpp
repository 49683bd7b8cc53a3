// The README's commands that the pipeline test does not run: every command of its table exists,
// the benchmarks print their key=value lines, and the demo runs on an S3DIS-layout tree.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <vector>

#include "cli/cli_fixture.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"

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

// What `pointmaml PATH --help` lists: the options (every spelling: "-n,--workers" gives both)
// and the subcommands. Read at run time, so a flag renamed in the code shows up here at once.
struct Help {
  int rc = 0;
  std::string text;
  std::set<std::string> flags, subcommands;
};

const Help& help_of(const std::string& path) {
  static std::map<std::string, Help> cache;
  const auto it = cache.find(path);
  if (it != cache.end()) return it->second;
  Help h;
  h.rc = sh(path + " --help", &h.text);
  std::istringstream in(h.text);
  std::string line, section;
  const std::regex option(R"(^ {1,8}(-[^ ]+))");  // "  -n,--workers INT=2  ..." (indented deeper: wrapped help)
  const std::regex subcommand(R"(^  ([a-z][a-z0-9-]*)(  |$))");
  while (std::getline(in, line)) {
    std::smatch m;
    if (!line.empty() && line[0] != ' ') {
      section = line;
    } else if (section == "Subcommands:" && std::regex_search(line, m, subcommand)) {
      h.subcommands.insert(m[1]);
    } else if (std::regex_search(line, m, option)) {
      std::istringstream names(m[1].str());
      for (std::string n; std::getline(names, n, ',');) h.flags.insert(n);
    }
  }
  return cache[path] = h;
}

bool is_flag(const std::string& t) { return std::regex_match(t, std::regex("--?[A-Za-z][A-Za-z0-9-]*(=.*)?")); }

std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string w; in >> w;) {
    while (!w.empty() && (w.front() == '[' || w.front() == '(')) w.erase(0, 1);
    while (!w.empty() && (w.back() == ']' || w.back() == ')' || w.back() == ',')) w.pop_back();
    if (!w.empty()) out.push_back(w);
  }
  return out;
}

// The flags of a command line (after "pointmaml") that its command does not list, each as
// "FLAG (not in `pointmaml CMD --help`)". The command is the longest run of subcommand names;
// `--` starts a command line of its own (launch's `-- meta-train ARGS`).
std::vector<std::string> unknown_flags(const std::vector<std::string>& tokens, size_t from = 0) {
  std::vector<std::string> bad;
  std::string path;
  bool positional = false;
  for (size_t i = from; i < tokens.size(); ++i) {
    const std::string& t = tokens[i];
    if (t == "--") {
      const auto rest = unknown_flags(tokens, i + 1);
      bad.insert(bad.end(), rest.begin(), rest.end());
      break;
    }
    if (is_flag(t)) {
      const std::string name = t.substr(0, t.find('='));
      const Help& h = help_of(path);
      if (h.rc != 0) {
        bad.push_back(cat(name, " (`pointmaml ", path, " --help` failed: ", h.text, ")"));
      } else if (h.flags.count(name) == 0) {
        bad.push_back(cat(name, " (not in `pointmaml ", path, " --help`)"));
      }
    } else if (!positional && help_of(path).subcommands.count(t) > 0) {
      path += (path.empty() ? "" : " ") + t;
    } else {
      positional = true;  // a value or a positional: no subcommand follows
    }
  }
  return bad;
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
  for (const std::string& name : names)
    EXPECT_EQ(help_of(name).rc, 0) << "README names `" << name << "`: " << help_of(name).text;
  // And every example in the table starts with a command the table names.
  const std::regex example("\\| `pointmaml ([a-z-]+)");
  for (auto it = std::sregex_iterator(rows.begin(), rows.end(), example); it != std::sregex_iterator(); ++it) {
    const std::string cmd = (*it)[1];
    bool named = false;
    for (const auto& n : names) named = named || n == cmd || n.rfind(cmd + " ", 0) == 0;
    EXPECT_TRUE(named) << cmd;
  }
  // Every flag of every `pointmaml ...` line of the README (the table's examples, code spans, the
  // lines of code blocks) is one its command lists in --help; so is every lone `--flag` span of a
  // table row's description, for the row's first command.
  std::vector<std::string> lines;
  const std::regex span("`(?:\\./build/)?pointmaml ([^`]+)`");
  for (auto it = std::sregex_iterator(readme.begin(), readme.end(), span); it != std::sregex_iterator(); ++it) {
    lines.push_back((*it)[1]);
  }
  std::istringstream doc(readme);
  bool code = false;
  for (std::string line; std::getline(doc, line);) {
    if (line.rfind("```", 0) == 0) {
      code = !code;
    } else if (code && std::regex_search(line, std::regex("^(\\./build/)?pointmaml "))) {
      lines.push_back(line.substr(line.find("pointmaml ") + 10));
    }
  }
  std::istringstream table_rows(rows);
  const std::regex lone_flag("`(--[a-z0-9-]+)[^`]*`"), first_command("^\\| `([a-z -]+)`");
  for (std::string row; std::getline(table_rows, row);) {
    std::smatch m;
    if (!std::regex_search(row, m, first_command)) continue;
    const std::string command = m[1];
    for (auto it = std::sregex_iterator(row.begin(), row.end(), lone_flag); it != std::sregex_iterator(); ++it) {
      lines.push_back(command + " " + (*it)[1].str());
    }
  }
  EXPECT_GE(lines.size(), 30u);
  // The check itself finds a flag no command has, and follows launch's `-- meta-train ARGS`.
  EXPECT_EQ(unknown_flags(words("synth --out x --no-such-flag 1")).size(), 1u);
  EXPECT_EQ(unknown_flags(words("launch -n 2 -- meta-train --no-such-flag 1")).size(), 1u);
  for (const std::string& line : lines) {
    for (const std::string& bad : unknown_flags(words(line)))
      ADD_FAILURE() << "README: `pointmaml " << line << "`: " << bad;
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
