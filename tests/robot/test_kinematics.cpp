// Closed-form kinematics of the bundled arms: the inverse of the forward kinematics on random
// joint values (1e5 per arm, issue 15; 1e4 under the sanitizers), the zero poses the makers publish, and poses out of reach.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>

#include "spraypath/kinematics.hpp"
#include "spraypath/robot_model.hpp"

namespace sp = spraypath;

namespace {
const char* kArms[] = {"abb_irb2400_10.json", "kuka_kr6_r700_sixx.json", "fanuc_m20ia.json", "ur10e.json"};
sp::RobotModel bundled(const std::string& file) { return sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / file); }
// 1e5 random joint values per arm (issue 15); the sanitizer preset sets SPRAYPATH_IK_SAMPLES to
// 1e4, which the instrumented build runs in about the time the plain one needs for 1e5.
int samples() {
  const char* v = std::getenv("SPRAYPATH_IK_SAMPLES");
  return v ? std::max(1, std::atoi(v)) : 100000;
}
double angleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return Eigen::AngleAxisd(a.transpose() * b).angle(); }
}  // namespace

TEST(Kinematics, InverseOfForwardOnRandomJointValues) {
  for (const std::string file : kArms) {
    SCOPED_TRACE(file);
    const sp::RobotModel m = bundled(file);
    std::mt19937 rng(7);
    std::size_t found = 0, checked = 0, singular = 0, solutions = 0;
    double worst_mm = 0, worst_rad = 0;
    const int n = samples();
    for (int k = 0; k < n; ++k) {
      sp::Joints q;
      for (int i = 0; i < 6; ++i) {
        // Joints 4 and 6 of some arms turn more than once: the principal value stands for them.
        std::uniform_real_distribution<double> u(std::max(m.joints[i].min_rad, -std::numbers::pi),
                                                 std::min(m.joints[i].max_rad, std::numbers::pi));
        q[i] = u(rng);
      }
      const Eigen::Isometry3d x = sp::forwardKinematics(m.arm, q);
      const auto sols = sp::inverseKinematics(m.arm, x);
      ASSERT_FALSE(sols.empty()) << "a pose the arm reached has no solution (k = " << k << ")";
      solutions += sols.size();
      for (const auto& s : sols) {
        const Eigen::Isometry3d y = sp::forwardKinematics(m.arm, s.joints);
        worst_mm = std::max(worst_mm, (y.translation() - x.translation()).norm());
        worst_rad = std::max(worst_rad, angleBetween(y.linear(), x.linear()));
      }
      // The joint values themselves are among the solutions, away from the wrist singularity
      // where only the sum of joints 4 and 6 is defined.
      const double wrist =
          m.arm.kind == sp::KinematicsKind::ur ? std::sin(q[4]) : std::sin(q[4] * m.arm.opw.signs[4] - m.arm.opw.offsets[4]);
      if (std::abs(wrist) < 1e-3) {
        ++singular;
        continue;
      }
      ++checked;
      for (const auto& s : sols) {
        double d = 0;
        for (int i = 0; i < 6; ++i) d = std::max(d, std::abs(std::remainder(s.joints[i] - q[i], 2 * std::numbers::pi)));
        if (d < 1e-6) {
          ++found;
          break;
        }
      }
    }
    RecordProperty(file + "_mean_solutions", std::to_string(static_cast<double>(solutions) / n));
    EXPECT_LE(worst_mm, 1e-6);
    EXPECT_LE(worst_rad, 1e-6);
    EXPECT_GT(static_cast<double>(checked), 0.99 * n);
    EXPECT_EQ(found, checked) << singular << " singular";
  }
}

// At zero joint values: the IRB 2400's flange 940 mm ahead and 1455 mm up, pointing ahead (ABB's
// product specification); the UR10e stretched out along −x (its DH table: x = a2 + a3,
// y = −(d4 + d6), z = d1 − d5), flange pointing along −y.
TEST(Kinematics, ZeroPosesAsPublished) {
  const sp::RobotModel abb = bundled("abb_irb2400_10.json");
  const Eigen::Isometry3d a = sp::forwardKinematics(abb.arm, {});
  EXPECT_NEAR((a.translation() - Eigen::Vector3d(940, 0, 1455)).norm(), 0, 1e-9);
  EXPECT_NEAR(a.linear().col(2).dot(Eigen::Vector3d::UnitX()), 1, 1e-12);
  const sp::RobotModel ur = bundled("ur10e.json");
  const Eigen::Isometry3d u = sp::forwardKinematics(ur.arm, {});
  EXPECT_NEAR((u.translation() - Eigen::Vector3d(-612.7 - 571.55, -(174.15 + 116.55), 180.7 - 119.85)).norm(), 0, 1e-9);
  EXPECT_NEAR(u.linear().col(2).dot(-Eigen::Vector3d::UnitY()), 1, 1e-12);
}

