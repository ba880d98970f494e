// The arm's links as capsules against obstacles whose distance the test knows: a belt plane a
// known height under each link, a post the arm sweeps through between two poses that both clear
// it, a post the moving belt carries under a standing arm; then whole plans with the bundled
// arm, whose links clear the part, and with a link made too fat to, which is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "spraypath/error.hpp"
#include "spraypath/link_clearance.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {

constexpr double kDeg = M_PI / 180;

sp::RobotModel irb2400() { return sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json"); }

// The index of the chain point named `name` (RobotModel::pointNames).
int point(const sp::RobotModel& robot, std::string_view name) {
  const auto names = robot.pointNames();
  const auto at = std::find(names.begin(), names.end(), name);
  EXPECT_NE(at, names.end()) << name;
  return static_cast<int>(at - names.begin());
}

sp::LinkCapsule capsule(const sp::RobotModel& robot, std::string name, std::string_view from, std::string_view to, double r) {
  return {std::move(name), point(robot, from), point(robot, to), r};
}

// A motion list of joint moves through `q` (the first one home), with joint values `q`: what the
// check needs of a program.
struct Program {
  std::vector<sp::Motion> motions;
  sp::ProgramJoints joints;
};

Program program(const sp::RobotModel& robot, const std::vector<sp::Joints>& q) {
  Program p;
  for (std::size_t k = 0; k < q.size(); ++k) {
    p.motions.push_back({.kind = sp::Motion::Kind::joint,
                         .role = k == 0 ? sp::Motion::Role::home : sp::Motion::Role::travel,
                         .pose = robot.tcpAt(q[k]),
                         .speed_mm_s = 100,
                         .gun = false,
                         .pass = 0,
                         .waypoint = 0});
    p.joints.joints.push_back(q[k]);
  }
  p.joints.via.assign(q.size(), {});
  p.joints.complete = true;
  return p;
}

// A vertical post of points, `half` mm half-wide about (x, y), from the floor to `top`.
std::vector<Eigen::Vector3f> post(double x, double y, double half, double top) {
  std::vector<Eigen::Vector3f> pts;
  for (double z = 0; z <= top; z += 5)
    for (double u = -half; u <= half; u += 2)
      for (double v = -half; v <= half; v += 2) pts.emplace_back(x + u, y + v, z);
  return pts;
}

// A few points far from the arm: the obstacle map must hold something.
std::vector<Eigen::Vector3f> farAway() { return {{-5000, -5000, 0}, {-5001, -5000, 0}, {-5000, -5001, 0}}; }

const Eigen::Vector3d kUp = Eigen::Vector3d::UnitZ();

}  // namespace

// Each link alone over a belt plane 50 mm below its lowest surface point: the clearance is 50 mm
// less at most half the step between the points along its segment (the lowest point is an end,
// which is sampled: exactly that half step), whatever the pose.
TEST(LinkClearance, EachLinkIsACapsuleOfItsRadiusAboutItsSegment) {
  sp::RobotModel robot = irb2400();
  const std::vector<sp::LinkCapsule> links = {
      capsule(robot, "lower arm", "shoulder", "elbow", 100), capsule(robot, "upper arm", "elbow", "wrist", 80),
      capsule(robot, "wrist", "wrist", "flange", 60), capsule(robot, "gun", "flange", "tcp", 40)};
  const sp::Joints q{0.3, 0.2, -0.1, 0.5, 0.7, 0.1};
  const Program p = program(robot, {q});
  const std::vector<Eigen::Vector3d> at = robot.pointsAt(q);
  for (const sp::LinkCapsule& link : links) {
    robot.links = {link};
    const Eigen::Vector3d &a = at[link.from], &b = at[link.to];
    const double floor = std::min(a.z(), b.z()) - link.radius_mm - 50;
    const sp::Obstacles obstacles(farAway(), kUp, sp::Plane{kUp, floor}, 2);
    const sp::LinkClearanceResult r = sp::checkLinkClearance(p.motions, p.joints, robot, obstacles);
    ASSERT_TRUE(r.checked);
    const double pieces = std::ceil((b - a).norm() / 20);
    EXPECT_NEAR(r.per_link.at(0).clearance_mm, 50 - (b - a).norm() / pieces / 2, 1e-6) << link.name;
    EXPECT_EQ(r.per_link.at(0).link, link.name);
    EXPECT_TRUE(r.safe);
    EXPECT_NEAR(r.per_link.at(0).position.z(), std::min(a.z(), b.z()), 1e-9) << "the lower end is the nearest";
  }
}

