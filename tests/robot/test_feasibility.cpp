// The robot in the loop: every waypoint of a planned path reached by the bundled IRB 2400 on one
// configuration a pass, within its joint limits and away from the wrist singularity; the joint
// values it keeps put the gun where the path says; a part out of reach named pass by pass.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <optional>

#include "spraypath/error.hpp"
#include "spraypath/feasibility.hpp"
#include "support/brute_force_time.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
sp::RobotModel irb2400() { return sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json"); }
sp::PlanResult plannedWith(const std::string& part, double yaw_deg, const std::optional<sp::RobotModel>& robot) {
  sp::ScannerOptions so;
  so.noise_mm = 0.1;
  so.x_pitch_mm = so.frame_pitch_mm = 3;
  so.air_outliers = 0.005;
  so.yaw_deg = yaw_deg;
  sp::PlanOptions o;
  o.robot = robot;
  return sp::plan(sp::synthesize(sp::makePart(part), so).cloud, o);
}
sp::ToolPath planned(const std::string& part, double yaw_deg) { return plannedWith(part, yaw_deg, std::nullopt).path; }
}  // namespace

// Issue 15's acceptance, in front of the bundled arm: six parts at a yaw each, every waypoint on
// one configuration a pass, and the program's cycle time within 10 % of the tests' own time
// integration (support/brute_force_time.hpp).
TEST(Feasibility, EveryWaypointOnOneConfigurationAPass) {
  const sp::RobotModel robot = irb2400();
  const sp::FeasibilityOptions o;
  double yaw = 17;
  for (const std::string part : {"door", "holes", "curved", "raised", "saddle", "lshape"}) {
    SCOPED_TRACE(part);
    yaw += 37;
    const sp::PlanResult plan = plannedWith(part, yaw, robot);  // the stage as the plan runs it
    const sp::ToolPath& path = plan.path;
    ASSERT_TRUE(plan.robot);
    const sp::FeasibilityResult& r = *plan.robot;
    ASSERT_EQ(r.passes.size(), path.passes.size());
    for (const auto& pj : r.passes) EXPECT_TRUE(pj.feasible) << "pass " << pj.pass + 1 << ": " << pj.reason;
    EXPECT_TRUE(r.feasible);
    EXPECT_EQ(r.infeasible_waypoints, 0u);
    EXPECT_GE(r.min_wrist_deg, o.min_wrist_deg);
    for (const auto& pj : r.passes) {
      if (!pj.feasible) continue;
      const sp::Pass& pass = path.passes[pj.pass];
      ASSERT_EQ(pj.joints.size(), pass.waypoints.size());
      ASSERT_EQ(pj.orientations.size(), pass.waypoints.size());
      for (std::size_t k = 0; k < pj.joints.size(); ++k) {
        // The joint values put the gun's TCP on the waypoint, its spray axis along the path's, at
        // the orientation the stage reports.
        const Eigen::Isometry3d tcp = robot.tcpAt(pj.joints[k]);
        const sp::Waypoint& w = pass.waypoints[k];
        ASSERT_LT((tcp.translation() - w.position).norm(), 1e-6);
        ASSERT_LT(Eigen::AngleAxisd(tcp.linear().transpose() * pj.orientations[k].toRotationMatrix()).angle(), 1e-6);
        ASSERT_GT(tcp.linear().col(2).dot(w.sprayDirection()), 1 - 1e-9);
        ASSERT_TRUE(robot.withinLimits(pj.joints[k]));
        // One configuration: every waypoint's solution on the pass's branch, and no swing.
        const auto sols = sp::inverseKinematics(robot.arm, robot.flangeFor(tcp));
        bool on_branch = false;
        for (const auto& s : sols) {
          double d = 0;
          for (int i = 0; i < 6; ++i)
            d = std::max(d, std::abs(std::remainder(s.joints[i] - pj.joints[k][i], 2 * std::numbers::pi)));
          on_branch = on_branch || (d < 1e-6 && s.branch == pj.branch);
        }
        ASSERT_TRUE(on_branch) << "waypoint " << k;
        // No joint turns more than max_joint_step_deg per 25 mm the TCP moves (this at least).
        const double reach = k > 0 ? std::max(1.0, (w.position - pass.waypoints[k - 1].position).norm() / 25) : 1;
        for (int i = 0; i < 6 && k > 0; ++i)
          ASSERT_LE(std::abs(pj.joints[k][i] - pj.joints[k - 1][i]), reach * o.max_joint_step_deg * std::numbers::pi / 180);
      }
    }
    // The whole program runs: every move between the passes within reach and the limits, no
    // configuration change in a linear move (a gun-off move the wrist cannot follow straight is a
    // joint move, its gun path checked against the scan), and its time is the brute-force
    // integration's.
    ASSERT_TRUE(plan.robot_moves_problem.empty()) << plan.robot_moves_problem;
    ASSERT_TRUE(plan.program_joints && plan.cycle);
    const auto motions = sp::motionList(path, plan.gun_speed_mm_s, sp::MotionOptions{});
    const sp::ProgramJoints& joints = plan.program_joints->joints;
    ASSERT_TRUE(joints.complete) << joints.problem;
    ASSERT_EQ(joints.joints.size(), motions.size());
    for (std::size_t k : joints.joint_moves) EXPECT_FALSE(motions[k].gun) << "a joint move with the gun on, motion " << k;
    for (std::size_t k = 0; k < motions.size(); ++k) {
      ASSERT_TRUE(robot.withinLimits(joints.joints[k])) << "motion " << k;
      ASSERT_LT((robot.tcpAt(joints.joints[k]).translation() - motions[k].pose.translation()).norm(), 1e-6) << "motion " << k;
    }
    const sp::CycleTimeResult& c = *plan.cycle;
    const double brute = sp::test::bruteForceTime(motions, robot, c, sp::CycleTimeOptions{}.zone_mm);
    EXPECT_NEAR(c.total_s, brute, 0.1 * brute);
    EXPECT_GE(c.gun_on_s, c.planned_gun_on_s - 1e-9);
    EXPECT_GT(c.total_s, c.gun_on_s);
    EXPECT_LT(c.gun_on_s, 1.1 * c.planned_gun_on_s);  // a gun-on move slowed by the joints is named, and there are few
    double passes = 0;
    for (const auto& p : c.passes) passes += p.duration_s;
    EXPECT_LT(passes, c.total_s);
    std::printf("%s: %.2f s (brute force %.2f s), gun on %.2f s of %.2f s planned\n", part.c_str(), c.total_s, brute, c.gun_on_s,
                c.planned_gun_on_s);
  }
}

