#include "spraypath/robot_placement.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "spraypath/error.hpp"

namespace spraypath {

void PlacementSearch::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, "robot place: " + m); };
  if (!(across_min_mm >= 0) || !(across_max_mm >= across_min_mm) || !std::isfinite(across_max_mm))
    bad(fmt::format("the distances across the belt must satisfy 0 <= min <= max, got [{}, {}] mm", across_min_mm, across_max_mm));
  if (!(across_step_mm > 0) || !(along_step_mm > 0)) bad("the search steps must be > 0 mm");
  if (heights_mm.empty() || !std::all_of(heights_mm.begin(), heights_mm.end(), [](double h) { return std::isfinite(h); }))
    bad("give at least one base height (finite, mm)");
  if (side < -1 || side > 1) bad(fmt::format("side must be -1 (x < 0), 1 (x > 0) or 0 (both), got {}", side));
  if (max_waypoints < 10) bad(fmt::format("max_waypoints must be >= 10, got {}", max_waypoints));
  if (finalists < 1) bad("finalists must be >= 1");
  feasibility.validate();
}

namespace {

constexpr double kDeg = std::numbers::pi / 180;

// k such that every k-th waypoint of each pass leaves at most `max` in all.
std::size_t thinning(const std::vector<ToolPath>& parts, std::size_t max) {
  std::size_t all = 0;
  for (const ToolPath& p : parts) all += p.waypointCount();
  return std::max<std::size_t>(1, (all + max - 1) / max);
}

// Every k-th waypoint of each pass and its last.
std::vector<ToolPath> thinned(const std::vector<ToolPath>& parts, std::size_t k) {
  std::vector<ToolPath> out;
  for (const ToolPath& p : parts) {
    ToolPath t;
    for (const Pass& pass : p.passes) {
      Pass q = pass;
      q.waypoints.clear();
      for (std::size_t i = 0; i < pass.waypoints.size(); ++i)
        if (i % k == 0 || i + 1 == pass.waypoints.size()) q.waypoints.push_back(pass.waypoints[i]);
      t.passes.push_back(std::move(q));
    }
    out.push_back(std::move(t));
  }
  return out;
}

struct Trial {
  bool feasible = false;
  double joint_margin_deg = 0, wrist_deg = 0, margin_deg = -std::numeric_limits<double>::infinity();
  std::size_t reached = 0;  // waypoints with a solution
  std::string why;
};

// `robot` (its base set) on every part: feasible, and its margins.
Trial tryOn(const std::vector<ToolPath>& parts, const RobotModel& robot, const FeasibilityOptions& o) {
  Trial t;
  t.feasible = true;
  t.joint_margin_deg = t.wrist_deg = std::numeric_limits<double>::infinity();
  for (const ToolPath& part : parts) {
    const FeasibilityResult f = checkFeasibility(part, robot, o);
    t.reached += f.waypoints - f.infeasible_waypoints;
    if (!f.feasible) {
      t.feasible = false;
      for (const PassJoints& pj : f.passes)
        if (!pj.feasible && t.why.empty()) t.why = fmt::format("pass {}: {}", pj.pass + 1, pj.reason);
      continue;
    }
    t.wrist_deg = std::min(t.wrist_deg, f.min_wrist_deg);
    for (const PassJoints& pj : f.passes)
      for (const Joints& q : pj.joints)
        for (const int j : {0, 1, 2, 4}) {
          const JointLimits& l = robot.joints[static_cast<std::size_t>(j)];
          t.joint_margin_deg =
              std::min(t.joint_margin_deg,
                       std::min(q[static_cast<std::size_t>(j)] - l.min_rad, l.max_rad - q[static_cast<std::size_t>(j)]) / kDeg);
        }
  }
  if (t.feasible) t.margin_deg = std::min(t.joint_margin_deg, t.wrist_deg - o.min_wrist_deg);
  return t;
}

// The base poses tried: either side of the belt, facing it.
std::vector<Eigen::Isometry3d> candidates(const std::vector<ToolPath>& parts, const PlacementSearch& s) {
  double y_lo = std::numeric_limits<double>::infinity(), y_hi = -y_lo;
  for (const ToolPath& p : parts)
    for (const Pass& pass : p.passes)
      for (const Waypoint& w : pass.waypoints) y_lo = std::min(y_lo, w.position.y()), y_hi = std::max(y_hi, w.position.y());
  if (!(y_hi >= y_lo)) throw Error(ErrorKind::usage, "robot place: the parts' paths have no waypoints");
  const double mid = 0.5 * (y_lo + y_hi);
  const auto half = static_cast<int>(std::floor(0.5 * (y_hi - y_lo) / s.along_step_mm));
  std::vector<Eigen::Isometry3d> out;
  for (const int side : {-1, 1}) {
    if (s.side != 0 && side != s.side) continue;
    for (const double h : s.heights_mm)
      for (double d = s.across_min_mm; d <= s.across_max_mm + 1e-9; d += s.across_step_mm)
        for (int k = -half; k <= half; ++k) {
          Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
          if (side > 0) b.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
          b.translation() = Eigen::Vector3d(side * d, mid + k * s.along_step_mm, h);
          out.push_back(b);
        }
  }
  return out;
}

}  // namespace

