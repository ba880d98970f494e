// The robot in the loop (issue 15): closed-form inverse kinematics of the IRB 2400, and the
// feasibility stage on a planned door path (about 1,000 waypoints) in front of it, its cycle time
// and its links' clearance, the search for where to put the arm, and the arm following the part
// on a moving belt.
#include <benchmark/benchmark.h>

#include "spraypath/belt_reach.hpp"
#include "spraypath/cycle_time.hpp"
#include "spraypath/feasibility.hpp"
#include "spraypath/link_clearance.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/robot_placement.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
const sp::RobotModel& irb2400() {
  static const sp::RobotModel m = sp::readRobotModel(SPRAYPATH_ROBOTS_DIR "/abb_irb2400_10.json");
  return m;
}
const sp::ToolPath& doorPath() {
  static const sp::ToolPath path = [] {
    sp::ScannerOptions so;
    so.noise_mm = 0.1;
    so.air_outliers = 0.005;
    so.yaw_deg = 11;
    return sp::plan(sp::synthesize(sp::makePart("door"), so).cloud, {}).path;
  }();
  return path;
}
// The door planned with the IRB 2400: the scan, the plan and its options.
struct DoorOnRobot {
  sp::PointCloud cloud;
  sp::PlanOptions options;
  sp::PlanResult plan;
};
const DoorOnRobot& doorOnRobot() {
  static const DoorOnRobot d = [] {
    DoorOnRobot x;
    x.options.robot = irb2400();
    sp::ScannerOptions so;
    so.noise_mm = 0.1, so.air_outliers = 0.005, so.yaw_deg = 11;
    x.cloud = sp::synthesize(sp::makePart("door"), so).cloud;
    x.plan = sp::plan(x.cloud, x.options);
    return x;
  }();
  return d;
}
}  // namespace

static void BM_InverseKinematics(benchmark::State& state) {
  const sp::RobotModel& m = irb2400();
  const Eigen::Isometry3d x = sp::forwardKinematics(m.arm, {0.3, 0.2, -0.4, 0.5, 0.7, -0.2});
  for (auto _ : state) benchmark::DoNotOptimize(sp::inverseKinematics(m.arm, x));
}
BENCHMARK(BM_InverseKinematics);

static void BM_FeasibilityDoorPath(benchmark::State& state) {
  const sp::ToolPath& path = doorPath();
  for (auto _ : state) benchmark::DoNotOptimize(sp::checkFeasibility(path, irb2400()));
  state.counters["waypoints"] = static_cast<double>(path.waypointCount());
}
BENCHMARK(BM_FeasibilityDoorPath)->Unit(benchmark::kMillisecond);

// The cycle time stage as the plan runs it: the program's motions, their joint values (every
// linear gun-off move followed every 25 mm / 5°) and the time profile.
static void BM_CycleTimeDoorProgram(benchmark::State& state) {
  const sp::PlanResult& r = doorOnRobot().plan;
  for (auto _ : state) {
    const auto motions = sp::motionList(r.path, r.gun_speed_mm_s, doorOnRobot().options.motion);
    const sp::ProgramJoints joints = sp::programJoints(motions, *r.robot, irb2400());
    benchmark::DoNotOptimize(sp::cycleTime(motions, joints, irb2400()));
  }
  state.counters["waypoints"] = static_cast<double>(r.path.waypointCount());
  state.counters["cycle_s"] = r.cycle ? r.cycle->total_s : 0;
}
BENCHMARK(BM_CycleTimeDoorProgram)->Unit(benchmark::kMillisecond);

// The link clearance stage on that program: the bundled arm's four capsules along every motion,
// against the door's scan on a 2 mm height map and the belt.
static void BM_LinkClearanceDoorProgram(benchmark::State& state) {
  const DoorOnRobot& d = doorOnRobot();
  const sp::Obstacles obstacles(d.cloud.points, Eigen::Vector3d::UnitZ(), d.plan.clearance.belt, 2);
  const auto motions = sp::motionList(d.plan.path, d.plan.gun_speed_mm_s, d.options.motion);
  sp::LinkClearanceResult l;
  for (auto _ : state)
    benchmark::DoNotOptimize(l = sp::checkLinkClearance(motions, d.plan.program_joints->joints, irb2400(), obstacles));
  state.counters["samples"] = static_cast<double>(l.samples);
  state.counters["evaluations"] = static_cast<double>(l.evaluations);
}
BENCHMARK(BM_LinkClearanceDoorProgram)->Unit(benchmark::kMillisecond);

// Where to put the robot (robot place): the search's 918 candidate bases for the door path, with
// the 880 × 600 mm envelope beside it.
static void BM_PlaceRobotDoor(benchmark::State& state) {
  const std::vector<sp::ToolPath> parts{doorPath(), sp::envelopePath(880, 600, 100, 0, 110)};
  std::size_t tried = 0;
  for (auto _ : state) tried = sp::placeRobot(parts, irb2400()).candidates;
  state.counters["candidates"] = static_cast<double>(tried);
}
BENCHMARK(BM_PlaceRobotDoor)->Unit(benchmark::kMillisecond)->UseRealTime();

// Conveyor tracking with the robot model (belt_reach.hpp): the door path followed on a belt at
// 20 mm/s over a 2.1 m window (the robot's base relative to the part at the sync point), every
// pickup screened, the program settled at the one chosen and its run of pickups followed out.
static void BM_BeltReachDoor(benchmark::State& state) {
  sp::ConveyorOptions c;
  c.sync_distance_mm = 800, c.speed_mm_s = 20, c.window_start_mm = -600, c.window_end_mm = 1500;
  const sp::MotionOptions motion;
  std::size_t tried = 0;
  for (auto _ : state) tried = sp::reachOnTheBelt(doorPath(), 300, motion, irb2400(), c, 0).pickups_tried;
  state.counters["pickups"] = static_cast<double>(tried);
}
BENCHMARK(BM_BeltReachDoor)->Unit(benchmark::kMillisecond)->UseRealTime();
