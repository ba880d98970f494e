// Robot programs: every format parsed back by an independent reader (tests/program_readers.hpp)
// gives every pose of the tool path within 1e-6 mm and 1e-6 rad, the gun switched exactly where
// the tool path's spray flags say, approach and retract at the clearance, and a well-formed program.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <numbers>
#include <optional>
#include <set>

#include "support/program_readers.hpp"
#include "spraypath/error.hpp"
#include "spraypath/export.hpp"
#include "spraypath/kinematics.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;
namespace pr = program_readers;

namespace {
// "door", or "door_film": planned with optimise film (a speed per spraying segment).
const sp::PlanResult& planned(const std::string& part, double pitch = 2) {
  static std::map<std::pair<std::string, double>, sp::PlanResult> cache;
  auto it = cache.find({part, pitch});
  if (it == cache.end()) {
    sp::ScannerOptions so;
    so.yaw_deg = 25, so.noise_mm = 0.1, so.x_pitch_mm = so.frame_pitch_mm = pitch;
    const bool film = part.size() > 5 && part.substr(part.size() - 5) == "_film";
    sp::PlanOptions o;
    if (film) o.optimise = sp::FilmOptimisation::film;
    const sp::PointCloud cloud = sp::synthesize(sp::makePart(film ? part.substr(0, part.size() - 5) : part), so).cloud;
    it = cache.emplace(std::make_pair(part, pitch), sp::plan(cloud, o)).first;
  }
  return it->second;
}

// What the program must do, from the tool path alone.
struct Expected {
  char kind;
  Eigen::Isometry3d pose;
  bool gun;
  double speed;
  bool path;  // a waypoint (not home, approach or retract)
};
std::vector<Expected> expected(const sp::ToolPath& path, double default_speed, const sp::ExportOptions& o) {
  auto pose = [](const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = q.toRotationMatrix();
    t.translation() = p;
    return t;
  };
  std::vector<Expected> e;
  const Eigen::Isometry3d home = o.home->isometry();
  e.push_back({'J', home, false, o.travel_speed_mm_s, false});
  // With a travel plane (the clearance stage sets one): from a retract straight up to the plane,
  // across on it above the next approach, down to the approach; the joint moves only to the first
  // point over the plane and back home from it.
  const bool plane = path.travel.has_value();
  const Eigen::Vector3d up = plane ? path.travel->up : Eigen::Vector3d::UnitZ();
  auto onPlane = [&](Eigen::Isometry3d t) {
    const double h = up.dot(t.translation());
    if (h < path.travel->height_mm) t.translation() += (path.travel->height_mm - h) * up;
    return t;
  };
  auto add = [&](char kind, const Eigen::Isometry3d& t) {
    if ((t.translation() - e.back().pose.translation()).norm() > 1e-9) e.push_back({kind, t, false, o.travel_speed_mm_s, false});
  };
  for (std::size_t p = 0; p < path.passes.size(); ++p) {
    const auto& w = path.passes[p].waypoints;
    const Eigen::Isometry3d approach =
        pose(w.front().position - o.clearance_mm * w.front().sprayDirection(), w.front().orientation);
    if (!plane) {
      e.push_back({'J', approach, false, o.travel_speed_mm_s, false});
    } else if (p == 0) {
      const bool below = (onPlane(approach).translation() - approach.translation()).norm() > 1e-9;
      if (below) add('J', onPlane(approach));
      e.push_back({below ? 'L' : 'J', approach, false, o.travel_speed_mm_s, false});
    } else {
      add('L', onPlane(e.back().pose));
      if ((onPlane(approach).translation() - approach.translation()).norm() > 1e-9) add('L', onPlane(approach));
      e.push_back({'L', approach, false, o.travel_speed_mm_s, false});
    }
    for (std::size_t i = 0; i < w.size(); ++i) {
      const double v = i == 0 ? o.travel_speed_mm_s : (w[i - 1].speed_mm_s > 0 ? w[i - 1].speed_mm_s : default_speed);
      e.push_back({'L', pose(w[i].position, w[i].orientation), i > 0 && w[i - 1].spray, v, true});
    }
    e.push_back({'L', pose(w.back().position - o.clearance_mm * w.back().sprayDirection(), w.back().orientation), false,
                 o.travel_speed_mm_s, false});
  }
  if (plane) add('L', onPlane(e.back().pose));
  e.push_back({'J', home, false, o.travel_speed_mm_s, false});
  return e;
}

sp::ExportOptions options(sp::ProgramFormat f) {
  sp::ExportOptions o;
  o.format = f;
  o.work_frame = {1200, -350, 420, 3, -2, 90};
  o.tool_frame = {0, 12, 210, 0, 30, 0};
  o.home = sp::Frame6{0, 400, 900, 180, 0, 0};
  o.clearance_mm = 80;
  o.zone_mm = 3;
  return o;
}

void expectSame(const std::vector<pr::Parsed>& got, const std::vector<Expected>& want, bool speeds, double speed_tol,
                const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  std::size_t switches_got = 0, switches_want = 0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    SCOPED_TRACE(what + " motion " + std::to_string(k));
    EXPECT_EQ(got[k].kind, want[k].kind);
    EXPECT_LE((got[k].pose.translation() - want[k].pose.translation()).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LE(Eigen::AngleAxisd(got[k].pose.linear().transpose() * want[k].pose.linear()).angle(), 1e-6);
    EXPECT_EQ(got[k].gun, want[k].gun);
    if (speeds && want[k].kind == 'L') {
      EXPECT_NEAR(got[k].speed_mm_s, want[k].speed, speed_tol);
    }
    if (k) switches_got += got[k].gun != got[k - 1].gun, switches_want += want[k].gun != want[k - 1].gun;
  }
  EXPECT_EQ(switches_got, switches_want) << what;
}

std::map<std::string, std::string> byName(const sp::ExportResult& r) {
  std::map<std::string, std::string> m;
  for (const auto& f : r.files) m[f.name] = f.text;
  return m;
}
}  // namespace

