#pragma once
// Rays against a triangle mesh (a bounding-volume hierarchy over its faces): what a sensor of a
// simulated rig sees first along each of its rays, so every sensor has its own occlusion.
// Private to the synth module.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "spraypath/point_cloud.hpp"

namespace spraypath::detail {

class RayCaster {
 public:
  /// The mesh (mm); its faces are copied. O(F log F).
  explicit RayCaster(const Mesh& mesh);

  struct Hit {
    double t = 0;                                      ///< distance along the (unit) ray, mm
    Eigen::Vector3d normal{Eigen::Vector3d::UnitZ()};  ///< the face's unit normal, facing the ray's origin
  };

  /// The first face the ray from `origin` along unit `dir` meets within (0, t_max]; nullopt when
  /// none. Thread-safe. O(log F) typical.
  [[nodiscard]] std::optional<Hit> cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    std::uint32_t first = 0, count = 0;  // a leaf: faces order_[first, first + count)
    std::uint32_t left = 0, right = 0;   // an inner node (count 0): its children
  };
  std::uint32_t build(std::uint32_t first, std::uint32_t count);
  std::vector<Eigen::Vector3d> a_, e1_, e2_;  // per face: a corner and its two edges
  std::vector<Eigen::Vector3d> centre_;
  std::vector<std::uint32_t> order_;
  std::vector<Node> nodes_;
};

}  // namespace spraypath::detail
