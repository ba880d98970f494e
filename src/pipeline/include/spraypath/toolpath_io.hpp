#pragma once
/// \file toolpath_io.hpp
/// The `spraypath.toolpath/1` JSON file of DESIGN.md, a CSV with one row per waypoint, and the
/// planner options as a flat JSON object (the `parameters` block and `--config` files).

#include <filesystem>
#include <string>
#include <string_view>

#include "spraypath/conveyor.hpp"
#include "spraypath/plan.hpp"

namespace spraypath {

/// Where a plan came from, for the file's `source` block.
struct ToolPathSource {
  std::string file;          ///< input file name as given
  std::size_t points = 0;    ///< points read
  std::string units = "mm";  ///< units of the input file
};

/// A part on the line (line mode, `plan --encoder-at-first-frame`): the JSON's `trigger` and,
/// with the conveyor, its encoder counts and `start_window` (conveyor.hpp).
struct PartOnLine {
  PartTrigger trigger{};
  std::optional<ConveyorOptions> conveyor{};  ///< the conveyor the window was figured on
  std::optional<StartWindow> window{};
  std::string program_time_from{};  ///< what the window's program time is: "robot cycle time" or "path at its speeds"
};

/// The planner options as a flat JSON object (every option that shapes a path), keys as in the
/// README's configuration table.
[[nodiscard]] std::string planOptionsToJson(const PlanOptions& options);

/// Applies a flat JSON object of options on top of `base`. Throws Error(usage) naming an unknown
/// key or a value of the wrong type or range.
[[nodiscard]] PlanOptions planOptionsFromJson(std::string_view json, const PlanOptions& base = {});

/// Serialises a plan as `spraypath.toolpath/1` JSON.
[[nodiscard]] std::string toolPathToJson(const PlanResult& plan, const PlanOptions& options, const ToolPathSource& source,
                                         const std::optional<PartOnLine>& line = std::nullopt);

/// The simulated film's figures (surface and interior), volumes and model as a JSON object (the
/// tool path's `coating` block and `spraypath simulate --json`).
[[nodiscard]] std::string coatingToJson(const CoatingResult& coating, const SprayModel& model);

/// Diagnostics as a JSON array of {"code", "message", "figures": {name: number}, "part"} objects
/// (the tool path's `diagnostics`, line mode's events). Non-finite figures are written as null.
[[nodiscard]] std::string diagnosticsToJson(const Diagnostics& diagnostics);

/// One CSV row per waypoint: pass, index, kind, x, y, z, surface x/y/z, normal, quaternion w x y z,
/// spray, on_part.
[[nodiscard]] std::string toolPathToCsv(const ToolPath& path);

/// A tool-path file read back.
struct ToolPathDocument {
  ToolPath path;
  Verdict verdict = Verdict::ok;  ///< `verdict.status` (a file without one: unsafe where "safe" is false, else ok)
  std::string verdict_message;    ///< `verdict.message`
  PlanOptions options;            ///< from `parameters` (keys it does not know are ignored)
  ToolPathSource source;
  std::optional<PartTrigger> trigger;  ///< `trigger`: where the part's first profile was taken on the line
  double point_spacing_mm = 0;         ///< `parameters.point_spacing_mm` (0: not given)
  std::optional<Plane> belt;           ///< the belt plane the clearance stage checked against (`safety.belt_plane`)
  /// Each part's frame (by number − 1; its top's, from `parts[]`: centroid, slicing_axis,
  /// normal_axis), for keep-out zones in the part's frame; nullopt where the file has none.
  std::vector<std::optional<PartFrame>> part_frames;
  /// `diagnostics` (a file of an earlier version with a `warnings` list of strings: each one with
  /// code "warning").
  Diagnostics diagnostics;
  /// `robot.program`: the joint values the plan checked on its robot, per motion of the program
  /// it checked (`export --robot` with the same robot writes them as they are).
  std::optional<CheckedJoints> checked_joints;
};

/// Reads a `spraypath.toolpath/1` file. Throws Error(bad_input) naming the file and the problem.
[[nodiscard]] ToolPathDocument readToolPath(const std::filesystem::path& file);

/// Parses `spraypath.toolpath/1` JSON text (`name` for messages).
[[nodiscard]] ToolPathDocument parseToolPath(std::string_view json, std::string_view name);

}  // namespace spraypath
