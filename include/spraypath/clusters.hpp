#pragma once
/// \file clusters.hpp
/// Euclidean clustering (paper III.D): points closer than a distance threshold, directly or
/// through a chain of such points, belong to the same cluster (one edge contour each).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "spraypath/kdtree.hpp"

namespace spraypath {

/// Result of clustering.
struct ClusterResult {
  std::vector<std::vector<std::uint32_t>> clusters;  ///< indices into the input, largest cluster first
  std::size_t dropped_clusters = 0;                  ///< clusters smaller than min_points
  std::size_t dropped_points = 0;
};

/// Clusters `points` (mm) by region growing over a k-d tree with radius `distance_mm`; clusters
/// with fewer than `min_points` points are dropped as noise. Deterministic (seeds in index order,
/// ties broken by size then first index). O(n log n + n·neighbours). Throws Error(usage) for
/// distance <= 0.
[[nodiscard]] ClusterResult euclideanClusters(const std::vector<Eigen::Vector3f>& points, double distance_mm,
                                              std::size_t min_points = 1);

/// The same over `tree.points()`, with the caller's index (no second tree).
[[nodiscard]] ClusterResult euclideanClusters(const KdTree& tree, double distance_mm, std::size_t min_points = 1);

}  // namespace spraypath
