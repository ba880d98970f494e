#include "spraypath/cell_zones.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/link_clearance.hpp"

namespace spraypath {

void CellZonesOptions::validate() const {
  if (!(clearance_mm >= 0) || !std::isfinite(clearance_mm))
    throw Error(ErrorKind::usage, fmt::format("cell zones: clearance must be >= 0 mm, got {}", clearance_mm));
  if (!(max_joint_step_deg > 0) || !std::isfinite(max_joint_step_deg))
    throw Error(ErrorKind::usage, fmt::format("cell zones: joint step must be > 0 deg, got {}", max_joint_step_deg));
}

namespace {

using Box = Eigen::AlignedBox3d;
constexpr double kBulgeMm = 1;  // the arc a link point follows between two joint samples strays less from their chord

// One link along one motion: its segment at each joint sample, the radius grown by half the most
// any end moves between two samples (every capsule between two samples lies within that of one of
// them) and the bulge, and the box round all of it.
struct Swept {
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> segments;
  double radius = 0;
  Box box;
};

// A block of a program: its motions [first, last], per motion each link's sweep, and the box of all.
struct Block {
  std::size_t first = 0, last = 0;
  std::vector<std::vector<Swept>> links;  // per motion of the block, per link
  Box all;
};

// The block of motion k: 0 the start (home), pass + 1, passes + 1 the end (the move home).
std::size_t blockOf(const std::vector<Motion>& m, std::size_t k, std::size_t passes) {
  if (m[k].role == Motion::Role::home) return k == 0 ? 0 : passes + 1;
  return m[k].pass + 1;
}

// Each link's sweep along motion k of program p.
std::vector<Swept> sweepsOf(const CellProgram& p, std::size_t k, double step_rad) {
  const RobotModel& robot = *p.robot;
  std::vector<Swept> sweeps(robot.links.size());
  std::vector<double> moved(robot.links.size(), 0.0);
  for (const JointSample& s : jointSamples(*p.joints, k, step_rad)) {
    const std::vector<Eigen::Vector3d> points = robot.pointsAt(s.q);
    for (std::size_t l = 0; l < robot.links.size(); ++l) {
      const Eigen::Vector3d &a = points[robot.links[l].from], &b = points[robot.links[l].to];
      auto& segments = sweeps[l].segments;
      if (!segments.empty())
        moved[l] = std::max({moved[l], (a - segments.back().first).norm(), (b - segments.back().second).norm()});
      segments.emplace_back(a, b);
    }
  }
  for (std::size_t l = 0; l < robot.links.size(); ++l) {
    Swept& w = sweeps[l];
    w.radius = robot.links[l].radius_mm + moved[l] / 2 + kBulgeMm;
    for (const auto& [a, b] : w.segments) w.box.extend(a), w.box.extend(b);
    const Eigen::Vector3d grow = Eigen::Vector3d::Constant(w.radius);
    w.box = Box(w.box.min() - grow, w.box.max() + grow);
  }
  return sweeps;
}

// The program's blocks in program order, each motion's sweeps filled in.
std::vector<Block> blocksOf(const CellProgram& p, double step_rad) {
  const std::vector<Motion>& m = *p.motions;
  std::size_t passes = 0;
  for (const Motion& x : m) passes = std::max(passes, x.pass + 1);
  std::vector<Block> blocks;
  std::size_t current = static_cast<std::size_t>(-1);
  for (std::size_t k = 0; k < m.size(); ++k) {
    const std::size_t b = blockOf(m, k, passes);
    if (b != current) blocks.push_back({k, k, {}, Box()}), current = b;
    Block& block = blocks.back();
    block.last = k;
    for (const Swept& w : block.links.emplace_back(sweepsOf(p, k, step_rad))) block.all.extend(w.box);
  }
  return blocks;
}

// The distance between segments [p0, p1] and [q0, q1] (their closest points), mm.
double segmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                       const Eigen::Vector3d& q1) {
  const Eigen::Vector3d u = p1 - p0, v = q1 - q0, w = p0 - q0;
  const double a = u.dot(u), b = u.dot(v), c = v.dot(v), d = u.dot(w), e = v.dot(w);
  const double den = a * c - b * b;
  double s = den > 1e-12 ? std::clamp((b * e - c * d) / den, 0.0, 1.0) : 0.0;  // parallel: any s, the ends decide below
  double t = c > 1e-12 ? (b * s + e) / c : 0.0;
  if (t < 0 || t > 1) {  // t clamped, s found again for it
    t = std::clamp(t, 0.0, 1.0);
    s = a > 1e-12 ? std::clamp((b * t - d) / a, 0.0, 1.0) : 0.0;
  }
  return ((p0 + s * u) - (q0 + t * v)).norm();
}

// The least distance between two sweeps' capsules (a lower bound of how near the links come), mm;
// `cap`: where the boxes are at least this apart, their distance (nothing nearer is asked).
double sweptDistance(const Swept& x, const Swept& y, double cap) {
  const double boxes = x.box.exteriorDistance(y.box);
  if (boxes >= cap) return boxes;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [a, b] : x.segments)
    for (const auto& [c, d] : y.segments) best = std::min(best, segmentDistance(a, b, c, d));
  return std::max(0.0, best - x.radius - y.radius);
}

