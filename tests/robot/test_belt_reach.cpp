// Conveyor tracking with the robot model against the model written out here: the robot's base is
// given relative to the part at the sync point, and at conveyor position s the part has moved s
// along −y; a target reached t seconds into a program picked up at p is where the belt has carried
// the part by then. The moves on the belt keep their time, the arrivals are the cycle time's, the
// pickups reported are those the test's own shifting reaches, and a robot standing further up the
// belt picks the part up earlier by as much.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "spraypath/belt_reach.hpp"
#include "spraypath/error.hpp"

namespace sp = spraypath;

namespace {

constexpr double kTrigger = 2500;  // the part's first profile, belt position, mm

sp::RobotModel irb2400() { return sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json"); }

Eigen::Isometry3d down(double x, double y, double z) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // z down, x along +x
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

// One straight pass across the belt (along x) 900 to 1300 mm from the robot, gun down 400 mm
// above its base, 9 waypoints at 100 mm/s, scanned at the trigger (y = trigger in the base
// frame: y = 0 in the part's); the robot at the origin of the part's frame.
sp::ToolPath acrossTheBelt() {
  sp::ToolPath path;
  sp::Pass pass;
  for (int k = 0; k <= 8; ++k) {
    sp::Waypoint w;
    const Eigen::Isometry3d t = down(900 + 50 * k, kTrigger, 400);
    w.position = t.translation(), w.surface_point = w.position - Eigen::Vector3d(0, 0, 110);
    w.orientation = Eigen::Quaterniond(t.linear()), w.speed_mm_s = 100;
    pass.waypoints.push_back(w);
  }
  path.passes.push_back(pass);
  return path;
}

sp::MotionOptions motion() {
  sp::MotionOptions m;
  m.approach_mm = 80;
  m.travel_speed_mm_s = 400;
  m.home = down(1000, kTrigger, 800);
  return m;
}

sp::ConveyorOptions belt(double from, double to) {
  sp::ConveyorOptions c;
  c.sync_distance_mm = 700, c.speed_mm_s = 50, c.window_start_mm = from, c.window_end_mm = to;
  return c;
}

// The test's own statement of the model: the path with each waypoint where the robot meets it.
sp::ToolPath metOnTheBelt(const sp::ToolPath& path, const std::vector<sp::Motion>& m, const sp::BeltTiming& t) {
  sp::ToolPath out = path;
  for (std::size_t k = 0; k < m.size(); ++k)
    if (m[k].role == sp::Motion::Role::path)
      out.passes[m[k].pass].waypoints[m[k].waypoint].position.y() -= kTrigger + t.pickup_mm + t.speed_mm_s * t.arrival_s[k];
  return out;
}

}  // namespace

TEST(BeltReach, EachTargetMovesAsFarAsTheBeltHasCarriedThePartAndEachMoveKeepsItsTime) {
  std::vector<sp::Motion> m{{sp::Motion::Kind::joint, sp::Motion::Role::home, down(0, 0, 900), 400, false, 0, 0},
                            {sp::Motion::Kind::linear, sp::Motion::Role::path, down(900, 0, 400), 100, false, 0, 0},
                            {sp::Motion::Kind::linear, sp::Motion::Role::path, down(1000, 0, 400), 100, true, 0, 1},
                            {sp::Motion::Kind::joint, sp::Motion::Role::home, down(0, 0, 900), 400, false, 0, 0}};
  const sp::BeltTiming t{50, kTrigger, 200, {0, 2, 3, 5}};
  const std::vector<sp::Motion> b = sp::motionsOnTheBelt(m, t);
  // Home stays where it is over the part at the pickup, first and last.
  for (std::size_t k : {0u, 3u}) EXPECT_NEAR(b[k].pose.translation().y(), -(kTrigger + 200), 1e-9);
  EXPECT_NEAR(b[1].pose.translation().y(), -(kTrigger + 200 + 50 * 2), 1e-9);
  EXPECT_NEAR(b[2].pose.translation().y(), -(kTrigger + 200 + 50 * 3), 1e-9);
  EXPECT_NEAR(b[2].pose.translation().x(), 1000, 1e-9);
  // 100 mm across at 100 mm/s while the belt moves 50 mm: 111.8 mm on the belt, still in 1 s.
  EXPECT_NEAR(b[2].speed_mm_s, std::hypot(100.0, 50.0), 1e-9);
  EXPECT_EQ(b[3].speed_mm_s, 400);  // a joint move runs at its joints' pace
  EXPECT_TRUE(b[1].pose.linear().isApprox(m[1].pose.linear()));
  const std::vector<double> at = sp::arrivalsAtSpeeds(m);
  EXPECT_NEAR(at[2] - at[1], 1.0, 1e-12);
  EXPECT_NEAR(at[1], std::hypot(900.0, 500.0) / 100, 1e-12);  // a move at its target's speed
  EXPECT_THROW((void)sp::motionsOnTheBelt(m, sp::BeltTiming{50, 0, 0, {0, 1}}), sp::Error);
}

TEST(BeltReach, ThePickupsReportedAreThoseFromWhichTheWholeProgramIsReached) {
  const sp::RobotModel robot = [] {
    sp::RobotModel r = irb2400();
    r.base = Eigen::Isometry3d::Identity();
    return r;
  }();
  const sp::ToolPath path = acrossTheBelt();
  const sp::BeltReach r = sp::reachOnTheBelt(path, 100, motion(), robot, belt(-3000, 3000), kTrigger);
  ASSERT_TRUE(r.reached) << r.problem;
  ASSERT_TRUE(r.joints && r.cycle);
  EXPECT_LE(r.from_mm, r.timing.pickup_mm);
  EXPECT_GE(r.to_mm, r.timing.pickup_mm);
  // The arm reaches about 1.5 m: the part carried metres away is out of reach, so the run of
  // pickups lies inside the window, and is wide (the pass moves 200 mm while it is sprayed).
  EXPECT_GT(r.from_mm, -3000);
  EXPECT_LT(r.to_mm, r.latest_pickup_mm);
  EXPECT_GT(r.to_mm - r.from_mm, 400);
  EXPECT_LT(r.pickups_reached, r.pickups_tried);
  // The arrivals are the cycle time's, settled.
  EXPECT_NEAR(r.timing.arrival_s.back(), r.cycle->total_s, 0.1 / 50);
  EXPECT_LE(r.residual_mm, 0.1);
  for (std::size_t k = 1; k < r.timing.arrival_s.size(); ++k) EXPECT_GE(r.timing.arrival_s[k], r.timing.arrival_s[k - 1]);
  // Every motion's joint values put the gun where the part is when the robot gets there.
  const std::vector<sp::Motion> m = sp::motionList(r.path, 100, motion());
  ASSERT_EQ(m.size(), r.joints->joints.size());
  for (std::size_t k = 0; k < m.size(); ++k) {
    const double s = m[k].role == sp::Motion::Role::home ? r.timing.pickup_mm : r.timing.pickup_mm + 50 * r.timing.arrival_s[k];
    const Eigen::Vector3d want = m[k].pose.translation() - Eigen::Vector3d(0, kTrigger + s, 0);
    EXPECT_LT((robot.tcpAt(r.joints->joints[k]).translation() - want).norm(), 0.01) << "motion " << k;
  }
  // The test's own shifting: the ends of the run reach the program; a step past either does not.
  sp::FeasibilityOptions kept;
  kept.keep_orientations = true;
  auto reached = [&](double pickup) {
    sp::BeltTiming t = r.timing;
    t.pickup_mm = pickup;
    return sp::checkFeasibility(metOnTheBelt(r.path, m, t), robot, kept).feasible;
  };
  EXPECT_TRUE(reached(r.from_mm));
  EXPECT_TRUE(reached(r.to_mm));
  EXPECT_FALSE(reached(r.from_mm - 10));
  EXPECT_FALSE(reached(r.to_mm + 10));
}

TEST(BeltReach, ARobotStandingFurtherDownTheBeltPicksThePartUpLaterByAsMuch) {
  sp::RobotModel robot = irb2400();
  robot.base = Eigen::Isometry3d::Identity();
  const sp::BeltReach here = sp::reachOnTheBelt(acrossTheBelt(), 100, motion(), robot, belt(-3000, 3000), kTrigger);
  // 300 mm further down the belt (−y): the part must be carried 300 mm further to be where it was
  // for the robot before, home included (it is over the part at the pickup).
  robot.base.translation().y() = -300;
  const sp::BeltReach there = sp::reachOnTheBelt(acrossTheBelt(), 100, motion(), robot, belt(-3000, 3000), kTrigger);
  ASSERT_TRUE(here.reached && there.reached);
  EXPECT_NEAR(there.from_mm, here.from_mm + 300, 1e-6);
  EXPECT_NEAR(there.to_mm, here.to_mm + 300, 1e-6);
  EXPECT_NEAR(there.timing.pickup_mm, here.timing.pickup_mm + 300, 1e-6);
  EXPECT_NEAR(there.cycle->total_s, here.cycle->total_s, 1e-9);
}

TEST(BeltReach, AWindowThePartIsNeverInReachIsRefusedWithTheClosestPickup) {
  sp::RobotModel robot = irb2400();
  robot.base = Eigen::Isometry3d::Identity();
  const sp::BeltReach r = sp::reachOnTheBelt(acrossTheBelt(), 100, motion(), robot, belt(4000, 6000), kTrigger);
  EXPECT_FALSE(r.reached);
  EXPECT_FALSE(r.joints.has_value());
  EXPECT_EQ(r.pickups_reached, 0u);
  EXPECT_EQ(r.timing.pickup_mm, 4000);  // the closest to the robot
  EXPECT_NE(r.problem.find("no pickup in [4000,"), std::string::npos) << r.problem;
  EXPECT_NE(r.problem.find("out of reach"), std::string::npos) << r.problem;
  sp::ConveyorOptions still = belt(0, 100);
  still.speed_mm_s = 0;
  EXPECT_THROW((void)sp::reachOnTheBelt(acrossTheBelt(), 100, motion(), robot, still, kTrigger), sp::Error);
}
