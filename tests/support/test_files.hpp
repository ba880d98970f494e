#pragma once
// Files for tests: a scratch folder per test (ctest runs tests in parallel processes) and reading
// a file back whole.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace spraypath::testing {

/// TempDir/AREA/TEST-NAME, created; emptied first when `fresh`.
inline std::filesystem::path scratchDir(const std::string& area, bool fresh = false) {
  const std::filesystem::path d =
      std::filesystem::path(::testing::TempDir()) / area / ::testing::UnitTest::GetInstance()->current_test_info()->name();
  if (fresh) std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// The bytes of a file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace spraypath::testing