// Joint 1 turns the arm from 60° one side of a post to 60° the other: both ends of the move clear
// it by far, the move itself sweeps the upper arm through it. Sampled along the move the check
// finds it on that move; with a step larger than the move (its ends only) it would not.
TEST(LinkClearance, AJointMoveIsCheckedAlongItsSweepNotAtItsEnds) {
  sp::RobotModel robot = irb2400();
  robot.base = Eigen::Isometry3d::Identity();
  robot.links = {capsule(robot, "lower arm", "shoulder", "elbow", 100), capsule(robot, "upper arm", "elbow", "wrist", 80),
                 capsule(robot, "wrist", "wrist", "flange", 60)};
  const sp::Joints mid{0, 20 * kDeg, 0, 0, 70 * kDeg, 0};
  const Eigen::Vector3d w = robot.pointsAt(mid)[point(robot, "wrist")];
  const sp::Obstacles obstacles(post(w.x(), 0, 30, w.z()), kUp, std::nullopt, 2);
  sp::Joints from = mid, to = mid;
  from[0] = -60 * kDeg, to[0] = 60 * kDeg;
  const Program p = program(robot, {from, to});

  const sp::LinkClearanceResult r = sp::checkLinkClearance(p.motions, p.joints, robot, obstacles);
  EXPECT_FALSE(r.safe);
  EXPECT_EQ(r.unsafe_motions, std::vector<std::size_t>{1});
  EXPECT_LT(r.closest.clearance_mm, 0) << "the arm passes through the post";
  EXPECT_EQ(r.closest.motion, 1u);
  EXPECT_LT(std::abs(r.closest.position.y()), 120) << "at the post, half way";
  ASSERT_EQ(r.diagnostics.size(), 1u);
  EXPECT_EQ(r.diagnostics[0].code, sp::DiagnosticCode::link_too_close);
  EXPECT_NE(r.diagnostics[0].message.find(r.closest.link), std::string::npos) << r.diagnostics[0].message;
  ASSERT_FALSE(r.problems.empty());
  EXPECT_NE(r.problems[0].find("travel move of pass 1"), std::string::npos) << r.problems[0];

  sp::LinkClearanceOptions ends_only;
  ends_only.max_joint_step_deg = 180;
  const sp::LinkClearanceResult e = sp::checkLinkClearance(p.motions, p.joints, robot, obstacles, std::nullopt, ends_only);
  EXPECT_TRUE(e.safe) << "at its two ends the arm clears the post";
  EXPECT_GT(e.closest.clearance_mm, 200);
}

