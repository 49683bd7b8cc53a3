// The formats module (core/formats_module.h): the program loads HDF5 and libxml2 only for the
// commands that read or write block files or E57 files, and says what is missing without it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "pointmaml/core/atomic_file.h"
#include "temp_dir.h"

namespace {

using pointmaml::testing::TempDir;

// Runs `command` (a shell line), its stdout and stderr into `log`; the exit status.
int run(const std::string& command, const std::string& log) {
  return std::system((command + " > " + log + " 2>&1").c_str());
}

// The dynamic loader's record of the libraries a command loaded (LD_DEBUG=libs).
std::string libraries_loaded(const std::string& args, const TempDir& dir) {
  const std::string log = dir / "ld.txt";
  EXPECT_EQ(run("LD_DEBUG=libs " + std::string(PM_CLI) + " " + args, log), 0) << pointmaml::read_file(log);
  return pointmaml::read_file(log);
}

TEST(FormatsModule, HDF5IsLoadedOnlyByTheCommandsThatReadBlockFiles) {
#ifdef POINTMAML_FORMATS_BUILT_IN
  GTEST_SKIP() << "the formats module is linked into the programs here (POINTMAML_FORMATS_MODULE=OFF)";
#endif
  TempDir dir("formats_module");
  ASSERT_EQ(run(std::string(PM_CLI) + " -q synth --areas 1 --rooms-per-area 1 --out " + (dir / "raw"), dir / "s.txt"),
            0)
      << pointmaml::read_file(dir / "s.txt");
  ASSERT_EQ(
      run(std::string(PM_CLI) + " -q prepare --s3dis " + (dir / "raw") + " --out " + (dir / "rooms"), dir / "p.txt"), 0)
      << pointmaml::read_file(dir / "p.txt");
  const std::string plain = libraries_loaded("--version", dir);
  EXPECT_EQ(plain.find("libhdf5"), std::string::npos) << plain;
  EXPECT_EQ(plain.find("libxml2"), std::string::npos) << plain;
  EXPECT_EQ(plain.find("libpointmaml_formats"), std::string::npos) << plain;
  const std::string blocks =
      libraries_loaded("-q blocks --prepared " + (dir / "rooms") + " --out-dir " + (dir / "b") + " --points 256", dir);
  EXPECT_NE(blocks.find("libpointmaml_formats"), std::string::npos) << blocks;
  EXPECT_NE(blocks.find("libhdf5"), std::string::npos) << blocks;
  // Without the module, a command that needs it fails saying where it looked; the others run.
  const std::string log = dir / "missing.txt";
  const std::string empty = dir / "no_module";
  std::filesystem::create_directories(empty);
  EXPECT_NE(run("POINTMAML_MODULE_DIR=" + empty + " " + PM_CLI + " -q blocks --prepared " + (dir / "rooms") +
                    " --out-dir " + (dir / "b2") + " --points 256",
                log),
            0);
  const std::string message = pointmaml::read_file(log);
  EXPECT_NE(message.find("libpointmaml_formats.so"), std::string::npos) << message;
  EXPECT_NE(message.find(empty), std::string::npos) << message;
  EXPECT_EQ(message.find("Segmentation"), std::string::npos) << message;
  EXPECT_EQ(run("POINTMAML_MODULE_DIR=" + empty + " " + PM_CLI + " --version", log), 0) << pointmaml::read_file(log);
}

}  // namespace
