#include "spraypath/belt_reach.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "spraypath/error.hpp"

namespace spraypath {

namespace {

constexpr double kSettledMm = 0.1;       // arrivals are settled once no target moves more on the belt between rounds
constexpr double kScanSpinStepDeg = 45;  // the scan of pickups tries turns about the spray axis this far apart

Eigen::Vector3d alongBelt(double mm) { return {0, -mm, 0}; }

// Throws Error(usage) where `t` does not have one arrival per motion.
void requireArrivals(const BeltTiming& t, std::size_t motions) {
  if (t.arrival_s.size() != motions)
    throw Error(ErrorKind::usage, fmt::format("belt timing: {} arrivals for {} motions (the timing is another program's)",
                                              t.arrival_s.size(), motions));
}

// The pickups tried: the window's start, then every step up to the latest (at least the start).
std::vector<double> pickupsToTry(double start, double latest, double step) {
  std::vector<double> p{start};
  for (double s = start + step; s <= latest + 1e-9 && p.size() < 10000; s += step) p.push_back(s);
  return p;
}

// The longest run of true in `ok` as [first, last]; {1, 0} where there is none.
std::pair<std::size_t, std::size_t> longestRun(const std::vector<char>& ok) {
  std::pair<std::size_t, std::size_t> best{1, 0};
  for (std::size_t i = 0; i < ok.size();) {
    if (!ok[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < ok.size() && ok[j + 1]) ++j;
    if (best.first > best.second || j - i > best.second - best.first) best = {i, j};
    i = j + 1;
  }
  return best;
}

// The path with the orientations the check chose (what the program runs).
ToolPath turnedAsChecked(const ToolPath& path, const FeasibilityResult& f) {
  ToolPath turned = path;
  for (const PassJoints& pj : f.passes)
    for (std::size_t k = 0; k < pj.orientations.size(); ++k) turned.passes[pj.pass].waypoints[k].orientation = pj.orientations[k];
  makeQuaternionsContinuous(turned);
  return turned;
}

// Why the closest pickup does not serve: its first pass that fails, and its reason.
std::string whyNotAt(const FeasibilityResult& f, double pickup) {
  const auto bad = std::find_if(f.passes.begin(), f.passes.end(), [](const PassJoints& p) { return !p.feasible; });
  if (bad == f.passes.end()) return fmt::format("picked up at {:.0f} mm", pickup);
  return fmt::format("picked up at {:.0f} mm (the closest: {} of {} waypoints reached), pass {} fails: {}", pickup,
                     f.waypoints - f.infeasible_waypoints, f.waypoints, bad->pass + 1, bad->reason);
}

// Every pickup tried with the first guess of the arrivals: which reach every pass, and each one's
// check (the closest one's says why where none does).
struct Scan {
  std::vector<char> reached;
  std::vector<FeasibilityResult> checks;
};
Scan scanPickups(const ToolPath& path, const std::vector<Motion>& m, const RobotModel& robot, const BeltReachOptions& o,
                 BeltTiming t, const std::vector<double>& pickups) {
  Scan s{std::vector<char>(pickups.size(), 0), std::vector<FeasibilityResult>(pickups.size())};
  FeasibilityOptions coarse = o.feasibility;  // turns about the spray axis on a coarser grid: a screen
  coarse.spin_step_deg = std::max(coarse.spin_step_deg, kScanSpinStepDeg);
  const auto n = static_cast<std::ptrdiff_t>(pickups.size());
#pragma omp parallel for schedule(dynamic) firstprivate(t)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    t.pickup_mm = pickups[static_cast<std::size_t>(i)];
    s.checks[static_cast<std::size_t>(i)] = checkFeasibility(pathOnTheBelt(path, m, t), robot, coarse);
    s.reached[static_cast<std::size_t>(i)] = s.checks[static_cast<std::size_t>(i)].feasible ? 1 : 0;
  }
  return s;
}

// The joint values and the arrivals at the pickup, in rounds until they agree: each round checks
// the path where the arrivals put it, then times the program those joint values give.
// `m` is the path's motion list; it ends as the program's (the turned path's).
void settleAtPickup(const ToolPath& path, double speed, const MotionOptions& motion, const RobotModel& robot,
                    const BeltReachOptions& o, std::vector<Motion>& m, BeltReach& r) {
  for (r.rounds = 1; r.rounds <= o.max_rounds; ++r.rounds) {
    r.feasibility = checkFeasibility(pathOnTheBelt(path, m, r.timing), robot, o.feasibility);
    if (!r.feasibility.feasible) {
      r.problem = "the program's own timing moves it out of reach, " + whyNotAt(r.feasibility, r.timing.pickup_mm);
      return;
    }
    r.path = turnedAsChecked(path, r.feasibility);
    m = motionList(r.path, speed, motion);
    const std::vector<Motion> on_belt = motionsOnTheBelt(m, r.timing);
    ProgramJoints j = programJoints(on_belt, r.feasibility, robot);
    if (!j.complete) {
      r.problem = fmt::format("picked up at {:.0f} mm, the moves between the passes fail: {}", r.timing.pickup_mm, j.problem);
      return;
    }
    CycleTimeResult c = cycleTime(on_belt, j, robot, o.cycle);
    const std::vector<double> next = arrivalsOf(c, m.size());
    r.residual_mm = 0;
    for (std::size_t k = 0; k < m.size(); ++k)
      r.residual_mm = std::max(r.residual_mm, r.timing.speed_mm_s * std::abs(next[k] - r.timing.arrival_s[k]));
    r.joints = std::move(j), r.cycle = std::move(c);
    if (r.residual_mm <= kSettledMm || r.rounds == o.max_rounds) return;
    r.timing.arrival_s = next;  // the next round checks where these arrivals put the targets
  }
}

// The run of pickups around the chosen one from which the program (its poses: the orientations
// chosen at the pickup) is reached and ends inside the window.
void runAround(const std::vector<Motion>& m, const RobotModel& robot, const BeltReachOptions& o, const ConveyorOptions& c,
               BeltReach& r) {
  FeasibilityOptions kept = o.feasibility;
  kept.keep_orientations = true;
  r.latest_pickup_mm = c.window_end_mm - r.timing.speed_mm_s * r.timing.arrival_s.back();
  auto serves = [&](double pickup) {
    if (pickup < c.window_start_mm - 1e-9 || pickup > r.latest_pickup_mm + 1e-9) return false;
    BeltTiming t = r.timing;
    t.pickup_mm = pickup;
    return checkFeasibility(pathOnTheBelt(r.path, m, t), robot, kept).feasible;
  };
  r.from_mm = r.to_mm = r.timing.pickup_mm;
  while (r.from_mm - o.pickup_step_mm >= c.window_start_mm - 1e-9 && serves(r.from_mm - o.pickup_step_mm))
    r.from_mm -= o.pickup_step_mm;
  while (serves(r.to_mm + o.pickup_step_mm)) r.to_mm += o.pickup_step_mm;
}

}  // namespace

std::vector<Motion> motionsOnTheBelt(const std::vector<Motion>& motions, const BeltTiming& t) {
  requireArrivals(t, motions.size());
  std::vector<Motion> out = motions;
  for (std::size_t k = 0; k < out.size(); ++k)
    out[k].pose.pretranslate(alongBelt(t.trigger_mm + (out[k].role == Motion::Role::home ? t.pickup_mm : t.conveyorAt(k))));
  for (std::size_t k = 1; k < out.size(); ++k) {  // each linear move in the time it takes on the part
    const double on_part = (motions[k].pose.translation() - motions[k - 1].pose.translation()).norm();
    const double on_belt = (out[k].pose.translation() - out[k - 1].pose.translation()).norm();
    if (out[k].kind == Motion::Kind::linear && on_part > 1e-6) out[k].speed_mm_s *= on_belt / on_part;
  }
  return out;
}

ToolPath pathOnTheBelt(const ToolPath& path, const std::vector<Motion>& motions, const BeltTiming& t) {
  requireArrivals(t, motions.size());
  ToolPath out = path;
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const Motion& m = motions[k];
    if (m.role != Motion::Role::path || m.pass >= out.passes.size() || m.waypoint >= out.passes[m.pass].waypoints.size())
      continue;
    Waypoint& w = out.passes[m.pass].waypoints[m.waypoint];
    const Eigen::Vector3d shift = alongBelt(t.trigger_mm + t.conveyorAt(k));
    w.position += shift, w.surface_point += shift;
  }
  return out;
}

