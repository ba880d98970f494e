#pragma once
/// \file diagnostic.hpp
/// Typed diagnostics: what a stage tells its caller beside its result (Ceres's Summary habit) — a
/// stable code a program can test, a sentence a line engineer can act on, and the figures behind
/// the sentence. A diagnostic is never an error: errors are thrown (error.hpp). Stages return them
/// in their result's `diagnostics`; `plan()` gathers them in `PlanResult::diagnostics`, apart from
/// the tool path itself, and the tool-path JSON writes them under `diagnostics`.
///
/// Every code is declared once, in diagnosticSpecs(): its name, the stage that raises it, its
/// figures and a line of documentation. The docs' table (docs/diagnostics.md, written by
/// `spraypath docs diagnostics`) is made from it, and the tests hold every diagnostic raised to it.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace spraypath {

/// Every diagnostic a stage can raise (diagnosticSpecs() documents each).
enum class DiagnosticCode : std::uint8_t {
  background_not_found,
  sensors_disagree,
  isolated_points_dropped,
  debris_unplanned,
  one_part_planned,
  part_skipped,
  walls_not_planned,
  wall_skipped,
  wall_partly_covered,
  surface_unreachable,
  hidden_points,
  in_plane_axes_ambiguous,
  part_smaller_than_spray,
  empty_slicing_planes,
  slice_fragments_dropped,
  no_surface_passes,
  segment_too_short,
  edge_contour_left_out,
  edge_contour_partly_planned,
  edge_contour_open,
  no_edge_contour,
  gun_speed_out_of_range,
  target_thickness_ignored,
  waypoints_backed_off,
  waypoints_tilted,
  waypoints_cut,
  edge_pass_left_out,
  pass_ends_trimmed,
  axis_turn_fast,
  zone_gun_off,
  unsafe_path,
  robot_infeasible,
  region_unreachable,
  robot_spin,
  robot_speed_limited,
  robot_joint_move,
  robot_travel_by_home,
  link_too_close,
  placement_skipped,
  off_surface_points,
  film_no_rim,
  bare_surface,
  walls,
  film_no_interior,
  film_uneven,
  zone_left_out,
  part_at_scan_side,
  part_cut_at_max_length,
  part_continued,
  sensor_lost,
  frames_missing_in_part,
  warning,
};

/// One code, documented.
struct DiagnosticSpec {
  DiagnosticCode code;
  std::string_view name;                  ///< stable snake_case identifier, as files and the log write it
  std::string_view stage;                 ///< where it is raised (and the exit code where it goes with one)
  std::vector<std::string_view> figures;  ///< the names its `figures` may hold
  std::string_view doc;                   ///< one line: what it means, what to do
};

/// The table, in pipeline order; one entry per DiagnosticCode.
[[nodiscard]] const std::vector<DiagnosticSpec>& diagnosticSpecs();

/// The entry of `code`.
[[nodiscard]] const DiagnosticSpec& diagnosticSpec(DiagnosticCode code);

/// The code's name ("unsafe_path").
[[nodiscard]] std::string_view toString(DiagnosticCode code);

/// The code named `name`; nullopt for a name no code has.
[[nodiscard]] std::optional<DiagnosticCode> parseDiagnosticCode(std::string_view name);

/// One thing a user should know about a result (nothing is ever silent).
struct Diagnostic {
  DiagnosticCode code = DiagnosticCode::warning;
  std::string message;  ///< one line for people, naming what happened and what to do
  /// The numbers in the message by name, units in the names (`_mm`, `_deg`, `_um`, `_mm2`; `_share`
  /// is a fraction in [0, 1]; a bare name is a count or a 1-based pass or part number); the names
  /// are the code's (DiagnosticSpec::figures).
  std::map<std::string, double> figures{};
  std::size_t part = 0;  ///< the part it is about (1-based, as in the tool path's `parts`); 0: the whole scan or plan
};

/// A stage's diagnostics, in the order they arose.
using Diagnostics = std::vector<Diagnostic>;

/// The first diagnostic of `list` with `code`, or nullptr. O(|list|).
[[nodiscard]] const Diagnostic* findDiagnostic(const Diagnostics& list, DiagnosticCode code);

/// How many diagnostics of `list` have `code`. O(|list|).
[[nodiscard]] std::size_t countDiagnostics(const Diagnostics& list, DiagnosticCode code);

/// The table as Markdown (code, stage, figures, meaning), as docs/diagnostics.md holds it.
[[nodiscard]] std::string diagnosticTableMarkdown();

}  // namespace spraypath
