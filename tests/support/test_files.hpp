#pragma once
// Files for tests: a scratch folder per test (ctest runs tests in parallel processes) and reading
// a file back whole.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <cstdlib>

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

/// True in the sanitizer preset's test run (it sets SPRAYPATH_SANITIZER_PARTS).
inline bool underSanitizer() { return std::getenv("SPRAYPATH_SANITIZER_PARTS") != nullptr; }

/// The parts a many-part test runs: all of them, or, where SPRAYPATH_SANITIZER_PARTS is set to N
/// (the sanitizer preset: its build runs some 10 times slower, and the plain build asserts every
/// part), N of them spread over the list, the first and the last included.
inline std::vector<std::string> partsUnderTest(const std::vector<std::string>& all) {
  const char* v = std::getenv("SPRAYPATH_SANITIZER_PARTS");
  const std::size_t n = v ? static_cast<std::size_t>(std::strtoul(v, nullptr, 10)) : 0;
  if (n == 0 || n >= all.size()) return all;
  std::vector<std::string> some;
  for (std::size_t k = 0; k < n; ++k) some.push_back(all[n == 1 ? 0 : k * (all.size() - 1) / (n - 1)]);
  return some;
}

}  // namespace spraypath::testing
