// The cell split against paths whose geometry the test knows: three raster passes along y and a
// rectangular edge loop round them, shared between two arms either side of the belt. The pieces
// together are the path (every waypoint kept, the loop's length kept), each on its robot's side
// of the plane, the plane in a gap between the passes; the orders a cell tries run the same
// segments with the same flags.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "spraypath/cell_split.hpp"
#include "spraypath/error.hpp"

namespace sp = spraypath;

namespace {

sp::RobotModel irb2400At(double x, bool mirrored) {
  sp::RobotModel r = sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json");
  r.base = Eigen::Translation3d(x, 250, 100) * Eigen::AngleAxisd(mirrored ? M_PI : 0, Eigen::Vector3d::UnitZ());
  return r;
}

sp::Waypoint at(double x, double y, bool spray = true) {
  sp::Waypoint w;
  w.position = {x, y, 130}, w.surface_point = {x, y, 20}, w.spray = spray;
  w.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));  // spraying down
  return w;
}

// Passes along y at x = -120, 0, 120 (0..500 mm, 5 mm apart) and a closed loop round them at
// x = ±180, y = -30..530 (its first waypoint repeated at its end).
sp::ToolPath doorPath() {
  sp::ToolPath path;
  for (int i = 0; i < 3; ++i) {
    sp::Pass p;
    for (int k = 0; k <= 100; ++k) p.waypoints.push_back(at(-120 + 120 * i, i % 2 ? 500 - 5 * k : 5 * k));
    path.passes.push_back(p);
  }
  sp::Pass loop;
  loop.kind = sp::PassKind::edge, loop.closed = true;
  const double x0 = -180, x1 = 180, y0 = -30, y1 = 530;
  for (double x = x0; x < x1; x += 5) loop.waypoints.push_back(at(x, y0));
  for (double y = y0; y < y1; y += 5) loop.waypoints.push_back(at(x1, y));
  for (double x = x1; x > x0; x -= 5) loop.waypoints.push_back(at(x, y1));
  for (double y = y1; y > y0; y -= 5) loop.waypoints.push_back(at(x0, y));
  loop.waypoints.push_back(loop.waypoints.front());
  path.passes.push_back(loop);
  path.travel = sp::TravelPlane{Eigen::Vector3d::UnitZ(), 230};
  return path;
}

double length(const sp::Pass& p) {
  double l = 0;
  for (std::size_t i = 1; i < p.waypoints.size(); ++i) l += (p.waypoints[i].position - p.waypoints[i - 1].position).norm();
  return l;
}

}  // namespace

TEST(CellSplit, ThePiecesTogetherAreThePathEachOnItsRobotsSideOfAPlaneInAGap) {
  const sp::ToolPath path = doorPath();
  const sp::RobotModel left = irb2400At(-1000, false), right = irb2400At(1000, true);
  const sp::CellSplit s = sp::splitForCell(path, 300, {}, {&left, &right}, {});
  ASSERT_TRUE(s.reached) << s.problem;
  EXPECT_NEAR(s.axis.x(), 1, 1e-12);
  EXPECT_EQ(s.cut_passes, 1U) << "the loop only: the plane lies between two raster passes";
  // The plane keeps the gap (50 mm) from the passes it leaves whole: between 0 and 120, or -120 and 0.
  EXPECT_GE(std::min(std::abs(s.split_mm - 0), std::abs(std::abs(s.split_mm) - 120)), 50 - 1e-9) << s.split_mm;
  double loop_pieces = 0;
  std::size_t raster = 0;
  for (std::size_t side = 0; side < 2; ++side)
    for (const sp::Pass& p : s.paths[side].passes) {
      for (const sp::Waypoint& w : p.waypoints) {
        const double d = s.axis.dot(w.position) - (p.kind == sp::PassKind::edge ? s.loop_split_mm : s.split_mm);
        if (side == 0)
          EXPECT_LE(d, 1e-9);
        else
          EXPECT_GE(d, -1e-9);
      }
      if (p.kind == sp::PassKind::edge) {
        EXPECT_FALSE(p.closed) << "a cut loop is two open pieces";
        loop_pieces += length(p);
      } else {
        EXPECT_EQ(p.waypoints.size(), 101U) << "a raster pass is not cut";
        ++raster;
      }
    }
  EXPECT_EQ(raster, 3U);
  EXPECT_NEAR(loop_pieces, length(path.passes[3]), 1e-6) << "the two pieces lay the whole loop";
  EXPECT_GT(s.estimated_s[0], 0);
  EXPECT_GT(s.estimated_s[1], 0);
}

