#pragma once
/// \file coating.hpp
/// Film-thickness simulation on the scanned part: the deposition model (spray_model.hpp) projected
/// from each gun pose onto the cloud along the spray rays, integrated over the spraying segments of
/// a tool path at the gun speed, and the uniformity figures a line engineer reads (DESIGN.md "Spray
/// model": CV = std/mean, share of area within ±10 %).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "spraypath/diagnostic.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/path.hpp"
#include "spraypath/point_cloud.hpp"
#include "spraypath/stage.hpp"
#include "spraypath/spray_model.hpp"

namespace spraypath {

/// Options of the simulation.
struct CoatingOptions {
  double gun_speed_mm_s = 300;  ///< gun speed where a waypoint carries none, mm/s, > 0
  double standoff_mm = 110;     ///< nominal standoff h, where the footprint is the model's, mm, > 0
  double step_mm = 0;           ///< gun sample step along the path, mm, >= 0 (0: the footprint's smaller radius / 25)
  double depth_mm = -1;         ///< surface farther than h + this along the gun axis gets no paint, mm (< 0: h / 2)
  bool occlusion = false;       ///< points hidden from the gun by other points of the part get nothing
  double interior_distance_mm =
      -1;  ///< the interior is farther than this from the rim, mm (< 0: half the footprint's larger radius)
  double target_thickness_um = 0;  ///< reference of the ±10 % and < 50 % shares, µm, >= 0 (0: the mean)
  int normal_k = 16;               ///< neighbours for normals when the cloud has none, [3, 256]
  /// Surface turned farther than this from the spray side (the part's axis towards the gun) is a
  /// wall that a path from one side cannot coat (its film goes as the cosine of the incidence): it
  /// is left out of the surface and interior figures and reported as `walls`, deg, (0, 90] (90: no
  /// wall, every point counts).
  double wall_angle_deg = 75;
  /// The path paints walls from their own sides (spray regions, regions.hpp): a wall's normals face
  /// the side with no surface near it, its area is its own (not its footprint on the part's plane),
  /// and only the walls no pass sprays at (within 60° of their normal) are figured apart as `walls`.
  bool all_round = false;
  /// The part's up (unit, base frame), where the caller knows it: the top's normals face it; zero:
  /// the part's PCA axis turned towards the gun's side of the path.
  Eigen::Vector3d up{Eigen::Vector3d::Zero()};
  /// Film per unit of dwell on surface, edge (outer rim) and hole-edge passes, relative to the
  /// spray model's deposition rate: their brushes' fluid flow over the surface brush's (brush.hpp), > 0.
  std::array<double, 3> flow_scale{1, 1, 1};
  void validate() const;  ///< throws Error(usage)
};

/// Uniformity figures over a set of points, weighted by the surface area each point stands for.
struct CoatingFigures {
  std::size_t points = 0;
  double area_mm2 = 0;  ///< surface area covered by these points
  double mean_um = 0;   ///< area-weighted mean thickness
  double std_um = 0;    ///< area-weighted standard deviation
  double cv = 0;        ///< std / mean (0 when the mean is 0)
  double min_um = 0;
  double max_um = 0;
  double reference_um = 0;  ///< the target thickness, or the mean when no target was given
  double within_10pct = 0;  ///< share of the area within ±10 % of the reference, [0, 1]
  double below_50pct = 0;   ///< share of the area below 50 % of the reference (uncovered), [0, 1]
};

/// The simulated film.
struct CoatingResult {
  std::vector<float> thickness_um;       ///< per cloud point, dry film, µm
  std::vector<float> area_mm2;           ///< per cloud point, the surface area it stands for
  std::vector<std::uint8_t> interior;    ///< per cloud point, 1 when farther than the interior distance from the rim
  std::vector<std::uint8_t> on_surface;  ///< per cloud point, 0 for a stray point far off its neighbours' plane
  std::vector<std::uint8_t> wall;        ///< per cloud point, 1 where the surface is steeper than the wall angle
  std::vector<std::uint8_t> kept_out;    ///< per cloud point, 1 where not to be painted (CoatingGeometry::kept_out); empty: none
  double kept_out_area_mm2 = 0;          ///< the surface left out of the figures as kept out
  CoatingFigures surface;                ///< over every point on the surface that faces the gun (no wall)
  CoatingFigures interior_figures;       ///< over interior points of that surface
  CoatingFigures walls;                  ///< over the walls (reference: the surface's)
  std::size_t off_surface_points = 0;    ///< stray points left out of the figures (only checked when normals are estimated)
  double interior_distance_mm = 0;       ///< the distance used
  double deposited_volume_mm3 = 0;       ///< Σ thickness × area over the cloud
  double sprayed_volume_mm3 = 0;         ///< Q × spray time: what left the gun (the rest fell beside the part)
  double spray_time_s = 0;               ///< time with the gun on
  std::size_t gun_samples = 0;           ///< gun poses the spraying segments were divided into
  std::size_t rim_points = 0;            ///< boundary points that define the interior
  std::size_t pairs = 0;                 ///< (point, gun pose) pairs that received paint
  std::size_t occluded_pairs = 0;        ///< pairs refused because another part of the surface was in the way
  std::vector<StageReport> stages;       ///< normals, rim, thickness, figures
  Diagnostics diagnostics;               ///< off_surface_points, film_no_rim, bare_surface, walls, film_no_interior
};

/// Simulates the film a tool path lays on `cloud` (mm, base frame; normals used when present, else
/// estimated by PCA of `normal_k` neighbours and oriented away from the part). For every gun sample
/// (waypoints interpolated every step_mm along the spraying segments, orientation by slerp) and
/// surface point p with l = p − gun, d = l·z_gun: q_s = q(x′, y′)·(h/|l|)²·cos γ / cos³ θ =
/// q(x′, y′)·h²·(−l·n) / d³ with (x′, y′) = h/d·(l·x_gun, l·y_gun) on the standoff plane; zero where
/// d <= 0 or −l·n <= 0. Thickness = Σ q_s·Δs/v. `tree` indexes cloud.points, `spacing_mm` is its
/// median spacing. Points are processed in tiles that share one range query into the gun samples'
/// k-d tree; parallel over tiles, deterministic (each point sums its samples in one fixed order; with
/// occlusion, parallel over samples with exact fixed-point sums). Throws Error(usage) for bad
/// options, Error(bad_input) for an empty cloud or a path that never sprays. `kept_out`: per
/// point, 1 where not to be painted (CoatingGeometry::kept_out; empty: none).
[[nodiscard]] CoatingResult simulateCoating(const PointCloud& cloud, const KdTree& tree, double spacing_mm, const ToolPath& path,
                                            const SprayModel& model, const CoatingOptions& options = {},
                                            std::vector<std::uint8_t> kept_out = {});

/// As above, building the k-d tree and the spacing itself.
[[nodiscard]] CoatingResult simulateCoating(const PointCloud& cloud, const ToolPath& path, const SprayModel& model,
                                            const CoatingOptions& options = {}, std::vector<std::uint8_t> kept_out = {});

/// The film (µm) `path` lays at each of a few `points` (mm, base frame; `normals` unit, outward):
/// the same gun samples, footprint and reach as simulateCoating, no occlusion, every gun sample
/// against every point (O(points × samples): for a probe of some tens of points, not a cloud).
/// Throws Error(usage) for a normal count that differs from the points'.
[[nodiscard]] std::vector<double> filmAt(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                                         const ToolPath& path, const SprayModel& model, const CoatingOptions& options = {});

/// Radius, in point spacings, within which CoatingGeometry::rim_neighbours counts.
inline constexpr double kRimReach = 4;

/// What the film is laid on, before any paint: the first half of simulateCoating, which the film
/// model (film_optimisation.hpp) shares with the simulation it predicts.
struct CoatingGeometry {
  std::vector<Eigen::Vector3f> normals;  ///< per cloud point, unit, facing the gun side (the cloud's, or PCA per cell)
  std::vector<float> area_mm2;           ///< per cloud point, the surface area it stands for
  std::vector<std::uint8_t> on_surface;  ///< per cloud point, 0 for a stray point far off its neighbours' plane
  std::vector<std::uint8_t> interior;    ///< per cloud point, 1 when farther than the interior distance from the rim
  std::vector<std::uint8_t> wall;        ///< per cloud point, 1 where the surface is steeper than the wall angle
  /// Per cloud point, 1 where it is not to be painted (a keep-out or outside the paint-only zones,
  /// zones.hpp): left out of the figures and of the film optimisation; empty: none. The caller sets it.
  std::vector<std::uint8_t> kept_out;
  double spacing_mm = 0;            ///< the cloud's median spacing it was computed with
  double interior_distance_mm = 0;  ///< the distance used
  std::size_t off_surface_points = 0;
  std::size_t rim_points = 0;
  /// Cloud indices of the rim points (the edge stage's boundary clusters), in cluster order.
  std::vector<std::uint32_t> rim;
  /// Per rim point, the cloud points within kRimReach spacings of it (itself included).
  std::vector<std::uint32_t> rim_neighbours;
  std::vector<StageReport> stages;                    ///< normals and areas, rim
  Diagnostics diagnostics;                            ///< off_surface_points, film_no_rim
  Eigen::Vector3d centroid{Eigen::Vector3d::Zero()};  ///< the cloud's, mm
  Eigen::Vector3d up{Eigen::Vector3d::UnitZ()};       ///< the part's axis turned towards the gun side of the path
  /// Whether `path` has its gun on the same side (coatingGeometry of it would give this geometry).
  [[nodiscard]] bool sameGunSide(const ToolPath& path) const;
};

/// The normals, areas, rim and masks of `cloud` (tree and spacing as for simulateCoating) that a
/// film of `path` with `model` and `options` is figured on (the gun side follows the path's gun
/// positions, not its speeds). O(n log n); parallel; deterministic.
[[nodiscard]] CoatingGeometry coatingGeometry(const PointCloud& cloud, const KdTree& tree, double spacing_mm,
                                              const ToolPath& path, const SprayModel& model, const CoatingOptions& options = {});

/// The second half: the film of `path` on `cloud` with the geometry coatingGeometry gave for this
/// cloud, path positions and options (taken over into the result). Same as the call above.
[[nodiscard]] CoatingResult simulateCoating(const PointCloud& cloud, CoatingGeometry geometry, const ToolPath& path,
                                            const SprayModel& model, const CoatingOptions& options = {});

/// Area-weighted figures of `thickness_um` over the points where `mask` is non-zero (every point
/// when `mask` is empty); reference = target_um when > 0, else the mean. O(n).
[[nodiscard]] CoatingFigures coatingFigures(const std::vector<float>& thickness_um, const std::vector<float>& area_mm2,
                                            const std::vector<std::uint8_t>& mask = {}, double target_um = 0);

}  // namespace spraypath
