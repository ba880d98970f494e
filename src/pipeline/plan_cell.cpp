// A plan's two-robot cell (PlanOptions::cell): the path split between the robots (cell_split.hpp),
// each side checked, run and timed on its robot as a plan with one robot is (plan_robot.cpp), both
// ways round, and the pair of orders whose shared zone (cell_zones.hpp) gives the shortest cycle.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <limits>

#include "plan_steps.hpp"

namespace spraypath::detail {

namespace {

// One side of the path run on its robot: what a plan with that robot alone made of it.
struct SideRun {
  PlanResult result;
  std::vector<Motion> motions;  // the program's (what the joint values are for)
  Eigen::Isometry3d home;       // its home pose
};

// `side` run on `robot`: a plan context of its own over the path's obstacles, from the clearance
// stage (the side's own moves) through the robot to the verdict.
SideRun runSide(const PlanContext& c, const CellRobot& robot, ToolPath side) {
  PlanOptions o = c.options;
  o.cell.reset(), o.robot = robot.robot;
  side = facingTheRobot(std::move(side), robot.robot);
  if (!c.options.motion.home) o.motion.home = homeFacingTheRobot(side, c.result.gun_speed_mm_s, o.motion, robot.robot);
  PlanContext sub{.input = c.input, .options = o, .cache = c.cache};
  sub.clearing = c.clearing;
  sub.result.path = std::move(side);
  sub.result.path.stages.clear();
  sub.result.parts = c.result.parts;
  sub.result.gun_speed_mm_s = c.result.gun_speed_mm_s;
  secureThePath(sub);
  runOnRobot(sub);
  judge(sub);
  SideRun run{std::move(sub.result), {}, *o.motion.home};
  if (run.result.program_joints) run.motions = motionList(run.result.path, run.result.gun_speed_mm_s, o.motion);
  return run;
}

// The shared zone of two sides that both run; nullopt where one does not.
std::optional<CellZonesResult> zonesOf(const Cell& cell, const std::array<const SideRun*, 2>& s) {
  for (const SideRun* x : s)
    if (!x->result.usable() || !x->result.program_joints || !x->result.cycle) return std::nullopt;
  CellZonesOptions zo;
  zo.clearance_mm = cell.clearance_mm;
  std::array<CellProgram, 2> programs;
  for (std::size_t i = 0; i < 2; ++i)
    programs[i] = {&cell.robots[i].robot, &s[i]->motions, &s[i]->result.program_joints->joints, &*s[i]->result.cycle};
  return shareTheZone(programs, zo);
}

// The chosen run of robot i into the cell's plan and the plan's stage table and diagnostics (each
// named by the robot).
void keepSide(PlanContext& c, std::size_t i, SideRun& run, const char* order) {
  PlanResult& r = c.result;
  const std::string& name = c.options.cell->robots[i].name;
  for (StageReport s : run.result.path.stages) s.note = name + ": " + s.note, r.path.stages.push_back(std::move(s));
  for (Diagnostic d : run.result.diagnostics) d.message = name + ": " + d.message, r.diagnostics.push_back(std::move(d));
  for (std::size_t p = 0; p < r.parts.size() && p < run.result.parts.size(); ++p)
    r.parts[p].unreachable_by_robot = r.parts[p].unreachable_by_robot || run.result.parts[p].unreachable_by_robot;
  r.unpainted_area_mm2 += run.result.unpainted_area_mm2;
  PlanResult::CellRobotPlan& plan = r.cell->robots[i];
  plan.name = name, plan.order = order, plan.home = run.home;
  plan.verdict = run.result.verdict;
  plan.verdict_message = run.result.verdict_message;
  plan.robot = std::move(run.result.robot), plan.cycle = std::move(run.result.cycle);
  plan.program_joints = std::move(run.result.program_joints), plan.links = std::move(run.result.links);
  plan.path = std::move(run.result.path);
  plan.path.stages.clear();
}

// Both robots' passes into the plan's path (for the coverage and the film), and its verdict.
void joinTheSides(PlanContext& c) {
  PlanResult& r = c.result;
  PlanResult::CellPlan& cell = *r.cell;
  r.path.passes.clear();
  bool safe = true;
  for (const PlanResult::CellRobotPlan& side : cell.robots) {
    r.path.passes.insert(r.path.passes.end(), side.path.passes.begin(), side.path.passes.end());
    safe = safe && side.path.safe.value_or(true);
    if (cell.verdict == Verdict::ok && side.verdict != Verdict::ok)
      cell.verdict = side.verdict, cell.verdict_message = fmt::format("{}: {}", side.name, side.verdict_message);
  }
  r.path.safe = safe;
}

// The ways each side is run: as split, backwards, nearest the plane first, farthest first.
constexpr std::size_t kOrders = 4;
constexpr std::array<const char*, kOrders> kOrderNames{"as split", "backwards", "by the plane first", "by the plane last"};

ToolPath inOrder(const CellSplit& split, std::size_t side, std::size_t order) {
  const ToolPath& p = split.paths[side];
  if (order == 1) return reversed(p);
  if (order >= 2) return orderedFromThePlane(p, split.axis, split.split_mm, order == 2);
  return p;
}

// The pair of orders whose cell cycle is shortest (the first where cycles tie, as split first);
// zones: its shared zone, none where no pair runs.
std::pair<std::size_t, std::size_t> bestOrders(const Cell& cell, const std::array<std::array<SideRun, kOrders>, 2>& runs,
                                               std::optional<CellZonesResult>& zones) {
  std::pair<std::size_t, std::size_t> best{0, 0};
  double shortest = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < kOrders; ++a)
    for (std::size_t b = 0; b < kOrders; ++b) {
      std::optional<CellZonesResult> z = zonesOf(cell, {&runs[0][a], &runs[1][b]});
      if (z && z->cycle_s < shortest - 1e-9) shortest = z->cycle_s, best = {a, b}, zones = std::move(z);
    }
  return best;
}

}  // namespace