// Eight solutions, on eight branches, where the pose is well inside the reach (joint 1 forward
// and back, elbow up and down, wrist flipped or not); none out of reach.
TEST(Kinematics, EightBranchesInsideTheReachNoneOutside) {
  for (const std::string file : {"abb_irb2400_10.json", "ur10e.json"}) {
    SCOPED_TRACE(file);
    const sp::RobotModel m = bundled(file);
    const sp::Joints q{0.3, 0.2, -0.4, 0.5, 0.7, -0.2};
    const auto sols = sp::inverseKinematics(m.arm, sp::forwardKinematics(m.arm, q));
    ASSERT_EQ(sols.size(), 8u);
    std::uint8_t seen = 0;
    for (const auto& s : sols) seen |= static_cast<std::uint8_t>(1u << s.branch);
    EXPECT_EQ(seen, 0xFF);
    Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
    far.translation() = Eigen::Vector3d(5000, 0, 500);
    EXPECT_TRUE(sp::inverseKinematics(m.arm, far).empty());
  }
}

// At the wrist singularity (joint 5 straight) joint 4 takes the hint and joint 6 the rest.
TEST(Kinematics, WristSingularityUsesTheHint) {
  const sp::RobotModel m = bundled("abb_irb2400_10.json");
  const sp::Joints q{0.1, 0.3, 0.2, 0.4, 0.0, 0.5};
  const Eigen::Isometry3d x = sp::forwardKinematics(m.arm, q);
  const auto sols = sp::inverseKinematics(m.arm, x, 0.4);
  ASSERT_FALSE(sols.empty());
  bool same = false;
  for (const auto& s : sols) {
    const Eigen::Isometry3d y = sp::forwardKinematics(m.arm, s.joints);
    EXPECT_LT((y.translation() - x.translation()).norm(), 1e-6);
    same = same || (std::abs(s.joints[3] - 0.4) < 1e-9 && std::abs(s.joints[5] - 0.5) < 1e-9);
  }
  EXPECT_TRUE(same);
}

// The chain's points against the arm's own geometry, at random joint values of every bundled arm:
// the flange is the forward kinematics' own, the wrist centre c4 back along its axis (OPW), and
// the distance between neighbours the published lengths (OPW: the shoulder at c1 over a1 and b
// from the base axis, the lower arm c2, the upper arm hypot(a2, c3); UR: d1, |a2|, |a3|, d4, d5, d6).
TEST(Kinematics, ChainPointsLieAtTheArmsPublishedLengths) {
  for (const std::string file : kArms) {
    SCOPED_TRACE(file);
    const sp::RobotModel m = bundled(file);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
    const bool opw = m.arm.kind == sp::KinematicsKind::opw;
    const auto& o = m.arm.opw;
    const auto& d = m.arm.ur;
    const std::vector<double> lengths =
        opw ? std::vector<double>{std::hypot(std::hypot(o.a1, o.b), o.c1), o.c2, std::hypot(o.a2, o.c3), std::abs(o.c4)}
            : std::vector<double>{d.d1, std::abs(d.a2), std::abs(d.a3), d.d4, d.d5, d.d6};
    ASSERT_EQ(sp::chainPointNames(m.arm.kind).size(), lengths.size() + 1);
    for (int k = 0; k < 200; ++k) {
      sp::Joints q;
      for (double& v : q) v = u(rng);
      const std::vector<Eigen::Vector3d> p = sp::chainPoints(m.arm, q);
      ASSERT_EQ(p.size(), lengths.size() + 1);
      const Eigen::Isometry3d flange = sp::forwardKinematics(m.arm, q);
      EXPECT_LT((p.back() - flange.translation()).norm(), 1e-9);
      EXPECT_LT(p.front().norm(), 1e-12) << "the base";
      for (std::size_t i = 0; i < lengths.size(); ++i) EXPECT_NEAR((p[i + 1] - p[i]).norm(), lengths[i], 1e-9) << i;
      if (opw) {
        EXPECT_NEAR(p[1].z(), o.c1, 1e-9) << "the shoulder turns with joint 1 at its height";
      }
    }
    // In spraypath's frame, through the base and with the TCP last.
    const sp::Joints q{0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
    const std::vector<Eigen::Vector3d> at = m.pointsAt(q);
    ASSERT_EQ(at.size(), m.pointNames().size());
    EXPECT_LT((at.back() - m.tcpAt(q).translation()).norm(), 1e-9);
    EXPECT_LT((at.front() - m.base.translation()).norm(), 1e-9);
  }
}