RobotPlacement placeRobot(const std::vector<ToolPath>& parts, const RobotModel& robot, const PlacementSearch& s) {
  s.validate();
  robot.validate();
  const std::vector<Eigen::Isometry3d> bases = candidates(parts, s);
  // Round 1: a few waypoints of each pass, then the thinned paths, on a coarse set of turns.
  // A joint may step k times as far between waypoints k apart.
  FeasibilityOptions coarse = s.feasibility;
  coarse.max_spin_deg = std::min(coarse.max_spin_deg, 60.0);
  coarse.spin_step_deg = std::max(coarse.spin_step_deg, 30.0);
  FeasibilityOptions first = coarse;
  first.max_joint_step_deg = 180;
  const std::size_t k = thinning(parts, s.max_waypoints);
  coarse.max_joint_step_deg = std::min(180.0, coarse.max_joint_step_deg * static_cast<double>(k));
  const std::vector<ToolPath> few = thinned(parts, thinning(parts, 40)), some = thinned(parts, k);
  std::vector<Trial> trials(bases.size());
#pragma omp parallel for schedule(dynamic, 4)
  for (std::size_t i = 0; i < bases.size(); ++i) {
    RobotModel r = robot;
    r.base = bases[i];
    trials[i] = tryOn(few, r, first);
    if (trials[i].feasible) trials[i] = tryOn(some, r, coarse);
  }
  RobotPlacement out;
  out.candidates = bases.size();
  std::vector<std::size_t> order(bases.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  // Best first: reaching, then by margin (within 0.5° a tie), then nearest the parts' middle along
  // the belt, then nearest the belt.
  const double mid = 0.5 * (bases.front().translation().y() + bases.back().translation().y());
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const Trial &ta = trials[a], &tb = trials[b];
    if (ta.feasible != tb.feasible) return ta.feasible;
    if (!ta.feasible) return ta.reached > tb.reached;
    if (std::abs(ta.margin_deg - tb.margin_deg) > 0.5) return ta.margin_deg > tb.margin_deg;
    const Eigen::Vector3d &pa = bases[a].translation(), &pb = bases[b].translation();
    if (std::abs(pa.y() - mid) != std::abs(pb.y() - mid)) return std::abs(pa.y() - mid) < std::abs(pb.y() - mid);
    return std::abs(pa.x()) < std::abs(pb.x());
  });
  out.reaching = static_cast<std::size_t>(std::count_if(trials.begin(), trials.end(), [](const Trial& t) { return t.feasible; }));
  // Round 2: the best few on the whole paths, with every turn the plan tries.
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < std::min(s.finalists, out.reaching); ++k) {
    RobotModel r = robot;
    r.base = bases[order[k]];
    const Trial t = tryOn(parts, r, s.feasibility);
    if (!t.feasible && out.why_not.empty()) {
      const Eigen::Vector3d at = r.base.translation();
      out.why_not = fmt::format("the best on the thinned paths, at ({:.0f}, {:.0f}, {:.0f}) mm, fails on the whole: {}", at.x(),
                                at.y(), at.z(), t.why);
    }
    if (t.feasible && t.margin_deg > best + 0.5) {  // the order above breaks ties
      best = t.margin_deg;
      out.found = true, out.base = r.base;
      out.joint_margin_deg = t.joint_margin_deg, out.wrist_deg = t.wrist_deg, out.margin_deg = t.margin_deg;
    }
  }
  if (!out.found && out.why_not.empty() && !order.empty()) {
    const Trial& near = trials[order.front()];
    const Eigen::Vector3d at = bases[order.front()].translation();
    out.why_not = fmt::format("nearest at ({:.0f}, {:.0f}, {:.0f}) mm: {}", at.x(), at.y(), at.z(),
                              near.why.empty() ? "a pass fails on the whole path" : near.why);
  }
  return out;
}

ToolPath envelopePath(double length_mm, double width_mm, double height_mm, double y0_mm, double standoff_mm) {
  if (!(length_mm > 0) || !(width_mm > 0) || !std::isfinite(length_mm + width_mm + height_mm + y0_mm))
    throw Error(ErrorKind::usage,
                fmt::format("robot place: the envelope must be L × W > 0 mm, got {} × {}", length_mm, width_mm));
  ToolPath path;
  const Eigen::Quaterniond down(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()));
  auto at = [&](double x, double y) {
    Waypoint w;
    w.surface_point = {x, y, height_mm};
    w.normal = Eigen::Vector3d::UnitZ();
    w.position = w.surface_point + standoff_mm * w.normal;
    w.orientation = down;
    return w;
  };
  const int lanes = std::max(1, static_cast<int>(std::ceil(width_mm / 100)));
  for (int k = 0; k <= lanes; ++k) {
    const double x = -0.5 * width_mm + width_mm * k / lanes;
    Pass p;
    for (double y = 0; y <= length_mm + 1e-9; y += 20) p.waypoints.push_back(at(x, y0_mm + (k % 2 ? length_mm - y : y)));
    path.passes.push_back(std::move(p));
  }
  return path;
}

}  // namespace spraypath
