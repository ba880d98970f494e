// Conveyor tracking: each vendor's tracked program replayed on a moving belt by the test's own
// controller model (the reader of tests/support/program_readers.hpp plus the tracking construct
// parsed here) puts the gun, relative to the moving part, where the plan put it, within 0.1 mm
// and 0.1°; and the start window.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <numbers>
#include <regex>

#include "support/program_readers.hpp"
#include "spraypath/conveyor.hpp"
#include "spraypath/delivery.hpp"
#include "spraypath/error.hpp"
#include "spraypath/export.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/toolpath_io.hpp"

namespace sp = spraypath;
namespace pr = program_readers;

namespace {

constexpr double kTrigger = 1500;  // belt position of the part's first profile, mm

// A door scanned 1.5 m down the belt (its first profile at y = 1500 mm).
sp::PointCloud doorAtTheTrigger() {
  sp::ScannerOptions so;
  so.yaw_deg = 25, so.noise_mm = 0.1, so.x_pitch_mm = so.frame_pitch_mm = 3;
  sp::PointCloud cloud = sp::synthesize(sp::makePart("door"), so).cloud;
  float lo = cloud.points.front().y();
  for (const auto& p : cloud.points) lo = std::min(lo, p.y());
  for (auto& p : cloud.points) p.y() += static_cast<float>(kTrigger) - lo;
  return cloud;
}

// That door planned with defaults.
const sp::PlanResult& door() {
  static const sp::PlanResult r = sp::plan(doorAtTheTrigger(), {});
  return r;
}

sp::ExportOptions tracked(sp::ProgramFormat f, std::optional<Eigen::Isometry3d> conveyor_frame = std::nullopt) {
  sp::ExportOptions o;
  o.format = f;
  o.work_frame = {1200, -350, 420, 3, -2, 90};  // a belt a little off level in the robot base
  o.tool_frame = {0, 12, 210, 0, 30, 0};
  o.home = sp::Frame6{0, 1900, 900, 180, 0, 0};
  sp::ConveyorTracking t;
  t.conveyor.sync_distance_mm = 800;
  t.conveyor.counts_per_mm = 12.5;
  t.conveyor.speed_mm_s = 200;
  t.conveyor.window_start_mm = 100;
  t.conveyor.window_end_mm = 1800;
  t.conveyor.frame = conveyor_frame;
  t.trigger = {4321, kTrigger};
  o.tracking = t;
  return o;
}

// The physics, written out here: the base frame is fixed to the belt and at W while the belt reads
// 0; the belt carries it along d = W·(0, −1, 0).
Eigen::Vector3d travel(const Eigen::Isometry3d& w) { return -(w.linear() * Eigen::Vector3d(0, 1, 0)); }
Eigen::Isometry3d baseFrameAt(const Eigen::Isometry3d& w, double belt_mm) {
  return Eigen::Translation3d(belt_mm * travel(w)) * w;
}
// The controller's conveyor base frame when none is given: at the sync point (W's origin moved D
// along the travel), x along the travel, z = W's z.
Eigen::Isometry3d defaultConveyor(const Eigen::Isometry3d& w, double d_mm) {
  Eigen::Isometry3d c = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d x = travel(w), z = w.linear().col(2);
  c.linear() << x, z.cross(x), z;
  c.translation() = w.translation() + d_mm * x;
  return c;
}

Eigen::Isometry3d pose(const sp::Waypoint& w) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = w.orientation.toRotationMatrix();
  t.translation() = w.position;
  return t;
}

std::map<std::string, std::string> byName(const sp::ExportResult& r) {
  std::map<std::string, std::string> m;
  for (const auto& f : r.files) m[f.name] = f.text;
  return m;
}

