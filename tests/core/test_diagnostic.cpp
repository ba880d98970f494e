// Typed diagnostics: lookups, and the README's table of codes in step with the codes the sources
// raise (a code added without its row, or a row whose code is gone, fails here).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "spraypath/diagnostic.hpp"

namespace sp = spraypath;
namespace fs = std::filesystem;

namespace {
std::string slurp(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::set<std::string> matches(const std::string& text, const std::regex& re) {
  std::set<std::string> out;
  for (std::sregex_iterator it(text.begin(), text.end(), re), end; it != end; ++it) out.insert((*it)[1].str());
  return out;
}
}  // namespace

TEST(Diagnostic, FindAndCountByCode) {
  const sp::Diagnostics list{{"a", "first", {{"x", 1.0}}}, {"b", "second"}, {"a", "third", {}, 2}};
  ASSERT_NE(sp::findDiagnostic(list, "a"), nullptr);
  EXPECT_EQ(sp::findDiagnostic(list, "a")->message, "first");
  EXPECT_EQ(sp::findDiagnostic(list, "c"), nullptr);
  EXPECT_EQ(sp::countDiagnostics(list, "a"), 2u);
  EXPECT_EQ(sp::countDiagnostics({}, "a"), 0u);
}

TEST(Diagnostic, EveryCodeTheSourcesRaiseIsInTheReadmeAndNoOther) {
  const fs::path root(SPRAYPATH_SOURCE_DIR);
  const std::regex raised(R"re((?:diagnostics\.push_back\(\s*\{|Diagnostic\{)\s*"([a-z][a-z_]*)")re");
  std::set<std::string> in_sources;
  for (const auto& e : fs::recursive_directory_iterator(root / "src"))
    if (e.path().extension() == ".cpp") in_sources.merge(matches(slurp(e.path()), raised));
  const std::string readme = slurp(root / "README.md");
  const auto start = readme.find("#### Diagnostics");
  ASSERT_NE(start, std::string::npos);
  const auto stop = readme.find("\n#", start + 1);
  const std::string table = readme.substr(start, stop - start);
  const std::set<std::string> documented = matches(table, std::regex(R"(\n\| `([a-z_]+)` \|)"));
  EXPECT_GT(in_sources.size(), 25u);  // the pattern still finds them
  for (const auto& c : in_sources) EXPECT_TRUE(documented.count(c)) << c << " is raised but not in the README's table";
  for (const auto& c : documented) EXPECT_TRUE(in_sources.count(c)) << c << " is in the README's table but never raised";
}
