#pragma once
/// \file robot_model.hpp
/// The robot that runs the program (`--robot robot.json`, schema spraypath.robot/1): its
/// kinematics, joint limits, where its base stands in spraypath's base frame, the gun (tool) on
/// its flange, and its TCP limits. Bundled examples in robots/ (README: "Robot models").

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/kinematics.hpp"

namespace spraypath {

/// One joint's limits, rad, rad/s, rad/s².
struct JointLimits {
  double min_rad = 0, max_rad = 0;  ///< min < max; a span over 2π lets the joint turn more than once
  double max_speed_rad_s = 0;       ///< > 0
  double max_accel_rad_s2 = 0;      ///< > 0
};

/// One of the arm's links as a capsule, the link clearance stage's model of it (link_clearance.hpp):
/// the segment between two points of the arm's chain (indices into RobotModel::pointNames) and a radius.
struct LinkCapsule {
  std::string name;      ///< e.g. "upper arm": diagnostics name it
  int from = 0, to = 0;  ///< chain points (RobotModel::pointsAt), from != to
  double radius_mm = 0;  ///< > 0
};

/// A robot: arm, limits, placement and tool.
struct RobotModel {
  std::string name;    ///< e.g. "ABB IRB 2400/10"
  std::string source;  ///< where its numbers come from
  ArmKinematics arm;
  std::array<JointLimits, 6> joints{};
  /// The arm's base frame in spraypath's base frame (x across the belt, y along it, z up), mm.
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  /// The gun's TCP frame (z the spray direction) in the flange frame, mm.
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  double max_tcp_speed_mm_s = 0;   ///< > 0
  double max_tcp_accel_mm_s2 = 0;  ///< > 0
  /// The arm's links (the file's "links"): none, and the links are not checked.
  std::vector<LinkCapsule> links;
  double link_clearance_mm = 20;  ///< every link keeps this from the part and the belt, mm, > 0
  void validate() const;          ///< throws Error(usage) naming the field

  /// The names of pointsAt's points: chainPointNames, then "tcp".
  [[nodiscard]] std::vector<std::string_view> pointNames() const;
  /// The arm's chain points (chainPoints) at joint values q in spraypath's base frame, then the TCP, mm.
  [[nodiscard]] std::vector<Eigen::Vector3d> pointsAt(const Joints& q) const;

  /// The flange pose (arm base frame) that puts the gun's TCP at `tcp` (spraypath base frame).
  [[nodiscard]] Eigen::Isometry3d flangeFor(const Eigen::Isometry3d& tcp) const { return base.inverse() * tcp * tool.inverse(); }
  /// The TCP pose (spraypath base frame) at joint values q.
  [[nodiscard]] Eigen::Isometry3d tcpAt(const Joints& q) const { return base * forwardKinematics(arm, q) * tool; }
  /// Whether every joint value lies within its limits.
  [[nodiscard]] bool withinLimits(const Joints& q) const;
  /// The value q + 2πk of joint `joint` within its limits nearest `near`, rad; NaN where none is
  /// (a joint whose span exceeds 2π reaches a value more than one way: the nearest is the one the
  /// arm moves to without winding).
  [[nodiscard]] double turnNear(int joint, double q, double near) const;
};

/// The robot's identity: "fnv1a64:" and 16 hex digits, a hash (64-bit FNV-1a) of its name and of
/// every number the checks use (kinematics, joint limits, base, tool, TCP limits, and where it has
/// links their names, points and radii and the link clearance, each number to 17 significant digits). Two files that differ only
/// in layout or `source` give the same one; a moved base gives another. Not a cryptographic hash: it tells robot files apart, it
/// does not authenticate them.
[[nodiscard]] std::string robotFingerprint(const RobotModel& robot);

/// Parses a spraypath.robot/1 document (mm and degrees; see robots/*.json). `name` labels errors.
/// Throws Error(bad_input) naming the key that is missing or wrong.
[[nodiscard]] RobotModel parseRobotModel(std::string_view json, std::string_view name);

/// Reads and parses a robot model file. Throws Error(bad_input) when it cannot be read.
[[nodiscard]] RobotModel readRobotModel(const std::filesystem::path& path);

}  // namespace spraypath