Eigen::Isometry3d rapidFrame(const std::string& text, const std::string& wobj, std::string* unit = nullptr) {
  const std::string n = R"(([-+0-9.eE]+))";
  const std::regex re(R"(TASK PERS wobjdata )" + wobj + R"re(:=\[FALSE,(TRUE|FALSE),"(\w*)",\[\[)re" + n + "," + n + "," + n +
                      R"(\],\[)" + n + "," + n + "," + n + "," + n + R"(\]\],\[\[0,0,0\],\[1,0,0,0\]\]\];)");
  std::smatch m;
  pr::require(std::regex_search(text, m, re), "no wobjdata " + wobj);
  if (unit) *unit = m[1] == "FALSE" ? m[2].str() : "";
  return pr::quatPose(pr::num(m[3]), pr::num(m[4]), pr::num(m[5]), pr::num(m[6]), pr::num(m[7]), pr::num(m[8]), pr::num(m[9]));
}

Eigen::Isometry3d krlFrame(const std::string& line) {
  const std::string n = R"(([-+0-9.eE]+))";
  const std::regex re(R"(\{X )" + n + ",Y " + n + ",Z " + n + ",A " + n + ",B " + n + ",C " + n + R"(\})");
  std::smatch m;
  pr::require(std::regex_search(line, m, re), "no frame in " + line);
  return pr::zyx(pr::num(m[1]), pr::num(m[2]), pr::num(m[3]), pr::num(m[4]), pr::num(m[5]), pr::num(m[6]));
}

double urNumber(const std::string& text, const std::string& pattern) {
  std::smatch m;
  const std::regex re(pattern);
  pr::require(std::regex_search(text, m, re), "no " + pattern);
  return pr::num(m[1]);
}

