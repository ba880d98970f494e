#pragma once
/// \file boundary.hpp
/// Edge extraction (paper III.C, eq. 11–13): a point is on the part's edge when the largest
/// angular gap between its neighbours, projected on its tangent plane, exceeds a threshold.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "spraypath/kdtree.hpp"
#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// Options of boundary detection.
struct BoundaryOptions {
  int k = 20;                       ///< neighbours per point (the paper's k), [4, 256]
  double radius_mm = 0;             ///< > 0: neighbours within this radius instead of the k nearest, mm
  double angle_threshold_deg = 90;  ///< largest gap that still counts as interior, deg, (0, 360)
  bool prefilter = true;            ///< test only points near an empty cell of a 2-D occupancy grid (same result, faster)
  /// The tangent plane is fitted again without neighbours this many robust sigmas off it (as
  /// NormalOptions::inlier_sigmas); those (mixed pixels hanging below a rim) get no angle, and a
  /// point that is one of them is no boundary point. 0: one fit, every neighbour counts; [0, 20].
  double inlier_sigmas = 3.0;
  /// Then planes through neighbour triples compete by consensus (NormalOptions::consensus): a
  /// streak of mixed pixels below a rim, which tilts every fitted plane, is no rim. Stricter than
  /// the coating's 1 so that noise near the floor does not pick a triple's plane; 0: off, [0, 4].
  double consensus = 1.5;
  void validate() const;  ///< throws Error(usage)
};

/// Result of boundary detection.
struct BoundaryResult {
  std::vector<std::uint32_t> indices;  ///< boundary points (indices into the cloud), increasing
  std::size_t tested = 0;              ///< points whose neighbourhood was examined
};

/// Detects boundary points (eq. 11–13): for each point its k nearest neighbours are projected on
/// the tangent plane of their PCA normal, their angles atan2(v·d, u·d) sorted, and the gaps between
/// consecutive angles, the wrap-around gap included, compared with the threshold. `tree` is the
/// index over cloud.points; `up` the part's normal axis and `spacing_mm` its median point spacing
/// (used by the prefilter grid). Parallel over points, thread-safe. O(m k log n) for m tested points.
[[nodiscard]] BoundaryResult detectBoundary(const PointCloud& cloud, const KdTree& tree, const Eigen::Vector3d& up,
                                            double spacing_mm, const BoundaryOptions& options = {});

}  // namespace spraypath
