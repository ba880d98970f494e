#pragma once
/// \file regions.hpp
/// Spray regions: the visible surface of a part split by orientation, each region painted from its
/// own direction. The top (whose normals turn at most wall_angle_deg from the part's up) is planned
/// as the raster and edge passes always were; walls, returns and flanges (steeper) are grouped by
/// the direction they face, one region a face of a box; a curved wall (a standing cylinder) in
/// sectors no wider than twice group_angle_deg, each nearly flat.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "spraypath/kdtree.hpp"
#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// Which regions a plan paints.
enum class RegionMode {
  top,  ///< the top only, from one side (the paper's planner): walls are figured apart
  all,  ///< the top and every wall region large enough, each from its own side
  /// all where the scan has side views (a rig: its cloud's "sensor" field holds several sensors),
  /// top for a scan from one sensor (whose view of walls is too oblique to plan them by)
  automatic,
};
[[nodiscard]] std::string_view toString(RegionMode mode);                        ///< "top", "all", "auto"
[[nodiscard]] std::optional<RegionMode> parseRegionMode(std::string_view name);  ///< nullopt for another name

/// Options of the region split.
struct RegionOptions {
  /// Surface whose normal turns more than this from the part's up is wall, degrees, (0, 90].
  double wall_angle_deg = 75;
  /// A wall cell joins a region whose first cell's normal is within this of its own, and a
  /// neighbouring cell of it, degrees, (0, 90].
  double group_angle_deg = 30;
  double cell_spacings = 3;  ///< normals one per cell of this many point spacings, > 0
  /// A wall region of less area than this is not planned on its own (it keeps to the film
  /// figures), mm², >= 0: 100 × 100 mm by default, a band the footprint can follow.
  double min_area_mm2 = 10000;
  void validate() const;  ///< throws Error(usage)
};

/// One region: its points and the direction it faces.
struct SprayRegion {
  enum class Kind { top, wall };
  Kind kind = Kind::top;
  std::vector<std::uint32_t> points;  ///< indices into the cloud, increasing
  /// Its mean outward normal, unit, levelled where it points below the belt's plane: the gun sprays against it.
  Eigen::Vector3d direction{Eigen::Vector3d::UnitZ()};
  double area_mm2 = 0;  ///< its cells' share of the surface, mm²
};

/// The split.
struct RegionResult {
  std::vector<SprayRegion> regions;      ///< the top first (when any), then the walls, largest first
  std::vector<Eigen::Vector3f> normals;  ///< per point: its cell's normal, outward
  std::size_t small_wall_regions = 0;    ///< wall regions smaller than min_area_mm2 (in no region)
  std::size_t small_wall_points = 0;     ///< their points
  double small_wall_area_mm2 = 0;
  /// Surface facing down by more than 90° − wall_angle_deg (an underside, a closed mesh's bottom):
  /// no gun above the belt sprays it; in no region.
  std::size_t unreachable_points = 0;
  double unreachable_area_mm2 = 0;
};

/// Splits `cloud` (indexed by `tree`, point spacing `spacing_mm`) into spray regions about `up`
/// (the part's up, unit). A cell's normal is PCA of the points round its centre; a wall cell's
/// faces the side with no surface near it (the free space a sensor saw it from), the top's faces
/// up. Deterministic; O(n log n).
[[nodiscard]] RegionResult sprayRegions(const PointCloud& cloud, const KdTree& tree, const Eigen::Vector3d& up, double spacing_mm,
                                        const RegionOptions& options = {});

/// Turns every normal of `normals` (one per point of `cloud`, unit) that is steeper than
/// `wall_angle_deg` to `up` towards the free side of its surface (the side with no surface near
/// it: the one a sensor saw it from, the outside of a closed mesh), one test per cell of six
/// spacings; the others are left as they are. `spacing_mm` is the cloud's point spacing.
void faceFreeSide(const PointCloud& cloud, const Eigen::Vector3d& up, double spacing_mm, double wall_angle_deg,
                  std::vector<Eigen::Vector3f>& normals);

}  // namespace spraypath
