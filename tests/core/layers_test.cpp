// The one rule of includes (docs/design.md): a module includes only modules below it, and the
// torch-free modules include no LibTorch header. Read from the sources, so a back-edge fails here.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>

namespace fs = std::filesystem;

namespace {

// Bottom to top; modules of one rank do not include each other.
const std::map<std::string, int> kRank = {{"core", 0}, {"io", 1},   {"synth", 2}, {"data", 3}, {"model", 4},
                                          {"meta", 5}, {"eval", 6}, {"infer", 6}, {"viz", 7},  {"cli", 8}};
const char* const kTorchFree[] = {"core", "io", "synth", "data", "viz"};

}  // namespace

TEST(Layers, EveryIncludeGoesDownAndTorchFreeModulesStayFree) {
  const fs::path root = fs::path(PM_SOURCE_DIR) / "src" / "pointmaml";
  const std::regex own(R"(^\s*#\s*include\s+"pointmaml/(\w+)/)"), torch(R"(^\s*#\s*include\s+<(ATen|torch|c10)/)");
  int files = 0, edges = 0;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    const std::string module = e.path().parent_path().filename().string();
    ASSERT_TRUE(kRank.count(module)) << e.path()
                                     << ": a module the layer rule does not know; add it to docs/design.md and here";
    const bool free = std::find(std::begin(kTorchFree), std::end(kTorchFree), module) != std::end(kTorchFree);
    std::ifstream in(e.path());
    std::string line;
    int n = 0;
    ++files;
    while (std::getline(in, line)) {
      ++n;
      std::smatch m;
      if (std::regex_search(line, m, own)) {
        const std::string to = m[1];
        ASSERT_TRUE(kRank.count(to)) << e.path() << ":" << n << ": includes unknown module " << to;
        ++edges;
        EXPECT_TRUE(to == module || kRank.at(to) < kRank.at(module))
            << e.path().string() << ":" << n << ": " << module << " includes " << to << " (" << line
            << "); expected only modules below it: core < io < synth < data < model < meta < eval, infer < viz < cli";
      }
      if (free)
        EXPECT_FALSE(std::regex_search(line, torch))
            << e.path().string() << ":" << n << ": " << module << " is torch-free but includes " << line;
    }
  }
  EXPECT_GT(files, 100) << "read the sources under " << root;
  EXPECT_GT(edges, 200);
}