class EveryFormat : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryFormat, RoundTripsEveryPoseAndGunSwitch) {
  const auto& plan = planned(GetParam());
  if (GetParam() == "door_film") {
    std::set<double> speeds;
    for (const auto& p : plan.path.passes)
      for (const auto& w : p.waypoints)
        if (w.spray) speeds.insert(w.speed_mm_s);
    ASSERT_GT(speeds.size(), 50u);  // the speeds do vary along the passes
  }
  ASSERT_TRUE(plan.path.travel) << "the clearance stage sets the travel plane the moves between passes use";
  for (const auto f : {sp::ProgramFormat::rapid, sp::ProgramFormat::krl, sp::ProgramFormat::urscript, sp::ProgramFormat::fanuc_ls,
                       sp::ProgramFormat::poses_yaml, sp::ProgramFormat::csv}) {
    const std::string what = GetParam() + " " + std::string(sp::toString(f));
    SCOPED_TRACE(what);
    const sp::ExportOptions o = options(f);
    const sp::ExportResult r = sp::exportProgram(plan.path, plan.gun_speed_mm_s, o);
    const auto want = expected(plan.path, plan.gun_speed_mm_s, o);
    const Eigen::Isometry3d work = o.work_frame.isometry();
    std::vector<pr::Parsed> got;
    try {
      switch (f) {
        case sp::ProgramFormat::rapid:
          got = pr::readRapid(r.files.at(0).text);
          break;
        case sp::ProgramFormat::krl:
          got = pr::readKrl(byName(r), "spraypath.src");
          break;
        case sp::ProgramFormat::urscript:
          got = pr::readUr(r.files.at(0).text, work);
          break;
        case sp::ProgramFormat::fanuc_ls:
          got = pr::readFanuc(byName(r), "SPRAYPATH.ls");
          break;
        case sp::ProgramFormat::poses_yaml:
          got = pr::readYaml(r.files.at(0).text, work);
          break;
        case sp::ProgramFormat::csv:
          got = pr::readCsv(r.files.at(0).text, work);
          break;
      }
    } catch (const std::exception& e) {
      FAIL() << what << ": " << e.what();
    }
    if (f == sp::ProgramFormat::poses_yaml) {  // the waypoints only, one array per pass
      std::vector<Expected> path_only;
      for (std::size_t k = 0; k < want.size(); ++k)
        if (want[k].path) {
          path_only.push_back(want[k]);
          if (!want[k - 1].path) path_only.back().speed = 0;  // a pass's first pose: no move of the pass leads there
        }
      expectSame(got, path_only, true, 1e-6, what);
      continue;
    }
    expectSame(got, want, true, f == sp::ProgramFormat::fanuc_ls ? 0.5 : 1e-6, what);
    EXPECT_EQ(r.motions, want.size());
    std::size_t switches = 0;
    for (std::size_t k = 1; k < want.size(); ++k) switches += want[k].gun != want[k - 1].gun;
    EXPECT_EQ(r.gun_switches, switches);
  }
}