// The least distance between a link of `a` and one of `b` (motion by motion), mm, looked at
// closely only below `cap`.
double closestBetween(const Block& a, const Block& b, double cap) {
  double best = std::numeric_limits<double>::infinity();
  for (const std::vector<Swept>& la : a.links)
    for (const std::vector<Swept>& lb : b.links)
      for (const Swept& x : la)
        for (const Swept& y : lb) best = std::min(best, sweptDistance(x, y, cap));
  return best;
}

// The program's end time of each motion, s (motion 0: 0), from its profile.
std::vector<double> endTimes(const CellProgram& p) {
  std::vector<double> t(p.motions->size(), 0.0);
  for (const ProfilePiece& piece : p.cycle->profile) {
    if (piece.motion >= t.size())
      throw Error(ErrorKind::usage, "cell zones: the cycle time's profile is another program's (a motion past its end)");
    t[piece.motion] += piece.time_s;
  }
  for (std::size_t k = 1; k < t.size(); ++k) t[k] += t[k - 1];
  return t;
}

// The blocks of a program for the result, timed by its own motions' end times.
std::vector<CellBlock> cellBlocks(const std::vector<Block>& blocks, const std::vector<double>& end) {
  std::vector<CellBlock> out;
  out.reserve(blocks.size());
  for (const Block& b : blocks) out.push_back({b.first, b.last, b.first > 0 ? end[b.first - 1] : 0.0, end[b.last], 0, 0});
  return out;
}

// How the conflicting pairs are ordered: by their starts in the programs run unhindered (the
// first robot first on a tie), or one robot's block first in every pair.
enum class Precedence { by_start, first_robot, second_robot };

// Orders each conflicting pair (a of the first robot, b of the second) by `rule`: the later one's
// block waits for the earlier one's to finish. Every rule gives an order without a cycle: by start
// it follows one timeline, else every pair points one way.
void orderThePairs(const std::vector<std::pair<std::size_t, std::size_t>>& pairs, Precedence rule,
                   std::array<RobotInZones, 2>& robots) {
  for (auto& r : robots)
    for (CellBlock& b : r.blocks) b.after_other_blocks = 0;
  for (const auto& [a, b] : pairs) {
    CellBlock &x = robots[0].blocks[a], &y = robots[1].blocks[b];
    const bool first = rule == Precedence::by_start ? x.start_s <= y.start_s : rule == Precedence::first_robot;
    if (first)
      y.after_other_blocks = std::max(y.after_other_blocks, a + 1);
    else
      x.after_other_blocks = std::max(x.after_other_blocks, b + 1);
  }
}

// The cell's cycle with the waits: each block starts when its robot's block before it and the
// other's blocks it waits for have finished. Fills in wait_s, waits_s and finish_s.
double cellCycle(std::array<RobotInZones, 2>& robots) {
  std::array<std::vector<double>, 2> ends{std::vector<double>(), std::vector<double>()};
  std::array<double, 2> delay{0, 0};
  for (std::size_t done = 0; done < robots[0].blocks.size() + robots[1].blocks.size();) {
    bool moved = false;
    for (std::size_t i = 0; i < 2; ++i) {
      const std::size_t k = ends[i].size(), other = 1 - i;
      if (k == robots[i].blocks.size()) continue;
      CellBlock& b = robots[i].blocks[k];
      if (b.after_other_blocks > ends[other].size()) continue;  // the other has not finished those yet
      const double ready = b.start_s + delay[i];
      const double go = b.after_other_blocks > 0 ? std::max(ready, ends[other][b.after_other_blocks - 1]) : ready;
      b.wait_s = go - ready, delay[i] += b.wait_s;
      ends[i].push_back(b.end_s + delay[i]);
      ++done, moved = true;
    }
    if (!moved) throw Error(ErrorKind::usage, "cell zones: the two robots would wait for each other");  // orderThePairs has none
  }
  for (std::size_t i = 0; i < 2; ++i) robots[i].waits_s = delay[i], robots[i].finish_s = robots[i].program_s + delay[i];
  return std::max(robots[0].finish_s, robots[1].finish_s);
}

