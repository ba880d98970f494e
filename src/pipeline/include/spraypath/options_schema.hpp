#pragma once
/// \file options_schema.hpp
/// Every configurable option of PlanOptions declared once: its key (the configuration file, line
/// mode's `plan` block, the tool path's "parameters", --print-config), the plan command's flag when
/// it has one, and what it is (unit, range, meaning). planOptionsToJson / planOptionsFromJson
/// (toolpath_io.hpp) and the plan command's flags are made from this one table; the ranges are
/// checked by each options struct's validate().

#include <string>
#include <string_view>
#include <vector>

#include "spraypath/plan.hpp"

namespace spraypath {

/// One option.
struct PlanOptionSpec {
  std::string_view key;    ///< configuration key, its unit in the name where it has one (`_mm`, `_deg`, `_um`, ...)
  std::string_view flag;   ///< the plan command's flag ("": configuration only)
  bool is_switch = false;  ///< a switch on the command line (`--x`, and `--no-x` to turn it off); true/false in JSON
  std::string_view help;   ///< what it is: unit, range, what the special values mean
};

/// The table, in the order of the pipeline.
[[nodiscard]] const std::vector<PlanOptionSpec>& planOptionSpecs();

/// Option `key` of `o` as JSON text. Throws Error(usage) for an unknown key.
[[nodiscard]] std::string planOptionValue(const PlanOptions& o, std::string_view key);

/// Sets option `key` of `o` from `value_json` (JSON text); `name` is how an error names it (the
/// key, or the flag that gave it). Throws Error(usage) for an unknown key or a value of the wrong
/// kind; the whole is checked by PlanOptions::validate().
void setPlanOption(PlanOptions& o, std::string_view key, std::string_view value_json, std::string_view name);

/// Command-line text as JSON text: true, false or null as they are, a number, numbers separated by
/// commas as a list, anything else as a string.
[[nodiscard]] std::string cliValueToJson(std::string_view text);

}  // namespace spraypath