void runOnCell(PlanContext& c) {
  PlanResult& r = c.result;
  const Cell& cell = *c.options.cell;
  r.cell = PlanResult::CellPlan{};
  r.cell->name = cell.name;
  FeasibilityOptions fo = c.options.feasibility;
  CellSplit split = splitForCell(r.path, r.gun_speed_mm_s, c.options.motion, {&cell.robots[0].robot, &cell.robots[1].robot}, fo);
  r.path.stages.insert(r.path.stages.end(), split.stages.begin(), split.stages.end());
  r.cell->axis = split.axis, r.cell->split_mm = split.split_mm, r.cell->loop_split_mm = split.loop_split_mm,
  r.cell->cut_passes = split.cut_passes;
  if (!split.reached) {
    r.cell->verdict = Verdict::unreachable;
    r.cell->verdict_message = fmt::format("the cell cannot share the part between its robots: {}", split.problem);
    r.diagnostics.push_back({DiagnosticCode::robot_infeasible, r.cell->verdict_message, {}});
    return;
  }
  std::array<std::array<SideRun, kOrders>, 2> runs;
  for (std::size_t i = 0; i < 2; ++i)
    for (std::size_t order = 0; order < kOrders; ++order) runs[i][order] = runSide(c, cell.robots[i], inOrder(split, i, order));
  std::optional<CellZonesResult> zones;
  const auto [a, b] = bestOrders(cell, runs, zones);
  keepSide(c, 0, runs[0][a], kOrderNames[a]);
  keepSide(c, 1, runs[1][b], kOrderNames[b]);
  if (zones) r.path.stages.insert(r.path.stages.end(), zones->stages.begin(), zones->stages.end());
  r.cell->zones = std::move(zones);
  joinTheSides(c);
}

}  // namespace spraypath::detail
