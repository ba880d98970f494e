#pragma once
/// \file cell_split.hpp
/// The stage "cell split": a tool path's passes shared between the two robots of a cell (one each
/// side of the belt, or one behind the other along it). The split axis runs in the belt plane from
/// the first robot's base towards the second's; a plane square to it (axis·p = split_mm) divides
/// the part. A pass that crosses the plane is cut there: an interpolated waypoint ends the piece on
/// one side and starts the piece on the other, so the two pieces together lay the film the pass
/// did (a closed edge loop is opened at a crossing and cut in two). Each piece goes to the robot on
/// its side, in the path's order.
///
/// The plane is placed where the two programs are closest in time: planes `step_mm` apart across
/// the path are tried (none where a pass runs along the plane, crossing it more than once, or a
/// loop more than twice, where a pass it does not cut comes within `min_gap_mm` of it, or where a
/// robot would get nothing), each side's time estimated by its
/// motion list at the programmed speeds (motion.hpp); the best balanced ones in turn are checked
/// for reach (the feasibility stage, each robot on its own side's passes) until one is reached by
/// both.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "spraypath/feasibility.hpp"
#include "spraypath/motion.hpp"
#include "spraypath/path.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/stage.hpp"

namespace spraypath {

/// Options of the stage.
struct CellSplitOptions {
  double step_mm = 10;           ///< the planes tried lie this far apart along the axis, mm, > 0
  std::size_t reach_checks = 8;  ///< the most planes (best balanced first) checked for reach, >= 1
  /// A pass the plane does not cut keeps at least this from it, mm, >= 0: the two arms would
  /// otherwise work side by side there (a plane through the gap between two passes, not beside one).
  double min_gap_mm = 50;
  void validate() const;  ///< throws Error(usage)
};

/// The stage's result.
struct CellSplit {
  bool reached = false;  ///< a plane was found whose pieces both robots reach
  /// Where none was: why (the best balanced plane's first robot and pass it could not reach).
  std::string problem;
  Eigen::Vector3d axis{Eigen::Vector3d::UnitX()};  ///< unit, in the belt plane, from the first robot's base to the second's
  double split_mm = 0;                             ///< the plane chosen: axis·p = split_mm (base frame, mm)
  double loop_split_mm = 0;                        ///< the plane the closed passes (edge loops) are cut at
  /// Each robot's passes (the pieces on its side of the plane), in the path's order; the travel
  /// plane as the path's.
  std::array<ToolPath, 2> paths;
  std::array<double, 2> estimated_s{};  ///< each side's motion list at its programmed speeds, s
  std::size_t cut_passes = 0;           ///< passes of the path the plane cuts
  std::size_t planes_tried = 0, planes_checked = 0;
  std::vector<StageReport> stages;
};

/// Splits `path` (its gun speed `gun_speed_mm_s`, its moves by `motion`) between `robots` (their
/// bases give the axis; reach checked with `reach`). Throws Error(usage) for bad options, two
/// bases at one place in the belt plane, or a path without waypoints. Deterministic.
[[nodiscard]] CellSplit splitForCell(const ToolPath& path, double gun_speed_mm_s, const MotionOptions& motion,
                                     const std::array<const RobotModel*, 2>& robots, const FeasibilityOptions& reach,
                                     const CellSplitOptions& options = {});

/// `path` run backwards: its passes in reverse order, each from its last waypoint to its first
/// (the spray flags and speeds of each segment kept with it, the tool's orientation as it was).
/// The film it lays is the same.
[[nodiscard]] ToolPath reversed(const ToolPath& path);

/// `path`'s passes in order of their distance from the plane axis·p = split_mm (each pass's
/// nearest waypoint; the nearest first, or the farthest), each run from the end nearer the one
/// before's last waypoint (a pass run backwards as reversed runs it): a robot of a cell that works
/// by the plane first and the other last keep out of each other's way.
[[nodiscard]] ToolPath orderedFromThePlane(const ToolPath& path, const Eigen::Vector3d& axis, double split_mm,
                                           bool nearest_first);

/// `path` with each pass's tool turned half a turn about its spray axis where that brings the
/// flange (and the wrist behind it) to `robot`'s side of the gun, judged at the pass's first
/// waypoint: an arm sharing a part keeps its wrist out of the other's half. A round or elliptical
/// spray lays the same film turned half a turn.
[[nodiscard]] ToolPath facingTheRobot(ToolPath path, const RobotModel& robot);

/// The home pose of `path`'s program (motionList's default for `motion` without a home) turned,
/// like facingTheRobot, so that the flange lies on `robot`'s side of the gun: out of the other
/// arm's way.
[[nodiscard]] Eigen::Isometry3d homeFacingTheRobot(const ToolPath& path, double gun_speed_mm_s, MotionOptions motion,
                                                   const RobotModel& robot);

}  // namespace spraypath
