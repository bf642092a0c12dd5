// Where tests find real data (../shared/data: TUM fr1_rpy frames, reference trajectories).
//
// The folder is SLAMADAPT_DATA_DIR from the environment if set, else the path CMake was configured
// with. A test that needs it calls SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy"): when the folder is missing
// the test is skipped with a message saying what is missing, except under CI=true, where a missing
// data folder is a failure (CI must never pass by skipping).
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace slamadapt::test {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SLAMADAPT_DATA_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return SLAMADAPT_DEFAULT_DATA_DIR;
}

inline std::filesystem::path data_path(const std::string& sub) { return data_dir() / sub; }

inline bool running_in_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

/// A fresh, empty scratch folder for one test under the build tree (never under the data folder).
inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path dir = std::filesystem::path(SLAMADAPT_BINARY_DIR) / "test-scratch" /
                              (std::string(info ? info->test_suite_name() : "suite") + "." +
                               (info ? info->name() : "test") + "." + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace slamadapt::test

/// Skips (or, under CI=true, fails) the current test when data_dir()/sub does not exist.
#define SLAMADAPT_REQUIRE_DATA(sub)                                                        \
  do {                                                                                     \
    const auto slamadapt_required_path_ = ::slamadapt::test::data_path(sub);               \
    if (!std::filesystem::exists(slamadapt_required_path_)) {                              \
      if (::slamadapt::test::running_in_ci()) {                                            \
        FAIL() << "CI=true but test data is missing: " << slamadapt_required_path_         \
               << " (set SLAMADAPT_DATA_DIR or put ../shared/data beside the checkout)";   \
      }                                                                                    \
      GTEST_SKIP() << "test data missing: " << slamadapt_required_path_                    \
                   << " (set SLAMADAPT_DATA_DIR to run this test)";                        \
    }                                                                                      \
  } while (0)
