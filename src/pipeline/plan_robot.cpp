// A plan's robot (PlanOptions::robot): feasibility, the moves between the passes, the program's
// cycle time; with conveyor tracking (PlanOptions::tracking) all of them on the moving belt
// (belt_reach.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "plan_steps.hpp"

namespace spraypath::detail {

namespace {

// The feasibility stage's options for the plan: the tool turns about its spray axis only for a
// round spray (an elliptical footprint turned would lay another film).
FeasibilityOptions feasibilityFor(const PlanOptions& o) {
  FeasibilityOptions fo = o.feasibility;
  const bool round = std::abs(o.spray.acrossRadius() - o.spray.alongRadius()) <= 1e-9 * o.spray.acrossRadius();
  if (!round) fo.max_spin_deg = 0;
  return fo;
}

// The arm's links along the program the robot runs (`motions` at `joints`; with tracking, on the
// belt at `belt`'s timing), against the clearance stage's obstacle map: PlanResult::links.
void checkTheLinks(PlanContext& c, const std::vector<Motion>& motions, const ProgramJoints& joints,
                   const std::optional<BeltTiming>& belt) {
  PlanResult& r = c.result;
  LinkClearanceResult links = checkLinkClearance(motions, joints, *c.options.robot, c.clearing->obstacles, belt);
  r.path.stages.insert(r.path.stages.end(), links.stages.begin(), links.stages.end());
  r.links = std::move(links);  // its diagnostics go in once the program is settled (runOnRobot)
}

// With conveyor tracking: the whole program followed on the moving belt at every pickup the window
// allows (belt_reach.hpp); the path takes the orientations checked at the pickup chosen, the
// program its joint values and timing there, and the links are checked along it. The walls the
// arm cannot spray are not left out here: a pass out of reach at every pickup refuses the part
// (unreachable), and so does a link too close (unsafe).
void runOnTheBelt(PlanContext& c, const FeasibilityOptions& fo) {
  PlanResult& r = c.result;
  const PlanOptions& o = c.options;
  BeltReachOptions bo;
  bo.feasibility = fo, bo.cycle = o.cycle;
  BeltReach b =
      reachOnTheBelt(r.path, r.gun_speed_mm_s, o.motion, *o.robot, o.tracking->conveyor, o.tracking->trigger.belt_mm, bo);
  r.path.stages.insert(r.path.stages.end(), b.feasibility.stages.begin(), b.feasibility.stages.end());
  r.path.stages.insert(r.path.stages.end(), b.stages.begin(), b.stages.end());
  r.diagnostics.insert(r.diagnostics.end(), b.diagnostics.begin(), b.diagnostics.end());
  r.belt = PlanResult::OnTheBelt{b.reached,          b.timing.pickup_mm, b.from_mm,         b.to_mm,
                                 b.latest_pickup_mm, b.pickups_tried,    b.pickups_reached, b.problem};
  if (!b.reached) {
    r.diagnostics.push_back({DiagnosticCode::robot_infeasible,
                             fmt::format("{} cannot follow the part on the belt: {}", o.robot->name, b.problem),
                             {{"pickups_tried", static_cast<double>(b.pickups_tried)}}});
    if (b.feasibility.feasible) r.robot_moves_problem = b.problem;  // the passes reached, the moves between them not
    r.robot = std::move(b.feasibility);
    return;
  }
  r.path.passes = std::move(b.path.passes);
  r.cycle = std::move(b.cycle);
  checkTheLinks(c, motionList(r.path, r.gun_speed_mm_s, o.motion), *b.joints, b.timing);
  r.program_joints = CheckedJoints{o.robot->name, robotFingerprint(*o.robot), std::move(*b.joints), std::move(b.timing)};
  r.robot = std::move(b.feasibility);
}

// The pass whose move from the pass before the arm cannot make across the travel plane (the first
// problem of `j`, at a travel or approach move into a pass after the first that does not go by home
// yet), or none.
std::optional<std::size_t> passToTakeByHome(const std::vector<Motion>& m, const ProgramJoints& j, const ToolPath& path) {
  if (!j.problem_motion) return std::nullopt;
  const Motion& at = m[*j.problem_motion];
  const auto first = std::find_if(m.begin(), m.end(), [](const Motion& x) { return x.role == Motion::Role::path; });
  const bool between = at.role == Motion::Role::travel || at.role == Motion::Role::approach;
  if (!between || first == m.end() || at.pass >= path.passes.size() || at.pass == first->pass || path.passes[at.pass].via_home)
    return std::nullopt;
  return at.pass;
}

// The program's joint values; a move between passes the arm cannot make across the travel plane
// goes by home instead (the path marks the pass via_home; the clearance stage checks the new moves).
ProgramJoints programJointsOnTheWayHome(PlanContext& c, const FeasibilityResult& f, std::vector<Motion>& motions) {
  PlanResult& r = c.result;
  const PlanOptions& o = c.options;
  const JointMoveCheck check = jointMoveClearance(c.clearing->obstacles, o.minClearance());
  motions = motionList(r.path, r.gun_speed_mm_s, o.motion);
  ProgramJoints joints = programJoints(motions, f, *o.robot, check);
  std::vector<std::size_t> by_home;
  for (std::optional<std::size_t> p;
       !joints.complete && by_home.size() < r.path.passes.size() && (p = passToTakeByHome(motions, joints, r.path));) {
    r.path.passes[*p].via_home = true, by_home.push_back(*p);
    secureThePath(c);
    motions = motionList(r.path, r.gun_speed_mm_s, o.motion);
    joints = programJoints(motions, f, *o.robot, check);
  }
  if (!by_home.empty()) {
    std::string named;
    for (const std::size_t p : by_home) named += fmt::format("{}{}", named.empty() ? "" : ", ", p + 1);
    r.diagnostics.push_back(
        {DiagnosticCode::robot_travel_by_home,
         fmt::format("{} cannot make the move{} into pass{} {} straight across the travel plane; {} by the home pose",
                     o.robot->name, by_home.size() > 1 ? "s" : "", by_home.size() > 1 ? "es" : "", named,
                     by_home.size() > 1 ? "they go" : "it goes"),
         {{"passes", static_cast<double>(by_home.size())}}});
  }
  return joints;
}

// With every pass feasible: the joint values of the program's moves between the passes (a gun-off
// move run as a joint move has its gun path checked against the scan, as every move is) and the
// program's time on the robot.
void timeTheProgram(PlanContext& c, const FeasibilityResult& f) {
  PlanResult& r = c.result;
  const PlanOptions& o = c.options;
  const Stopwatch clock;
  std::vector<Motion> motions;
  ProgramJoints joints = programJointsOnTheWayHome(c, f, motions);
  if (!joints.complete) {
    r.robot_moves_problem = joints.problem;
    if (joints.problem_motion) c.moves_problem_pass = motions[*joints.problem_motion].pass;
    r.diagnostics.push_back(
        {DiagnosticCode::robot_infeasible,
         fmt::format("the program's moves leave {}'s reach or joint limits: {}", o.robot->name, joints.problem),
         {}});
    return;
  }
  CycleTimeResult ct = cycleTime(motions, joints, *o.robot, o.cycle);
  ct.stages.front().ms = clock.ms();
  r.path.stages.insert(r.path.stages.end(), ct.stages.begin(), ct.stages.end());
  r.diagnostics.insert(r.diagnostics.end(), ct.diagnostics.begin(), ct.diagnostics.end());
  r.cycle = std::move(ct);
  checkTheLinks(c, motions, joints, std::nullopt);
  r.program_joints = CheckedJoints{o.robot->name, robotFingerprint(*o.robot), std::move(joints), std::nullopt};
}

// A wall region to leave out: (part, region), and why the robot cannot spray it.
struct WallOut {
  std::size_t part = 0, region = 0;
  std::string why;
};

// Adds the wall of pass `pass` to `out` with `why`, once (the first why stands); the top (region
// 0) never.
void addWall(std::vector<WallOut>& out, const ToolPath& path, std::size_t pass, std::string why) {
  if (pass >= path.passes.size() || path.passes[pass].region == 0) return;
  const Pass& p = path.passes[pass];
  if (std::none_of(out.begin(), out.end(), [&](const WallOut& w) { return w.part == p.part && w.region == p.region; }))
    out.push_back({p.part, p.region, std::move(why)});
}

// The walls `out` out of the path, each named (region_unreachable) with its area and why.
void leaveOutWalls(PlanContext& c, const std::vector<WallOut>& out) {
  PlanResult& r = c.result;
  for (const WallOut& w : out) {
    const auto left = std::erase_if(r.path.passes, [&](const Pass& p) { return p.part == w.part && p.region == w.region; });
    for (PartSummary& s : r.parts)
      if (s.number == w.part && s.region == w.region) {
        s.unreachable_by_robot = true, s.passes = 0;
        r.unpainted_area_mm2 += s.area_mm2;
        r.diagnostics.push_back(
            {DiagnosticCode::region_unreachable,
             fmt::format("part {}: wall {} ({:.0f} mm², facing {:.2f}, {:.2f}, {:.2f}): {}; its {} pass(es) are left out and "
                         "it stays unpainted (a robot base that reaches that side would paint it)",
                         w.part, w.region, s.area_mm2, s.direction.x(), s.direction.y(), s.direction.z(), w.why, left),
             {{"area_mm2", s.area_mm2}, {"region", static_cast<double>(w.region)}, {"passes", static_cast<double>(left)}},
             w.part});
      }
  }
}

// The wall regions with a pass the robot cannot run (`f`): their passes out of the path; whether
// there was any. A part's top is never left out: it is the plan (robot_infeasible then refuses it).
bool leaveOutUnreachableWalls(PlanContext& c, const FeasibilityResult& f) {
  std::vector<WallOut> out;
  for (const PassJoints& pj : f.passes)
    if (!pj.feasible) addWall(out, c.result.path, pj.pass, fmt::format("{} cannot spray it", c.options.robot->name));
  leaveOutWalls(c, out);
  return !out.empty();
}

// The wall regions the program cannot run: the one whose move (its own, or the travel into it)
// leaves the arm's reach or joint limits, else those on whose moves an arm link comes too close
// (the first unsafe motion of each says why); none where the program runs. The top is never among
// them (the plan is then refused: moves_unreachable, or unsafe by the links).
std::vector<WallOut> wallsTheProgramCannotRun(const PlanContext& c) {
  const PlanResult& r = c.result;
  const std::string& robot = c.options.robot->name;
  std::vector<WallOut> out;
  if (!r.robot_moves_problem.empty() && c.moves_problem_pass) {
    addWall(out, r.path, *c.moves_problem_pass,
            fmt::format("{} cannot make the moves to spray it ({})", robot, r.robot_moves_problem));
    return out;
  }
  if (!r.links || r.links->safe) return out;
  for (const LinkSpot& s : r.links->unsafe_spots)
    addWall(out, r.path, s.pass,
            fmt::format("{}'s {} would come {:.1f} mm from the part or the belt spraying it (at least {:.1f})", robot, s.link,
                        s.clearance_mm, r.links->required_mm));
  return out;
}

// Feasibility with the walls the arm cannot reach left out (the rest checked again, from the
// clearance stage on: the moves between the passes left change), then, where every pass runs,
// the orientations it chose (turned about the spray axis) into the path, and the program's
// joint values, time and links.
void runTheProgram(PlanContext& c, const FeasibilityOptions& fo) {
  PlanResult& r = c.result;
  FeasibilityResult f = checkFeasibility(r.path, *c.options.robot, fo);
  while (!f.feasible && leaveOutUnreachableWalls(c, f)) {
    secureThePath(c);
    f = checkFeasibility(r.path, *c.options.robot, fo);
  }
  if (f.feasible) {
    for (const PassJoints& pj : f.passes)
      for (std::size_t k = 0; k < pj.orientations.size(); ++k)
        r.path.passes[pj.pass].waypoints[k].orientation = pj.orientations[k];
    makeQuaternionsContinuous(r.path);
  }
  r.path.stages.insert(r.path.stages.end(), f.stages.begin(), f.stages.end());
  r.diagnostics.insert(r.diagnostics.end(), f.diagnostics.begin(), f.diagnostics.end());
  if (f.feasible) timeTheProgram(c, f);
  r.robot = std::move(f);
}

}  // namespace

// The program on the robot; a wall whose moves it cannot run or on whose moves a link comes too
// close is left out too, and the rest planned again from the clearance stage on (what the try
// before said goes: the stage table keeps its rows). The verdict is the last try's.
void runOnRobot(PlanContext& c) {
  PlanResult& r = c.result;
  const PlanOptions& o = c.options;
  if (o.tracking) {
    runOnTheBelt(c, feasibilityFor(o));
  } else {
    for (std::size_t said = r.diagnostics.size();; said = r.diagnostics.size()) {
      r.links.reset(), r.cycle.reset(), r.program_joints.reset(), r.robot_moves_problem.clear(), c.moves_problem_pass.reset();
      runTheProgram(c, feasibilityFor(o));
      const std::vector<WallOut> out = wallsTheProgramCannotRun(c);
      if (out.empty()) break;
      // What this try said goes but for the walls it left out (they stay out); then the walls it
      // cannot run go too, and the rest is checked again.
      r.diagnostics.erase(std::remove_if(r.diagnostics.begin() + static_cast<std::ptrdiff_t>(said), r.diagnostics.end(),
                                         [](const Diagnostic& d) { return d.code != DiagnosticCode::region_unreachable; }),
                          r.diagnostics.end());
      leaveOutWalls(c, out);
      secureThePath(c);
    }
  }
  if (r.links) r.diagnostics.insert(r.diagnostics.end(), r.links->diagnostics.begin(), r.links->diagnostics.end());
}

}  // namespace spraypath::detail
