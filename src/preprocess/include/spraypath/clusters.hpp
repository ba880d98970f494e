#pragma once
/// \file clusters.hpp
/// Euclidean clustering (paper III.D): points closer than a distance threshold, directly or
/// through a chain of such points, belong to the same cluster (one edge contour each).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// Result of clustering.
struct ClusterResult {
  std::vector<std::vector<std::uint32_t>> clusters;  ///< indices into the input, largest cluster first
  std::size_t dropped_clusters = 0;                  ///< clusters smaller than min_points
  std::size_t dropped_points = 0;
};

/// Clusters `points` (mm): points closer than `distance_mm` (directly or through a chain) share a
/// cluster; clusters with fewer than `min_points` points are dropped as noise. On a grid of cells
/// of side distance_mm, pairs are tested only within a cell and between neighbouring cells
/// (union-find); a cloud with a cell of over 512 points is grown over a k-d tree instead. Each
/// cluster's indices increase; largest cluster first, ties by lowest index. Deterministic.
/// O(n log n + n·points per cell). Throws Error(usage) for distance <= 0 or one too small for the
/// cloud's extent (over 2·10⁶ cells along an axis).
[[nodiscard]] ClusterResult euclideanClusters(const std::vector<Eigen::Vector3f>& points, double distance_mm,
                                              std::size_t min_points = 1);

/// `clusters` of `points` with those joined that face each other across a scan gap: a point of one
/// within the gap's reach before it (y within 2·distance_mm of from_mm) and a point of the other
/// past it (within 2·distance_mm of to_mm), no farther apart along y than the gap and distance_mm,
/// across the belt no farther than distance_mm, in height no farther than distance_mm plus their
/// distance along y (a slope up to 45°). What clustersOfLabels makes of the joined clusters, those
/// under `min_points` dropped (added to the counts of those dropped before). A straight-down
/// sensor's gap (its points' y is the belt position). O(n + points near the gaps).
[[nodiscard]] ClusterResult joinAcrossGaps(const std::vector<Eigen::Vector3f>& points, const ClusterResult& clusters,
                                           const std::vector<ScanGap>& gaps, double distance_mm, std::size_t min_points = 1);

/// The clusters of points labelled by `label_of` (point i's component, any id below `labels`):
/// what euclideanClusters makes of its components (each cluster's indices increasing, largest
/// first, ties by lowest index, those under `min_points` dropped). Throws Error(usage) for a label
/// not below `labels`. O(n + labels).
[[nodiscard]] ClusterResult clustersOfLabels(const std::vector<std::uint32_t>& label_of, std::size_t labels,
                                             std::size_t min_points = 1);

}  // namespace spraypath
