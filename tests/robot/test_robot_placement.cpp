// Where to put the robot (robot_placement.hpp): every bundled arm runs the sample door where its
// file stands it (the KR 6 R700, too short for it, says which parts it serves), and the search
// finds a placement for the 880 × 600 mm envelope for the larger arms, checked again here.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/robot_placement.hpp"
#include "support/test_files.hpp"

namespace sp = spraypath;
namespace fs = std::filesystem;

namespace {
sp::RobotModel bundled(const char* file) { return sp::readRobotModel(fs::path(SPRAYPATH_ROBOTS_DIR) / file); }

// The search as shipped; under the sanitizers (some 10 times slower) a 200 mm grid at two heights,
// 180 candidates instead of 918: the same code, a placement found for each arm all the same.
sp::PlacementSearch search() {
  sp::PlacementSearch s;
  if (spraypath::testing::underSanitizer()) s.across_step_mm = s.along_step_mm = 200, s.heights_mm = {0, 250};
  return s;
}
const char* searchFlags() { return spraypath::testing::underSanitizer() ? " --step 200 --heights 0,250" : ""; }
}  // namespace

TEST(RobotPlacement, EveryBundledArmPlansTheSampleDoorWhereItsFileStandsIt) {
  const auto door = sp::readFile(fs::path(SPRAYPATH_SAMPLES) / "door_scan.ply");
  for (const char* file : {"abb_irb2400_10.json", "fanuc_m20ia.json", "ur10e.json"}) {
    SCOPED_TRACE(file);
    sp::PlanOptions o;
    o.robot = bundled(file);
    const sp::PlanResult r = sp::plan(door.cloud, o);
    ASSERT_TRUE(r.robot.has_value());
    EXPECT_TRUE(r.robot->feasible) << r.verdict_message;
    EXPECT_EQ(r.verdict, sp::Verdict::ok) << r.verdict_message;
    ASSERT_TRUE(r.cycle.has_value());
    EXPECT_GT(r.cycle->total_s, r.cycle->gun_on_s);
  }
  const sp::RobotModel small = bundled("kuka_kr6_r700_sixx.json");
  EXPECT_NE(small.source.find("Serves parts up to 500 x 400 mm"), std::string::npos) << small.source;
  const sp::RobotPlacement none = sp::placeRobot({sp::envelopePath(832, 794, 100, 0, 110)}, small, search());
  EXPECT_FALSE(none.found);
  EXPECT_NE(none.why_not.find("nearest at"), std::string::npos) << none.why_not;
}

TEST(RobotPlacement, TheLargerArmsArePlacedForThe880By600Envelope) {
  const sp::ToolPath envelope = sp::envelopePath(880, 600, 100, 0, 110);
  ASSERT_GT(envelope.waypointCount(), 200u);
  for (const char* file : {"abb_irb2400_10.json", "fanuc_m20ia.json", "ur10e.json"}) {
    SCOPED_TRACE(file);
    sp::RobotModel robot = bundled(file);
    const sp::RobotPlacement p = sp::placeRobot({envelope}, robot, search());
    ASSERT_TRUE(p.found) << p.why_not;
    EXPECT_GT(p.reaching, 0u);
    EXPECT_GE(p.margin_deg, 0);
    // Beside the belt, facing it: the base's x axis points at the belt's centre line.
    const Eigen::Vector3d x = p.base.linear().col(0), t = p.base.translation();
    EXPECT_GE(std::abs(t.x()), 400 - 1e-9);
    EXPECT_NEAR(x.dot(Eigen::Vector3d(-t.x(), 0, 0).normalized()), 1, 1e-9);
    // Checked again, on its own: every waypoint of the envelope in reach at that base.
    robot.base = p.base;
    const sp::FeasibilityResult f = sp::checkFeasibility(envelope, robot);
    EXPECT_TRUE(f.feasible);
    EXPECT_NEAR(f.min_wrist_deg, p.wrist_deg, 1e-9);
  }
  // One side only, when asked.
  sp::PlacementSearch right = search();
  right.side = 1;
  const sp::RobotPlacement r = sp::placeRobot({envelope}, bundled("abb_irb2400_10.json"), right);
  ASSERT_TRUE(r.found);
  EXPECT_GT(r.base.translation().x(), 0);
}

TEST(RobotPlacement, TheCommandWritesTheRobotFileWithThePlacementAndBadOptionsAreRefused) {
  const fs::path dir = spraypath::testing::scratchDir("spraypath_placement", true);
  const fs::path out = dir / "placed.json";
  const std::string cmd =
      fmt::format("{} robot place {} --envelope 880,600,100 --side left -q -o {}{}", SPRAYPATH_CLI,
                  (fs::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json").string(), out.string(), searchFlags());
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const sp::RobotModel placed = sp::readRobotModel(out);
  EXPECT_EQ(placed.name, "ABB IRB 2400/10");
  EXPECT_LT(placed.base.translation().x(), 0);
  sp::RobotModel again = bundled("abb_irb2400_10.json");
  again.base = placed.base;
  EXPECT_TRUE(sp::checkFeasibility(sp::envelopePath(880, 600, 100, 0, 110), again).feasible);
  // Nothing reaches: exit 5 with the nearest candidate's reason.
  const std::string far = fmt::format("{} robot place {} --envelope 3000,3000,100 -q{} 2>/dev/null", SPRAYPATH_CLI,
                                      (fs::path(SPRAYPATH_ROBOTS_DIR) / "kuka_kr6_r700_sixx.json").string(), searchFlags());
  const int status = std::system(far.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 5);
  sp::PlacementSearch bad;
  bad.across_max_mm = 100;
  EXPECT_THROW((void)sp::placeRobot({sp::envelopePath(100, 100, 0, 0, 110)}, bundled("ur10e.json"), bad), sp::Error);
  EXPECT_THROW((void)sp::envelopePath(0, 100, 0, 0, 110), sp::Error);
}
