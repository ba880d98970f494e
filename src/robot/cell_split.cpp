#include "spraypath/cell_split.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "spraypath/error.hpp"

namespace spraypath {

void CellSplitOptions::validate() const {
  if (!(step_mm > 0) || !std::isfinite(step_mm))
    throw Error(ErrorKind::usage, fmt::format("cell split: step must be > 0 mm, got {}", step_mm));
  if (reach_checks < 1) throw Error(ErrorKind::usage, "cell split: reach_checks must be >= 1");
  if (!(min_gap_mm >= 0) || !std::isfinite(min_gap_mm))
    throw Error(ErrorKind::usage, fmt::format("cell split: min_gap_mm must be >= 0, got {}", min_gap_mm));
}

namespace {

// The waypoint a fraction t of the way from a to b (the segment's spray flag and speed: a's).
Waypoint between(const Waypoint& a, const Waypoint& b, double t) {
  Waypoint w = a;
  w.position = a.position + t * (b.position - a.position);
  w.surface_point = a.surface_point + t * (b.surface_point - a.surface_point);
  const Eigen::Vector3d n = a.normal + t * (b.normal - a.normal);
  if (n.norm() > 1e-12) w.normal = n.normalized();
  w.orientation = a.orientation.slerp(t, b.orientation).normalized();
  w.on_part = a.on_part && b.on_part;
  return w;
}

// The pieces of `pass` on each side of the plane `axis`·p = s (side 1: axis·p >= s), appended to
// `out` in travel order; the number of crossings.
std::size_t cut(const Pass& pass, const Eigen::Vector3d& axis, double s, std::array<std::vector<Pass>, 2>& out) {
  std::vector<Waypoint> w = pass.waypoints;
  auto sideOf = [&](const Waypoint& x) { return axis.dot(x.position) >= s ? 1U : 0U; };
  auto crossing = [&](const Waypoint& a, const Waypoint& b) {
    const double da = axis.dot(a.position) - s, db = axis.dot(b.position) - s;
    return between(a, b, da / (da - db));
  };
  if (pass.closed && w.size() > 2 && (w.front().position - w.back().position).norm() < 1e-6) w.pop_back();
  std::size_t crossings = 0;
  for (std::size_t i = 0; i + 1 < w.size(); ++i) crossings += sideOf(w[i]) != sideOf(w[i + 1]);
  const bool ring = pass.closed && w.size() > 1 && sideOf(w.back()) != sideOf(w.front());
  crossings += ring;
  if (crossings == 0) {
    out[sideOf(pass.waypoints.front())].push_back(pass);
    return 0;
  }
  std::vector<unsigned> side(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) side[i] = sideOf(w[i]);
  if (pass.closed) {  // opened at a crossing: from it round the loop back to it
    std::size_t at = 0;
    while (at + 1 < w.size() && side[at] == side[at + 1]) ++at;
    const std::size_t next = (at + 1) % w.size();
    const Waypoint x = crossing(w[at], w[next]);
    std::rotate(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(next), w.end());
    std::rotate(side.begin(), side.begin() + static_cast<std::ptrdiff_t>(next), side.end());
    w.insert(w.begin(), x), side.insert(side.begin(), side.front());
    w.push_back(x), side.push_back(side.back());
  }
  Pass piece = pass;
  piece.closed = false, piece.via_home = false, piece.waypoints.clear();
  for (std::size_t i = 0; i < w.size(); ++i) {
    piece.waypoints.push_back(w[i]);
    if (i + 1 == w.size() || side[i] == side[i + 1]) continue;
    const Waypoint x = crossing(w[i], w[i + 1]);
    piece.waypoints.push_back(x);
    out[side[i]].push_back(piece);
    piece.waypoints.assign(1, x);
  }
  out[side.back()].push_back(piece);
  return crossings;
}

// The time of the motion list of `path` at its programmed speeds, s: the proxy of each side's
// cycle the plane is placed by.
double estimatedTime(const ToolPath& path, double gun_speed, const MotionOptions& motion) {
  const std::vector<Motion> m = motionList(path, gun_speed, motion);
  double t = 0;
  for (std::size_t k = 1; k < m.size(); ++k)
    t += (m[k].pose.translation() - m[k - 1].pose.translation()).norm() / std::max(m[k].speed_mm_s, 1e-9);
  return t;
}

// One pair of planes tried (the open passes cut at `s`, the closed ones at `loop_s`): the sides, their times.
struct Tried {
  double s = 0, loop_s = 0;
  std::array<ToolPath, 2> sides;
  std::size_t cut = 0;
  std::array<double, 2> time{};
};

// Whether the plane at `s` may divide the open passes: none crosses it twice, none it leaves whole
// comes within `min_gap` of it. Their sides (2: cut), where it may.
std::optional<std::vector<int>> openSides(const ToolPath& path, const Eigen::Vector3d& axis, double s, double min_gap) {
  std::vector<int> sides;
  for (const Pass& p : path.passes) {
    if (p.closed) continue;
    std::size_t crossings = 0;
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
      const double d = axis.dot(p.waypoints[i].position) - s;
      nearest = std::min(nearest, std::abs(d));
      if (i > 0) crossings += (d >= 0) != (axis.dot(p.waypoints[i - 1].position) - s >= 0);
    }
    if (crossings > 1 || (crossings == 0 && nearest < min_gap)) return std::nullopt;
    sides.push_back(crossings > 0 ? 2 : axis.dot(p.waypoints.front().position) >= s ? 1 : 0);
  }
  return sides;
}

// The path cut at `s` (its open passes) and `loop_s` (its closed ones); nullopt where a loop
// runs along its plane or a side gets nothing.
std::optional<Tried> tryPlanes(const ToolPath& path, double gun_speed, const MotionOptions& motion, const Eigen::Vector3d& axis,
                               double s, double loop_s) {
  Tried t{s, loop_s, {}, 0, {}};
  std::array<std::vector<Pass>, 2> pieces;
  for (const Pass& p : path.passes) {
    const std::size_t x = cut(p, axis, p.closed ? loop_s : s, pieces);
    if (x > (p.closed ? 2U : 1U)) return std::nullopt;
    t.cut += x > 0;
  }
  for (std::size_t i = 0; i < 2; ++i) {
    std::erase_if(pieces[i], [](const Pass& p) { return p.waypoints.size() < 2; });
    if (pieces[i].empty()) return std::nullopt;
    t.sides[i].passes = std::move(pieces[i]);
    t.sides[i].travel = path.travel;
    t.time[i] = estimatedTime(t.sides[i], gun_speed, motion);
  }
  return t;
}

// The planes for the open passes: of each run of planes `step` apart that divide them alike (and
// may: openSides), the middle one.
std::vector<double> openPlanes(const ToolPath& path, const Eigen::Vector3d& axis, double lo, double hi, double step,
                               double min_gap) {
  std::vector<double> out;
  std::optional<std::vector<int>> run;
  double from = 0, to = 0;
  for (double s = lo + step / 2;; s += step) {
    const std::optional<std::vector<int>> sides = s < hi ? openSides(path, axis, s, min_gap) : std::nullopt;
    if (run && sides == run) {
      to = s;
      continue;
    }
    if (run) out.push_back((from + to) / 2);
    if (s >= hi) break;
    run = sides, from = to = s;
  }
  return out;
}

// The axis: the first robot's base towards the second's, in the belt plane (z = 0).
Eigen::Vector3d axisOf(const std::array<const RobotModel*, 2>& robots) {
  Eigen::Vector3d d = robots[1]->base.translation() - robots[0]->base.translation();
  d.z() = 0;
  if (d.norm() < 1) throw Error(ErrorKind::usage, "cell split: the two robots' bases stand at one place on the belt plane");
  return d.normalized();
}

}  // namespace

