#pragma once
// Shared by the fuzz targets: the input as a file for readers that take a path, and the rule that
// an exception derived from std::exception is the expected answer to bad input (anything else, a
// crash, a sanitizer report, a hang or a huge allocation, is a bug libFuzzer reports).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "pointmaml/core/log.h"

namespace pointmaml::fuzz {

// Readers warn on every defect; printing each one would cost more than the parsing. Set
// PM_FUZZ_LOG=1 to see them when reproducing a finding.
inline const bool kLogsQuiet = [] {
  if (std::getenv("PM_FUZZ_LOG") == nullptr) log::set_level(log::Level::kQuiet);
  return true;
}();

/// A folder private to this process: /dev/shm when there is one (no disk writes per input).
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    std::filesystem::path base = "/dev/shm";
    if (!std::filesystem::is_directory(base, ec)) base = std::filesystem::temp_directory_path();
    const std::filesystem::path d = base / ("pm_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code e;
      std::filesystem::remove_all(scratch_dir(), e);
    });
    return d;
  }();
  return dir;
}

/// Writes the input to `scratch_dir()/name` (parents created) and returns the path.
inline std::string put_file(const std::string& name, const uint8_t* data, size_t size) {
  const std::filesystem::path p = scratch_dir() / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();  // the harness itself failed: not a finding about the reader
  return p.string();
}

/// Runs `f`; an std::exception is a clean refusal of bad input.
template <typename F>
void expect_clean(F&& f) {
  try {
    f();
  } catch (const std::exception&) {
  }
}

}  // namespace pointmaml::fuzz
