#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/io/npy.h"
#include "pointmaml/viz/image.h"
#include "pointmaml/viz/palette.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

struct Cli {
  fs::path dir;
  Cli() {
    dir = fs::temp_directory_path() / ("pm_viz_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Cli() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string path(const std::string& name) const { return (dir / name).string(); }
  // Runs the CLI; returns the exit code and fills `output` with stdout+stderr.
  int run(const std::string& args, std::string* output) const {
    const std::string log = path("log.txt");
    const int rc = std::system((std::string(PM_CLI) + " " + args + " > " + log + " 2>&1").c_str());
    *output = read_file(log);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }
};

// A 4 x 3 m floor of class 1 with a chair (class 8) cluster, as `x y z r g b label` text.
void write_scene(const std::string& path, int* points) {
  std::ofstream f(path);
  int n = 0;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 30; ++j, ++n) f << i * 0.1 << " " << j * 0.1 << " 0 120 100 80 1\n";
  }
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j, ++n) f << 1 + i * 0.05 << " " << 1 + j * 0.05 << " 0.5 20 20 200 8\n";
  }
  *points = n;
}

}  // namespace

TEST(VizRenderCli, RendersLabelsPredictionsAndErrors) {
  Cli cli;
  int n = 0;
  write_scene(cli.path("room.txt"), &n);
  std::string out;
  ASSERT_EQ(cli.run("render " + cli.path("room.txt") + " --out " + cli.path("label.png") +
                        " --color label --view top --ortho --size 320x200 --caption 'Area 6'",
                    &out),
            0)
      << out;
  const Image label = load_png(cli.path("label.png"));
  EXPECT_EQ(label.width, 320);
  EXPECT_EQ(label.height, 200);
  EXPECT_GT(count_color(label, s3dis_palette()[1]), 100);  // floor
  EXPECT_GT(count_color(label, s3dis_palette()[8]), 10);   // chair
  // Prediction as .npy int64: everything floor, so the chair points are errors.
  std::vector<int64_t> pred(static_cast<size_t>(n), 1);
  write_npy(cli.path("pred.npy"), "<i8", {n}, pred.data());
  ASSERT_EQ(cli.run("render " + cli.path("room.txt") + " --out " + cli.path("err.png") + " --color error --pred " +
                        cli.path("pred.npy") + " --view top --no-shading",
                    &out),
            0)
      << out;
  const Image err = load_png(cli.path("err.png"));
  EXPECT_EQ(err.width, 800);
  EXPECT_GT(count_color(err, kWrongColor), 10);
  EXPECT_GT(count_color(err, kCorrectColor), 1000);
  // Prediction as text, one label per line.
  {
    std::ofstream t(cli.path("pred.txt"));
    for (int i = 0; i < n; ++i) t << (i % 2 ? 8 : 1) << "\n";
  }
  ASSERT_EQ(cli.run("render " + cli.path("room.txt") + " --out " + cli.path("pred.png") + " --color pred --pred " +
                        cli.path("pred.txt") + " --size 300x200",
                    &out),
            0)
      << out;
  EXPECT_TRUE(fs::exists(cli.path("pred.png")));
}

TEST(VizRenderCli, BadChoicesAndInputsFailWithReasons) {
  Cli cli;
  int n = 0;
  write_scene(cli.path("room.txt"), &n);
  std::string out;
  const std::string base = "render " + cli.path("room.txt") + " --out " + cli.path("x.png");
  EXPECT_EQ(cli.run(base + " --color heat", &out), 1);
  EXPECT_NE(out.find("rgb, label, pred, error"), std::string::npos) << out;
  EXPECT_EQ(cli.run(base + " --view iso", &out), 1);
  EXPECT_NE(out.find("top, oblique, front, side"), std::string::npos) << out;
  EXPECT_EQ(cli.run(base + " --size 800by600", &out), 1);
  EXPECT_NE(out.find("WIDTHxHEIGHT"), std::string::npos) << out;
  EXPECT_EQ(cli.run(base + " --color pred", &out), 1);
  EXPECT_NE(out.find("--pred"), std::string::npos) << out;
  {
    std::ofstream t(cli.path("short.txt"));
    t << "1\n2\n";
  }
  EXPECT_EQ(cli.run(base + " --color pred --pred " + cli.path("short.txt"), &out), 1);
  EXPECT_NE(out.find("expected one label per point"), std::string::npos) << out;
  {
    std::ofstream t(cli.path("bad.txt"));
    t << "1\nchair\n";
  }
  EXPECT_EQ(cli.run(base + " --color pred --pred " + cli.path("bad.txt"), &out), 1);
  EXPECT_NE(out.find("bad.txt:2"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(cli.path("x.png")));
}