CellSplit splitForCell(const ToolPath& path, double gun_speed, const MotionOptions& motion,
                       const std::array<const RobotModel*, 2>& robots, const FeasibilityOptions& reach,
                       const CellSplitOptions& options) {
  options.validate();
  const Stopwatch clock;
  if (path.waypointCount() == 0) throw Error(ErrorKind::bad_input, "cell split: the tool path has no waypoints");
  CellSplit r;
  r.axis = axisOf(robots);
  double lo = 1e300, hi = -1e300;
  for (const Pass& p : path.passes)
    for (const Waypoint& w : p.waypoints) lo = std::min(lo, r.axis.dot(w.position)), hi = std::max(hi, r.axis.dot(w.position));
  const bool loops = std::any_of(path.passes.begin(), path.passes.end(), [](const Pass& p) { return p.closed; });
  std::vector<Tried> tried;
  const std::vector<double> planes = openPlanes(path, r.axis, lo, hi, options.step_mm, options.min_gap_mm);
  for (const double s : planes) {
    const std::optional<std::vector<int>> sides = openSides(path, r.axis, s, options.min_gap_mm);
    for (double loop_s = loops ? lo + options.step_mm / 2 : s; loop_s < hi; loop_s += options.step_mm) {
      if (!loops) loop_s = s;
      // A loop is cut in the same gap between the open passes: each arm's piece of it beside its own passes.
      else if (openSides(path, r.axis, loop_s, options.min_gap_mm) != sides)
        continue;
      ++r.planes_tried;
      if (std::optional<Tried> t = tryPlanes(path, gun_speed, motion, r.axis, s, loop_s)) tried.push_back(std::move(*t));
      if (!loops) break;
    }
  }
  std::stable_sort(tried.begin(), tried.end(), [](const Tried& a, const Tried& b) {
    return std::max(a.time[0], a.time[1]) < std::max(b.time[0], b.time[1]);
  });
  for (Tried& t : tried) {
    if (r.planes_checked == options.reach_checks) break;
    ++r.planes_checked;
    std::string why;
    for (std::size_t i = 0; i < 2 && why.empty(); ++i) {
      const FeasibilityResult f = checkFeasibility(t.sides[i], *robots[i], reach);
      if (!f.feasible)
        why = fmt::format("{} cannot spray its side of the plane at {:.0f} mm: {}", robots[i]->name, t.s,
                          f.diagnostics.empty() ? "out of reach" : f.diagnostics.front().message);
    }
    if (!why.empty()) {
      if (r.problem.empty()) r.problem = why;
      continue;
    }
    r.reached = true, r.problem.clear();
    r.split_mm = t.s, r.loop_split_mm = t.loop_s, r.paths = std::move(t.sides), r.estimated_s = t.time, r.cut_passes = t.cut;
    break;
  }
  if (tried.empty()) r.problem = "no plane between the robots divides the path with passes on both sides";
  r.stages.push_back(
      {StageId::cell_split, clock.ms(), path.passes.size(), r.paths[0].passes.size() + r.paths[1].passes.size(),
       r.reached ? fmt::format("plane at {:.1f} mm along ({:.2f}, {:.2f}), loops cut at {:.1f} mm: {} {} passes ({:.1f} s "
                               "est.), {} {} passes ({:.1f} s est.); {} cut; {} plane pairs tried, {} checked for reach",
                               r.split_mm, r.axis.x(), r.axis.y(), r.loop_split_mm, robots[0]->name, r.paths[0].passes.size(),
                               r.estimated_s[0], robots[1]->name, r.paths[1].passes.size(), r.estimated_s[1], r.cut_passes,
                               r.planes_tried, r.planes_checked)
                 : fmt::format("no split: {}", r.problem)});
  return r;
}

