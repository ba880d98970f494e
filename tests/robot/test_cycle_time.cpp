// The program's time on the robot against what the physics says: a straight move from rest to
// rest in closed form, a joint move's synchronised trapezoid, a gun-on move the wrist cannot
// follow at its speed named with its joint, exact stops slower than blends, and the stage's
// time against the tests' own time stepping (support/brute_force_time.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "spraypath/cycle_time.hpp"
#include "spraypath/error.hpp"
#include "support/brute_force_time.hpp"

namespace sp = spraypath;

namespace {
constexpr double kDeg = std::numbers::pi / 180;
sp::RobotModel irb2400() { return sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json"); }

// The TCP pose with the gun pointing straight down at (x, y, z), mm, its x axis along `x_axis`.
Eigen::Isometry3d down(double x, double y, double z, const Eigen::Vector3d& x_axis = Eigen::Vector3d::UnitX()) {
  Eigen::Matrix3d r;
  r.col(2) = -Eigen::Vector3d::UnitZ();
  r.col(0) = x_axis.normalized();
  r.col(1) = r.col(2).cross(r.col(0));
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r, t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

// A program: a joint move to the first pose, then linear moves through the rest at `speed`, the
// gun on after the first; the joint values of every motion solved on one configuration.
struct Program {
  std::vector<sp::Motion> motions;
  sp::ProgramJoints joints;
};
Program program(const sp::RobotModel& robot, const std::vector<Eigen::Isometry3d>& poses, double speed) {
  sp::ToolPath path;
  sp::Pass pass;
  for (const auto& t : poses) {
    sp::Waypoint w;
    w.position = t.translation(), w.orientation = Eigen::Quaterniond(t.linear()), w.speed_mm_s = speed;
    pass.waypoints.push_back(w);
  }
  path.passes.push_back(pass);
  Program p;
  p.motions.push_back({sp::Motion::Kind::joint, sp::Motion::Role::home, poses.front(), 500, false, 0, 0});
  for (std::size_t k = 0; k < poses.size(); ++k)
    p.motions.push_back({sp::Motion::Kind::linear, sp::Motion::Role::path, poses[k], speed, k > 0, 0, k});
  sp::FeasibilityOptions keep;
  keep.keep_orientations = true;
  const sp::FeasibilityResult f = sp::checkFeasibility(path, robot, keep);
  EXPECT_TRUE(f.feasible);
  p.joints = sp::programJoints(p.motions, f, robot);
  EXPECT_TRUE(p.joints.complete) << p.joints.problem;
  return p;
}
}  // namespace

// With joints that never limit, one straight move from rest to rest at speed v and acceleration
// a takes L/v + v/a (it reaches v), and 2·√(L/a) where it cannot.
TEST(CycleTime, AStraightMoveFromRestToRestInClosedForm) {
  sp::RobotModel robot = irb2400();
  for (auto& j : robot.joints) j.max_speed_rad_s = j.max_accel_rad_s2 = 1e6;
  robot.max_tcp_accel_mm_s2 = 2000;
  const Program p = program(robot, {down(-300, 300, 300), down(-300, 700, 300)}, 400);
  const sp::CycleTimeResult c = sp::cycleTime(p.motions, p.joints, robot);
  ASSERT_EQ(c.passes.size(), 1u);
  EXPECT_NEAR(c.gun_on_s, 400.0 / 400 + 400.0 / 2000, 1e-9);
  EXPECT_NEAR(c.planned_gun_on_s, 1.0, 1e-9);
  const Program short_move = program(robot, {down(-300, 300, 300), down(-300, 340, 300)}, 400);
  EXPECT_NEAR(sp::cycleTime(short_move.motions, short_move.joints, robot).gun_on_s, 2 * std::sqrt(40.0 / 2000), 1e-9);
  // The TCP speed limit caps the programmed speed, and says so.
  robot.max_tcp_speed_mm_s = 200;
  const sp::CycleTimeResult capped = sp::cycleTime(p.motions, p.joints, robot);
  EXPECT_NEAR(capped.gun_on_s, 400.0 / 200 + 200.0 / 2000, 1e-9);
  ASSERT_FALSE(capped.slow.empty());
  EXPECT_EQ(capped.slow.front().limited_by, "TCP speed");
  EXPECT_NE(sp::findDiagnostic(capped.diagnostics, sp::DiagnosticCode::robot_speed_limited), nullptr);
}

// A joint move: every joint on a trapezoid, the slowest one's time (here joint 1's 90° at
// 150°/s and 750°/s²: 0.6 s + 0.2 s).
TEST(CycleTime, AJointMoveTakesItsSlowestJointsTrapezoid) {
  const sp::RobotModel robot = irb2400();
  std::vector<sp::Motion> m(2);
  m[0].kind = m[1].kind = sp::Motion::Kind::joint;
  m[0].pose = robot.tcpAt({0, 0, 0, 0, 30 * kDeg, 0});
  m[1].pose = robot.tcpAt({90 * kDeg, 0, 0, 0, 30 * kDeg, 0});
  sp::ProgramJoints pj;
  pj.joints = {{0, 0, 0, 0, 30 * kDeg, 0}, {90 * kDeg, 0, 0, 0, 30 * kDeg, 0}};
  pj.branch = {0, 0}, pj.via = {{}, {}}, pj.complete = true;
  const sp::CycleTimeResult c = sp::cycleTime(m, pj, robot);
  EXPECT_NEAR(c.total_s, 90.0 / 150 + 150.0 / 750, 1e-9);
  EXPECT_NEAR(c.joint_moves_s, c.total_s, 1e-12);
  EXPECT_NEAR(c.total_s, sp::test::bruteForceTime(m, robot, c, 5), 0.01 * c.total_s);
}

// The gun turning fast about its axis (1200°/s at the planned speed): the wrist cannot follow;
// the moves are named with the joint that limits them, runs no faster than the joint allows, and the time
// matches the brute-force integration.
TEST(CycleTime, AMoveTheWristCannotFollowIsNamedWithItsJoint) {
  const sp::RobotModel robot = irb2400();
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k <= 30; ++k) {  // 60 mm, the gun turning 6° every 2 mm
    const double a = 6.0 * k * kDeg;
    poses.push_back(down(-250, 300 + 2.0 * k, 300, Eigen::Vector3d(std::cos(a), std::sin(a), 0)));
  }
  const Program p = program(robot, poses, 400);
  const sp::CycleTimeResult c = sp::cycleTime(p.motions, p.joints, robot);
  ASSERT_FALSE(c.slow.empty());
  EXPECT_EQ(c.slow[c.slow.size() / 2].limited_by.rfind("joint ", 0), 0u) << c.slow[c.slow.size() / 2].limited_by;
  EXPECT_GT(c.gun_on_s, 1.2 * c.planned_gun_on_s);
  for (const auto& piece : c.profile) {  // no joint faster than its limit on any piece
    if (piece.joint_move || piece.time_s <= 0) continue;
    for (std::size_t i = 0; i < 6; ++i)
      EXPECT_LE(piece.travel_rad[i] / piece.time_s, robot.joints[i].max_speed_rad_s * (1 + 1e-9));
  }
  EXPECT_NEAR(c.total_s, sp::test::bruteForceTime(p.motions, robot, c, 5), 0.02 * c.total_s);
}

// A zigzag: blended at the zone, the TCP keeps moving through the corners; with exact stops
// (zone 0) it stops at each, which takes longer; both match the brute-force integration.
TEST(CycleTime, ExactStopsTakeLongerThanBlends) {
  const sp::RobotModel robot = irb2400();
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k <= 8; ++k) poses.push_back(down(k % 2 ? -200 : -300, 200 + 50.0 * k, 300));
  const Program p = program(robot, poses, 300);
  sp::CycleTimeOptions blend, stop;
  blend.zone_mm = 20, stop.zone_mm = 0;
  const sp::CycleTimeResult b = sp::cycleTime(p.motions, p.joints, robot, blend),
                            s = sp::cycleTime(p.motions, p.joints, robot, stop);
  EXPECT_GT(s.total_s, b.total_s + 0.05);
  EXPECT_NEAR(b.total_s, sp::test::bruteForceTime(p.motions, robot, b, 20), 0.02 * b.total_s);
  EXPECT_NEAR(s.total_s, sp::test::bruteForceTime(p.motions, robot, s, 0), 0.02 * s.total_s);
  EXPECT_THROW((void)sp::cycleTime(p.motions, p.joints, robot, sp::CycleTimeOptions{-1}), sp::Error);
}

