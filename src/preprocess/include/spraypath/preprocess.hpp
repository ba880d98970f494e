#pragma once
/// \file preprocess.hpp
/// Cleaning a raw scan (the paper's filtering step, IV): belt/background removal, crop box,
/// voxel-grid downsampling, statistical and radius outlier removal. Each stage is a free function;
/// `preprocess()` composes them and reports a stage table. Parallel (OpenMP) where it pays.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/diagnostic.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/point_cloud.hpp"
#include "spraypath/stage.hpp"

namespace spraypath {

/// A plane n·p = d with unit normal n pointing up (n.z >= 0).
struct Plane {
  Eigen::Vector3d normal{Eigen::Vector3d::UnitZ()};  ///< unit
  double offset = 0;                                 ///< d, mm
  [[nodiscard]] double signedDistance(const Eigen::Vector3f& p) const { return normal.dot(p.cast<double>()) - offset; }
};

/// How the belt or other background is found.
enum class BackgroundMode {
  none,       ///< keep everything
  height,     ///< a known horizontal plane z = `background_height_mm`
  automatic,  ///< RANSAC of the dominant plane with (almost) nothing below it
};

/// Options of the background stage.
struct BackgroundOptions {
  BackgroundMode mode = BackgroundMode::none;
  double height_mm = 0;              ///< plane height for mode == height, mm
  double tolerance_mm = 3.0;         ///< points up to this far above the plane are background, mm, > 0
  double ransac_threshold_mm = 1.0;  ///< inlier distance for the RANSAC fit, mm, > 0
  int ransac_iterations = 300;       ///< candidate planes tried, [1, 100000]
  double max_below_fraction = 0.02;  ///< a candidate with more points below it than this is not the belt, (0, 1]
  double min_support = 0.02;         ///< minimum share of points on the plane to accept it, (0, 1]
  std::uint64_t seed = 1;            ///< RANSAC seed (deterministic)
  void validate() const;             ///< throws Error(usage)
};

/// Result of background removal.
struct BackgroundResult {
  std::vector<std::uint32_t> kept;  ///< indices of points that are not background, increasing
  std::optional<Plane> plane;       ///< the plane found (nullopt: none found, nothing removed)
  std::size_t inliers = 0;          ///< points within tolerance of the plane or below it
  std::string note;                 ///< what was found, for people
};

/// Finds the belt plane and marks the points on or below it. O(n · iterations / subsample).
[[nodiscard]] BackgroundResult removeBackground(const PointCloud& cloud, const BackgroundOptions& options);

/// Indices of points inside the box (inclusive), increasing. O(n).
[[nodiscard]] std::vector<std::uint32_t> cropBox(const PointCloud& cloud, const Aabb& box);

/// Result of voxel downsampling.
struct VoxelResult {
  PointCloud cloud;                   ///< one point per occupied voxel
  std::vector<std::uint32_t> source;  ///< per output point: the lowest input index in its voxel
};

/// Voxel-grid downsampling: one point per occupied voxel at the centroid of its points (normals
/// averaged and renormalised, scalars averaged, the first point's label kept). Output ordered by
/// voxel key: deterministic. O(n log n). Throws Error(usage) for voxel <= 0 or too small for the
/// cloud's extent.
[[nodiscard]] VoxelResult voxelDownsample(const PointCloud& cloud, double voxel_mm);

/// Options of statistical outlier removal.
struct SorOptions {
  int k = 16;              ///< neighbours (excluding the point), [1, 256]
  double std_ratio = 2.0;  ///< α: drop if mean neighbour distance > μ + α·σ, > 0
  void validate() const;
};

/// Statistical outlier removal: keep[i] false when point i's mean distance to its k nearest
/// neighbours exceeds μ + α·σ over the cloud. Uses `tree` (built on cloud.points). O(n k log n).
[[nodiscard]] std::vector<bool> statisticalInliers(const PointCloud& cloud, const KdTree& tree, const SorOptions& options);

/// Options of radius outlier removal.
struct RadiusOptions {
  double radius_mm = 0;   ///< search radius, mm; 0 disables the stage
  int min_neighbors = 4;  ///< neighbours required within the radius (excluding the point), >= 1
  void validate() const;
};

/// Radius outlier removal: keep[i] false when fewer than min_neighbors other points lie strictly
/// within the radius (a count that stops at min_neighbors + 1 per point). O(n log n), parallel.
[[nodiscard]] std::vector<bool> radiusInliers(const PointCloud& cloud, const KdTree& tree, const RadiusOptions& options);

/// Options of the whole preprocessing chain (stages run in this order; each can be off).
struct PreprocessOptions {
  BackgroundOptions background;  ///< mode none by default
  std::optional<Aabb> crop;      ///< crop box in mm, none by default
  double voxel_mm = 0;           ///< voxel edge, mm; 0 disables downsampling, else > 0
  bool sor = true;               ///< statistical outlier removal on/off
  SorOptions sor_options;        ///< k = 16, α = 2
  RadiusOptions radius;          ///< off by default
  void validate() const;         ///< throws Error(usage)
  /// True when at least one stage is on (otherwise preprocessing leaves the cloud as it is).
  [[nodiscard]] bool enabled() const {
    return background.mode != BackgroundMode::none || crop || voxel_mm > 0 || sor || radius.radius_mm > 0;
  }
};

/// Result of preprocessing.
struct PreprocessResult {
  PointCloud cloud;                 ///< cleaned cloud, mm, base frame
  std::vector<StageReport> stages;  ///< one row per stage that ran
  std::optional<Plane> background_plane;
  /// For each output point, the index of the input point it came from (the first point of its
  /// voxel when downsampling); lets callers carry labels or colours along.
  std::vector<std::uint32_t> source;
  Diagnostics diagnostics;  ///< things a user should know (nothing is ever silent): code background_not_found
};

/// Runs the chain. One k-d index over the (downsampled) cloud serves SOR and radius removal.
/// Throws Error(bad_input) when the input is empty or nothing is left after filtering.
[[nodiscard]] PreprocessResult preprocess(const PointCloud& cloud, const PreprocessOptions& options = {});

}  // namespace spraypath
