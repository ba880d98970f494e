#pragma once
/// \file feasibility.hpp
/// Can the robot run the path? For every waypoint of every pass a joint solution inside
/// the joint limits, on one configuration (IK branch) along the whole pass, away from the wrist
/// and elbow singularities; the tool may turn about its own spray axis (a round spray does not change) to get
/// there. Unreachable or infeasible waypoints are named by pass and index.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "spraypath/diagnostic.hpp"
#include "spraypath/kinematics.hpp"
#include "spraypath/path.hpp"
#include "spraypath/point_cloud.hpp"
#include "spraypath/stage.hpp"
#include "spraypath/robot_model.hpp"

namespace spraypath {

/// Options of the feasibility stage.
struct FeasibilityOptions {
  /// The turn of the tool about its spray axis is tried in steps of this, deg, (0, 180]: along a
  /// pass the tool's x axis holds one direction, the pass before's last (so the gun does not turn
  /// between passes; the first pass: its first waypoint's), turned by it (0 first, then ±step,
  /// ±2 step, ...).
  double spin_step_deg = 15;
  double max_spin_deg = 180;  ///< the largest turn tried, deg, [0, 180]
  /// Joint 5 (the wrist bend) keeps at least this from straight, where joints 4 and 6 align and a
  /// small move of the TCP swings them (the wrist singularity), deg, [0, 90).
  double min_wrist_deg = 5;
  /// The elbow keeps at least this from stretched (the wrist centre on the lower arm's line: the
  /// elbow singularity at the edge of the reach, where the TCP cannot move outward), deg, [0, 90).
  double min_elbow_deg = 5;
  /// Largest change of any joint between consecutive waypoints, deg per 25 mm of the TCP's travel
  /// between them (this at least), > 0: a larger one is a swing through a singularity, not a
  /// motion the controller can follow at the pass's speed (a gun-off move across a wide gap may
  /// turn a joint further: the program's moves are followed along their line, cycle_time.hpp).
  double max_joint_step_deg = 30;
  /// Check the path's own orientations only, no turn about the spray axis (a path that a plan
  /// with the robot turned already: `spraypath export --robot`).
  bool keep_orientations = false;
  void validate() const;  ///< throws Error(usage)
};

/// How one pass runs.
struct PassJoints {
  std::size_t pass = 0;   ///< index in ToolPath::passes
  bool feasible = false;  ///< every waypoint has a solution on `branch` at `spin_deg`
  /// The configuration kept along the pass (IkSolution::branch); among those that serve, the
  /// pass before's.
  std::uint8_t branch = 0;
  double spin_deg = 0;  ///< the tool's turn about its spray axis, deg
  /// True where no single turn served and the turn varies along the pass (a step at most from one
  /// waypoint to the next, chosen for the least joint travel): `orientations` gives it.
  bool spin_varies = false;
  double min_wrist_deg = 0;    ///< the least |joint 5| bend from straight along the pass, deg
  std::vector<Joints> joints;  ///< per waypoint (feasible passes), continuous (joints 4 and 6 may pass ±π)
  /// Per waypoint, the tool orientation the joints reach: the path's turned about the spray axis
  /// so that the tool's x axis holds one direction (FeasibilityOptions::spin_step_deg) turned by spin_deg (no wind-up
  /// round a loop). The program must carry these (a round spray paints the same).
  std::vector<Eigen::Quaterniond> orientations;
  std::vector<std::size_t> infeasible;  ///< waypoint indices with no solution (the best try's)
  std::string reason;                   ///< why the first of them fails: out of reach, a joint limit, the wrist
};

/// The stage's result.
struct FeasibilityResult {
  bool feasible = false;  ///< every pass feasible
  std::vector<PassJoints> passes;
  std::size_t waypoints = 0, infeasible_waypoints = 0;
  double min_wrist_deg = 0;  ///< over all feasible passes
  std::vector<StageReport> stages;
  Diagnostics diagnostics;  ///< robot_infeasible (per pass), robot_spin (passes turned about the spray axis)
};

/// Checks every pass of `path` (mm, spraypath's base frame) against `robot`. O(waypoints × turns
/// tried × 8): the first turn (0) is enough where the arm reaches the part comfortably.
[[nodiscard]] FeasibilityResult checkFeasibility(const ToolPath& path, const RobotModel& robot,
                                                 const FeasibilityOptions& options = {});

}  // namespace spraypath