// Replays the program at belt position `belt_mm` (past the pickup): the gun's pose in the robot
// base for every motion, by each controller's rule, from the file's numbers and the controller's
// own set-up (its conveyor base frame C, the encoder's counts per mm, the sync at trigger + D).
std::vector<Eigen::Isometry3d> replay(const sp::ExportOptions& o, const sp::ExportResult& r, const Eigen::Isometry3d& c,
                                      double belt_mm, std::vector<bool>& on_belt) {
  const sp::ConveyorTracking& t = *o.tracking;
  const Eigen::Isometry3d w = o.work_frame.isometry();
  const double s = belt_mm - (t.trigger.belt_mm + t.conveyor.sync_distance_mm);  // conveyor position since the sync
  const Eigen::Isometry3d moving = c * Eigen::Translation3d(s, 0, 0);            // C carried s along its x
  std::vector<Eigen::Isometry3d> out;
  on_belt.clear();
  const std::string text = r.files.front().text;
  switch (o.format) {
    case sp::ProgramFormat::rapid: {
      std::string unit;
      const Eigen::Isometry3d u = rapidFrame(text, "wobjSpray", &unit), home = rapidFrame(text, "wobjHome");
      EXPECT_EQ(unit, "CNV1");
      for (const auto& m : pr::readRapid(text)) {
        on_belt.push_back(m.frame == "wobjSpray");
        out.push_back(on_belt.back() ? moving * u * m.pose : home * m.pose);
      }
      // The part is connected before the first move on it and dropped after the last.
      const auto wait = text.find("WaitWObj wobjSpray\\RelDist:=100.000000;"), drop = text.find("DropWObj wobjSpray;");
      EXPECT_NE(wait, std::string::npos);
      EXPECT_NE(drop, std::string::npos);
      EXPECT_LT(text.find("MoveJ pHome"), wait);
      EXPECT_LT(wait, text.find("    pass1;"));
      EXPECT_GT(drop, text.rfind("    pass"));
      break;
    }
    case sp::ProgramFormat::krl: {
      const auto files = byName(r);
      const std::string& main = files.at("spraypath.src");
      const auto ek = main.find("$BASE=EK(MACHINE_DEF[2].ROOT,MACHINE_DEF[2].MECH_TYPE,");
      EXPECT_NE(ek, std::string::npos);
      EXPECT_LT(main.find("WAIT FOR $IN[1]"), ek);
      const Eigen::Isometry3d u = krlFrame(main.substr(ek, main.find('\n', ek) - ek));
      const Eigen::Isometry3d base = krlFrame(main.substr(main.find("$BASE={"), 200));
      for (const auto& m : pr::readKrl(files, "spraypath.src")) {
        on_belt.push_back(m.frame == "conveyor");
        out.push_back(on_belt.back() ? moving * u * m.pose : base * m.pose);
      }
      break;
    }
    case sp::ProgramFormat::fanuc_ls: {
      const auto files = byName(r);
      EXPECT_NE(files.at("SPRAYPATH.ls").find("  WAIT DI[1]=ON ;"), std::string::npos);
      EXPECT_NE(files.at("SPRAYPATH_1.ls").find("/APPL\n  LINE_TRACK ;\n    LINE_TRACK_SCHEDULE_NUMBER      : 1 ;"),
                std::string::npos);
      for (const auto& m : pr::readFanuc(files, "SPRAYPATH.ls")) {  // UF 0: the nominal tracking frame; UF 1: the work frame
        on_belt.push_back(m.frame == "UF0");
        EXPECT_TRUE(on_belt.back() || m.frame == "UF1");
        out.push_back(on_belt.back() ? moving * m.pose : w * m.pose);
      }
      break;
    }
    case sp::ProgramFormat::urscript: {
      // The controller starts tracking a little after the count it waits for, wherever the part
      // then is: 37 counts late here; the program's shift makes up for it.
      const double cpmm = t.conveyor.counts_per_mm;
      const double sync = urNumber(text, R"(sync_ticks = ([-+0-9.eE]+))");
      const double start = urNumber(text, R"(while get_conveyor_tick_count\(\) < ([-+0-9.eE]+):)") + 37;
      const double per_m = urNumber(text, R"(track_conveyor_linear\(p\[[^\]]*\], ([-+0-9.eE]+)\))");
      const std::regex dir_re(R"(track_conveyor_linear\(p\[([-+0-9.eE]+),([-+0-9.eE]+),([-+0-9.eE]+),0,0,0\])");
      std::smatch dm;
      pr::require(std::regex_search(text, dm, dir_re), "no track_conveyor_linear");
      const Eigen::Vector3d dir(pr::num(dm[1]), pr::num(dm[2]), pr::num(dm[3]));
      EXPECT_NEAR(per_m, cpmm * 1000, 1e-6);
      // The program's shift: p[a * past_m, b * past_m, c * past_m, 0, 0, 0], past_m = (start - sync) / k.
      const double k = urNumber(text, R"(past_m = \(start_ticks - sync_ticks\) / ([-+0-9.eE]+))");
      const std::string c = R"(([-+0-9.eE]+) \* past_m)";
      const std::regex shift_re(R"(shift = p\[)" + c + ", " + c + ", " + c + R"(, 0, 0, 0\])");
      std::smatch sm;
      pr::require(std::regex_search(text, sm, shift_re), "no shift");
      const double now = belt_mm * cpmm;  // the encoder's count at this moment
      EXPECT_GE(now, start);
      const Eigen::Vector3d shift = Eigen::Vector3d(pr::num(sm[1]), pr::num(sm[2]), pr::num(sm[3])) * (start - sync) / k * 1000;
      const Eigen::Vector3d tracked = dir * (now - start) / per_m * 1000;  // what tracking has added since
      EXPECT_LT(text.find("track_conveyor_linear"), text.find("pose_add(shift"));
      EXPECT_GT(text.find("stop_conveyor_tracking()"), text.rfind("pose_add(shift"));
      for (const auto& m : pr::readUr(text, w)) {
        on_belt.push_back(m.frame == "shift");
        out.push_back(on_belt.back() ? Eigen::Translation3d(shift + tracked) * m.pose : w * m.pose);
      }
      break;
    }
    default:
      ADD_FAILURE() << "no tracked replay for this format";
  }
  return out;
}

