#pragma once
/// \file link_clearance.hpp
/// The stage "link clearance": the arm's links, each a capsule (RobotModel::links: the segment
/// between two points of the arm's chain and a radius), keep RobotModel::link_clearance_mm from
/// the scan's obstacle map and the belt along every motion of the program, at the joint values
/// the program runs (ProgramJoints: the ones checked for reach and timed). The clearance stage
/// checks the gun's TCP; this checks what the TCP drags behind it: the gun body, the wrist, the
/// upper and lower arm.
///
/// Along each motion the joints are sampled (a linear move at the points it is followed at,
/// ProgramJoints::via, and between them; a joint move, which the controller interpolates joint
/// by joint, as that interpolation) so that no joint turns more than `max_joint_step_deg` between
/// two samples. Each capsule's distance is the least over points along its segment (at most
/// `segment_step_mm` apart) of the obstacle map's distance, less half that step (the segment
/// between two of them is no nearer) and the radius. A capsule is evaluated afresh only where
/// its ends have moved, since it last was, by as much as it had to spare: a rigid segment whose
/// ends each move less than d comes no nearer than d.
///
/// With conveyor tracking (BeltTiming) the program's joint values are those of the motions as the
/// robot sees them on the moving belt (belt_reach.hpp); each sample is then moved back into the
/// part's frame by the belt's travel at its time (the arrival times interpolated), where the
/// obstacle map is.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/clearance.hpp"
#include "spraypath/cycle_time.hpp"
#include "spraypath/diagnostic.hpp"
#include "spraypath/motion.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/stage.hpp"

namespace spraypath {

/// Options of the stage.
struct LinkClearanceOptions {
  double max_joint_step_deg = 1;  ///< the most any joint turns between two samples of a motion, deg, > 0
  double segment_step_mm = 20;    ///< points along a capsule's segment at most this apart, mm, > 0
  void validate() const;          ///< throws Error(usage)
};

/// Where a link came closest.
struct LinkSpot {
  std::string link;         ///< the capsule's name (RobotModel::links)
  double clearance_mm = 0;  ///< from its surface to the nearest obstacle (negative: inside it, or below the belt)
  /// Nothing was within 250 mm beyond the clearance asked for (where the distance queries stop
  /// looking): clearance_mm is that much, the link was farther.
  bool farther = false;
  std::size_t motion = 0;  ///< index in the motion list: on the move to this motion's target
  Motion::Role role = Motion::Role::path;
  std::size_t pass = 0, waypoint = 0;                 ///< that motion's
  Eigen::Vector3d position{Eigen::Vector3d::Zero()};  ///< the point of the segment nearest the obstacle, mm, base frame
};

/// The stage's result.
struct LinkClearanceResult {
  bool checked = false;                     ///< the robot has links to check
  bool safe = true;                         ///< every link keeps the clearance on every motion (true where nothing was checked)
  double required_mm = 0;                   ///< RobotModel::link_clearance_mm
  std::size_t links = 0;                    ///< capsules checked
  std::size_t samples = 0;                  ///< joint samples along the program
  std::size_t evaluations = 0;              ///< capsule evaluations made (the rest skipped: they had room to spare)
  LinkSpot closest;                         ///< the smallest clearance found over every link and motion
  std::vector<LinkSpot> per_link;           ///< each link's closest, in RobotModel::links order
  std::vector<std::size_t> unsafe_motions;  ///< indices of the motions on which some link comes too close
  std::vector<LinkSpot> unsafe_spots;       ///< per unsafe motion (in that order), the closest link there
  std::vector<std::string> problems;        ///< the first of them, for people (link, role, pass, waypoint, clearance)
  std::vector<StageReport> stages;          ///< the link clearance row
  Diagnostics diagnostics;                  ///< link_too_close where it is not safe
};

/// A joint sample along a motion: the joint values and the fraction of the move they lie at.
struct JointSample {
  Joints q{};
  double fraction = 0;
};

/// The joint samples of the move to motion k's target of `joints`: from motion k − 1's joint
/// values by the points it is followed at (ProgramJoints::via) to motion k's, no joint turning
/// more than `max_step_rad` between two of them (the first motion: its target alone). O(samples).
[[nodiscard]] std::vector<JointSample> jointSamples(const ProgramJoints& joints, std::size_t k, double max_step_rad);

/// Checks the links of `robot` along `motions` run at `joints` (programJoints of the same
/// motions; with tracking `belt` the arrivals on the belt and the joint values on it) against
/// `obstacles` (spraypath's base frame, the part's). A robot without links gives checked false.
/// Throws Error(usage) where `joints` does not have one set per motion (or `belt` one arrival per
/// motion). O(samples × links × points along a link × distance query); deterministic.
[[nodiscard]] LinkClearanceResult checkLinkClearance(const std::vector<Motion>& motions, const ProgramJoints& joints,
                                                     const RobotModel& robot, const Obstacles& obstacles,
                                                     const std::optional<BeltTiming>& belt = std::nullopt,
                                                     const LinkClearanceOptions& options = {});

}  // namespace spraypath