// Moved 3 m away along the belt, the door is out of reach: every pass named, with the reason.
TEST(Feasibility, APartOutOfReachIsNamedPassByPass) {
  sp::RobotModel robot = irb2400();
  robot.base.translation() = Eigen::Vector3d(-950, 3400, 0);
  const sp::ToolPath path = planned("door", 20);
  const sp::FeasibilityResult r = sp::checkFeasibility(path, robot);
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.infeasible_waypoints, path.waypointCount());
  EXPECT_EQ(sp::countDiagnostics(r.diagnostics, sp::DiagnosticCode::robot_infeasible), path.passes.size());
  EXPECT_NE(r.passes.front().reason.find("out of reach"), std::string::npos);
}

// With joint 6 held to ±45°, the gun turns about its spray axis to keep it there (a round spray
// paints the same), and says so.
TEST(Feasibility, TheGunTurnsAboutItsSprayAxisToStayInTheLimits) {
  sp::RobotModel robot = irb2400();
  robot.joints[5].min_rad = -45 * std::numbers::pi / 180, robot.joints[5].max_rad = 45 * std::numbers::pi / 180;
  const sp::ToolPath path = planned("door", 20);
  sp::FeasibilityOptions none;
  none.max_spin_deg = 0;
  const sp::FeasibilityResult fixed = sp::checkFeasibility(path, robot, none), free = sp::checkFeasibility(path, robot);
  EXPECT_FALSE(fixed.feasible);
  EXPECT_TRUE(free.feasible);
  EXPECT_NE(sp::findDiagnostic(free.diagnostics, sp::DiagnosticCode::robot_spin), nullptr);
  bool turned = false;
  for (const auto& pj : free.passes) turned = turned || pj.spin_deg != 0;
  EXPECT_TRUE(turned);
}

// The elbow keeps its margin from stretched (the edge of the reach): every kept solution at
// least 5° (the tests' own angle between the upper arm and the lower arm's line), and asking for
// 60° names the elbow.
TEST(Feasibility, TheElbowKeepsAwayFromStretched) {
  const sp::RobotModel robot = irb2400();
  const sp::ToolPath path = planned("door", 20);
  const sp::FeasibilityResult r = sp::checkFeasibility(path, robot);
  ASSERT_TRUE(r.feasible);
  const auto& p = robot.arm.opw;
  for (const auto& pj : r.passes)
    for (const auto& q : pj.joints) {
      const double bend = std::abs(std::sin(p.signs[2] * q[2] - p.offsets[2] + std::atan2(p.a2, p.c3)));
      ASSERT_GE(bend, std::sin(5 * std::numbers::pi / 180) - 1e-12);
    }
  sp::FeasibilityOptions strict;
  strict.min_elbow_deg = 60;
  const sp::FeasibilityResult s = sp::checkFeasibility(path, robot, strict);
  EXPECT_FALSE(s.feasible);
  bool named = false;
  for (const auto& pj : s.passes) named = named || pj.reason.find("elbow") != std::string::npos;
  EXPECT_TRUE(named);
  strict.min_elbow_deg = 90;
  EXPECT_THROW((void)sp::checkFeasibility(path, robot, strict), sp::Error);
}
