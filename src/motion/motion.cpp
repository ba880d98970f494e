#include "spraypath/motion.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "spraypath/error.hpp"

namespace spraypath {

const char* toString(Motion::Role role) {
  switch (role) {
    case Motion::Role::home:
      return "home";
    case Motion::Role::approach:
      return "approach";
    case Motion::Role::path:
      return "path";
    case Motion::Role::retract:
      return "retract";
    case Motion::Role::travel:
      return "travel";
  }
  return "path";
}

void MotionOptions::validate() const {
  if (!(approach_mm >= 0) || !std::isfinite(approach_mm))
    throw Error(ErrorKind::usage, fmt::format("approach/retract clearance must be >= 0 mm, got {}", approach_mm));
  if (!(travel_speed_mm_s > 0) || !std::isfinite(travel_speed_mm_s))
    throw Error(ErrorKind::usage, fmt::format("travel speed must be > 0 mm/s, got {}", travel_speed_mm_s));
  if (!(spray_speed_mm_s >= 0) || !std::isfinite(spray_speed_mm_s))
    throw Error(ErrorKind::usage, fmt::format("export speed must be >= 0 mm/s, got {}", spray_speed_mm_s));
}

namespace {
Eigen::Isometry3d poseOf(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q.normalized().toRotationMatrix();
  t.translation() = p;
  return t;
}
}  // namespace

namespace {

// The home pose: the given one, or the gun pointing down `up` 300 mm above the approach height over
// the path's centre, tool x as near base x as the axis allows.
Eigen::Isometry3d homePose(const MotionOptions& o, const Eigen::Vector3d& up, const Eigen::Vector3d& centre, double top) {
  if (o.home) return *o.home;
  Eigen::Matrix3d down;
  down.col(2) = -up;
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(up) * up;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(up) * up;
  down.col(0) = x.normalized();
  down.col(1) = down.col(2).cross(down.col(0));
  Eigen::Isometry3d home = Eigen::Isometry3d::Identity();
  home.linear() = down;
  home.translation() = centre + (top + o.approach_mm + 300 - up.dot(centre)) * up;
  return home;
}

// The way the gun comes to a pass and leaves it: back along its spray axis, or up where the axis is
// turned more than 60° from straight down (a wall's band: along the wall at its standoff, not out
// into the cell where the arm may not reach).
Eigen::Vector3d awayFrom(const Eigen::Vector3d& spray, const Eigen::Vector3d& up) {
  return -spray.dot(up) >= 0.5 ? Eigen::Vector3d(-spray) : up;
}

// A pose lifted along `up` onto the travel plane at `height` (the pose itself when it is above it).
Eigen::Isometry3d lifted(const Eigen::Isometry3d& t, const Eigen::Vector3d& up, double height) {
  Eigen::Isometry3d l = t;
  const double h = up.dot(t.translation());
  if (h < height) l.translation() += (height - h) * up;
  return l;
}

// The moves to pass p's approach pose `a`: one joint move without a travel plane; with one, from
// the last retract up to the plane, across it (a pass marked via_home: a joint move to home and one
// back down to above its approach) and down to the approach (the first pass: down from
// home, or a joint move straight to an approach above the plane).
void appendApproach(std::vector<Motion>& m, const ToolPath& path, const Eigen::Vector3d& up, const Eigen::Isometry3d& a,
                    const Eigen::Isometry3d& home, std::size_t p, bool first, double v_travel) {
  auto move = [&](Motion::Kind kind, Motion::Role role, const Eigen::Isometry3d& pose, std::size_t waypoint) {
    m.push_back(
        {.kind = kind, .role = role, .pose = pose, .speed_mm_s = v_travel, .gun = false, .pass = p, .waypoint = waypoint});
  };
  if (!path.travel) {
    move(Motion::Kind::joint, Motion::Role::approach, a, 0);
    return;
  }
  const double height = path.travel->height_mm;
  std::size_t k = 0;
  const Eigen::Isometry3d above = lifted(a, up, height);
  const bool descend = (above.translation() - a.translation()).norm() > 1e-9;  // the approach is below the plane
  auto differs = [&](const Eigen::Isometry3d& t) { return (t.translation() - m.back().pose.translation()).norm() > 1e-9; };
  if (first) {
    if (descend) move(Motion::Kind::joint, Motion::Role::travel, above, k++);
  } else {  // from the last retract: up to the plane, across on it (or by home), down in the approach
    const Eigen::Isometry3d rise = lifted(m.back().pose, up, height);
    if (differs(rise)) move(Motion::Kind::linear, Motion::Role::travel, rise, k++);
    if (path.passes[p].via_home) {
      move(Motion::Kind::joint, Motion::Role::travel, home, k++);
      if (descend) move(Motion::Kind::joint, Motion::Role::travel, above, k++);
    } else if (descend && differs(above)) {
      move(Motion::Kind::linear, Motion::Role::travel, above, k++);
    }
  }
  const bool from_home = first || path.passes[p].via_home;
  move(from_home && !descend ? Motion::Kind::joint : Motion::Kind::linear, Motion::Role::approach, a, 0);
}

}  // namespace

std::vector<Motion> motionList(const ToolPath& path, double default_speed, const MotionOptions& o) {
  o.validate();
  if (!(default_speed > 0)) throw Error(ErrorKind::usage, "the tool path's gun speed must be > 0 mm/s");
  const Eigen::Vector3d up = path.travel ? path.travel->up.normalized() : Eigen::Vector3d::UnitZ();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double top = path.travel ? path.travel->height_mm : -1e300;
  std::size_t count = 0;
  for (const Pass& p : path.passes)
    for (const Waypoint& w : p.waypoints) centre += w.position, top = std::max(top, up.dot(w.position)), ++count;
  if (count == 0) throw Error(ErrorKind::bad_input, "the tool path has no waypoints: nothing to export");
  centre /= static_cast<double>(count);
  const Eigen::Isometry3d home = homePose(o, up, centre, top);
  const double v_travel = o.travel_speed_mm_s;
  std::vector<Motion> m;
  // A move with the gun off at the travel speed.
  auto gunOff = [&](Motion::Kind kind, Motion::Role role, const Eigen::Isometry3d& pose, std::size_t pass, std::size_t waypoint) {
    m.push_back(
        {.kind = kind, .role = role, .pose = pose, .speed_mm_s = v_travel, .gun = false, .pass = pass, .waypoint = waypoint});
  };
  gunOff(Motion::Kind::joint, Motion::Role::home, home, 0, 0);
  bool first = true;
  for (std::size_t p = 0; p < path.passes.size(); ++p) {
    const auto& ws = path.passes[p].waypoints;
    if (ws.empty()) continue;
    Eigen::Isometry3d a = poseOf(ws.front().position, ws.front().orientation);
    a.translation() += o.approach_mm * awayFrom(ws.front().sprayDirection(), up);
    appendApproach(m, path, up, a, home, p, first, v_travel);
    first = false;
    for (std::size_t i = 0; i < ws.size(); ++i) {
      const bool gun = i > 0 && ws[i - 1].spray;
      double v = v_travel;
      if (i > 0)
        v = o.spray_speed_mm_s > 0 ? o.spray_speed_mm_s : ws[i - 1].speed_mm_s > 0 ? ws[i - 1].speed_mm_s : default_speed;
      m.push_back({.kind = Motion::Kind::linear,
                   .role = Motion::Role::path,
                   .pose = poseOf(ws[i].position, ws[i].orientation),
                   .speed_mm_s = v,
                   .gun = gun,
                   .pass = p,
                   .waypoint = i});
    }
    Eigen::Isometry3d r = poseOf(ws.back().position, ws.back().orientation);
    r.translation() += o.approach_mm * awayFrom(ws.back().sprayDirection(), up);
    gunOff(Motion::Kind::linear, Motion::Role::retract, r, p, ws.size() - 1);
  }
  if (path.travel) {
    const Eigen::Isometry3d rise = lifted(m.back().pose, up, path.travel->height_mm);
    if ((rise.translation() - m.back().pose.translation()).norm() > 1e-9)
      gunOff(Motion::Kind::linear, Motion::Role::travel, rise, path.passes.size(), 0);
  }
  gunOff(Motion::Kind::joint, Motion::Role::home, home, path.passes.size(), 0);
  return m;
}

}  // namespace spraypath
