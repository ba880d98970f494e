#pragma once
/// \file clearance.hpp
/// The clearance stage: every gun position and every motion of the robot program (approach, path,
/// retract, travel between passes, the joint moves to and from home) keeps at least a minimum
/// distance from the part and the belt. Gun positions that come too close are moved back along
/// the gun axis or cut out of their pass; the moves between passes go over the part on a travel
/// plane; what cannot be made safe is reported, so that no program is written for it.
///
/// The obstacle model is conservative for a scan taken from the spray side: the scanned surface
/// and everything under it along −up (what a single-view scan cannot see into is taken as solid),
/// on a height map of `cell_mm` cells (each cell a column from its highest point down), plus the
/// belt plane when one is known.

#include <Eigen/Core>
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/diagnostic.hpp"
#include "spraypath/motion.hpp"
#include "spraypath/path.hpp"
#include "spraypath/preprocess.hpp"

namespace spraypath {

/// Options of the clearance stage.
struct ClearanceOptions {
  double travel_margin_mm = 10;  ///< travel plane this far above the highest point + the minimum clearance, mm, >= 0
  double max_backoff_mm = 30;    ///< a waypoint too close may move back along its gun axis this far, mm, >= 0 (0: never)
  double repair_margin_mm =
      2;  ///< waypoints are moved back until this much beyond the minimum (room for the moves between them), mm, >= 0
  /// A waypoint that backing off cannot save may turn about its aim point (where its axis meets the
  /// part), away from the obstacle, this far, deg, [0, 60] (0: never): the gun keeps painting the
  /// same spot from beside the wall it would hit.
  double max_tilt_deg = 30;
  /// How fast that tilt may change along a pass, deg per mm of the gun's travel (it ramps in and
  /// out over the neighbouring waypoints: at 300 mm/s, 1°/mm turns the wrist at 300°/s; keep it
  /// no faster than the pose stage's max_axis_turn_deg_per_mm), > 0.
  double tilt_rate_deg_per_mm = 1;
  double cell_mm = 0;     ///< height-map cell, mm, >= 0 (0: the point spacing, within [1, 5] mm)
  void validate() const;  ///< throws Error(usage)
  /// The cell used for a cloud of median spacing `spacing_mm`, mm.
  [[nodiscard]] double cellFor(double spacing_mm) const { return cell_mm > 0 ? cell_mm : std::clamp(spacing_mm, 1.0, 5.0); }
};

/// What the gun must keep clear of (see the file comment). Immutable after construction; queries
/// are thread-safe.
class Obstacles {
 public:
  /// `points` (mm, base frame), `up` the direction from the part towards the gun side (unit),
  /// `belt` the belt plane if known, `cell_mm` > 0. O(n). Throws Error(bad_input) for no points.
  Obstacles(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& up, const std::optional<Plane>& belt,
            double cell_mm);
  /// Distance from `p` (mm, base frame) to the nearest obstacle, capped at `cap_mm`; negative
  /// below the belt. Never more than the true distance to the model. O(cells within cap).
  [[nodiscard]] double distance(const Eigen::Vector3d& p, double cap_mm = 1e4) const;
  /// Distance from the box spanned by `a` and `b` (base frame, mm) along the obstacle axes (u1, u2,
  /// up: the frame of the height map) to the nearest obstacle; 0 when they meet. O(cells).
  [[nodiscard]] double boxDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  [[nodiscard]] double top() const noexcept { return top_; }    ///< highest point along up, mm
  [[nodiscard]] double cell() const noexcept { return cell_; }  ///< the height map's cell, mm (the one asked for, or coarser)
  [[nodiscard]] std::size_t cells() const noexcept { return height_.size(); }  ///< the height map's cells
  [[nodiscard]] const Eigen::Vector3d& up() const noexcept { return up_; }
  [[nodiscard]] const std::optional<Plane>& belt() const noexcept { return belt_; }

