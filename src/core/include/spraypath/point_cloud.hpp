#pragma once
/// \file point_cloud.hpp
/// Plain data types shared by every stage: `PointCloud`, `Mesh` and `Aabb` (the stage
/// log is stage.hpp).
/// Coordinates are millimetres in the base frame (x across the belt, y along it, z up) unless a
/// function says otherwise. Points are float (12 bytes each); geometry is computed in double.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace spraypath {

/// Per-point label used by the synthetic scanner's ground truth.
enum class PointLabel : std::uint8_t { part = 0, belt = 1, outlier = 2 };

/// A named per-point float attribute (for example `thickness`, written as a PLY property).
struct ScalarField {
  std::string name;           ///< property name in files, [A-Za-z_][A-Za-z0-9_]*
  std::vector<float> values;  ///< one value per point
};

/// A point cloud: positions plus optional per-point attributes, all of the same length when set.
struct PointCloud {
  std::vector<Eigen::Vector3f> points;   ///< positions, mm
  std::vector<Eigen::Vector3f> normals;  ///< unit normals, empty when absent
  std::vector<std::uint8_t> labels;      ///< `PointLabel` values, empty when absent
  std::vector<ScalarField> scalars;      ///< extra float attributes, each of points.size()
  /// Where the sensor stood, mm, when the file says (PCD VIEWPOINT): the side it saw is the side
  /// the gun sprays (frame.hpp). Unset: the base frame's convention, sensor above (+z).
  std::optional<Eigen::Vector3d> sensor_origin;

  [[nodiscard]] std::size_t size() const noexcept { return points.size(); }
  [[nodiscard]] bool empty() const noexcept { return points.empty(); }
  [[nodiscard]] bool hasNormals() const noexcept { return !normals.empty(); }
  [[nodiscard]] bool hasLabels() const noexcept { return !labels.empty(); }
};

/// A triangle mesh (faces index into `vertices`, counter-clockwise seen from outside).
struct Mesh {
  std::vector<Eigen::Vector3f> vertices;            ///< mm
  std::vector<std::array<std::uint32_t, 3>> faces;  ///< triangles
};

/// A band across the belt that a line scan holds no frames for (a sensor dropout, an encoder jump
/// inside a part): the belt positions of the frames either side, along the cloud's y axis, mm
/// (from_mm < to_mm). The surface goes on under it: a scan hole, not the part's rim.
struct ScanGap {
  double from_mm = 0, to_mm = 0;
};

/// Axis-aligned bounding box. An empty box has min > max.
struct Aabb {
  Eigen::Vector3f min{Eigen::Vector3f::Constant(std::numeric_limits<float>::max())};
  Eigen::Vector3f max{Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest())};
  [[nodiscard]] bool empty() const noexcept { return (min.array() > max.array()).any(); }
  [[nodiscard]] Eigen::Vector3f extent() const { return empty() ? Eigen::Vector3f::Zero() : Eigen::Vector3f(max - min); }
  [[nodiscard]] bool contains(const Eigen::Vector3f& p) const {
    return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
};

/// Bounding box of a set of points. O(n).
[[nodiscard]] Aabb boundingBox(const std::vector<Eigen::Vector3f>& points);

/// A new cloud holding `indices` of `cloud` in the given order, every attribute carried along.
/// O(|indices|). Indices must be < cloud.size().
[[nodiscard]] PointCloud select(const PointCloud& cloud, const std::vector<std::uint32_t>& indices);

/// Indices i where keep[i] is true, in increasing order.
[[nodiscard]] std::vector<std::uint32_t> indicesWhere(const std::vector<bool>& keep);

/// Scales every position (not the normals) by `factor`, e.g. 1000 for metres to mm.
void scale(PointCloud& cloud, double factor);

}  // namespace spraypath