void expectFollowsThePart(sp::ProgramFormat f, std::optional<Eigen::Isometry3d> conveyor_frame = std::nullopt) {
  const sp::PlanResult& plan = door();
  ASSERT_TRUE(plan.path.safe.value_or(false));
  const sp::ExportOptions o = tracked(f, conveyor_frame);
  const sp::ExportResult r = sp::exportProgram(plan.path, plan.gun_speed_mm_s, o);
  const Eigen::Isometry3d w = o.work_frame.isometry();
  const sp::ConveyorTracking& t = *o.tracking;
  const Eigen::Isometry3d c = conveyor_frame ? *conveyor_frame : defaultConveyor(w, t.conveyor.sync_distance_mm);
  const double pickup = t.trigger.belt_mm + t.conveyor.sync_distance_mm + t.conveyor.window_start_mm;
  std::vector<const sp::Waypoint*> waypoints;
  for (const auto& p : plan.path.passes)
    for (const auto& wp : p.waypoints) waypoints.push_back(&wp);
  for (const double belt : {pickup + 3, pickup + 650.5, pickup + 1690}) {
    SCOPED_TRACE(std::string(sp::toString(f)) + " at belt position " + std::to_string(belt));
    std::vector<bool> on_belt;
    std::vector<Eigen::Isometry3d> gun;
    try {
      gun = replay(o, r, c, belt, on_belt);
    } catch (const std::exception& e) {
      FAIL() << e.what();
    }
    ASSERT_GE(gun.size(), waypoints.size() + 2);
    // Home, first and last, stays put in the robot base; everything else moves with the part.
    EXPECT_FALSE(on_belt.front());
    EXPECT_FALSE(on_belt.back());
    EXPECT_EQ(std::count(on_belt.begin(), on_belt.end(), true), static_cast<long>(gun.size()) - 2);
    const Eigen::Isometry3d home = w * o.home->isometry();
    for (const auto& g : {gun.front(), gun.back()}) EXPECT_LE((g.translation() - home.translation()).norm(), 1e-4);
    // Relative to the part (its scan frame where the belt has carried it), the gun goes through
    // every waypoint of the plan, in order, within 0.1 mm and 0.1°.
    const Eigen::Isometry3d part = baseFrameAt(w, belt);
    std::size_t next = 0;
    double worst_mm = 0, worst_deg = 0;
    for (std::size_t k = 0; k < gun.size() && next < waypoints.size(); ++k) {
      if (!on_belt[k]) continue;
      const Eigen::Isometry3d rel = part.inverse() * gun[k];
      const Eigen::Isometry3d want = pose(*waypoints[next]);
      const double mm = (rel.translation() - want.translation()).norm();
      const double deg = Eigen::AngleAxisd(rel.linear().transpose() * want.linear()).angle() * 180 / std::numbers::pi;
      if (mm < 0.1 && deg < 0.1) ++next, worst_mm = std::max(worst_mm, mm), worst_deg = std::max(worst_deg, deg);
    }
    EXPECT_EQ(next, waypoints.size()) << "waypoints the tracked program passes through, of " << waypoints.size();
    EXPECT_LT(worst_mm, 1e-3);
    EXPECT_LT(worst_deg, 1e-3);
  }
}

}  // namespace

TEST(Conveyor, RapidFollowsThePartOnTheMovingBelt) { expectFollowsThePart(sp::ProgramFormat::rapid); }
TEST(Conveyor, KrlFollowsThePartOnTheMovingBelt) { expectFollowsThePart(sp::ProgramFormat::krl); }
TEST(Conveyor, FanucFollowsThePartOnTheMovingBelt) { expectFollowsThePart(sp::ProgramFormat::fanuc_ls); }
TEST(Conveyor, UrScriptFollowsThePartOnTheMovingBelt) { expectFollowsThePart(sp::ProgramFormat::urscript); }

