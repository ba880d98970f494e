// One verdict, one delivery: a plan says whether it may be run (unsafe before unreachable before a
// start window too short), the tool path document carries the verdict and reads it back, and a
// program is made only for a usable plan.
#include <gtest/gtest.h>

#include <filesystem>

#include "spraypath/delivery.hpp"
#include "spraypath/error.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
sp::PointCloud door() {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.air_outliers = 0.005;
  return sp::synthesize(sp::makePart("door"), so).cloud;
}

sp::ConveyorOptions belt(double window_mm) {
  sp::ConveyorOptions c;
  c.speed_mm_s = 100;
  c.sync_distance_mm = 500;
  c.window_start_mm = 0, c.window_end_mm = window_mm;
  return c;
}

// The part's program runs for some seconds; the belt moves 100 mm/s.
double programSeconds(const sp::PlanResult& r, const sp::MotionOptions& m) {
  return sp::motionTime(sp::motionList(r.path, r.gun_speed_mm_s, m));
}
}  // namespace

TEST(Delivery, AnOkPlanIsUsableAndGetsItsProgram) {
  const sp::PlanOptions o;
  sp::PlanResult r = sp::plan(door(), o);
  EXPECT_EQ(r.verdict, sp::Verdict::ok);
  EXPECT_TRUE(r.usable());
  EXPECT_TRUE(r.verdict_message.empty());
  const sp::Delivery d = sp::deliver(r, o, {});
  EXPECT_FALSE(d.line.has_value()) << "no trigger: not on a line";
  const sp::ToolPathDocument back = sp::parseToolPath(d.toolpath_json, "door");
  EXPECT_EQ(back.verdict, sp::Verdict::ok);
  const auto program = sp::deliverProgram(r, {});
  ASSERT_TRUE(program.has_value());
  EXPECT_FALSE(program->files.empty());
}

TEST(Delivery, AnUnsafePathIsRefusedWithItsReasonAndReadsBackSo) {
  sp::PlanOptions o;
  o.min_clearance_mm = 200;  // more than the standoff: every waypoint is cut, no move keeps it
  o.clearance.max_backoff_mm = 0, o.clearance.max_tilt_deg = 0;
  sp::PlanResult r = sp::plan(door(), o);
  ASSERT_EQ(r.verdict, sp::Verdict::unsafe);
  EXPECT_FALSE(r.usable());
  EXPECT_NE(r.verdict_message.find("unsafe path"), std::string::npos) << r.verdict_message;
  EXPECT_FALSE(sp::deliverProgram(r, {}).has_value()) << "no program for an unsafe path";
  const sp::ToolPathDocument back = sp::parseToolPath(sp::deliver(r, o, {}).toolpath_json, "door");
  EXPECT_EQ(back.verdict, sp::Verdict::unsafe);
  EXPECT_EQ(back.verdict_message, r.verdict_message);
  // On a line its trigger is written, no window (there is no program to time), and it stays unsafe.
  const sp::PartOnLine line = sp::placeOnLine(r, {0, 100}, belt(10), o.motion);
  EXPECT_FALSE(line.window.has_value());
  EXPECT_EQ(r.verdict, sp::Verdict::unsafe);
}

TEST(Delivery, ARobotThatCannotReachThePathMakesItUnreachable) {
  sp::PlanOptions o;
  o.robot = sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "kuka_kr6_r700_sixx.json");
  sp::PlanResult r = sp::plan(door(), o);  // the KR 6 R700 reaches none of the door at its base
  ASSERT_TRUE(r.robot.has_value());
  ASSERT_FALSE(r.robot->feasible);
  EXPECT_EQ(r.verdict, sp::Verdict::unreachable);
  EXPECT_NE(r.verdict_message.find(o.robot->name), std::string::npos) << r.verdict_message;
  EXPECT_FALSE(sp::deliverProgram(r, {}).has_value());
}

TEST(Delivery, AProgramLongerThanTheWindowIsRefusedOnTheLine) {
  const sp::PlanOptions o;
  sp::PlanResult r = sp::plan(door(), o);
  const double program_s = programSeconds(r, o.motion);
  ASSERT_GT(program_s, 1);
  // A window the belt crosses in twice the program's time: it fits, the verdict stays ok.
  sp::PlanResult fits = r;
  const sp::Delivery d = sp::deliver(fits, o, {.trigger = sp::PartTrigger{7, 100}, .conveyor = belt(2 * 100 * program_s)});
  ASSERT_TRUE(d.line && d.line->window);
  EXPECT_TRUE(d.line->window->fits);
  EXPECT_EQ(fits.verdict, sp::Verdict::ok);
  EXPECT_NEAR(d.line->window->program_s, program_s, 1e-9) << "the path's moves at their speeds (no robot)";
  EXPECT_EQ(d.line->program_time_from, "path at its speeds");
  // Half the program's time: it cannot finish, and the document says so.
  sp::PlanResult short_window = r;
  const sp::Delivery e = sp::deliver(short_window, o, {.trigger = sp::PartTrigger{7, 100}, .conveyor = belt(50 * program_s)});
  EXPECT_EQ(short_window.verdict, sp::Verdict::too_long_for_window);
  EXPECT_NE(short_window.verdict_message.find("part_too_long_for_window"), std::string::npos);
  EXPECT_FALSE(sp::deliverProgram(short_window, {}).has_value());
  EXPECT_EQ(sp::parseToolPath(e.toolpath_json, "door").verdict, sp::Verdict::too_long_for_window);
}

TEST(Delivery, OnlyAnOkVerdictPassesTheGate) {
  sp::PlanResult r = sp::plan(door(), {});
  for (const sp::Verdict v :
       {sp::Verdict::unsafe, sp::Verdict::unreachable, sp::Verdict::moves_unreachable, sp::Verdict::too_long_for_window}) {
    EXPECT_FALSE(sp::gatedProgram(r.path, r.gun_speed_mm_s, v, {}).has_value()) << sp::toString(v);
    ASSERT_TRUE(sp::parseVerdict(sp::toString(v)).has_value());
    EXPECT_EQ(*sp::parseVerdict(sp::toString(v)), v);
  }
  EXPECT_TRUE(sp::gatedProgram(r.path, r.gun_speed_mm_s, sp::Verdict::ok, {}).has_value());
  EXPECT_FALSE(sp::parseVerdict("maybe").has_value());
}

TEST(Delivery, AFileWithoutAVerdictIsUnsafeWhereItsPathIs) {
  const std::string old = R"({"schema": "spraypath.toolpath/1", "safe": false, "passes": []})";
  const sp::ToolPathDocument d = sp::parseToolPath(old, "old");
  EXPECT_EQ(d.verdict, sp::Verdict::unsafe);
  EXPECT_EQ(sp::parseToolPath(R"({"schema": "spraypath.toolpath/1", "passes": []})", "old").verdict, sp::Verdict::ok);
  EXPECT_THROW((void)sp::parseToolPath(R"({"schema": "spraypath.toolpath/1", "passes": [], "verdict": {"status": "meh"}})", "x"),
               sp::Error);
}
