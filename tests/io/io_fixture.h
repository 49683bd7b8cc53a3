#pragma once
// The reader tests' fixture: a fresh temp folder per test, a way to put bytes in it, and the
// message of the Error a call throws.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pointmaml/core/check.h"

namespace pointmaml::testing {

/// `../shared/data/<rel>` (the developers' real files), or "" when this machine has no such path
/// (a user's clone): tests that need it skip through PM_SKIP_WITHOUT_SHARED.
inline std::string shared_data(const std::string& rel) {
  const std::string p = std::string(PM_SHARED_DIR) + "/data/" + rel;
  std::error_code ec;
  return std::filesystem::exists(p, ec) ? p : "";
}

}  // namespace pointmaml::testing

/// Skips the test with one line naming the missing real-data path.
#define PM_SKIP_WITHOUT_SHARED(var, rel)                          \
  const std::string var = ::pointmaml::testing::shared_data(rel); \
  if (var.empty()) GTEST_SKIP() << "needs ../shared/data/" << (rel) << " (not on this machine)"

namespace pointmaml::testing {

class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("pm_io_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string put(const std::string& name, const std::string& bytes) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // The message of the Error `f` throws; fails the test when it throws none.
  template <typename F>
  std::string error_of(F f) {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected an Error";
    return "";
  }
  std::filesystem::path dir_;
};

}  // namespace pointmaml::testing