std::vector<double> arrivalsAtSpeeds(const std::vector<Motion>& m) {
  std::vector<double> t(m.size(), 0.0);
  for (std::size_t k = 1; k < m.size(); ++k) {
    const double d = (m[k].pose.translation() - m[k - 1].pose.translation()).norm();
    t[k] = t[k - 1] + (m[k].speed_mm_s > 0 ? d / m[k].speed_mm_s : 0.0);
  }
  return t;
}

std::vector<double> arrivalsOf(const CycleTimeResult& c, std::size_t motions) {
  std::vector<double> t(motions, 0.0);
  std::vector<char> seen(motions, 0);
  double at = 0;
  for (const ProfilePiece& p : c.profile) {
    at += p.time_s;
    if (p.motion < motions) t[p.motion] = at, seen[p.motion] = 1;
  }
  for (std::size_t k = 1; k < motions; ++k)
    if (!seen[k]) t[k] = t[k - 1];  // a motion without a piece (no length, no turn) takes no time
  return t;
}

void BeltReachOptions::validate() const {
  if (!(scan_step_mm > 0) || !std::isfinite(scan_step_mm))
    throw Error(ErrorKind::usage, fmt::format("belt reach: scan_step_mm must be > 0, got {}", scan_step_mm));
  if (!(pickup_step_mm > 0) || !std::isfinite(pickup_step_mm))
    throw Error(ErrorKind::usage, fmt::format("belt reach: pickup_step_mm must be > 0, got {}", pickup_step_mm));
  if (max_rounds < 1) throw Error(ErrorKind::usage, fmt::format("belt reach: max_rounds must be >= 1, got {}", max_rounds));
  feasibility.validate();
  cycle.validate();
}