 private:
  [[nodiscard]] Eigen::Vector3d local(const Eigen::Vector3d& p) const { return basis_ * p; }
  Eigen::Matrix3d basis_;  // rows: u1, u2, up
  Eigen::Vector3d up_;
  std::optional<Plane> belt_;
  double cell_ = 1, x0_ = 0, y0_ = 0, top_ = 0;
  int nx_ = 0, ny_ = 0, bx_ = 0, by_ = 0;
  std::vector<float> height_;        // per cell: highest point, −inf when empty
  std::vector<float> block_height_;  // per block of kBlock × kBlock cells
  static constexpr int kBlock = 16;
};

/// Where the smallest clearance was found.
struct ClearanceSpot {
  double clearance_mm = 0;  ///< distance to the nearest obstacle there
  std::size_t motion = 0;   ///< index in the motion list
  Motion::Role role = Motion::Role::path;
  std::size_t pass = 0;                               ///< pass index of that motion
  std::size_t waypoint = 0;                           ///< waypoint index (path motions)
  Eigen::Vector3d position{Eigen::Vector3d::Zero()};  ///< mm, base frame
};

/// What the stage found and did.
struct ClearanceResult {
  bool safe = false;                        ///< every motion keeps the minimum clearance
  double required_mm = 0;                   ///< the minimum clearance asked for
  ClearanceSpot closest;                    ///< the smallest clearance over all motions
  std::size_t motions = 0;                  ///< motions checked
  std::vector<std::size_t> unsafe_motions;  ///< indices of the motions closer than the minimum
  std::size_t moved_waypoints = 0;          ///< waypoints moved back along their axis
  double max_backoff_used_mm = 0;           ///< the largest such move
  std::size_t tilted_waypoints = 0;         ///< waypoints turned about their aim point (and their ramps)
  double max_tilt_used_deg = 0;             ///< the largest such turn
  std::size_t cut_waypoints = 0;            ///< waypoints removed (no safe pose by backing off or tilting)
  std::size_t dropped_passes = 0;           ///< edge passes left out because their own moves were too close
  std::size_t queries = 0;                  ///< distance queries made (secureToolPath: over all its rounds)
  double travel_height_mm = 0;              ///< the travel plane set on the path (up·p)
  std::optional<Plane> belt;                ///< the belt plane checked against (none: not known)
  std::vector<std::string> problems;        ///< the first violations, for people (pass, waypoint, role, clearance)
  Diagnostics diagnostics;                  ///< repairs made (codes waypoints_*, edge_pass_left_out, pass_ends_trimmed)
  [[nodiscard]] std::size_t violations() const noexcept { return unsafe_motions.size(); }
};

/// Checks a motion list: each linear motion along its segment (sphere tracing: steps of the
/// distance found minus the minimum, at least 0.5 mm, so a dip below the minimum is missed by at
/// most 0.25 mm), each joint motion as the box spanned by its two ends (the robot's path between
/// them is not known, the box is a conservative stand-in when the move is short or high). Does not
/// change anything. O(motions × query).
[[nodiscard]] ClearanceResult checkMotions(const Obstacles& obstacles, const std::vector<Motion>& motions,
                                           double min_clearance_mm);

/// The whole stage on a planned path: moves waypoints closer than `min_clearance_mm` +
/// repair_margin_mm back along their gun axis (at most max_backoff_mm), else turns them about their
/// aim point away from the obstacle (at most max_tilt_deg, ramped along the pass at
/// tilt_rate_deg_per_mm; what neither saves is cut, splitting its pass), sets the travel plane (highest point + minimum + travel
/// margin), builds the motion list with `motion` and checks it. An edge pass whose own moves (approach, path, retract, travel to
/// and from it) still come too close is left out, and the rest checked again; a surface pass never is: then the path is unsafe.
/// Warnings name every repair. Deterministic.
[[nodiscard]] ClearanceResult secureToolPath(ToolPath& path, const Obstacles& obstacles, double min_clearance_mm,
                                             double default_speed_mm_s, const MotionOptions& motion,
                                             const ClearanceOptions& options = {});

}  // namespace spraypath