// door_film: every spraying segment at its own speed, which each program must carry.
INSTANTIATE_TEST_SUITE_P(Parts, EveryFormat, ::testing::Values("door", "holes", "door_film"));

// Brushes: every program switches to the brush of each spraying stretch where it starts (surface
// passes, edges round the outer rim, edges round holes) and to the travel brush where the gun goes
// off; the brush in effect is read back by each format's reader.
TEST(Export, BrushChangesAtTheRightWaypointsInEveryFormat) {
  const auto& plan = planned("holes");
  std::size_t holes = 0, rims = 0;
  for (const auto& p : plan.path.passes)
    holes += p.kind == sp::PassKind::edge && p.hole, rims += p.kind == sp::PassKind::edge && !p.hole;
  ASSERT_GT(holes, 0u);
  ASSERT_GT(rims, 0u);
  sp::BrushTable table;
  table.brushes = {
      {11, "flat", 200, 300, 250, 0}, {22, "rim", 150, 300, 150, 0}, {33, "hole", 100, 250, 100, 0}, {44, "idle", 0, 50, 0, 0}};
  table.surface = "flat", table.edge = "rim", table.hole_edge = "hole", table.travel = "idle";
  // The spraying stretches in program order, each with its brush: runs of waypoints whose segment sprays.
  std::vector<int> want;
  for (const auto& p : plan.path.passes) {
    const int b = p.kind == sp::PassKind::surface ? 11 : p.hole ? 33 : 22;
    for (std::size_t i = 1; i < p.waypoints.size(); ++i)
      if (p.waypoints[i - 1].spray && (i == 1 || !p.waypoints[i - 2].spray)) want.push_back(b);
  }
  for (const auto f : {sp::ProgramFormat::rapid, sp::ProgramFormat::krl, sp::ProgramFormat::urscript, sp::ProgramFormat::fanuc_ls,
                       sp::ProgramFormat::csv}) {
    SCOPED_TRACE(std::string(sp::toString(f)));
    sp::ExportOptions o = options(f);
    o.brushes = table;
    o.max_targets = 700;  // KRL and FANUC over several modules: the brush carries across
    const sp::ExportResult r = sp::exportProgram(plan.path, plan.gun_speed_mm_s, o);
    const Eigen::Isometry3d work = o.work_frame.isometry();
    std::vector<pr::Parsed> got;
    try {
      got = f == sp::ProgramFormat::rapid      ? pr::readRapid(r.files.at(0).text)
            : f == sp::ProgramFormat::krl      ? pr::readKrl(byName(r), "spraypath.src")
            : f == sp::ProgramFormat::urscript ? pr::readUr(r.files.at(0).text, work)
            : f == sp::ProgramFormat::fanuc_ls ? pr::readFanuc(byName(r), "SPRAYPATH.ls")
                                               : pr::readCsv(r.files.at(0).text, work);
    } catch (const std::exception& e) {
      FAIL() << e.what();
    }
    std::vector<int> runs;
    for (std::size_t k = 1; k < got.size(); ++k) {
      if (got[k].gun) {
        if (!got[k - 1].gun) runs.push_back(got[k].brush);
        EXPECT_EQ(got[k].brush, runs.back()) << "the brush changed inside a spraying stretch, motion " << k;
      } else {
        EXPECT_EQ(got[k].brush, 44) << "a gun-off motion without the travel brush, motion " << k;
      }
    }
    EXPECT_EQ(runs, want);
    if (f != sp::ProgramFormat::csv) {
      EXPECT_EQ(r.brush_switches, 2 * want.size() + 1);  // the first move off home takes the travel brush
    }
  }
  // Without a travel brush the gun-off moves keep the brush before them; the film scale follows the fluid.
  table.travel.clear();
  EXPECT_EQ(table.brushFor(sp::BrushUse::travel), nullptr);
  EXPECT_DOUBLE_EQ(table.flowScale(sp::BrushUse::hole_edge), 0.5);
  EXPECT_DOUBLE_EQ(table.flowScale(sp::BrushUse::edge), 0.75);
  table.hole_edge.clear();
  EXPECT_EQ(table.brushFor(sp::BrushUse::hole_edge)->name, "rim");  // holes fall back to the edge brush
  table.brushes[1].number = 11;
  EXPECT_THROW(table.validate(), sp::Error);  // numbers are unique
}

