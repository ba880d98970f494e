#pragma once
/// \file kinematics.hpp
/// Closed-form kinematics of six-axis arms: the OPW family (ortho-parallel base and a
/// spherical wrist, after Brandstötter, Angerer and Hofbaur 2014: most ABB, KUKA, FANUC and
/// Yaskawa arms) and the Universal Robots family (its DH chain, solved in closed form). Forward
/// and inverse kinematics of the flange frame (tool0) in the arm's own base frame; lengths in mm,
/// angles in rad. Every inverse solution is checked against the forward kinematics.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace spraypath {

/// Joint values q1..q6, rad.
using Joints = std::array<double, 6>;

/// OPW geometry, mm, as published for ROS-Industrial's opw_kinematics: a1 shoulder offset
/// along x, a2 elbow offset, b lateral offset, c1 shoulder height, c2 lower arm, c3 upper arm
/// (elbow to wrist centre), c4 wrist centre to flange. The model's angle of joint i is
/// θi = signs[i]·qi − offsets[i] (the same convention as those parameter sets); at θ = 0 the arm
/// points straight up and the flange's z axis is the base's z axis.
struct OpwParameters {
  double a1 = 0, a2 = 0, b = 0, c1 = 0, c2 = 0, c3 = 0, c4 = 0;
  std::array<double, 6> offsets{};             ///< rad
  std::array<int, 6> signs{1, 1, 1, 1, 1, 1};  ///< +1 or −1
  void validate() const;                       ///< throws Error(usage)
};

/// UR geometry, mm: the standard DH parameters Universal Robots publish (d1, a2, a3, d4, d5, d6;
/// α = π/2, 0, 0, π/2, −π/2, 0; a2 and a3 are negative on UR arms). Joint values are the DH angles.
struct UrParameters {
  double d1 = 0, a2 = 0, a3 = 0, d4 = 0, d5 = 0, d6 = 0;
  void validate() const;  ///< throws Error(usage)
};

enum class KinematicsKind { opw, ur };
[[nodiscard]] std::string_view toString(KinematicsKind kind);

/// An arm's kinematics: one of the two families.
struct ArmKinematics {
  KinematicsKind kind = KinematicsKind::opw;
  OpwParameters opw;  ///< with kind opw
  UrParameters ur;    ///< with kind ur
  void validate() const;
};

/// One inverse solution and its branch: bit 0 the shoulder (front or back), bit 1 the elbow
/// (up or down), bit 2 the wrist (flip). Solutions on the same branch move continuously between
/// poses away from singularities; a branch change inside a pass swings the arm.
struct IkSolution {
  Joints joints{};
  std::uint8_t branch = 0;
};

/// Flange pose (tool0) in the arm's base frame for the joint values. O(1).
[[nodiscard]] Eigen::Isometry3d forwardKinematics(const ArmKinematics& arm, const Joints& q);

/// Points along the arm's chain at joint values q, in its base frame, mm, named by
/// chainPointNames: for an OPW arm the base, the shoulder (joint 2's axis), the elbow (joint 3's
/// axis), the wrist centre and the flange; for a UR arm the origins of its DH frames: the base,
/// the shoulder, the elbow, wrists 1, 2 and 3 (joints 4, 5, 6) and the flange. A link's capsule
/// runs between two of them (RobotModel::links). O(1).
[[nodiscard]] std::vector<Eigen::Vector3d> chainPoints(const ArmKinematics& arm, const Joints& q);
/// The names of chainPoints' points, in its order.
[[nodiscard]] std::vector<std::string_view> chainPointNames(KinematicsKind kind);

/// Every solution (up to 8) whose forward kinematics reaches `flange` within `tolerance_mm` and
/// 1e-6 rad, joint values in (−π, π]; none when the pose is out of reach. At a wrist singularity
/// (joint 5 at 0 or π) joint 4 takes `wrist_hint` and joint 6 the rest. O(1).
[[nodiscard]] std::vector<IkSolution> inverseKinematics(const ArmKinematics& arm, const Eigen::Isometry3d& flange,
                                                        double wrist_hint = 0, double tolerance_mm = 1e-6);

/// An OPW arm's configuration as controllers name it (ABB confdata cfx, KUKA Status, FANUC
/// CONFIG), at joint values q: the wrist centre behind joint 1's axis (x < 0 in the frame that
/// turns with joint 1: KUKA's overhead area, FANUC's B), the wrist centre behind the lower arm's
/// line (the elbow down: FANUC's D), joint 5 below zero (FANUC's F).
struct ArmPosture {
  bool behind_axis1 = false, elbow_down = false, wrist_negative = false;
};

/// The posture of an OPW arm at q. Throws Error(usage) for a UR arm (no such convention: its
/// programs carry joint values).
[[nodiscard]] ArmPosture armPosture(const ArmKinematics& arm, const Joints& q);

}  // namespace spraypath
