#pragma once
/// \file path.hpp
/// The tool path (DESIGN.md's `spraypath.toolpath/1`) and the gun-pose stage (paper III.E): the
/// spray axis from normals smoothed along the pass, the gun at the standoff on the outward side,
/// the tool frame (z = spray direction, x = direction of travel), overspray margins.

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/point_cloud.hpp"
#include "spraypath/stage.hpp"

namespace spraypath {

/// One gun pose.
struct Waypoint {
  Eigen::Vector3d position{Eigen::Vector3d::Zero()};       ///< gun tip, mm, base frame
  Eigen::Vector3d surface_point{Eigen::Vector3d::Zero()};  ///< where the gun axis meets the part (or its tangent extension)
  Eigen::Vector3d normal{Eigen::Vector3d::UnitZ()};        ///< measured outward surface normal, unit
  Eigen::Quaterniond orientation{Eigen::Quaterniond::Identity()};  ///< tool frame → base frame, unit
  bool spray = true;                                               ///< gun on for the segment that starts here
  bool on_part = true;                                             ///< false on overspray margins beyond the part's edge
  double speed_mm_s = 0;  ///< gun speed on the segment that starts here, mm/s (0: the plan's gun speed)
  /// Spray direction (tool +z), from the gun towards the surface.
  [[nodiscard]] Eigen::Vector3d sprayDirection() const { return orientation * Eigen::Vector3d::UnitZ(); }
};

enum class PassKind { surface, edge };

/// One continuous pass, waypoints in execution order.
struct Pass {
  PassKind kind = PassKind::surface;
  bool closed = false;
  std::size_t part = 1;    ///< which part of the cloud it paints: 1 the largest (PlanResult::parts), >= 1
  bool hole = false;       ///< an edge pass round a hole (not the outer rim)
  std::size_t region = 0;  ///< which spray region of its part: 0 the top, k >= 1 its k-th wall (PartSummary::region)
  /// The move to it from the pass before goes by the home pose (up to the travel plane, a joint move
  /// to home and one down to above its approach) instead of straight across the plane: set where the
  /// robot cannot make the straight move (plan.hpp's robot check; motion.hpp).
  bool via_home = false;
  std::vector<Waypoint> waypoints;
};

/// The plane the gun travels on between passes, above everything it must clear: the points p with
/// up·p = height_mm (set by the clearance stage, clearance.hpp; the motion list follows it).
struct TravelPlane {
  Eigen::Vector3d up{Eigen::Vector3d::UnitZ()};  ///< unit, from the part towards the gun side
  double height_mm = 0;                          ///< up·p on the plane, mm
};

/// A planned path: passes in execution order plus the per-stage timings (the paper's Table I).
struct ToolPath {
  std::vector<Pass> passes;
  std::optional<TravelPlane> travel;  ///< moves between passes go over the part on this plane (unset: joint moves)
  /// Set by the clearance stage (clearance.hpp): false when some motion comes closer to the part
  /// than the minimum clearance; exportProgram refuses such a path (Error unsafe). Unset: not checked.
  std::optional<bool> safe;
  std::vector<StageReport> stages;
  [[nodiscard]] std::size_t waypointCount() const {
    std::size_t n = 0;
    for (const auto& p : passes) n += p.waypoints.size();
    return n;
  }
};

/// Ordered samples of a curve on the surface with measured normals (base frame).
struct SurfaceCurve {
  std::vector<Eigen::Vector3d> points;   ///< on the surface, mm, in travel order
  std::vector<Eigen::Vector3d> normals;  ///< unit, outward, one per point
};

/// Options of the gun-pose stage.
struct PoseOptions {
  double standoff_mm = 110;         ///< gun tip to surface along the spray axis, mm, > 0 (Table I)
  double normal_smoothing_mm = 15;  ///< σ of the Gaussian smoothing of normals along the pass, mm, >= 0 (0: off)
  double margin_mm = 125;           ///< overspray margin past the part's edge, mm, >= 0
  double gap_margin_share = 0.4;    ///< at an interior gap of width g the margin is at most this × g, [0, 0.5)
  /// The fastest the spray axis may turn along a pass, deg per mm of the gun's travel, >= 0 (0: no
  /// bound). At the default gun speed (300 mm/s) 1°/mm asks the wrist for 300°/s. Where the
  /// smoothed normals turn faster (a concave bend whose radius is near the standoff keeps the gun
  /// in place while the axis turns), the axes are smoothed further (limitAxisTurn).
  double max_axis_turn_deg_per_mm = 1;
  /// The most that bound may turn an axis from its smoothed normal, deg, [0, 45]: a gun tilted by
  /// θ lays cos θ of the film over a footprint 1/cos θ longer (15°: 3.4 % less, spread 3.5 % wider).
  double max_axis_smoothing_deg = 15;
  void validate() const;  ///< throws Error(usage)
};

/// What limitAxisTurn did to one curve's axes.
struct AxisTurn {
  double before_deg_per_mm = 0;  ///< the fastest turn before, deg per mm of gun travel
  double after_deg_per_mm = 0;   ///< after: above the bound only where the smoothing limit stopped it
  double max_change_deg = 0;     ///< the most an axis was turned
  std::size_t changed = 0;       ///< axes turned
};

/// Bounds how fast the gun's axis turns along a curve: `axis[i]` (unit, from `points[i]` towards
/// the gun, which stands `standoff_mm` along it) turns at most `max_deg_per_mm` per mm the gun
/// moves between consecutive points (`closed`: the last point joins the first). Where it turns
/// faster, the axes there are averaged with their neighbours ([1 2 1], repeated, the region
/// growing with the turn), each kept within `max_change_deg` of its own start. O(n × rounds),
/// at most 400 rounds.
[[nodiscard]] AxisTurn limitAxisTurn(const std::vector<Eigen::Vector3d>& points, std::vector<Eigen::Vector3d>& axis,
                                     double standoff_mm, double max_deg_per_mm, double max_change_deg, bool closed = false);

/// The fastest turn of the spray axis between consecutive waypoints of `pass` with the gun on
/// (where the film needs the gun's speed), deg per mm of gun travel (a turn in place counts over
/// 0.001 mm); 0 where there is none.
[[nodiscard]] double fastestAxisTurn(const Pass& pass);

/// Builds one pass from its segments (in order): smoothed spray axis, gun positions at the
/// standoff, tool orientation continuous along the pass (quaternion signs kept consistent), a
/// margin waypoint before and after each segment along its end tangent (gun on into the part,
/// off after it: across gaps the gun is off). Segments with fewer than 2 points are skipped.
[[nodiscard]] Pass gunPass(const std::vector<SurfaceCurve>& segments, PassKind kind, const PoseOptions& options = {});

/// Builds a closed edge pass around `loop` (points in travel order, the last joining the first).
/// `outward[i]` is the unit in-plane direction away from the material at point i. The spray axis
/// is the normal smoothed around the loop, tilted outward by `tilt_rad` (the gun leans out over the
/// rim and sprays back towards the side face); the first waypoint is repeated at the end with the
/// gun off. Margins do not apply. `on_part` is false when `offset_mm` > 0 moved the path off the part.
[[nodiscard]] Pass gunLoop(const SurfaceCurve& loop, const std::vector<Eigen::Vector3d>& outward, double tilt_rad, bool on_part,
                           const PoseOptions& options = {});

/// Makes quaternion signs continuous along the passes (q and −q are the same rotation; robot
/// controllers interpolate better without sign jumps).
void makeQuaternionsContinuous(ToolPath& path);

}  // namespace spraypath
