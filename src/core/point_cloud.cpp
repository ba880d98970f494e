#include "spraypath/point_cloud.hpp"

#include <fmt/format.h>

namespace spraypath {

Aabb boundingBox(const std::vector<Eigen::Vector3f>& points) {
  Aabb box;
  for (const auto& p : points) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

PointCloud select(const PointCloud& cloud, const std::vector<std::uint32_t>& indices) {
  PointCloud out;
  out.sensor_origin = cloud.sensor_origin;
  out.points.reserve(indices.size());
  for (auto i : indices) out.points.push_back(cloud.points[i]);
  if (cloud.hasNormals()) {
    out.normals.reserve(indices.size());
    for (auto i : indices) out.normals.push_back(cloud.normals[i]);
  }
  if (cloud.hasLabels()) {
    out.labels.reserve(indices.size());
    for (auto i : indices) out.labels.push_back(cloud.labels[i]);
  }
  for (const auto& field : cloud.scalars) {
    ScalarField f{field.name, {}};
    f.values.reserve(indices.size());
    for (auto i : indices) f.values.push_back(field.values[i]);
    out.scalars.push_back(std::move(f));
  }
  return out;
}

std::vector<std::uint32_t> indicesWhere(const std::vector<bool>& keep) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

void scale(PointCloud& cloud, double factor) {
  const float f = static_cast<float>(factor);
  for (auto& p : cloud.points) p *= f;
  if (cloud.sensor_origin) *cloud.sensor_origin *= factor;
}

}  // namespace spraypath
