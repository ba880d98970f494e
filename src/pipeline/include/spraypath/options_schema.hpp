#pragma once
/// \file options_schema.hpp
/// Every configurable option of PlanOptions declared once: its key (the configuration file, line
/// mode's `plan` block, the tool path's "parameters", --print-config), the plan command's flag when
/// it has one, and what it is (unit, range, meaning). planOptionsToJson / planOptionsFromJson
/// (toolpath_io.hpp), the plan command's flags and their help are made from this one table, and
/// every value set through it is checked against its range here, naming the key or flag; each
/// options struct's validate() keeps the same ranges for library callers (a test holds the two to
/// agree at every bound).

#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/plan.hpp"

namespace spraypath {

/// The numbers a numeric option accepts: finite, within [min, max], either end open.
struct OptionRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;  ///< min itself is refused
  bool max_open = false;  ///< max itself is refused
  [[nodiscard]] bool contains(double v) const;
  /// As the help and the errors write it: "> 0", ">= 1", "<= 5", "[1, 20]", "(0, 1]", or "finite".
  [[nodiscard]] std::string text() const;
};

/// One option.
struct PlanOptionSpec {
  std::string_view key;    ///< configuration key, its unit in the name where it has one (`_mm`, `_deg`, `_um`, ...)
  std::string_view flag;   ///< the plan command's flag ("": configuration only)
  bool is_switch = false;  ///< a switch on the command line (`--x`, and `--no-x` to turn it off); true/false in JSON
  std::string_view help;   ///< what it is: unit, what the special values mean (the range is `range`)
  /// The numbers it accepts (of an option that also takes words, such as "auto", its numbers);
  /// setPlanOption refuses others, naming the key or flag.
  OptionRange range{};
  /// The help with the range: "HELP; range TEXT" (help alone where any finite number goes).
  [[nodiscard]] std::string describe() const;
};

/// The table, in the order of the pipeline.
[[nodiscard]] const std::vector<PlanOptionSpec>& planOptionSpecs();

/// A configuration value being read (JSON), with the name an error gives it (a key or a flag)
/// and the range its key accepts: the checks every configuration reader makes (the plan options
/// here, the line config in line_config.cpp), with one wording: "NAME must be WHAT, got VALUE".
class ConfigValue {
 public:
  /// `json` is the value's JSON text; Error(usage) naming `name` where it is none.
  ConfigValue(std::string_view json, std::string name, OptionRange range = {});
  ~ConfigValue();
  ConfigValue(const ConfigValue&) = delete;
  ConfigValue& operator=(const ConfigValue&) = delete;
  [[nodiscard]] bool isNull() const;
  [[nodiscard]] bool isNumber() const;
  [[nodiscard]] bool isString() const;
  [[nodiscard]] bool is(std::string_view word) const;              ///< the string `word`
  [[nodiscard]] double number() const;                             ///< a number in the range
  [[nodiscard]] int integer() const;                               ///< an integer in the range (and |n| <= 10^9)
  [[nodiscard]] std::size_t count() const;                         ///< an integer in a range that starts at 0 or above
  [[nodiscard]] bool boolean() const;                              ///< true or false
  [[nodiscard]] std::string text() const;                          ///< a string
  [[nodiscard]] std::vector<double> numbers(std::size_t n) const;  ///< an array of `n` numbers, each in the range
  [[nodiscard]] std::string json() const;                          ///< the value as JSON text
  [[noreturn]] void bad(std::string_view what) const;              ///< Error(usage): "NAME must be WHAT, got VALUE"

 private:
  struct Parsed;
  std::unique_ptr<Parsed> p_;
  std::string name_;
  OptionRange range_;
};

/// Option `key` of `o` as JSON text. Throws Error(usage) for an unknown key.
[[nodiscard]] std::string planOptionValue(const PlanOptions& o, std::string_view key);

/// Sets option `key` of `o` from `value_json` (JSON text); `name` is how an error names it (the
/// key, or the flag that gave it). Throws Error(usage) for an unknown key, a value of the wrong
/// kind or a number outside the option's range ("--voxel must be >= 0, got -1"); options that
/// depend on each other are checked together by PlanOptions::validate().
void setPlanOption(PlanOptions& o, std::string_view key, std::string_view value_json, std::string_view name);

/// The table as Markdown (key, flag, default, range, meaning), as docs/options.md holds it.
[[nodiscard]] std::string planOptionTableMarkdown();

/// Command-line text as JSON text: true, false or null as they are, a number, numbers separated by
/// commas as a list, anything else as a string.
[[nodiscard]] std::string cliValueToJson(std::string_view text);

}  // namespace spraypath
