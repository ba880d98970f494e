#pragma once
/// \file cell.hpp
/// A robot cell: two robots sharing each part (`plan --cell FILE`), read from a spraypath.cell/1
/// file (docs/robots.md "Two robots"):
///
///     {"schema": "spraypath.cell/1", "name": "booth 1", "clearance_mm": 50,
///      "robots": [{"name": "left", "robot": "abb_irb2400_10.json", "format": "rapid",
///                  "base": {"position_mm": [-1000, 300, 100], "quaternion_wxyz": [1, 0, 0, 0]},
///                  "progress_output": "goLeftDone", "progress_input": "giRightDone"}, {...}]}
///
/// Each robot's file is read relative to the cell file; "base" (optional) replaces the robot
/// file's own. "name" is the robot's program (module) name in the cell, "format" its program's
/// language (export.hpp). The two robots' interlock (cell_zones.hpp): each counts the blocks of
/// its program it has done on its `progress_output` (a group output or integer register), wired
/// to the other's `progress_input`, and waits on that input where a block must follow one of the
/// other's.

#include <array>
#include <filesystem>
#include <string>
#include <string_view>

#include "spraypath/export.hpp"
#include "spraypath/robot_model.hpp"

namespace spraypath {

/// One robot of a cell.
struct CellRobot {
  std::string name;  ///< its program's name in the cell ([A-Za-z][A-Za-z0-9_]*): "left"
  RobotModel robot;  ///< its model, with its base in the cell
  ProgramFormat format = ProgramFormat::rapid;
  /// The interlock's signals (cell_zones.hpp; ExportOptions::Interlock): its progress output and
  /// the input the other robot's is wired to. Empty: the format's default (RAPID
  /// goProgress/giProgress, KRL $OUT[20..27]/$IN[20..27], FANUC GO[2]/GI[2], URScript integer
  /// registers 1).
  std::string progress_output, progress_input;
};

/// A two-robot cell.
struct Cell {
  std::string name;
  std::array<CellRobot, 2> robots;
  double clearance_mm = 50;  ///< the two arms' link capsules keep at least this apart, mm, >= 0
  void validate() const;     ///< throws Error(usage) naming the field
};

/// Parses a spraypath.cell/1 document; robot files are read relative to `dir`; `name` labels
/// errors. Throws Error(bad_input) naming the key that is missing or wrong.
[[nodiscard]] Cell parseCell(std::string_view json, const std::filesystem::path& dir, std::string_view name);

/// Reads and parses a cell file. Throws Error(bad_input) when it or a robot file cannot be read.
[[nodiscard]] Cell readCell(const std::filesystem::path& path);

}  // namespace spraypath
