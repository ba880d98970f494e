#pragma once
/// \file robot_placement.hpp
/// Where to put the robot (`spraypath robot place`): the base pose beside the belt from which the
/// arm runs every pass of the given parts in one configuration each, with the most margin to its
/// joint limits and to its wrist singularity. The candidates stand on either side of the belt
/// (x < 0 or x > 0 in spraypath's base frame), facing it (the base's x axis across the belt,
/// towards its centre line x = 0), at a grid of distances across the belt, positions along it
/// (over the parts' extent) and heights (a riser). Each is tried on a thinned copy of the paths
/// (every k-th waypoint and each pass's ends, at most `max_waypoints` in all); the best few are
/// checked again on the whole paths, and the best of those is the placement.

#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "spraypath/feasibility.hpp"
#include "spraypath/path.hpp"
#include "spraypath/robot_model.hpp"

namespace spraypath {

/// The placements tried.
struct PlacementSearch {
  double across_min_mm = 400;                   ///< nearest distance of the base from the belt's centre line, mm, >= 0
  double across_max_mm = 2000;                  ///< farthest, mm, >= across_min_mm
  double across_step_mm = 100;                  ///< mm, > 0
  double along_step_mm = 100;                   ///< along the belt over the parts' y extent, mm, > 0
  std::vector<double> heights_mm{0, 250, 500};  ///< base heights tried (z in spraypath's base frame), mm, not empty
  int side = 0;                                 ///< −1: only x < 0, 1: only x > 0, 0: both
  std::size_t max_waypoints = 600;              ///< per candidate, over every part, in the first round, >= 10
  std::size_t finalists = 12;                   ///< best candidates checked on the whole paths, >= 1
  FeasibilityOptions feasibility{};             ///< as the plan checks the robot
  void validate() const;                        ///< throws Error(usage)
};

/// One placement and how well it serves.
struct RobotPlacement {
  bool found = false;                                      ///< some candidate runs every pass of every part
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();  ///< the robot's base in spraypath's base frame
  double joint_margin_deg = 0;  ///< the least distance of joints 1, 2, 3 and 5 from their limits over every waypoint, deg
  double wrist_deg = 0;         ///< the least wrist bend from straight over every waypoint, deg
  double margin_deg = 0;        ///< the score: the lesser of joint_margin_deg and wrist_deg − min_wrist_deg
  std::size_t candidates = 0;   ///< placements tried
  std::size_t reaching = 0;     ///< of those, the ones that run every pass (first round)
  /// Where nothing serves: the candidate that came nearest (most waypoints reached) and why not.
  std::string why_not;
};

/// Searches a base pose for `robot` (its tool, kinematics and limits; its base is replaced) that
/// runs every pass of every one of `parts` (tool paths in spraypath's base frame). Deterministic.
/// O(candidates × max_waypoints × turns tried). Throws Error(usage) for bad options or no waypoints.
[[nodiscard]] RobotPlacement placeRobot(const std::vector<ToolPath>& parts, const RobotModel& robot,
                                        const PlacementSearch& search = {});

/// A top raster over a box L × W (along × across the belt) whose top is `height_mm` above z = 0,
/// centred across the belt and starting at y = `y0_mm`: passes along the belt at most 100 mm
/// apart, the outer two on its long edges, each its whole length, waypoints every 20 mm, the gun
/// `standoff_mm` above the top, pointing down. The part envelope a line serves, as a path to place
/// the robot for. Throws Error(usage) for a box without area.
[[nodiscard]] ToolPath envelopePath(double length_mm, double width_mm, double height_mm, double y0_mm, double standoff_mm);

}  // namespace spraypath
