// Plans with a two-robot cell on the synthetic door (a scan with outliers and dropouts), against
// what holds whatever the split: every pass of the one-robot plan painted by one robot or the
// other, each robot's checked joint values putting its TCP on its program's targets (forward
// kinematics), the cell faster than one robot, and a cell whose robot cannot reach its side refused.
#include <gtest/gtest.h>

#include <filesystem>

#include "spraypath/delivery.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {

sp::PointCloud door() {
  sp::ScannerOptions so;
  so.noise_mm = 0.1, so.x_pitch_mm = so.frame_pitch_mm = 4, so.air_outliers = 0.005, so.dropouts = 0.005;
  return sp::synthesize(sp::makePart("door"), so).cloud;
}

sp::Cell bundledCell() { return sp::readCell(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "cells" / "two_irb2400.json"); }

double sprayedLength(const std::vector<sp::Pass>& passes) {
  double l = 0;
  for (const sp::Pass& p : passes)
    for (std::size_t i = 1; i < p.waypoints.size(); ++i)
      if (p.waypoints[i - 1].spray) l += (p.waypoints[i].position - p.waypoints[i - 1].position).norm();
  return l;
}

}  // namespace

TEST(PlanCell, TheDoorIsSharedByTwoArmsEachRunningWhatItsPlanChecked) {
  const sp::PointCloud cloud = door();
  sp::PlanOptions one;
  one.robot = bundledCell().robots[0].robot;
  const sp::PlanResult alone = sp::plan(cloud, one);
  ASSERT_EQ(alone.verdict, sp::Verdict::ok) << alone.verdict_message;
  ASSERT_TRUE(alone.cycle.has_value());

  sp::PlanOptions o;
  o.cell = bundledCell();
  const sp::PlanResult r = sp::plan(cloud, o);
  ASSERT_EQ(r.verdict, sp::Verdict::ok) << r.verdict_message;
  ASSERT_TRUE(r.cell.has_value());
  ASSERT_TRUE(r.cell->zones.has_value());
  // Every sprayed millimetre of the one-robot plan is sprayed by one arm or the other.
  EXPECT_NEAR(sprayedLength(r.path.passes), sprayedLength(alone.path.passes), 0.01 * sprayedLength(alone.path.passes));
  EXPECT_GE(r.coverage, alone.coverage - 1e-9);
  for (std::size_t i = 0; i < 2; ++i) {
    const sp::PlanResult::CellRobotPlan& side = r.cell->robots[i];
    SCOPED_TRACE(side.name);
    ASSERT_TRUE(side.program_joints.has_value());
    const sp::RobotModel& robot = o.cell->robots[i].robot;
    sp::MotionOptions m = o.motion;
    m.home = side.home;
    const std::vector<sp::Motion> motions = sp::motionList(side.path, r.gun_speed_mm_s, m);
    ASSERT_EQ(side.program_joints->joints.joints.size(), motions.size());
    for (std::size_t k = 0; k < motions.size(); ++k) {
      const Eigen::Isometry3d tcp = robot.tcpAt(side.program_joints->joints.joints[k]);
      EXPECT_LT((tcp.translation() - motions[k].pose.translation()).norm(), 0.05) << k;
      EXPECT_LT(Eigen::AngleAxisd(tcp.linear().transpose() * motions[k].pose.linear()).angle() * 180 / M_PI, 0.05) << k;
    }
    ASSERT_TRUE(side.links.has_value());
    EXPECT_TRUE(side.links->safe);
  }
  // The cell runs both sides at once: faster than one arm, never longer than the slower side plus its waits.
  const sp::CellZonesResult& z = *r.cell->zones;
  EXPECT_LT(z.cycle_s, 0.8 * alone.cycle->total_s) << "cell " << z.cycle_s << " s, one robot " << alone.cycle->total_s << " s";
  for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(z.robots[i].finish_s, z.robots[i].program_s + z.robots[i].waits_s, 1e-9);

  // On the conveyor the start window is timed by the cell's cycle (both robots done), not the
  // path's moves: a window the cell needs more than 1 mm beyond is too short.
  sp::PlanResult placed = r;
  sp::ConveyorOptions belt;
  belt.speed_mm_s = 100, belt.sync_distance_mm = 500, belt.window_start_mm = 0, belt.window_end_mm = 100 * z.cycle_s - 1;
  const sp::PartOnLine line = sp::placeOnLine(placed, {0, 100}, belt, o.motion);
  ASSERT_TRUE(line.window.has_value());
  EXPECT_EQ(line.program_time_from, "cell cycle time");
  EXPECT_NEAR(line.window->program_s, z.cycle_s, 1e-9);
  EXPECT_EQ(placed.verdict, sp::Verdict::too_long_for_window);
}

TEST(PlanCell, ACellWhoseArmCannotReachItsSideIsRefused) {
  sp::PlanOptions o;
  o.cell = bundledCell();
  o.cell->robots[1].robot.base.translation().x() = 4000;
  const sp::PlanResult r = sp::plan(door(), o);
  EXPECT_EQ(r.verdict, sp::Verdict::unreachable) << r.verdict_message;
  EXPECT_NE(r.verdict_message.find("cell"), std::string::npos) << r.verdict_message;
}