// An arm that stands still while the belt carries the part 200 mm in 2 s: a post 200 mm up the
// part's y from the flange is clear of it without tracking, and under it at the end of the move
// with it (the robot sees the part moved −200 mm along y, so the post comes to the flange); a
// post 200 mm the other way moves away.
TEST(LinkClearance, OnTheBeltEachSampleIsWhereTheBeltHasCarriedThePart) {
  sp::RobotModel robot = irb2400();
  robot.links = {capsule(robot, "wrist", "wrist", "flange", 60)};
  const sp::Joints q{0.2, 0.3, -0.2, 0, 0.9, 0};
  const Program p = program(robot, {q, q});
  const Eigen::Vector3d f = robot.pointsAt(q)[point(robot, "flange")];
  sp::BeltTiming belt;
  belt.speed_mm_s = 100, belt.trigger_mm = 40, belt.pickup_mm = -40, belt.arrival_s = {0, 2};

  const sp::Obstacles ahead(post(f.x(), f.y() + 200, 20, f.z() - 10), kUp, std::nullopt, 2);
  EXPECT_TRUE(sp::checkLinkClearance(p.motions, p.joints, robot, ahead).safe);
  const sp::LinkClearanceResult moved = sp::checkLinkClearance(p.motions, p.joints, robot, ahead, belt);
  EXPECT_FALSE(moved.safe);
  EXPECT_EQ(moved.unsafe_motions, std::vector<std::size_t>{1});
  EXPECT_NEAR(moved.closest.position.y(), f.y() + 200, 10) << "in the part's frame, at the post";

  const sp::Obstacles behind(post(f.x(), f.y() - 200, 20, f.z() - 10), kUp, std::nullopt, 2);
  EXPECT_TRUE(sp::checkLinkClearance(p.motions, p.joints, robot, behind, belt).safe);

  belt.arrival_s = {0};
  EXPECT_THROW((void)sp::checkLinkClearance(p.motions, p.joints, robot, ahead, belt), sp::Error);
}

TEST(LinkClearance, ARobotWithoutLinksIsNotChecked) {
  sp::RobotModel robot = irb2400();
  robot.links.clear();
  const Program p = program(robot, {sp::Joints{0, 0, 0, 0, 0.5, 0}});
  const sp::Obstacles obstacles(farAway(), kUp, std::nullopt, 2);
  const sp::LinkClearanceResult r = sp::checkLinkClearance(p.motions, p.joints, robot, obstacles);
  EXPECT_FALSE(r.checked);
  EXPECT_TRUE(r.safe);
  ASSERT_EQ(r.stages.size(), 1u);
  EXPECT_NE(r.stages[0].note.find("links not checked"), std::string::npos);
}

// The bundled arm on its bundled base: the door's program keeps every link clear (a gun-down raster
// far under the wrist); made 1.2 m thick, its upper arm is in the part, and the plan is refused as
// unsafe, naming it.
TEST(LinkClearance, APlanChecksTheBundledArmsLinksAndRefusesALinkInThePart) {
  sp::ScannerOptions so;
  so.noise_mm = 0.1, so.x_pitch_mm = so.frame_pitch_mm = 4, so.air_outliers = 0.005;
  const sp::PointCloud door = sp::synthesize(sp::makePart("door"), so).cloud;
  sp::PlanOptions o;
  o.robot = irb2400();
  ASSERT_FALSE(o.robot->links.empty()) << "the bundled arm ships its links";
  const sp::PlanResult r = sp::plan(door, o);
  ASSERT_EQ(r.verdict, sp::Verdict::ok) << r.verdict_message;
  ASSERT_TRUE(r.links.has_value());
  EXPECT_TRUE(r.links->checked);
  EXPECT_TRUE(r.links->safe);
  EXPECT_EQ(r.links->per_link.size(), o.robot->links.size());
  for (const sp::LinkSpot& l : r.links->per_link) EXPECT_GE(l.clearance_mm, o.robot->link_clearance_mm) << l.link;

  for (sp::LinkCapsule& l : o.robot->links)
    if (l.name == "upper arm") l.radius_mm = 1200;
  const sp::PlanResult fat = sp::plan(door, o);
  EXPECT_EQ(fat.verdict, sp::Verdict::unsafe);
  EXPECT_NE(fat.verdict_message.find("upper arm"), std::string::npos) << fat.verdict_message;
  const sp::Diagnostic* d = sp::findDiagnostic(fat.diagnostics, sp::DiagnosticCode::link_too_close);
  ASSERT_NE(d, nullptr);
  EXPECT_LT(d->figures.at("closest_mm"), 20);
}