TEST(Conveyor, AGivenConveyorFrameIsTheOneTheProgramIsRelativeTo) {
  // The controller's conveyor base frame somewhere else along the line, turned about its x (the
  // travel) by 30°: the programs still follow the part.
  const Eigen::Isometry3d w = tracked(sp::ProgramFormat::rapid).work_frame.isometry();
  Eigen::Isometry3d c = defaultConveyor(w, -250);
  c.linear() = c.linear() * Eigen::AngleAxisd(30 * std::numbers::pi / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  c.translation() += Eigen::Vector3d(0, 0, 35) + c.linear().col(1) * 120;
  for (const auto f : {sp::ProgramFormat::rapid, sp::ProgramFormat::krl, sp::ProgramFormat::fanuc_ls}) expectFollowsThePart(f, c);
  // One whose x is not the belt's travel is refused: the controller would carry the part elsewhere.
  c.linear() = c.linear() * Eigen::AngleAxisd(0.5 * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  try {
    (void)sp::exportProgram(door().path, door().gun_speed_mm_s, tracked(sp::ProgramFormat::rapid, c));
    FAIL() << "a conveyor frame off the belt's travel was accepted";
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::usage);
    EXPECT_NE(std::string(e.what()).find("off the belt's travel"), std::string::npos) << e.what();
  }
}

TEST(Conveyor, CsvAndYamlGiveThePosesInThePartsFrame) {
  const sp::PlanResult& plan = door();
  const sp::ExportOptions o = tracked(sp::ProgramFormat::csv);
  const std::string csv = sp::exportProgram(plan.path, plan.gun_speed_mm_s, o).files.front().text;
  const auto lines = pr::linesOf(csv);
  ASSERT_GT(lines.size(), 3u);
  EXPECT_NE(lines.front().find(",frame,trigger_belt_mm"), std::string::npos);
  // The first waypoint of the first pass, y less the trigger's belt position.
  const sp::Waypoint& first = plan.path.passes.front().waypoints.front();
  bool found = false;
  for (const auto& l : lines) {
    if (l.find(",path,0,0,") == std::string::npos) continue;
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    EXPECT_EQ(f[f.size() - 2], "part");
    EXPECT_NEAR(pr::num(f[5]), first.position.x(), 1e-5);
    EXPECT_NEAR(pr::num(f[6]), first.position.y() - kTrigger, 1e-5);
    EXPECT_NEAR(pr::num(f[7]), first.position.z(), 1e-5);
    found = true;
  }
  EXPECT_TRUE(found);
  sp::ExportOptions y = o;
  y.format = sp::ProgramFormat::poses_yaml;
  const std::string yaml = sp::exportProgram(plan.path, plan.gun_speed_mm_s, y).files.front().text;
  EXPECT_NE(yaml.find("frame_id: part\n"), std::string::npos);
  EXPECT_NE(yaml.find("trigger: {frame: 4321, belt_mm: 1500.000000, counts: 18750.000000}"), std::string::npos);
}

TEST(Conveyor, TrackingIsRefusedWithBadOptions) {
  sp::ExportOptions o = tracked(sp::ProgramFormat::rapid);
  auto refused = [&](const sp::ExportOptions& x, const char* what) {
    try {
      x.validate();
      ADD_FAILURE() << "accepted: " << what;
    } catch (const sp::Error& e) {
      EXPECT_EQ(e.kind(), sp::ErrorKind::usage);
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  sp::ExportOptions bad = o;
  bad.tracking->conveyor.counts_per_mm = 0;
  refused(bad, "counts_per_mm must be > 0");
  bad = o;
  bad.tracking->conveyor.window_end_mm = 50;
  refused(bad, "the window must end after it starts");
  bad = o;
  bad.tracking->conveyor.sync_distance_mm = -1;
  refused(bad, "sync_distance_mm must be >= 0");
  bad = o;
  bad.robot = sp::RobotModel{};
  bad.tracking->conveyor.speed_mm_s = 0;
  refused(bad, "give the belt's speed");
}

TEST(Conveyor, StartWindowSaysWhenThePartIsPickedUpAndWhetherItFinishes) {
  sp::ConveyorOptions c;
  c.sync_distance_mm = 800, c.speed_mm_s = 200, c.window_start_mm = 100, c.window_end_mm = 1800;
  const sp::PartTrigger t{10, 1500};
  // 8 s at 200 mm/s: 1600 mm of belt from the pickup at 100 mm, inside the window's 1800 mm.
  sp::StartWindow w = sp::startWindow(c, t, 8);
  EXPECT_DOUBLE_EQ(w.sync_belt_mm, 2300);
  EXPECT_DOUBLE_EQ(w.pickup_belt_mm, 2400);
  EXPECT_DOUBLE_EQ(w.finish_belt_mm, 4000);
  EXPECT_DOUBLE_EQ(w.end_belt_mm, 4100);
  EXPECT_DOUBLE_EQ(w.pickup_s, 4.5);
  EXPECT_DOUBLE_EQ(w.slack_mm, 100);
  EXPECT_TRUE(w.fits);
  w = sp::startWindow(c, t, 8.6);  // 1720 mm of belt: 20 mm past the window's end
  EXPECT_NEAR(w.slack_mm, -20, 1e-9);
  EXPECT_FALSE(w.fits);
  c.speed_mm_s = 0;
  EXPECT_THROW((void)sp::startWindow(c, t, 1), sp::Error);
}

TEST(Conveyor, MotionTimeIsEveryMoveAtItsSpeed) {
  std::vector<sp::Motion> m(3);
  m[1].pose.translation() = Eigen::Vector3d(300, 400, 0), m[1].speed_mm_s = 250;   // 500 mm: 2 s
  m[2].pose.translation() = Eigen::Vector3d(300, 400, 100), m[2].speed_mm_s = 50;  // 100 mm: 2 s
  EXPECT_DOUBLE_EQ(sp::motionTime(m), 4);
}

namespace {

// Issue 36, item 2: the door on the belt with the bundled IRB 2400, whose base is given relative
// to the part when it reaches the sync point; the belt at 20 mm/s, the controller's conveyor base
// frame calibrated somewhere along the line (x along the travel, which is the part's −y as the
// robot sees it).
struct OnTheBelt {
  sp::RobotModel robot;
  sp::PlanOptions plan;
  sp::ExportOptions program;
  sp::PlanResult result;
};
OnTheBelt onTheBelt(double window_start, double window_end) {
  OnTheBelt b;
  b.robot = sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json");
  sp::ConveyorTracking t;
  t.conveyor.sync_distance_mm = 800, t.conveyor.counts_per_mm = 12.5, t.conveyor.speed_mm_s = 20;
  t.conveyor.window_start_mm = window_start, t.conveyor.window_end_mm = window_end;
  Eigen::Isometry3d c = Eigen::Isometry3d::Identity();
  c.linear() << 0, 1, 0, -1, 0, 0, 0, 0, 1;  // x = −y, y = x, z = z of the part's frame
  c.translation() = Eigen::Vector3d(200, 300, -50);
  t.conveyor.frame = b.robot.base.inverse() * c;
  t.trigger = {4321, kTrigger};
  b.program.format = sp::ProgramFormat::rapid;
  b.program.robot = b.robot;
  b.program.tracking = t;
  b.plan.robot = b.robot;
  b.plan.tracking = t;
  b.plan.motion = b.program.motion();
  b.result = sp::plan(doorAtTheTrigger(), b.plan);
  return b;
}

}  // namespace

TEST(Conveyor, WithTheRobotModelEveryTargetIsMetWhereTheBeltHasCarriedThePart) {
  OnTheBelt b = onTheBelt(-600, 700);
  const sp::PlanResult& r = b.result;
  ASSERT_EQ(r.verdict, sp::Verdict::ok) << r.verdict_message;
  ASSERT_TRUE(r.belt && r.belt->reached && r.program_joints && r.program_joints->belt && r.cycle);
  const sp::BeltTiming& t = *r.program_joints->belt;
  EXPECT_LE(r.belt->from_mm, r.belt->pickup_mm);
  EXPECT_GE(r.belt->to_mm, r.belt->pickup_mm);
  EXPECT_GE(r.belt->from_mm, -600);
  EXPECT_LE(r.belt->to_mm, r.belt->latest_pickup_mm);
  EXPECT_NEAR(t.arrival_s.back(), r.cycle->total_s, 0.01);
  // The start window starts at the pickup the check chose, and fits.
  const sp::Delivery d = sp::deliver(b.result, b.plan,
                                     {.source = {"door", 0, "mm"},
                                      .trigger = b.plan.tracking->trigger,
                                      .conveyor = b.plan.tracking->conveyor,
                                      .motion = b.plan.motion});
  ASSERT_TRUE(d.line && d.line->window);
  EXPECT_NEAR(d.line->window->pickup_belt_mm, kTrigger + 800 + r.belt->pickup_mm, 1e-9);
  EXPECT_TRUE(d.line->window->fits);
  // The RAPID program on the controller: a target in wobjSpray is at C·Tx(s)·U·target when the
  // conveyor is at s; at each motion's arrival (s = pickup + speed × arrival) that is where the
  // checked joint values put the gun (forward kinematics, in the robot base), home too.
  const std::optional<sp::ExportResult> program = sp::deliverProgram(r, b.program);
  ASSERT_TRUE(program && program->joints_as_checked) << (program ? program->checked_afresh_because : "no program");
  const std::string text = program->files.front().text;
  EXPECT_NE(text.find(fmt::format("WaitWObj wobjSpray\\RelDist:={:.6f};", r.belt->pickup_mm)), std::string::npos);
  const Eigen::Isometry3d c = *b.program.tracking->conveyor.frame;
  const Eigen::Isometry3d u = rapidFrame(text, "wobjSpray"), home = rapidFrame(text, "wobjHome");
  const std::vector<pr::Parsed> moves = pr::readRapid(text);
  const std::vector<sp::Joints>& q = r.program_joints->joints.joints;
  ASSERT_EQ(moves.size(), q.size());
  double worst_mm = 0, worst_deg = 0;
  for (std::size_t k = 0; k < moves.size(); ++k) {
    const bool tracked = moves[k].frame == "wobjSpray";
    EXPECT_EQ(tracked, k > 0 && k + 1 < moves.size()) << k;
    const double s = t.pickup_mm + t.speed_mm_s * t.arrival_s[k];
    const Eigen::Isometry3d gun = tracked ? c * Eigen::Translation3d(s, 0, 0) * u * moves[k].pose : home * moves[k].pose;
    const Eigen::Isometry3d arm = sp::forwardKinematics(b.robot.arm, q[k]) * b.robot.tool;
    worst_mm = std::max(worst_mm, (gun.translation() - arm.translation()).norm());
    worst_deg = std::max(worst_deg, Eigen::AngleAxisd(gun.linear().transpose() * arm.linear()).angle() * 180 / std::numbers::pi);
  }
  EXPECT_LT(worst_mm, 0.05);
  EXPECT_LT(worst_deg, 0.05);
  // Planned, then exported from its tool path with the same robot: the same program, byte for byte.
  const sp::ToolPathDocument doc = sp::parseToolPath(d.toolpath_json, "door.toolpath.json");
  ASSERT_TRUE(doc.checked_joints && doc.checked_joints->belt);
  sp::ExportOptions again = b.program;
  again.joints = doc.checked_joints;
  const sp::ExportResult e = sp::exportProgram(doc.path, r.gun_speed_mm_s, again);
  EXPECT_TRUE(e.joints_as_checked) << e.checked_afresh_because;
  EXPECT_EQ(e.files.front().text, text);
  // Another trigger is another belt: checked afresh, and said why.
  again.tracking->trigger.belt_mm += 40;
  const sp::ExportResult other = sp::exportProgram(doc.path, r.gun_speed_mm_s, again);
  EXPECT_FALSE(other.joints_as_checked);
  EXPECT_NE(other.checked_afresh_because.find("trigger"), std::string::npos) << other.checked_afresh_because;
}

TEST(Conveyor, WithTheRobotModelAWindowTooShortOrOutOfReachIsRefused) {
  // The whole program would need the part to stay in reach for its cycle: 100 mm of window at
  // 20 mm/s is 5 s.
  OnTheBelt b = onTheBelt(0, 100);
  const sp::PlanResult& r = b.result;
  const sp::Delivery d = sp::deliver(b.result, b.plan,
                                     {.source = {"door", 0, "mm"},
                                      .trigger = b.plan.tracking->trigger,
                                      .conveyor = b.plan.tracking->conveyor,
                                      .motion = b.plan.motion});
  EXPECT_EQ(r.verdict, sp::Verdict::too_long_for_window) << r.verdict_message;
  EXPECT_FALSE(sp::deliverProgram(r, b.program).has_value());
  // A window 3 m down the belt: the part never comes within the arm's reach.
  const OnTheBelt far = onTheBelt(3000, 9000);
  EXPECT_EQ(far.result.verdict, sp::Verdict::unreachable);
  EXPECT_NE(far.result.verdict_message.find("on the moving belt: no pickup in [3000,"), std::string::npos)
      << far.result.verdict_message;
}
