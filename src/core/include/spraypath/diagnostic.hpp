#pragma once
/// \file diagnostic.hpp
/// Typed diagnostics: what a stage tells its caller beside its result (Ceres's Summary habit) — a
/// stable code a program can test, a sentence a line engineer can act on, and the figures behind
/// the sentence. A diagnostic is never an error: errors are thrown (error.hpp). Stages return them
/// in their result's `diagnostics`; `plan()` gathers them in `PlanResult::diagnostics`, apart from
/// the tool path itself, and the tool-path JSON writes them under `diagnostics`. The README lists
/// every code.

#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace spraypath {

/// One thing a user should know about a result (nothing is ever silent).
struct Diagnostic {
  std::string code;     ///< stable snake_case identifier, e.g. "waypoints_tilted"; the README lists them
  std::string message;  ///< one line for people, naming what happened and what to do
  /// The numbers in the message by name, units in the names (`_mm`, `_deg`, `_um`, `_mm2`; `_share`
  /// is a fraction in [0, 1]; a bare name is a count or a 1-based pass or part number).
  std::map<std::string, double> figures{};
  std::size_t part = 0;  ///< the part it is about (1-based, as in the tool path's `parts`); 0: the whole scan or plan
};

/// A stage's diagnostics, in the order they arose.
using Diagnostics = std::vector<Diagnostic>;

/// The first diagnostic of `list` with `code`, or nullptr. O(|list|).
[[nodiscard]] const Diagnostic* findDiagnostic(const Diagnostics& list, std::string_view code);

/// How many diagnostics of `list` have `code`. O(|list|).
[[nodiscard]] std::size_t countDiagnostics(const Diagnostics& list, std::string_view code);

}  // namespace spraypath