TEST(Export, LongProgramsAreSplitIntoModules) {
  const auto& plan = planned("holes");
  for (const auto f : {sp::ProgramFormat::krl, sp::ProgramFormat::fanuc_ls}) {
    sp::ExportOptions o = options(f);
    o.max_targets = 150;
    const sp::ExportResult r = sp::exportProgram(plan.path, plan.gun_speed_mm_s, o);
    EXPECT_GT(r.modules, 3u) << sp::toString(f);
    const auto want = expected(plan.path, plan.gun_speed_mm_s, o);
    const auto got =
        f == sp::ProgramFormat::krl ? pr::readKrl(byName(r), "spraypath.src") : pr::readFanuc(byName(r), "SPRAYPATH.ls");
    expectSame(got, want, true, f == sp::ProgramFormat::fanuc_ls ? 0.5 : 1e-6, std::string(sp::toString(f)));
  }
}

TEST(Export, RapidForA1200kPointDoorPlanIsWellFormed) {
  const auto& plan = planned("door", 0.5);
  sp::ExportOptions o = options(sp::ProgramFormat::rapid);
  const sp::ExportResult r = sp::exportProgram(plan.path, plan.gun_speed_mm_s, o);
  std::size_t targets = 0;
  const auto got = pr::readRapid(r.files.at(0).text, &targets);
  EXPECT_EQ(got.size(), expected(plan.path, plan.gun_speed_mm_s, o).size());
  EXPECT_EQ(targets, got.size() - 1);  // home is one target for both home moves
  RecordProperty("rapid_bytes", std::to_string(r.files.at(0).text.size()));
}