// Issue 36, item 1: joint values checked on a robot are written as they are only for that robot
// (the fingerprint of every number the checks use, not of the file's layout) and for motions
// they reach; anything else says why.
TEST(CycleTime, CheckedJointsApplyOnlyToTheirRobotAndTheirMotions) {
  const sp::RobotModel robot = irb2400();
  const Program p = program(robot, {down(-300, 300, 300), down(-300, 500, 300), down(-200, 500, 300)}, 300);
  const sp::CheckedJoints checked{robot.name, sp::robotFingerprint(robot), p.joints, std::nullopt};
  EXPECT_EQ(sp::whyNotTheseJoints(p.motions, checked, robot), "");
  EXPECT_EQ(checked.fingerprint.rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(checked.fingerprint.size(), 8u + 16u);

  sp::RobotModel renamed = robot;
  renamed.source = "another drawing";  // not a number the checks use
  EXPECT_EQ(sp::robotFingerprint(renamed), checked.fingerprint);
  sp::RobotModel moved = robot;
  moved.base.translation().x() += 1e-3;
  EXPECT_NE(sp::robotFingerprint(moved), checked.fingerprint);
  EXPECT_NE(sp::whyNotTheseJoints(p.motions, checked, moved).find("fingerprint"), std::string::npos);
  sp::RobotModel slower = robot;
  slower.joints[5].max_speed_rad_s *= 0.5;
  EXPECT_NE(sp::robotFingerprint(slower), checked.fingerprint);

  std::vector<sp::Motion> fewer(p.motions.begin(), p.motions.end() - 1);
  EXPECT_NE(sp::whyNotTheseJoints(fewer, checked, robot).find("for 4 motions, this program has 3"), std::string::npos);
  std::vector<sp::Motion> shifted = p.motions;
  shifted[2].pose.translation().z() += 0.5;
  EXPECT_NE(sp::whyNotTheseJoints(shifted, checked, robot).find("motion 3's joint values put the gun 0.500 mm"),
            std::string::npos);
  sp::CheckedJoints past = checked;
  past.joints.joints[1][4] = 130 * kDeg;  // joint 5's limit is 120°
  EXPECT_NE(sp::whyNotTheseJoints(p.motions, past, robot).find("motion 2's joint values are past"), std::string::npos);
  sp::CheckedJoints partial = checked;
  partial.joints.complete = false;
  EXPECT_NE(sp::whyNotTheseJoints(p.motions, partial, robot), "");
}
