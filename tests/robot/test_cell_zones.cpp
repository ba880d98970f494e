// The cell zones against two arms whose meeting the test knows: mirrored IRB 2400s either side
// of a point both reach for (their guns 100 mm apart there, within the 50 mm clearance of their
// capsules), and the same arms too far apart to meet. Block times are whole seconds by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "spraypath/cell_zones.hpp"
#include "spraypath/error.hpp"

namespace sp = spraypath;

namespace {

constexpr double kDeg = M_PI / 180;

sp::RobotModel irb2400At(double x, bool mirrored) {
  sp::RobotModel r = sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json");
  r.base = Eigen::Translation3d(x, 0, 0) * Eigen::AngleAxisd(mirrored ? M_PI : 0, Eigen::Vector3d::UnitZ());
  return r;
}

// Home (arm up), then pass 0 (a joint move out to `reach`, a linear move holding there), then home:
// 1 s a motion.
struct Program {
  std::vector<sp::Motion> motions;
  sp::ProgramJoints joints;
  sp::CycleTimeResult cycle;
};

Program reachOut(const sp::RobotModel& robot, const sp::Joints& reach) {
  const sp::Joints home{0, -10 * kDeg, 0, 0, 60 * kDeg, 0};
  const std::vector<std::pair<sp::Motion::Role, sp::Joints>> steps{{sp::Motion::Role::home, home},
                                                                   {sp::Motion::Role::travel, reach},
                                                                   {sp::Motion::Role::path, reach},
                                                                   {sp::Motion::Role::home, home}};
  Program p;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    p.motions.push_back({.kind = k == 2 ? sp::Motion::Kind::linear : sp::Motion::Kind::joint,
                         .role = steps[k].first,
                         .pose = robot.tcpAt(steps[k].second),
                         .speed_mm_s = 100,
                         .gun = k == 2,
                         .pass = 0,
                         .waypoint = 0});
    p.joints.joints.push_back(steps[k].second);
    if (k > 0) p.cycle.profile.push_back({.motion = k, .time_s = 1});
  }
  p.joints.via.assign(steps.size(), {});
  p.joints.complete = true;
  p.cycle.total_s = 3;
  return p;
}

// Joint 2 (the lower arm leaning out) that puts the TCP nearest x = `x` in the base frame.
sp::Joints reachingTo(const sp::RobotModel& robot, double x) {
  sp::Joints best{}, q{0, 0, 0, 0, 60 * kDeg, 0};
  double err = 1e300;
  for (double j2 = 0; j2 <= 80; j2 += 0.25) {
    q[1] = j2 * kDeg;
    const double e = std::abs(robot.tcpAt(q).translation().x() - x);
    if (e < err) err = e, best = q;
  }
  return best;
}

}  // namespace

TEST(CellZones, ArmsThatCannotMeetNeedNoInterlock) {
  const sp::RobotModel a = irb2400At(-1000, false), b = irb2400At(3000, true);
  const Program pa = reachOut(a, reachingTo(a, -50)), pb = reachOut(b, reachingTo(b, 2050));
  const sp::CellZonesResult z = sp::shareTheZone(
      {sp::CellProgram{&a, &pa.motions, &pa.joints, &pa.cycle}, sp::CellProgram{&b, &pb.motions, &pb.joints, &pb.cycle}});
  EXPECT_TRUE(z.apart);
  EXPECT_EQ(z.conflicting_blocks, 0U);
  EXPECT_GT(z.closest_mm, 50);
  EXPECT_DOUBLE_EQ(z.cycle_s, 3) << "both run unhindered";
  for (const sp::RobotInZones& r : z.robots) EXPECT_DOUBLE_EQ(r.waits_s, 0);
}

TEST(CellZones, TwoArmsReachingForOnePlaceNeverWorkThereAtOnce) {
  const sp::RobotModel a = irb2400At(-1000, false), b = irb2400At(1000, true);
  const Program pa = reachOut(a, reachingTo(a, -50)), pb = reachOut(b, reachingTo(b, 50));
  ASSERT_NEAR((pa.motions[2].pose.translation() - pb.motions[2].pose.translation()).norm(), 100, 2) << "the guns 100 mm apart";
  const sp::CellZonesResult z = sp::shareTheZone(
      {sp::CellProgram{&a, &pa.motions, &pa.joints, &pa.cycle}, sp::CellProgram{&b, &pb.motions, &pb.joints, &pb.cycle}});
  EXPECT_FALSE(z.apart);
  EXPECT_DOUBLE_EQ(z.closest_mm, 0);
  // The pass blocks (block 1 of each: the reach out and the hold, 0-2 s alone) run one after the
  // other: the one that waits starts when the other's has finished.
  const sp::CellBlock &x = z.robots[0].blocks.at(1), &y = z.robots[1].blocks.at(1);
  auto begin = [&](std::size_t i, std::size_t k) {
    double t = z.robots[i].blocks[k].start_s;
    for (std::size_t j = 0; j <= k; ++j) t += z.robots[i].blocks[j].wait_s;
    return t;
  };
  const double x0 = begin(0, 1), x1 = x0 + x.end_s - x.start_s, y0 = begin(1, 1), y1 = y0 + y.end_s - y.start_s;
  EXPECT_TRUE(x1 <= y0 + 1e-9 || y1 <= x0 + 1e-9) << x0 << "-" << x1 << " and " << y0 << "-" << y1;
  EXPECT_GE(z.cycle_s, 4 - 1e-9) << "the two 2 s blocks one after the other, then the move home";
  EXPECT_LE(z.cycle_s, 6 + 1e-9) << "no more than both programs one after the other";
  EXPECT_NEAR(z.cycle_s, std::max(z.robots[0].finish_s, z.robots[1].finish_s), 1e-12);
  EXPECT_TRUE(x.after_other_blocks > 0 || y.after_other_blocks > 0) << "one of them waits for the other";
}

TEST(CellZones, AnArmWithoutLinksCannotBeChecked) {
  sp::RobotModel a = irb2400At(-1000, false), b = irb2400At(1000, true);
  b.links.clear();
  const Program pa = reachOut(a, reachingTo(a, -50)), pb = reachOut(b, reachingTo(b, 50));
  EXPECT_THROW((void)sp::shareTheZone({sp::CellProgram{&a, &pa.motions, &pa.joints, &pa.cycle},
                                       sp::CellProgram{&b, &pb.motions, &pb.joints, &pb.cycle}}),
               sp::Error);
}