void requireProgram(const CellProgram& p) {
  if (!p.robot || !p.motions || !p.joints || !p.cycle) throw Error(ErrorKind::usage, "cell zones: a program is missing");
  if (p.robot->links.empty())
    throw Error(ErrorKind::usage, fmt::format("cell zones: {} has no link geometry (the robot file's 'links'): a cell cannot "
                                              "check that the two arms keep apart without it",
                                              p.robot->name));
  if (p.joints->joints.size() != p.motions->size())
    throw Error(ErrorKind::usage,
                fmt::format("cell zones: {} joint sets for {} motions", p.joints->joints.size(), p.motions->size()));
}

}  // namespace

CellZonesResult shareTheZone(const std::array<CellProgram, 2>& programs, const CellZonesOptions& options) {
  options.validate();
  const Stopwatch clock;
  for (const CellProgram& p : programs) requireProgram(p);
  CellZonesResult r;
  r.clearance_mm = options.clearance_mm;
  const double step = options.max_joint_step_deg * std::numbers::pi / 180;
  const std::array<std::vector<Block>, 2> blocks{blocksOf(programs[0], step), blocksOf(programs[1], step)};
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  r.closest_mm = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < blocks[0].size(); ++a)
    for (std::size_t b = 0; b < blocks[1].size(); ++b) {
      const double rough = blocks[0][a].all.exteriorDistance(blocks[1][b].all);
      const double d = rough >= options.clearance_mm ? rough : closestBetween(blocks[0][a], blocks[1][b], options.clearance_mm);
      r.closest_mm = std::min(r.closest_mm, d);
      if (d < options.clearance_mm) pairs.emplace_back(a, b);
    }
  for (std::size_t i = 0; i < 2; ++i) {
    r.robots[i].blocks = cellBlocks(blocks[i], endTimes(programs[i]));
    r.robots[i].program_s = programs[i].cycle->total_s;
  }
  r.conflicting_blocks = pairs.size();
  r.apart = pairs.empty();
  // The order of the pairs whose cycle is shortest.
  r.cycle_s = std::numeric_limits<double>::infinity();
  for (const Precedence rule : {Precedence::by_start, Precedence::first_robot, Precedence::second_robot}) {
    std::array<RobotInZones, 2> robots = r.robots;
    orderThePairs(pairs, rule, robots);
    const double cycle = cellCycle(robots);
    if (cycle < r.cycle_s - 1e-9) r.cycle_s = cycle, r.robots = std::move(robots);
  }
  std::array<std::size_t, 2> waits{0, 0};
  for (std::size_t i = 0; i < 2; ++i)
    for (const CellBlock& b : r.robots[i].blocks) waits[i] += b.after_other_blocks > 0;
  r.stages.push_back(
      {StageId::cell_zones, clock.ms(), programs[0].motions->size() + programs[1].motions->size(), r.conflicting_blocks,
       r.apart ? fmt::format("apart: the arms' swept boxes keep {:.1f} mm ({:.1f} required); cell {:.2f} s", r.closest_mm,
                             r.clearance_mm, r.cycle_s)
               : fmt::format("{} conflicting block pair(s) ({:.1f} mm required): {} and {} interlocked block(s), waits "
                             "{:.2f} s and {:.2f} s; cell {:.2f} s (programs {:.2f} s and {:.2f} s)",
                             r.conflicting_blocks, r.clearance_mm, waits[0], waits[1], r.robots[0].waits_s, r.robots[1].waits_s,
                             r.cycle_s, r.robots[0].program_s, r.robots[1].program_s)});
  return r;
}

}  // namespace spraypath