TEST(Export, DefaultHomeIsAboveThePathGunDown) {
  const auto& plan = planned("door");
  sp::ExportOptions o;
  const auto m = sp::motionList(plan.path, plan.gun_speed_mm_s, o);
  double top = -1e9;
  for (const auto& p : plan.path.passes)
    for (const auto& w : p.waypoints) top = std::max(top, w.position.z());
  EXPECT_NEAR(m.front().pose.translation().z(), top + o.clearance_mm + 300, 1e-9);
  EXPECT_LE((m.front().pose.linear() * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_EQ(m.back().role, sp::Motion::Role::home);
}

TEST(Export, SpeedOverrideAndZeroZone) {
  const auto& plan = planned("door");
  sp::ExportOptions o = options(sp::ProgramFormat::krl);
  o.speed_mm_s = 450;
  o.zone_mm = 0;
  const sp::ExportResult r = sp::exportProgram(plan.path, plan.gun_speed_mm_s, o);
  for (const auto& p : pr::readKrl(byName(r), "spraypath.src"))
    if (p.gun) {
      EXPECT_NEAR(p.speed_mm_s, 450, 1e-9);
    }
  EXPECT_EQ(r.files[2].text.find("C_DIS"), std::string::npos);  // exact stops everywhere
}

TEST(Export, Frame6RoundTripAndGimbalLock) {
  for (const sp::Frame6 f :
       {sp::Frame6{1, 2, 3, 10, 20, 30}, sp::Frame6{-5, 0, 7, -170, 80, 179}, sp::Frame6{0, 0, 0, 0, 90, 40}}) {
    const Eigen::Isometry3d t = f.isometry();
    const Eigen::Isometry3d back = sp::Frame6::fromIsometry(t).isometry();
    EXPECT_LE((t.matrix() - back.matrix()).norm(), 1e-9);
  }
  EXPECT_NEAR(sp::Frame6::fromIsometry(sp::Frame6{0, 0, 0, 0, 90, 40}.isometry()).ry, 90, 1e-9);
}

TEST(Export, NamesAndErrors) {
  EXPECT_EQ(sp::parseProgramFormat("fanuc-ls"), sp::ProgramFormat::fanuc_ls);
  EXPECT_FALSE(sp::parseProgramFormat("gcode"));
  const auto& plan = planned("door");
  sp::ExportOptions o;
  o.name = "9lives";
  EXPECT_THROW((void)sp::exportProgram(plan.path, 300, o), sp::Error);
  o = {};
  o.format = sp::ProgramFormat::krl;
  o.gun_output = "doGun";  // KRL needs an output number
  EXPECT_THROW((void)sp::exportProgram(plan.path, 300, o), sp::Error);
  o = {};
  o.zone_mm = -1;
  EXPECT_THROW((void)sp::exportProgram(plan.path, 300, o), sp::Error);
  EXPECT_THROW((void)sp::exportProgram(sp::ToolPath{}, 300, sp::ExportOptions{}), sp::Error);
}

namespace {
constexpr double kPi = std::numbers::pi;
sp::RobotModel bundled(const char* file) { return sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / file); }

// The door planned for `robot` (its passes turned about the spray axis as the robot needs) and
// the joint values of every motion of its program.
struct RobotPlan {
  sp::PlanResult plan;
  std::vector<sp::Motion> motions;
  sp::ProgramJoints joints;
};
RobotPlan plannedFor(const sp::RobotModel& robot, const sp::ExportOptions& o) {
  sp::ScannerOptions so;
  so.yaw_deg = 25, so.noise_mm = 0.1, so.x_pitch_mm = so.frame_pitch_mm = 3;
  sp::PlanOptions po;
  po.robot = robot, po.motion = o.motion();
  RobotPlan r{sp::plan(sp::synthesize(sp::makePart("door"), so).cloud, po), {}, {}};
  EXPECT_TRUE(r.plan.robot && r.plan.robot->feasible);
  r.motions = sp::motionList(r.plan.path, r.plan.gun_speed_mm_s, o.motion());
  r.joints = sp::programJoints(r.motions, *r.plan.robot, robot);
  EXPECT_TRUE(r.joints.complete) << r.joints.problem;
  return r;
}

// The tests' own reading of an OPW arm's posture: the wrist centre (from the forward kinematics)
// behind the plane through joint 1's axis, and behind the lower arm's line.
struct Posture {
  bool behind = false, elbow_down = false;
};
Posture posture(const sp::RobotModel& r, const sp::Joints& q) {
  const auto& p = r.arm.opw;
  const Eigen::Isometry3d f = sp::forwardKinematics(r.arm, q);
  const Eigen::Vector3d w = f.translation() - p.c4 * f.linear().col(2);
  const double t1 = p.signs[0] * q[0] - p.offsets[0], t2 = p.signs[1] * q[1] - p.offsets[1];
  const Eigen::Vector3d radial(std::cos(t1), std::sin(t1), 0), shoulder = p.a1 * radial + Eigen::Vector3d(0, 0, p.c1);
  const Eigen::Vector3d ahead = std::cos(t2) * radial - std::sin(t2) * Eigen::Vector3d::UnitZ();  // across the lower arm, forward
  return {w.dot(radial) < 0, (w - shoulder).dot(ahead) < 0};
}

// Of the inverse solutions for the TCP pose `tcp` (robot base), the joint values `decode` makes of
// each (nullopt where the configuration rules it out), within the limits.
std::vector<sp::Joints> decoded(const sp::RobotModel& r, const Eigen::Isometry3d& tcp,
                                const std::function<std::optional<sp::Joints>(const sp::Joints&)>& decode) {
  std::vector<sp::Joints> out;
  for (const auto& s : sp::inverseKinematics(r.arm, tcp * r.tool.inverse()))
    if (const auto q = decode(s.joints); q && r.withinLimits(*q)) out.push_back(*q);
  return out;
}
// The value q + 2πk in [lo, hi), if any.
std::optional<double> turnIn(double q, double lo, double hi) {
  for (int k = -2; k <= 2; ++k)
    if (const double c = q + 2 * kPi * k; c >= lo && c < hi) return c;
  return std::nullopt;
}
double farthest(const sp::Joints& a, const sp::Joints& b) {
  double d = 0;
  for (int i = 0; i < 6; ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}
}  // namespace

// Issue 15, item 5: with the robot given, every target carries the configuration of the joint
// values the feasibility stage checked, so that the controller takes the same branch: decoding
// each target's configuration as the controller does (the tests' own reading of ABB's confdata,
// KUKA's Status and Turn and FANUC's CONFIG) leaves exactly one inverse solution, and it is those
// joint values. URScript's joint moves carry the joint values themselves; CSV lists them.
TEST(Export, EveryTargetCarriesTheConfigurationItWasCheckedIn) {
  const sp::RobotModel irb = bundled("abb_irb2400_10.json");
  sp::ExportOptions o;
  o.robot = irb;
  const RobotPlan rp = plannedFor(irb, o);
  const Eigen::Isometry3d base = irb.base.inverse();  // the programs' work frame: spraypath's base in the robot's
  auto expectOnly = [&](const std::vector<sp::Joints>& got, std::size_t k, const std::string& what) {
    ASSERT_EQ(got.size(), 1u) << what << ": motion " << k << " decodes to " << got.size() << " solutions";
    ASSERT_LT(farthest(got.front(), rp.joints.joints[k]), 1e-6) << what << ": motion " << k;
  };
  for (const auto f : {sp::ProgramFormat::rapid, sp::ProgramFormat::krl, sp::ProgramFormat::fanuc_ls, sp::ProgramFormat::csv}) {
    const std::string what(sp::toString(f));
    o.format = f;
    const sp::ExportResult r = sp::exportProgram(rp.plan.path, rp.plan.gun_speed_mm_s, o);
    ASSERT_TRUE(r.configured);
    std::vector<pr::Parsed> got;
    if (f == sp::ProgramFormat::rapid) got = pr::readRapid(r.files.at(0).text);
    if (f == sp::ProgramFormat::krl) got = pr::readKrl(byName(r), "spraypath.src");
    if (f == sp::ProgramFormat::fanuc_ls) got = pr::readFanuc(byName(r), "SPRAYPATH.ls");
    if (f == sp::ProgramFormat::csv) got = pr::readCsv(r.files.at(0).text, base);
    ASSERT_EQ(got.size(), rp.motions.size()) << what;
    if (f == sp::ProgramFormat::rapid) {
      ASSERT_NE(r.files.at(0).text.find("ConfL\\On;"), std::string::npos);
    }
    for (std::size_t k = 0; k < got.size(); ++k) {
      const pr::Parsed& p = got[k];
      ASSERT_LT((p.pose.translation() - rp.motions[k].pose.translation()).norm(), 1e-4) << what << " " << k;
      const Eigen::Isometry3d tcp = base * p.pose;
      if (f == sp::ProgramFormat::rapid) {  // [cf1, cf4, cf6, cfx]: quadrants, and 4·behind + 2·elbow down + axis 5 < 0
        ASSERT_EQ(p.config.size(), 4u);
        expectOnly(decoded(irb, tcp,
                           [&](sp::Joints q) -> std::optional<sp::Joints> {
                             for (int i : {0, 3, 5}) {
                               const double c = p.config[i == 0 ? 0 : i == 3 ? 1 : 2];
                               const auto t = turnIn(q[i], c * kPi / 2, (c + 1) * kPi / 2);
                               if (!t) return std::nullopt;
                               q[i] = *t;
                             }
                             const Posture a = posture(irb, q);
                             if (p.config[3] != 4 * a.behind + 2 * a.elbow_down + (q[4] < 0)) return std::nullopt;
                             return q;
                           }),
                   k, what);
      } else if (f == sp::ProgramFormat::krl) {  // Status: overhead, A3 past stretched, A5 <= 0; Turn: the signs
        ASSERT_EQ(p.config.size(), 2u);
        const int status = static_cast<int>(p.config[0]), turn = static_cast<int>(p.config[1]);
        expectOnly(decoded(irb, tcp,
                           [&](sp::Joints q) -> std::optional<sp::Joints> {
                             for (int i = 0; i < 6; ++i) {
                               const auto t = (turn >> i & 1) ? turnIn(q[i], -2 * kPi, 0) : turnIn(q[i], 0, 2 * kPi);
                               if (!t) return std::nullopt;
                               q[i] = *t;
                             }
                             const Posture a = posture(irb, q);
                             if (status != (a.behind | !a.elbow_down << 1 | (q[4] <= 0) << 2)) return std::nullopt;
                             return q;
                           }),
                   k, what);
      } else if (f == sp::ProgramFormat::fanuc_ls) {  // 'N|F U|D T|B, t1, t4, t6'
        char wrist = 0, elbow = 0, arm = 0;
        int t1 = 0, t4 = 0, t6 = 0;
        ASSERT_EQ(std::sscanf(p.config_text.c_str(), "%c %c %c, %d, %d, %d", &wrist, &elbow, &arm, &t1, &t4, &t6), 6);
        expectOnly(decoded(irb, tcp,
                           [&](sp::Joints q) -> std::optional<sp::Joints> {
                             q[0] += 2 * kPi * t1, q[3] += 2 * kPi * t4, q[5] += 2 * kPi * t6;  // q in (−π, π] + turns
                             const Posture a = posture(irb, q);
                             if ((wrist == 'F') != (q[4] < 0) || (elbow == 'D') != a.elbow_down || (arm == 'B') != a.behind)
                               return std::nullopt;
                             return q;
                           }),
                   k, what);
      } else {  // the joint values in degrees and the configuration number
        ASSERT_EQ(p.config.size(), 7u);
        sp::Joints q;
        std::copy_n(p.config.begin(), 6, q.begin());
        ASSERT_LT(farthest(q, rp.joints.joints[k]), 1e-6) << what << " " << k;
        ASSERT_EQ(p.config[6], rp.joints.branch[k]);
      }
    }
    // The path motions' joint values are the feasibility stage's (up to whole turns of a joint,
    // a pass going on from where the arm arrives).
    for (std::size_t k = 0; k < rp.motions.size(); ++k)
      if (rp.motions[k].role == sp::Motion::Role::path) {
        const auto& pj = rp.plan.robot->passes[rp.motions[k].pass];
        for (int i = 0; i < 6; ++i)
          ASSERT_LT(std::abs(std::remainder(pj.joints[rp.motions[k].waypoint][i] - rp.joints.joints[k][i], 2 * kPi)), 1e-12);
      }
  }
  // URScript on the UR10e: every joint move carries its joint values, whose forward kinematics is
  // the target, on the configuration checked.
  const sp::RobotModel ur = bundled("ur10e.json");
  sp::ExportOptions u;
  u.robot = ur, u.format = sp::ProgramFormat::urscript;
  const RobotPlan up = plannedFor(ur, u);
  const sp::ExportResult r = sp::exportProgram(up.plan.path, up.plan.gun_speed_mm_s, u);
  const auto got = pr::readUr(r.files.at(0).text, ur.base.inverse(), [&](const std::vector<double>& v) {
    sp::Joints q;
    std::copy_n(v.begin(), 6, q.begin());
    return sp::forwardKinematics(ur.arm, q) * ur.tool;
  });
  ASSERT_EQ(got.size(), up.motions.size());
  std::size_t joint_moves = 0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    ASSERT_LT((got[k].pose.translation() - up.motions[k].pose.translation()).norm(), 1e-4) << k;
    if (got[k].kind != 'J') continue;
    ++joint_moves;
    ASSERT_EQ(got[k].config.size(), 6u);
    sp::Joints q;
    std::copy_n(got[k].config.begin(), 6, q.begin());
    ASSERT_LT(farthest(q, up.joints.joints[k]), 1e-8) << k;
  }
  EXPECT_GE(joint_moves, 2u);
  // A path the robot cannot run with its own orientations is refused, not written.
  sp::RobotModel far = irb;
  far.base.translation() += Eigen::Vector3d(-2000, 0, 0);
  o.robot = far;
  EXPECT_THROW((void)sp::exportProgram(rp.plan.path, rp.plan.gun_speed_mm_s, o), sp::Error);
}

// A cell's interlock (ExportOptions::Interlock) on the door's path: the program counts its blocks
// (home, each pass with the moves into it, the move home) and waits before pass 2 for the other
// robot's count to reach 3, in every language, the count and the wait where the blocks meet.
TEST(Export, TheCellInterlockCountsEachBlockAndWaitsWhereToldInEveryFormat) {
  const auto& plan = planned("door");
  ASSERT_GE(plan.path.passes.size(), 3u);
  for (const auto f : {sp::ProgramFormat::rapid, sp::ProgramFormat::krl, sp::ProgramFormat::urscript, sp::ProgramFormat::fanuc_ls,
                       sp::ProgramFormat::csv, sp::ProgramFormat::poses_yaml}) {
    SCOPED_TRACE(std::string(sp::toString(f)));
    sp::ExportOptions o = options(f);
    const std::vector<sp::Motion> m = sp::motionList(plan.path, plan.gun_speed_mm_s, o);
    sp::ExportOptions::Interlock lock;
    std::size_t wait_at = 0;
    for (std::size_t k = 0; k < m.size(); ++k) {
      const bool ends = k + 1 == m.size() || m[k].role == sp::Motion::Role::home || m[k + 1].pass != m[k].pass ||
                        m[k + 1].role == sp::Motion::Role::home;
      if (ends) lock.block_ends.push_back(k);
      if (k > 0 && m[k].pass == 1 && m[k - 1].pass == 0 && m[k].role != sp::Motion::Role::home) wait_at = k;
    }
    ASSERT_GT(wait_at, 0u);
    lock.waits = {{wait_at, 3}};
    o.interlock = lock;
    const sp::ExportResult r = sp::exportProgram(plan.path, plan.gun_speed_mm_s, o);
    std::string all;
    for (const sp::ProgramFile& file : r.files) all += file.text;
    const std::size_t blocks = lock.block_ends.size();
    const std::string wait = f == sp::ProgramFormat::rapid      ? "WaitUntil GInput(giProgress)>=3;"
                             : f == sp::ProgramFormat::krl      ? "WAIT FOR GI_OTHER>=3"
                             : f == sp::ProgramFormat::urscript ? "while read_input_integer_register(1) < 3:"
                             : f == sp::ProgramFormat::fanuc_ls ? "WAIT GI[2]>=3 ;"
                             : f == sp::ProgramFormat::csv      ? ",3,"
                                                                : "wait_for_other_blocks: 3";
    EXPECT_NE(all.find(wait), std::string::npos);
    auto count = [&](std::size_t n) {
      switch (f) {
        case sp::ProgramFormat::rapid:
          return fmt::format("SetGO goProgress,{};", n);
        case sp::ProgramFormat::krl:
          return fmt::format("GO_PROGRESS={}\n", n);
        case sp::ProgramFormat::urscript:
          return fmt::format("write_output_integer_register(1, {})", n);
        case sp::ProgramFormat::fanuc_ls:
          return fmt::format("GO[2]={} ;", n);
        default:
          return std::string();
      }
    };
    if (count(1).empty()) continue;
    for (std::size_t n = 1; n <= blocks; ++n) EXPECT_NE(all.find(count(n)), std::string::npos) << n;
    if (f == sp::ProgramFormat::rapid || f == sp::ProgramFormat::urscript) {  // one file, in program order
      EXPECT_LT(all.find(count(2)), all.find(wait)) << "pass 1's block is done before the wait for pass 2's";
      EXPECT_LT(all.find(wait), all.find(count(3)));
    }
  }
}
