#pragma once
/// \file belt_reach.hpp
/// Conveyor tracking with the robot model, the stage "belt reach": the part moves on while the
/// robot runs its program, so each target's pose in the robot base depends on where the belt has
/// carried the part when the robot gets there. The stage follows the program in time (each
/// motion's arrival from the program's start, belt speed, the pickup position), checks reach,
/// joint limits, one configuration per pass and the wrist along the whole program at each pickup
/// position the window allows, and keeps the joint values at the pickup chosen.
///
/// The model (docs/conveyor.md, "With a robot model"). With tracking, the robot file's `base` is
/// the robot's pose relative to the part's frame (the base frame moved by the part's trigger: y −
/// trigger) when the part reaches the sync point (conveyor position 0). The belt carries the part
/// along −y, so at conveyor position s the robot stands at that base moved +s along the part's y.
/// A target reached at program time t of a program started (picked up) at conveyor position p
/// is seen by the robot as the target moved −(trigger + p + v·t) along y, v the belt speed. Home
/// is a fixed pose of the robot: where the program's home lies over the part at the pickup (moved
/// by −(trigger + p) only), and the program ends there as it starts. A linear move relative to
/// the part at its speed is a straight line in the robot base too (two constant velocities); its
/// speed there is set so that it takes the time it takes on the part.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/conveyor.hpp"
#include "spraypath/cycle_time.hpp"
#include "spraypath/feasibility.hpp"
#include "spraypath/motion.hpp"
#include "spraypath/path.hpp"
#include "spraypath/robot_model.hpp"

namespace spraypath {

/// The motions as the robot base sees them on the moving belt: every target but home moved
/// −(trigger + conveyorAt(k)) along y, home by −(trigger + pickup); linear moves at the speed that
/// keeps their time. Throws Error(usage) where `timing` does not have one arrival per motion.
[[nodiscard]] std::vector<Motion> motionsOnTheBelt(const std::vector<Motion>& motions, const BeltTiming& timing);

/// The path as the robot base sees it on the moving belt: each waypoint moved as the path motion
/// to it (`motions` is the path's motion list, `timing` its arrivals).
[[nodiscard]] ToolPath pathOnTheBelt(const ToolPath& path, const std::vector<Motion>& motions, const BeltTiming& timing);

/// Arrivals at the programmed speeds (joint moves straight at theirs): the first guess, s.
[[nodiscard]] std::vector<double> arrivalsAtSpeeds(const std::vector<Motion>& motions);
/// Arrivals of the program as the cycle time runs it (its profile's pieces summed per motion), s.
[[nodiscard]] std::vector<double> arrivalsOf(const CycleTimeResult& cycle, std::size_t motions);

/// Options of the stage.
struct BeltReachOptions {
  /// Pickup positions are tried every this across the window first, mm, > 0: the whole check
  /// at each, as a screen with the turns about the spray axis at least 45° apart (the pickup
  /// chosen is then checked with the feasibility options' own).
  double scan_step_mm = 50;
  /// The run of pickups that serve is then followed out from the one chosen in steps of this
  /// (the program's own poses checked), mm, > 0: the range is given to this.
  double pickup_step_mm = 10;
  /// Rounds of joint values and arrivals at the chosen pickup (the time of each move depends on
  /// the joint values, which depend on when the robot gets there), >= 1; they stop once no
  /// target moves more than 0.1 mm from the round before.
  int max_rounds = 4;
  FeasibilityOptions feasibility;  ///< the static check's (PlanOptions::feasibility)
  CycleTimeOptions cycle;          ///< the program's zone (PlanOptions::cycle)
  void validate() const;           ///< throws Error(usage)
};

/// The stage's result.
struct BeltReach {
  bool reached = false;  ///< some pickup inside the window reaches the whole program
  /// The run of pickup positions around the chosen one (timing.pickup_mm) from which the whole program is reached, mm
  /// (conveyor positions past the sync point): a pickup anywhere in it serves.
  double from_mm = 0, to_mm = 0;
  std::size_t pickups_tried = 0, pickups_reached = 0;
  double latest_pickup_mm = 0;           ///< the last pickup from which the program ends inside the window
  std::string problem;                   ///< where none reaches: why, at the pickup that reached most waypoints
  FeasibilityResult feasibility;         ///< on the belt at the pickup (where none reaches: the closest one)
  std::optional<ProgramJoints> joints;   ///< every motion's joint values at the pickup (reached only)
  std::optional<CycleTimeResult> cycle;  ///< the program's time on the belt (reached only)
  /// What `joints` were checked at; its pickup_mm is the pickup chosen (the conveyor position past
  /// the sync point where the program starts: the middle of the longest run of pickups that reach
  /// every pass; where none reaches, the closest one).
  BeltTiming timing;
  /// The path with the orientations the joints reach (turned about the spray axis where the
  /// check turned them): the program's (reached only; else the path given).
  ToolPath path;
  int rounds = 0;                   ///< rounds of joints and arrivals it took
  double residual_mm = 0;           ///< belt travel between the last two rounds' arrivals, largest over the motions, mm
  std::vector<StageReport> stages;  ///< the belt reach row, then the cycle time's
  Diagnostics diagnostics;          ///< the feasibility stage's at the pickup, the cycle time's
};

/// Follows the program of `path` (its motion list at `default_speed_mm_s` with `motion`) on
/// `robot` while the belt carries the part: every pickup inside [window start, window end − belt
/// travel during the program] (ConveyorOptions::window_start_mm, window_end_mm; at least the
/// window start) in steps, then the joint values and arrivals at the pickup chosen, then the run of
/// pickups around it from which that program (its poses) is reached. Throws Error(usage) without a belt speed. O(pickups ×
/// feasibility + rounds × (joints + cycle time)); the pickups are tried side by side.
[[nodiscard]] BeltReach reachOnTheBelt(const ToolPath& path, double default_speed_mm_s, const MotionOptions& motion,
                                       const RobotModel& robot, const ConveyorOptions& conveyor, double trigger_mm,
                                       const BeltReachOptions& options = {});

}  // namespace spraypath