TEST(CellSplit, BackwardsEachSegmentKeepsItsSprayFlag) {
  sp::ToolPath path;
  sp::Pass p;
  p.waypoints = {at(0, 0, true), at(0, 10, true), at(0, 20, false), at(0, 30, true), at(0, 40, true)};
  path.passes = {p, p};
  path.passes[1].waypoints.front().position.x() = 50;
  const sp::ToolPath r = sp::reversed(path);
  ASSERT_EQ(r.passes.size(), 2U);
  EXPECT_DOUBLE_EQ(r.passes[1].waypoints.back().position.x(), 0) << "the passes in reverse order";
  // Segments y 30..40 on, 20..30 off, 10..20 on, 0..10 on, run from y = 40 down.
  const std::vector<bool> flags{true, false, true, true};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(r.passes[0].waypoints[i].position.y(), 40 - 10.0 * static_cast<double>(i));
    EXPECT_EQ(r.passes[0].waypoints[i].spray, flags[i]) << i;
  }
}

TEST(CellSplit, OrderedFromThePlaneRunsThePassesByTheirDistanceFromIt) {
  const sp::ToolPath path = doorPath();
  const sp::ToolPath near = sp::orderedFromThePlane(path, Eigen::Vector3d::UnitX(), -170, true);
  ASSERT_EQ(near.passes.size(), 4U);
  EXPECT_EQ(near.passes[0].kind, sp::PassKind::edge) << "the loop comes within 10 mm of x = -170";
  EXPECT_NEAR(near.passes[1].waypoints.front().position.x(), -120, 1e-9);
  EXPECT_NEAR(near.passes[3].waypoints.front().position.x(), 120, 1e-9);
  const sp::ToolPath far = sp::orderedFromThePlane(path, Eigen::Vector3d::UnitX(), -170, false);
  EXPECT_NEAR(far.passes[0].waypoints.front().position.x(), 120, 1e-9);
  // Each pass starts at the end nearer the one before's last waypoint.
  for (std::size_t i = 2; i < 4; ++i)
    EXPECT_LT((near.passes[i].waypoints.front().position - near.passes[i - 1].waypoints.back().position).norm(), 130) << i;
}

TEST(CellSplit, EachArmsToolIsTurnedSoItsFlangeIsOnItsSide) {
  const sp::ToolPath path = doorPath();
  for (const sp::RobotModel& robot : {irb2400At(-1000, false), irb2400At(1000, true)}) {
    const sp::ToolPath turned = sp::facingTheRobot(path, robot);
    for (const sp::Pass& p : turned.passes) {
      const sp::Waypoint& w = p.waypoints.front();
      const Eigen::Vector3d flange = (Eigen::Translation3d(w.position) * w.orientation * robot.tool.inverse()).translation();
      EXPECT_GT((flange.x() - w.position.x()) * (robot.base.translation().x() - w.position.x()), 0);
      EXPECT_NEAR(w.sprayDirection().z(), -1, 1e-9) << "turned about the spray axis only";
    }
  }
}

TEST(CellSplit, TwoRobotsAtOnePlaceCannotShareAPath) {
  const sp::RobotModel a = irb2400At(-1000, false), b = irb2400At(-1000, true);
  EXPECT_THROW((void)sp::splitForCell(doorPath(), 300, {}, {&a, &b}, {}), sp::Error);
}
