#pragma once
/// \file frame.hpp
/// Pose adjustment (paper III.A, eq. 3–8): centroid, covariance and eigen-decomposition of the
/// cloud give an aligned frame in which the slicing planes are s = const.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// Which way the raster passes run.
enum class PassDirection {
  paper,    ///< planes perpendicular to the longest extent (III.A): passes run across the part
  longest,  ///< passes run along the longest extent (fewer, longer passes, fewer turns)
  angle,    ///< passes run at `angle_deg` in the base xy plane (measured from +x towards +y)
};

/// Options of the pose stage.
struct FrameOptions {
  PassDirection direction = PassDirection::paper;
  double angle_deg = 0;  ///< pass direction for PassDirection::angle, degrees, finite
  /// A spray region's pose (regions.hpp; set by the planner for a wall, not in the configuration):
  /// e3 turned towards `facing` (unit, base frame) whatever the cloud's sensor origin, and the
  /// passes along `along` projected on the part's plane instead of by `direction`.
  std::optional<Eigen::Vector3d> facing, along;
  void validate() const;  ///< throws Error(usage)
};

/// The aligned frame: columns of `axes` are unit vectors in the base frame:
/// e1 the slicing axis (plane normal), e2 the pass direction, e3 the surface normal, up (+z of the
/// base frame). Right-handed: e1 × e2 = e3. Aligned coordinates (s, t, n) = axesᵀ (p − centroid).
struct PartFrame {
  Eigen::Vector3d centroid{Eigen::Vector3d::Zero()};     ///< mm, base frame (eq. 3)
  Eigen::Matrix3d axes{Eigen::Matrix3d::Identity()};     ///< aligned → base rotation
  Eigen::Vector3d eigenvalues{Eigen::Vector3d::Zero()};  ///< covariance eigenvalues, descending, mm²
  bool in_plane_ambiguous = false;                       ///< major and middle eigenvalues within 2 %: axis taken from base x
  bool facing_sensor = false;                            ///< e3 points to the cloud's sensor origin (else up the base frame's +z)
  [[nodiscard]] Eigen::Vector3d toAligned(const Eigen::Vector3d& p) const { return axes.transpose() * (p - centroid); }
  [[nodiscard]] Eigen::Vector3d toBase(const Eigen::Vector3d& q) const { return axes * q + centroid; }
};

/// Result of pose adjustment.
struct FrameResult {
  PartFrame frame;
  std::vector<Eigen::Vector3f> aligned;  ///< every point in aligned coordinates (s, t, n), mm
  Aabb aligned_box;                      ///< bounding box of `aligned`
};

/// Computes the aligned frame (eq. 3–8) and transforms the cloud into it. Deterministic: axis
/// signs are fixed by the base frame (e3 up, e1 towards +x, or +y when e1 ⟂ x), except that e3
/// points towards the cloud's sensor origin when it has one outside its bounding box (a camera-frame
/// scan: the gun sprays the side the sensor saw; an origin inside the box is a default a tool
/// wrote, not a sensor position, and is ignored). O(n).
/// Throws Error(bad_input) for fewer than 3 points or a degenerate (collinear) cloud.
[[nodiscard]] FrameResult alignCloud(const PointCloud& cloud, const FrameOptions& options = {});

}  // namespace spraypath
