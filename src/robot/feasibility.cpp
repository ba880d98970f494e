#include "spraypath/feasibility.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "spraypath/error.hpp"

namespace spraypath {

namespace {

constexpr double kPi = std::numbers::pi, kDeg = kPi / 180;

// The model's wrist bend from straight (joints 4 and 6 aligned), rad, [0, π/2].
double wristBend(const ArmKinematics& arm, const Joints& q) {
  const double t5 = arm.kind == KinematicsKind::opw ? arm.opw.signs[4] * q[4] - arm.opw.offsets[4] : q[4];
  return std::asin(std::min(1.0, std::abs(std::sin(t5))));
}

// The elbow's bend from stretched (the wrist centre on the line of the lower arm: the elbow
// singularity), rad, [0, π/2].
double elbowBend(const ArmKinematics& arm, const Joints& q) {
  const double e =
      arm.kind == KinematicsKind::opw ? arm.opw.signs[2] * q[2] - arm.opw.offsets[2] + std::atan2(arm.opw.a2, arm.opw.c3) : q[2];
  return std::asin(std::min(1.0, std::abs(std::sin(e))));
}

// How a solution fails at a waypoint: a joint outside its limits, a joint swinging too far from
// the waypoint before, the wrist too near straight, or the elbow too near stretched.
struct Misfit {
  enum Kind { none, limit, swing, wrist, elbow } kind = none;
  int joint = 0;
};

// The joint values of solution `s` (each the turn nearest the previous waypoint's; at the first,
// nearest `start`, else mid-range) into q, and whether they fit the limits, the step (`reach`
// times the options' largest: waypoints far apart may turn a joint further) and the wrist margin.
Misfit placeJoints(const RobotModel& robot, const IkSolution& s, const Joints* prev, const FeasibilityOptions& o, Joints& q,
                   const Joints* start = nullptr, double reach = 1) {
  for (int i = 0; i < 6; ++i) {
    const JointLimits& l = robot.joints[i];
    q[i] = robot.turnNear(i, s.joints[i], prev ? (*prev)[i] : start ? (*start)[i] : 0.5 * (l.min_rad + l.max_rad));
    if (std::isnan(q[i])) return {Misfit::limit, i};
    if (prev && std::abs(q[i] - (*prev)[i]) > reach * o.max_joint_step_deg * kDeg) return {Misfit::swing, i};
  }
  if (wristBend(robot.arm, q) < o.min_wrist_deg * kDeg) return {Misfit::wrist, 4};
  if (elbowBend(robot.arm, q) < o.min_elbow_deg * kDeg) return {Misfit::elbow, 2};
  return {};
}

// Per waypoint of `pass`, how many times max_joint_step_deg its joints may turn from the waypoint
// before: 1 per 25 mm of TCP travel, at least 1 (a swing through a singularity turns a joint far
// over a short move; a gun-off move across a gap 600 mm wide may turn the base 40° as it should).
std::vector<double> stepReach(const Pass& pass) {
  std::vector<double> r(pass.waypoints.size(), 1.0);
  for (std::size_t k = 1; k < r.size(); ++k)
    r[k] = std::max(1.0, (pass.waypoints[k].position - pass.waypoints[k - 1].position).norm() / 25);
  return r;
}

// The solution on `branch` among a waypoint's, or none.
const IkSolution* onBranch(const std::vector<IkSolution>& sols, std::uint8_t branch) {
  for (const IkSolution& c : sols)
    if (c.branch == branch) return &c;
  return nullptr;
}

// The tool's orientation at every waypoint of the pass when it turns about its spray axis so
// that its x axis stays as near as it can to the first waypoint's turned by `spin` (rad): the
// gun does not wind up about its own axis round a loop. Where the spray axis is (nearly) along
// that direction the waypoint's own x axis, turned by `spin`, stands in.
std::vector<Eigen::Quaterniond> heldOrientations(const Pass& pass, double spin, const Eigen::Vector3d* from = nullptr) {
  std::vector<Eigen::Quaterniond> out(pass.waypoints.size());
  if (pass.waypoints.empty()) return out;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Matrix3d first = pass.waypoints.front().orientation.normalized().toRotationMatrix();
  if (from) {  // the first waypoint's frame turned about its spray axis to put x nearest `from`
    const Eigen::Vector3d z = first.col(2);
    if (Eigen::Vector3d x = *from - from->dot(z) * z; x.norm() > 0.1) {
      first.col(0) = x.normalized(), first.col(1) = z.cross(first.col(0));
    }
  }
  const Eigen::Vector3d ref = first * turn.col(0);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const Eigen::Matrix3d r = pass.waypoints[k].orientation.normalized().toRotationMatrix();
    const Eigen::Vector3d z = r.col(2);
    Eigen::Vector3d x = ref - ref.dot(z) * z;
    if (x.norm() < 0.1) x = r * turn.col(0);
    x.normalize();
    Eigen::Matrix3d m;
    m.col(0) = x, m.col(2) = z, m.col(1) = z.cross(x);
    out[k] = Eigen::Quaterniond(m);
  }
  return out;
}

// One try: a branch at a turn along a pass.
struct Try {
  bool feasible = false;
  std::size_t ok = 0;
  double min_wrist = kPi / 2, travel = 0;
  std::vector<Joints> joints;
  std::vector<std::size_t> bad;
  std::string reason;
};

// `start`: the joint values the arm comes from (the pass before's last), whose turns the first
// waypoint's take.
// `reach[k]`: how many times the largest step the joints may take from waypoint k − 1 to k
// (stepReach; none: 1).
Try walk(const RobotModel& robot, const std::vector<std::vector<IkSolution>>& sols, std::uint8_t branch,
         const FeasibilityOptions& o, const Joints* start = nullptr, const std::vector<double>* reach = nullptr) {
  Try t;
  t.joints.resize(sols.size());
  bool have_prev = false;
  Joints prev{};
  for (std::size_t k = 0; k < sols.size(); ++k) {
    std::string why;
    const IkSolution* s = onBranch(sols[k], branch);
    Joints q{};
    if (sols[k].empty()) {
      why = "out of reach";
    } else if (!s) {
      why = fmt::format("not reachable in configuration {}", branch);
    } else {
      const Misfit f = placeJoints(robot, *s, have_prev ? &prev : nullptr, o, q, start, reach ? (*reach)[k] : 1.0);
      const int i = f.joint;
      if (f.kind == Misfit::limit)
        why = fmt::format("joint {} at {:.1f}° is outside [{:.1f}°, {:.1f}°]", i + 1, s->joints[i] / kDeg,
                          robot.joints[i].min_rad / kDeg, robot.joints[i].max_rad / kDeg);
      else if (f.kind == Misfit::swing)
        why = fmt::format("joint {} swings {:.1f}° from the waypoint before", i + 1, std::abs(q[i] - prev[i]) / kDeg);
      else if (f.kind == Misfit::wrist)
        why = fmt::format("the wrist is {:.1f}° from straight (at least {:.1f}°: a wrist singularity)",
                          wristBend(robot.arm, q) / kDeg, o.min_wrist_deg);
      else if (f.kind == Misfit::elbow)
        why = fmt::format("the elbow is {:.1f}° from stretched (at least {:.1f}°: the elbow singularity, the edge of the reach)",
                          elbowBend(robot.arm, q) / kDeg, o.min_elbow_deg);
      else
        t.min_wrist = std::min(t.min_wrist, wristBend(robot.arm, q));
    }
    if (!why.empty()) {
      if (t.bad.empty()) t.reason = fmt::format("waypoint {}: {}", k, why);
      t.bad.push_back(k);
      continue;
    }
    if (have_prev)
      for (int i = 0; i < 6; ++i) t.travel += std::abs(q[i] - prev[i]);
    t.joints[k] = q, prev = q, have_prev = true;
    ++t.ok;
  }
  t.feasible = t.bad.empty();
  return t;
}

// Whether try a (on branch ba) is the better one than b (on bb): feasible first, then, both
// feasible, the configuration of the pass before (a change between passes is a joint move
// where the program has a linear one), then more waypoints reached, then a wider wrist margin,
// then less joint travel.
bool better(const Try& a, std::uint8_t ba, const Try& b, std::uint8_t bb, int preferred) {
  if (a.feasible != b.feasible) return a.feasible;
  if (a.feasible && (ba == preferred) != (bb == preferred)) return ba == preferred;
  if (a.ok != b.ok) return a.ok > b.ok;
  if (std::abs(a.min_wrist - b.min_wrist) > 1e-9) return a.min_wrist > b.min_wrist;
  return a.travel < b.travel;
}

// Where no single turn serves a whole pass: the turn about the spray axis varies along it, on
// the grid of turns, by at most one step from a waypoint to the next, each branch searched by
// dynamic programming for the least joint travel (Viterbi over waypoint × turn). On success the
// pass's joints and orientations; an empty result where no branch gets through.
struct Varied {
  bool feasible = false;
  std::uint8_t branch = 0;
  double min_wrist = kPi / 2;
  std::vector<Joints> joints;
  std::vector<Eigen::Quaterniond> orientations;
};

Varied varyTurns(const RobotModel& robot, const Pass& pass, const FeasibilityOptions& o, const Joints* start,
                 const Eigen::Vector3d* from) {
  Varied out;
  const std::size_t n = pass.waypoints.size();
  const std::vector<double> reach = stepReach(pass);
  const auto m = static_cast<std::size_t>(std::max(1.0, std::round(360 / o.spin_step_deg)));
  if (n == 0 || o.max_spin_deg < 180 - 1e-9) return out;  // the full circle of turns is the grid
  const std::vector<Eigen::Quaterniond> held = heldOrientations(pass, 0, from);
  std::vector<std::vector<IkSolution>> sols(n * m);
  std::vector<Eigen::Quaterniond> at(n * m);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < m; ++j) {
      const double spin = static_cast<double>(j) * 2 * kPi / static_cast<double>(m);
      at[k * m + j] = held[k] * Eigen::Quaterniond(Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()));
      Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
      tcp.linear() = at[k * m + j].toRotationMatrix();
      tcp.translation() = pass.waypoints[k].position;
      sols[k * m + j] = inverseKinematics(robot.arm, robot.flangeFor(tcp));
    }
  const double inf = std::numeric_limits<double>::infinity();
  double best_cost = inf;
  for (std::uint8_t b = 0; b < 8; ++b) {
    std::vector<double> cost(n * m, inf);
    std::vector<std::size_t> from(n * m, 0);
    std::vector<Joints> q(n * m);
    auto solve = [&](std::size_t k, std::size_t j, const Joints* prev, Joints& got) {
      const IkSolution* c = onBranch(sols[k * m + j], b);
      return c && placeJoints(robot, *c, prev, o, got, start, reach[k]).kind == Misfit::none;
    };
    for (std::size_t j = 0; j < m; ++j)
      if (solve(0, j, nullptr, q[j])) {  // from where the arm comes: the joint travel to get there
        cost[j] = 0;
        for (int i = 0; i < 6 && start; ++i) cost[j] += std::abs(q[j][i] - (*start)[i]);
      }
    for (std::size_t k = 1; k < n; ++k)
      for (std::size_t j = 0; j < m; ++j)
        for (const std::size_t d : {std::size_t{0}, std::size_t{1}, m - 1}) {
          const std::size_t pj = (j + d) % m, p = (k - 1) * m + pj;
          if (cost[p] == inf) continue;
          Joints got;
          if (!solve(k, j, &q[p], got)) continue;
          double c = cost[p] + (d == 0 ? 0 : o.spin_step_deg * kDeg);
          for (int i = 0; i < 6; ++i) c += std::abs(got[i] - q[p][i]);
          if (c < cost[k * m + j]) cost[k * m + j] = c, from[k * m + j] = p, q[k * m + j] = got;
        }
    std::size_t end = 0;
    for (std::size_t j = 1; j < m; ++j)
      if (cost[(n - 1) * m + j] < cost[(n - 1) * m + end]) end = j;
    if (cost[(n - 1) * m + end] >= best_cost) continue;
    best_cost = cost[(n - 1) * m + end];
    out.feasible = true, out.branch = b, out.min_wrist = kPi / 2;
    out.joints.assign(n, {}), out.orientations.assign(n, {});
    for (std::size_t k = n, s = (n - 1) * m + end; k-- > 0; s = from[s]) {
      out.joints[k] = q[s], out.orientations[k] = at[s];
      out.min_wrist = std::min(out.min_wrist, wristBend(robot.arm, q[s]));
    }
  }
  return out;
}

}  // namespace

void FeasibilityOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(spin_step_deg > 0 && spin_step_deg <= 180))
    bad(fmt::format("robot spin step must be in (0, 180] deg, got {}", spin_step_deg));
  if (!(max_spin_deg >= 0 && max_spin_deg <= 180))
    bad(fmt::format("robot max spin must be in [0, 180] deg, got {}", max_spin_deg));
  if (!(min_wrist_deg >= 0 && min_wrist_deg < 90))
    bad(fmt::format("robot min wrist bend must be in [0, 90) deg, got {}", min_wrist_deg));
  if (!(min_elbow_deg >= 0 && min_elbow_deg < 90))
    bad(fmt::format("robot min elbow bend must be in [0, 90) deg, got {}", min_elbow_deg));
  if (!(max_joint_step_deg > 0) || !std::isfinite(max_joint_step_deg))
    bad(fmt::format("robot max joint step must be > 0 deg, got {}", max_joint_step_deg));
}

FeasibilityResult checkFeasibility(const ToolPath& path, const RobotModel& robot, const FeasibilityOptions& o) {
  o.validate();
  robot.validate();
  const Stopwatch t0;
  FeasibilityResult r;
  r.min_wrist_deg = 90;
  std::vector<double> spins{0};  // 0, then ±step, ±2 step, ... up to the largest turn
  for (double s = o.spin_step_deg; s <= o.max_spin_deg + 1e-9; s += o.spin_step_deg) {
    spins.push_back(s);
    if (s < 180 - 1e-9) spins.push_back(-s);
  }
  if (o.keep_orientations) spins = {0};
  std::vector<std::size_t> turned, failed;
  int preferred = -1;                     // the configuration of the last feasible pass
  std::optional<Joints> last;             // and its last joint values
  std::optional<Eigen::Vector3d> last_x;  // and its tool's last x axis
  for (std::size_t p = 0; p < path.passes.size(); ++p) {
    const Pass& pass = path.passes[p];
    r.waypoints += pass.waypoints.size();
    Try best;
    PassJoints pj;
    pj.pass = p;
    bool tried = false;
    std::vector<Eigen::Quaterniond> best_turned;
    const std::vector<double> reach = stepReach(pass);
    FeasibilityOptions screen = o;  // waypoints 8 apart: no swing test between them
    screen.max_joint_step_deg = 1e9;
    for (const double spin : spins) {
      std::vector<Eigen::Quaterniond> turned_here;
      if (o.keep_orientations)
        for (const Waypoint& w : pass.waypoints) turned_here.push_back(w.orientation.normalized());
      else
        turned_here = heldOrientations(pass, spin * kDeg, last_x ? &*last_x : nullptr);
      if (spin != spins.front() && pass.waypoints.size() > 16) {
        // A turn is screened on every 8th waypoint before all of them are solved.
        std::vector<std::vector<IkSolution>> few;
        for (std::size_t k = 0; k < pass.waypoints.size(); k += 8) {
          Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
          tcp.linear() = turned_here[k].toRotationMatrix();
          tcp.translation() = pass.waypoints[k].position;
          few.push_back(inverseKinematics(robot.arm, robot.flangeFor(tcp)));
        }
        bool any = false;
        for (std::uint8_t b = 0; b < 8 && !any; ++b) any = walk(robot, few, b, screen).feasible;
        if (!any) continue;
      }
      std::vector<std::vector<IkSolution>> sols(pass.waypoints.size());
#pragma omp parallel for schedule(static)
      for (std::size_t k = 0; k < pass.waypoints.size(); ++k) {
        Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
        tcp.linear() = turned_here[k].toRotationMatrix();
        tcp.translation() = pass.waypoints[k].position;
        sols[k] = inverseKinematics(robot.arm, robot.flangeFor(tcp));
      }
      bool improved = false;
      for (std::uint8_t b = 0; b < 8; ++b) {
        Try t = walk(robot, sols, b, o, last ? &*last : nullptr, &reach);
        if (!tried || better(t, b, best, pj.branch, preferred))
          best = std::move(t), pj.branch = b, pj.spin_deg = spin, tried = improved = true;
      }
      if (improved) best_turned = turned_here;
      if (best.feasible) break;  // the smallest turn that works
    }
    pj.orientations = std::move(best_turned);
    if (!best.feasible && !o.keep_orientations) {
      if (Varied v = varyTurns(robot, pass, o, last ? &*last : nullptr, last_x ? &*last_x : nullptr); v.feasible) {
        best.feasible = true, best.bad.clear(), best.reason.clear(), best.joints = std::move(v.joints);
        best.min_wrist = v.min_wrist, pj.branch = v.branch, pj.orientations = std::move(v.orientations);
        pj.spin_varies = true;
      }
    }
    pj.feasible = best.feasible;
    pj.min_wrist_deg = best.min_wrist / kDeg;
    pj.infeasible = std::move(best.bad);
    pj.reason = std::move(best.reason);
    if (pj.feasible) {
      preferred = pj.branch;
      pj.joints = std::move(best.joints);
      if (!pj.joints.empty()) last = pj.joints.back();
      if (!pj.orientations.empty()) last_x = pj.orientations.back().toRotationMatrix().col(0);
      r.min_wrist_deg = std::min(r.min_wrist_deg, pj.min_wrist_deg);
      if (pj.spin_deg != 0 || pj.spin_varies) turned.push_back(p);
    } else {
      r.infeasible_waypoints += pj.infeasible.size();
      failed.push_back(p);
      r.diagnostics.push_back({DiagnosticCode::robot_infeasible,
                               fmt::format("pass {}: {} of its {} waypoints cannot be reached by {} in one configuration ({})",
                                           p + 1, pj.infeasible.size(), pass.waypoints.size(), robot.name, pj.reason),
                               {{"pass", static_cast<double>(p + 1)}, {"waypoints", static_cast<double>(pj.infeasible.size())}}});
    }
    r.passes.push_back(std::move(pj));
  }
  r.feasible = failed.empty();
  if (!turned.empty())
    r.diagnostics.push_back({DiagnosticCode::robot_spin,
                             fmt::format("{} pass(es) run with the gun turned about its spray axis to stay within {}'s "
                                         "joint limits and away from the wrist singularity",
                                         turned.size(), robot.name),
                             {{"passes", static_cast<double>(turned.size())}}});
  r.stages.push_back({StageId::robot_feasibility, t0.ms(), r.waypoints, r.waypoints - r.infeasible_waypoints,
                      fmt::format("{}: {} of {} passes feasible, wrist at least {:.1f}° from straight", robot.name,
                                  path.passes.size() - failed.size(), path.passes.size(), r.min_wrist_deg)});
  return r;
}

}  // namespace spraypath
