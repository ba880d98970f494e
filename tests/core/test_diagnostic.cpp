// Typed diagnostics: lookups; the table of codes complete and in order; every code raised by some
// source through its enumerator (never a string at the push site); the docs' table made from it.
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

// Every .cpp and .hpp under src/ but the table's own file, in one string.
std::string sources() {
  std::string all;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(SPRAYPATH_SOURCE_DIR) / "src"))
    if ((e.path().extension() == ".cpp" || e.path().extension() == ".hpp") && e.path().filename() != "diagnostic.cpp")
      all += slurp(e.path());
  return all;
}
}  // namespace

TEST(Diagnostic, FindAndCountByCode) {
  using C = sp::DiagnosticCode;
  const sp::Diagnostics list{{C::walls, "first", {{"x", 1.0}}}, {C::film_no_rim, "second"}, {C::walls, "third", {}, 2}};
  ASSERT_NE(sp::findDiagnostic(list, C::walls), nullptr);
  EXPECT_EQ(sp::findDiagnostic(list, C::walls)->message, "first");
  EXPECT_EQ(sp::findDiagnostic(list, C::unsafe_path), nullptr);
  EXPECT_EQ(sp::countDiagnostics(list, C::walls), 2u);
  EXPECT_EQ(sp::countDiagnostics({}, C::walls), 0u);
}

TEST(Diagnostic, TableHasEveryCodeOnceInOrderWithItsNameAndDoc) {
  const auto& t = sp::diagnosticSpecs();
  ASSERT_EQ(t.size(), static_cast<std::size_t>(sp::DiagnosticCode::warning) + 1);
  std::set<std::string_view> names;
  const std::regex snake("[a-z][a-z_]*[a-z]"), figure("[a-z][a-z0-9_]*");
  for (std::size_t k = 0; k < t.size(); ++k) {
    const sp::DiagnosticSpec& s = t[k];
    EXPECT_EQ(static_cast<std::size_t>(s.code), k) << s.name << " is out of order";
    EXPECT_TRUE(std::regex_match(std::string(s.name), snake)) << s.name;
    EXPECT_TRUE(names.insert(s.name).second) << s.name << " twice";
    EXPECT_FALSE(s.stage.empty()) << s.name;
    EXPECT_GT(s.doc.size(), 20u) << s.name << ": its line of documentation";
    for (const std::string_view f : s.figures) EXPECT_TRUE(std::regex_match(std::string(f), figure)) << s.name << ": " << f;
    ASSERT_TRUE(sp::parseDiagnosticCode(s.name).has_value());
    EXPECT_EQ(*sp::parseDiagnosticCode(s.name), s.code);
    EXPECT_EQ(sp::toString(s.code), s.name);
  }
  EXPECT_FALSE(sp::parseDiagnosticCode("no_such_code").has_value());
}

TEST(Diagnostic, EveryCodeIsRaisedBySomeSourceByItsEnumerator) {
  const std::string src = sources();
  for (const sp::DiagnosticSpec& s : sp::diagnosticSpecs()) {
    const std::string use = "DiagnosticCode::" + std::string(s.name);
    EXPECT_NE(src.find(use), std::string::npos) << s.name << " is in the table but no source raises it";
  }
  // No code as a string at a push site: a diagnostic is made from its enumerator only.
  const std::regex literal(R"re((?:diagnostics(?:\.|->)(?:push_back|emplace_back)\(\s*\{|Diagnostic\{)\s*")re");
  EXPECT_FALSE(std::regex_search(src, literal)) << "a diagnostic made with a string code";
}

TEST(Diagnostic, DocsTableIsTheOneMadeFromTheTable) {
  const std::string doc = slurp(fs::path(SPRAYPATH_SOURCE_DIR) / "docs" / "diagnostics.md");
  const std::string table = sp::diagnosticTableMarkdown();
  EXPECT_NE(table.find("| `unsafe_path` | clearance (exit 5) |"), std::string::npos) << table;
  EXPECT_NE(doc.find(table), std::string::npos)
      << "docs/diagnostics.md is not current: write its table with `spraypath docs diagnostics`";
}
