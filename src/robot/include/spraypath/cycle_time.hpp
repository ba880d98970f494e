#pragma once
/// \file cycle_time.hpp
/// How long the robot takes to run the program: the joint values of every motion of
/// the motion list (motion.hpp) on the configurations the feasibility stage chose, then the time
/// of every motion under the robot's joint and TCP limits. Linear moves run at their programmed
/// speed where the joints and the TCP allow it, blended at the zone (through a corner of a blend
/// arc of radius r no faster than √(a·r)), accelerating and braking at the least of the TCP and
/// joint limits (trapezoidal profiles); joint moves run from rest to rest, every joint on a
/// trapezoidal profile stretched to the slowest one. Gun-on moves the robot cannot run at their
/// planned speed are named.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/diagnostic.hpp"
#include "spraypath/feasibility.hpp"
#include "spraypath/motion.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/stage.hpp"

namespace spraypath {

/// The joint values of a program: one set per motion, at its target.
struct ProgramJoints {
  std::vector<Joints> joints;        ///< per motion
  std::vector<std::uint8_t> branch;  ///< per motion, the configuration (IkSolution::branch)
  /// Per motion, the joint values at the points a linear move is followed at between its start
  /// and its target (none for a short move or a joint move).
  std::vector<std::vector<Joints>> via;
  bool complete = false;                      ///< every target and every move between them reached
  std::string problem;                        ///< where not: the first motion that is not, and why
  std::optional<std::size_t> problem_motion;  ///< that motion's index in the motion list
  /// Linear gun-off motions (approach, retract, travel) the program runs as joint moves: the
  /// wrist cannot follow their straight line within its limits (through the wrist singularity, a
  /// joint past its range), or the arm changes configuration there (no controller does that in a
  /// linear move). Each is kept only where its gun path (the joint interpolation sampled 33
  /// times) passes the check; the exporters write them as joint moves.
  std::vector<std::size_t> joint_moves;
};

/// Checks a joint move's gun path (its TCP poses sampled along the joint interpolation, in
/// spraypath's base frame): empty where it is clear, else why not (e.g. the clearance stage's
/// check against the scan).
using JointMoveCheck = std::function<std::string(const std::vector<Eigen::Isometry3d>& tcp)>;

/// The joint values of `motions` (the path's motion list) on `robot`: the path motions take the
/// feasibility stage's (`feasible` must be the result for the same path, every pass feasible),
/// a whole pass turned by whole turns of a joint where that goes on from where the arm arrives;
/// approach, retract, travel and home take the solution on the configuration of the motion
/// before (of the pass after for the first motions), the turn nearest the motion before; the last
/// home the first one's joint values (the program ends as it starts). Linear
/// moves are followed every 25 mm and 5°, on their configuration. O(motions).
/// A gun-off move the wrist cannot follow in a straight line becomes a joint move where `check`
/// passes its gun path (no check given: where the gun stays no lower than the lower of its ends).
[[nodiscard]] ProgramJoints programJoints(const std::vector<Motion>& motions, const FeasibilityResult& feasible,
                                          const RobotModel& robot, const JointMoveCheck& check = {});

/// Where the part is while a program runs: what the joint values on the belt were checked at.
struct BeltTiming {
  double speed_mm_s = 0;  ///< belt speed, mm/s, > 0
  double trigger_mm = 0;  ///< the part's trigger (PartTrigger::belt_mm): its frame is the base frame moved −trigger along y
  double pickup_mm = 0;   ///< conveyor position (past the sync point) where the program starts, mm
  std::vector<double> arrival_s;  ///< per motion, when the robot reaches its target, s from the program's start
  /// The conveyor position of the part when the robot reaches motion k's target, mm.
  [[nodiscard]] double conveyorAt(std::size_t k) const { return pickup_mm + speed_mm_s * arrival_s.at(k); }
};

/// Joint values checked on one robot (a plan with `--robot`; the tool path's `robot.program`), with
/// that robot's identity, so that a program written later carries exactly what was checked.
struct CheckedJoints {
  std::string robot;        ///< RobotModel::name
  std::string fingerprint;  ///< robotFingerprint() of the model they were checked on
  ProgramJoints joints;
  /// With conveyor tracking (belt_reach.hpp): where the part was on the belt when each motion's
  /// target was reached; the joint values are those of motionsOnTheBelt(motions, *belt).
  std::optional<BeltTiming> belt;
};

/// Why `checked` are not the joint values of `motions` on `robot`, empty where they are: the same
/// robot (by fingerprint), one set per motion (and one arrival per motion on the belt: then
/// checked against the motions as the robot sees them there), and every motion's target reached by its joint
/// values within the robot's limits (forward kinematics within 0.01 mm and 0.01°). A program written for other motions
/// (another home, approach or path) or another robot must be checked afresh. O(motions).
[[nodiscard]] std::string whyNotTheseJoints(const std::vector<Motion>& motions, const CheckedJoints& checked,
                                            const RobotModel& robot);

/// Options of the cycle time.
struct CycleTimeOptions {
  /// The blend at every linear target (the program's zone), mm, >= 0: 0 stops at every target.
  /// The blend never reaches past half of either move beside the target.
  double zone_mm = 5;
  void validate() const;  ///< throws Error(usage)
};

/// One piece of the speed profile: a linear move (or the part of one between two of the points
/// it is followed at) or a whole joint move.
struct ProfilePiece {
  std::size_t motion = 0;                ///< index in the motion list
  bool joint_move = false;               ///< a joint move: from rest to rest, `time_s` its synchronised time
  double length_mm = 0;                  ///< TCP path length
  Joints travel_rad{};                   ///< each joint's travel over the piece, rad (>= 0)
  double cap_mm_s = 0;                   ///< the most TCP speed: the programmed speed within the TCP and joint speed limits
  double accel_mm_s2 = 0;                ///< the most TCP acceleration the TCP and joint limits allow along it
  double v_in_mm_s = 0, v_out_mm_s = 0;  ///< speed at its start and end
  double time_s = 0;
};

/// A gun-on move the robot runs slower than planned.
struct SlowMove {
  std::size_t pass = 0, waypoint = 0;  ///< the move to this waypoint
  double planned_mm_s = 0;
  double mean_mm_s = 0;    ///< its length over its time
  std::string limited_by;  ///< "joint N speed", "TCP speed" or "acceleration"
};

/// One pass's share of the cycle.
struct PassTime {
  std::size_t pass = 0;
  double start_s = 0;     ///< from the start of the program to the start of its approach
  double duration_s = 0;  ///< from its approach to its retract, both included
  double gun_on_s = 0, planned_gun_on_s = 0;
};

/// The stage's result.
struct CycleTimeResult {
  double total_s = 0;                 ///< home to home
  double gun_on_s = 0;                ///< moves with the gun on, as the robot runs them
  double planned_gun_on_s = 0;        ///< the same moves at their planned speed (length / speed)
  double joint_moves_s = 0;           ///< in joint moves (home, reconfigurations)
  std::vector<PassTime> passes;       ///< by pass, in program order
  std::vector<SlowMove> slow;         ///< gun-on moves more than 1 % slower than planned, in program order
  std::vector<ProfilePiece> profile;  ///< the speed profile, in program order
  std::vector<StageReport> stages;
  Diagnostics diagnostics;  ///< robot_speed_limited (gun-on moves slower than planned), robot_joint_move
};

/// The time of the program `motions` with joint values `joints` (programJoints) on `robot`.
/// O(motions).
[[nodiscard]] CycleTimeResult cycleTime(const std::vector<Motion>& motions, const ProgramJoints& joints, const RobotModel& robot,
                                        const CycleTimeOptions& options = {});

}  // namespace spraypath
