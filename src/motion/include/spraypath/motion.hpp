#pragma once
/// \file motion.hpp
/// The robot's motions for a tool path, as every program writer runs them and as the clearance
/// stage checks them: a joint move from home to above the first pass, per pass an approach along
/// the spray axis, linear moves through the waypoints, a retract back along the axis, travel to the
/// next pass over the part (up to the tool path's travel plane, across, down), and home again.

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "spraypath/path.hpp"

namespace spraypath {

/// One motion of the program (what every writer writes, in order).
struct Motion {
  enum class Kind { joint, linear };
  enum class Role { home, approach, path, retract, travel };
  Kind kind = Kind::linear;
  Role role = Role::path;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< TCP in the work frame (spraypath base), mm
  double speed_mm_s = 0;
  bool gun = false;          ///< gun on during this motion
  std::size_t pass = 0;      ///< pass index (home and travel: the next pass)
  std::size_t waypoint = 0;  ///< waypoint index within the pass (path motions); travel: 0, 1, … before the pass
  int brush = 0;             ///< the brush it runs with (brush.hpp; 0: none given, the programs switch nothing)
};

/// "home", "approach", "path", "retract", "travel".
[[nodiscard]] const char* toString(Motion::Role role);

/// What shapes the motions around the passes.
struct MotionOptions {
  /// Approach and retract distance, mm, >= 0: back along the spray axis, or along the travel
  /// plane's up where the axis is turned more than 60° from straight down (a wall's band).
  double approach_mm = 100;
  double travel_speed_mm_s = 500;  ///< approach, retract, travel and home moves, mm/s, > 0
  double spray_speed_mm_s = 0;     ///< speed of every path move, mm/s, >= 0 (0: each waypoint's, else the default)
  /// Home pose (TCP in the work frame). Default: above the path's centre, gun pointing down the
  /// travel plane's up direction (base −z without one), approach_mm + 300 mm above the highest of
  /// the path's gun positions and of the travel plane.
  std::optional<Eigen::Isometry3d> home;
  void validate() const;  ///< throws Error(usage)
};

/// The motion list of `path` (default_speed_mm_s: the speed of waypoints that carry none).
/// Without a travel plane (path.travel unset): home → joint to each pass's approach → path →
/// retract → … → home, the move between passes a joint move (the program this tool wrote before
/// clearance checking; kept for tool paths read from old files). With one: the moves between
/// passes are linear, first up along `travel.up` to the plane (when below it), across on the
/// plane, down to the next approach (a pass marked `via_home`: from the plane a joint move to home
/// and one back to the plane above its approach); the joint moves to and from home run between
/// home and points on the plane. The motion to waypoint i (i > 0) sprays when waypoint i − 1 does. O(waypoints).
/// Throws Error(usage) for bad options or speed, Error(bad_input) for a path without waypoints.
[[nodiscard]] std::vector<Motion> motionList(const ToolPath& path, double default_speed_mm_s, const MotionOptions& options);

}  // namespace spraypath
