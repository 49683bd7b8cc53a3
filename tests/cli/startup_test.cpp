// The torch-free `pointmaml` (data commands start without LibTorch) and its hand-over of the
// tensor commands to pointmaml-torch, as a user types them.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/cli_fixture.h"

namespace {

using pointmaml::testing::kCli;

std::string run(const std::string& cmd, int* rc = nullptr) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  if (rc != nullptr) *rc = WEXITSTATUS(status);
  return out;
}

const std::string kTorchCli = (std::filesystem::path(kCli).parent_path() / "pointmaml-torch").string();

}  // namespace

TEST(Startup, DataCommandsDoNotLoadLibTorch) {
  const std::string light = run("ldd " + kCli), heavy = run("ldd " + kTorchCli);
  EXPECT_NE(heavy.find("libtorch"), std::string::npos) << "pointmaml-torch links LibTorch:\n" << heavy;
  EXPECT_EQ(light.find("libtorch"), std::string::npos) << light;
  EXPECT_EQ(light.find("libc10"), std::string::npos) << light;
  int rc = -1;
  const std::string v = run(kCli + " --version", &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(v.find("pointmaml "), std::string::npos) << v;
  EXPECT_NE(v.find("torch "), std::string::npos) << v;
}

TEST(Startup, TensorCommandsAreListedAndHandedOverWithEveryArgument) {
  int rc = -1;
  const std::string help = run(kCli + " --help", &rc);
  EXPECT_EQ(rc, 0);
  for (const char* c : {"meta-train", "segment", "site-eval", "prepare", "synth", "suggest-blocks"})
    EXPECT_NE(help.find(c), std::string::npos) << c << " missing from\n" << help;
  // --help of a tensor command is the command's own (its flags), through pointmaml-torch.
  const std::string seg = run(kCli + " segment --help", &rc);
  EXPECT_EQ(rc, 0) << seg;
  EXPECT_NE(seg.find("--norm-stats"), std::string::npos) << seg;
  EXPECT_NE(seg.find("--support"), std::string::npos) << seg;
  // Global flags before the command travel too, and errors come back with the exit status.
  const std::string bad = run(kCli + " --threads 1 segment --model /nonexistent.ckpt --input x.ply --out o", &rc);
  EXPECT_NE(rc, 0);
  EXPECT_NE(bad.find("/nonexistent.ckpt"), std::string::npos) << bad;
  // Nested groups mix both programs' commands: bench parse (torch-free) and bench meta-step.
  const std::string bench = run(kCli + " bench --help", &rc);
  EXPECT_NE(bench.find("parse"), std::string::npos) << bench;
  EXPECT_NE(bench.find("meta-step"), std::string::npos) << bench;
}