namespace {

// `p` from its last waypoint to its first (the spray flags and speeds of each segment kept with it).
void runBackwards(Pass& p) {
  p.via_home = false;
  std::vector<Waypoint>& w = p.waypoints;
  const std::size_t n = w.size();
  std::vector<char> spray(n, 0);
  std::vector<double> speed(n, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) spray[n - 2 - i] = w[i].spray, speed[n - 2 - i] = w[i].speed_mm_s;
  std::reverse(w.begin(), w.end());
  for (std::size_t i = 0; i + 1 < n; ++i) w[i].spray = spray[i] != 0, w[i].speed_mm_s = speed[i];
  if (n > 1) w.back().spray = false, w.back().speed_mm_s = w[n - 2].speed_mm_s;
}

}  // namespace

ToolPath reversed(const ToolPath& path) {
  ToolPath out = path;
  std::reverse(out.passes.begin(), out.passes.end());
  for (Pass& p : out.passes) runBackwards(p);
  return out;
}

ToolPath orderedFromThePlane(const ToolPath& path, const Eigen::Vector3d& axis, double split_mm, bool nearest_first) {
  std::vector<std::pair<double, std::size_t>> by;  // (distance, pass)
  for (std::size_t i = 0; i < path.passes.size(); ++i) {
    double d = std::numeric_limits<double>::infinity();
    for (const Waypoint& w : path.passes[i].waypoints) d = std::min(d, std::abs(axis.dot(w.position) - split_mm));
    by.emplace_back(nearest_first ? d : -d, i);
  }
  std::stable_sort(by.begin(), by.end());
  ToolPath out = path;
  out.passes.clear();
  for (const auto& [d, i] : by) {
    Pass p = path.passes[i];
    p.via_home = false;
    if (!out.passes.empty() && !p.waypoints.empty()) {
      const Eigen::Vector3d& at = out.passes.back().waypoints.back().position;
      if ((p.waypoints.back().position - at).norm() < (p.waypoints.front().position - at).norm()) runBackwards(p);
    }
    out.passes.push_back(std::move(p));
  }
  return out;
}

namespace {

// Whether the tool at `orientation` and `position` has its flange on the far side of the gun from
// `robot`'s base (in the belt plane).
bool flangeAway(const Eigen::Quaterniond& orientation, const Eigen::Vector3d& position, const RobotModel& robot) {
  Eigen::Vector3d to_flange = orientation * robot.tool.inverse().translation(), to_base = robot.base.translation() - position;
  to_flange.z() = 0, to_base.z() = 0;
  return to_flange.dot(to_base) < 0;
}

const Eigen::Quaterniond kHalfTurn(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()));

}  // namespace

ToolPath facingTheRobot(ToolPath path, const RobotModel& robot) {
  for (Pass& p : path.passes)
    if (!p.waypoints.empty() && flangeAway(p.waypoints.front().orientation, p.waypoints.front().position, robot))
      for (Waypoint& x : p.waypoints) x.orientation = (x.orientation * kHalfTurn).normalized();
  return path;
}

Eigen::Isometry3d homeFacingTheRobot(const ToolPath& path, double gun_speed, MotionOptions motion, const RobotModel& robot) {
  motion.home.reset();
  Eigen::Isometry3d home = motionList(path, gun_speed, motion).front().pose;
  const Eigen::Quaterniond q(home.linear());
  if (flangeAway(q, home.translation(), robot)) home.linear() = (q * kHalfTurn).normalized().toRotationMatrix();
  return home;
}

}  // namespace spraypath