BeltReach reachOnTheBelt(const ToolPath& path, double speed, const MotionOptions& motion, const RobotModel& robot,
                         const ConveyorOptions& conveyor, double trigger_mm, const BeltReachOptions& o) {
  o.validate();
  conveyor.validate();
  if (!(conveyor.speed_mm_s > 0))
    throw Error(ErrorKind::usage, "conveyor: following the part with the robot model needs the belt speed (speed_mm_s > 0)");
  const Stopwatch clock;
  std::vector<Motion> m = motionList(path, speed, motion);
  BeltReach r;
  r.path = path;
  r.timing = {conveyor.speed_mm_s, trigger_mm, conveyor.window_start_mm, arrivalsAtSpeeds(m)};
  r.latest_pickup_mm = conveyor.window_end_mm - conveyor.speed_mm_s * r.timing.arrival_s.back();
  const std::vector<double> pickups =
      pickupsToTry(conveyor.window_start_mm, std::max(conveyor.window_start_mm, r.latest_pickup_mm), o.scan_step_mm);
  Scan scan = scanPickups(path, m, robot, o, r.timing, pickups);
  r.pickups_tried = pickups.size();
  r.pickups_reached = static_cast<std::size_t>(std::count(scan.reached.begin(), scan.reached.end(), 1));
  const auto [first, last] = longestRun(scan.reached);
  if (first <= last) {
    r.timing.pickup_mm = pickups[(first + last) / 2];
    settleAtPickup(path, speed, motion, robot, o, m, r);
    r.reached = r.problem.empty();
    if (r.reached) {
      runAround(m, robot, o, conveyor, r);
    } else {  // a round after the first failed: nothing of the rounds before is the program's
      r.joints.reset(), r.cycle.reset();
      r.path = path;
    }
  } else {  // none: the one that reached most waypoints says why
    std::size_t best = 0;
    for (std::size_t i = 1; i < pickups.size(); ++i)
      if (scan.checks[i].infeasible_waypoints < scan.checks[best].infeasible_waypoints) best = i;
    r.timing.pickup_mm = pickups[best];
    r.feasibility = std::move(scan.checks[best]);
    r.problem = fmt::format("no pickup in [{:.0f}, {:.0f}] mm reaches the whole program; {}", pickups.front(), pickups.back(),
                            whyNotAt(r.feasibility, pickups[best]));
  }
  r.diagnostics = r.feasibility.diagnostics;
  r.stages.push_back(
      {StageId::belt_reach, clock.ms(), pickups.size(), r.pickups_reached,
       r.reached ? fmt::format("{}: {} of {} pickups reach every pass; picked up at {:.0f} mm, serves from {:.0f} to {:.0f} mm; "
                               "{} round(s), arrivals settled to {:.2f} mm of belt",
                               robot.name, r.pickups_reached, pickups.size(), r.timing.pickup_mm, r.from_mm, r.to_mm, r.rounds,
                               r.residual_mm)
                 : fmt::format("{}: {}", robot.name, r.problem)});
  if (r.cycle) {
    r.stages.insert(r.stages.end(), r.cycle->stages.begin(), r.cycle->stages.end());
    r.diagnostics.insert(r.diagnostics.end(), r.cycle->diagnostics.begin(), r.cycle->diagnostics.end());
  }
  return r;
}

}  // namespace spraypath
