#include "spraypath/link_clearance.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "spraypath/error.hpp"

namespace spraypath {

void LinkClearanceOptions::validate() const {
  if (!(max_joint_step_deg > 0) || !std::isfinite(max_joint_step_deg))
    throw Error(ErrorKind::usage, fmt::format("link clearance: joint step must be > 0 deg, got {}", max_joint_step_deg));
  if (!(segment_step_mm > 0) || !std::isfinite(segment_step_mm))
    throw Error(ErrorKind::usage, fmt::format("link clearance: segment step must be > 0 mm, got {}", segment_step_mm));
}

namespace {

// Beyond this over the clearance asked for (and the capsule's radius), a link is far enough:
// the distance queries stop looking there.
constexpr double kLookFarther = 250;
constexpr std::size_t kProblemsKept = 10;

// Where a capsule was last evaluated, and what it had to spare there.
struct LastSeen {
  bool seen = false;
  Eigen::Vector3d a{Eigen::Vector3d::Zero()}, b{Eigen::Vector3d::Zero()};
  double slack_mm = 0;
};

// Checks the capsules at one joint sample after another, keeping what the result needs.
class LinkCheck {
 public:
  LinkCheck(const std::vector<Motion>& motions, const RobotModel& robot, const Obstacles& obstacles,
            const LinkClearanceOptions& options, LinkClearanceResult& result)
      : motions_(motions), robot_(robot), obstacles_(obstacles), options_(options), r_(result), last_(robot.links.size()) {
    r_.per_link.resize(robot.links.size());
    for (std::size_t l = 0; l < robot.links.size(); ++l)
      r_.per_link[l].link = robot.links[l].name, r_.per_link[l].clearance_mm = std::numeric_limits<double>::infinity();
    r_.closest.clearance_mm = std::numeric_limits<double>::infinity();
  }

  // The capsules at joint values q on the move to motion k's target, the part's frame `shift`
  // along the robot's (y, mm) from where the robot sees it.
  void at(const Joints& q, std::size_t k, double shift) {
    ++r_.samples;
    std::vector<Eigen::Vector3d> points = robot_.pointsAt(q);
    for (Eigen::Vector3d& p : points) p.y() += shift;
    for (std::size_t l = 0; l < robot_.links.size(); ++l) {
      const LinkCapsule& link = robot_.links[l];
      const Eigen::Vector3d &a = points[link.from], &b = points[link.to];
      LastSeen& last = last_[l];
      if (last.seen && std::max((a - last.a).norm(), (b - last.b).norm()) < last.slack_mm) continue;
      Eigen::Vector3d nearest;
      bool farther = false;
      const double c = capsuleClearance(a, b, link.radius_mm, nearest, farther);
      last = {true, a, b, c - r_.required_mm};
      record(l, c, farther, k, nearest);
    }
  }

 private:
  // From the capsule's surface to the nearest obstacle, mm (see the file comment); `nearest` the
  // point of its segment where that is.
  double capsuleClearance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, Eigen::Vector3d& nearest,
                          bool& farther) {
    ++r_.evaluations;
    const double length = (b - a).norm();
    const int pieces = std::max(1, static_cast<int>(std::ceil(length / options_.segment_step_mm)));
    const double half_step = length / pieces / 2;
    const double cap = r_.required_mm + radius + half_step + kLookFarther;
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= pieces; ++i) {
      const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(i) / pieces);
      const double d = obstacles_.distance(p, cap);
      if (d < best) best = d, nearest = p;
    }
    farther = best >= cap;
    return best - half_step - radius;
  }

  void record(std::size_t l, double c, bool farther, std::size_t k, const Eigen::Vector3d& nearest) {
    const Motion& m = motions_[k];
    const LinkSpot spot{robot_.links[l].name, c, farther, k, m.role, m.pass, m.waypoint, nearest};
    if (c < r_.per_link[l].clearance_mm) r_.per_link[l] = spot;
    if (c < r_.closest.clearance_mm) r_.closest = spot;
    if (c >= r_.required_mm) return;
    r_.safe = false;
    if (!r_.unsafe_motions.empty() && r_.unsafe_motions.back() == k) {
      if (c < r_.unsafe_spots.back().clearance_mm) r_.unsafe_spots.back() = spot;
      return;
    }
    r_.unsafe_motions.push_back(k);
    r_.unsafe_spots.push_back(spot);
    if (r_.problems.size() < kProblemsKept)
      r_.problems.push_back(fmt::format("{} {:.1f} mm from the {} (at least {:.1f}) on the {} move of pass {}{}", spot.link, c,
                                        nearBelt(nearest, c + robot_.links[l].radius_mm) ? "belt" : "part", r_.required_mm,
                                        toString(m.role), m.pass + 1,
                                        m.role == Motion::Role::path ? fmt::format(" (waypoint {})", m.waypoint) : ""));
  }

  // Whether the belt is what lies `distance` from p (rather than the part).
  [[nodiscard]] bool nearBelt(const Eigen::Vector3d& p, double distance) const {
    const auto& belt = obstacles_.belt();
    return belt && belt->normal.dot(p) - belt->offset <= distance + options_.segment_step_mm;
  }

  const std::vector<Motion>& motions_;
  const RobotModel& robot_;
  const Obstacles& obstacles_;
  const LinkClearanceOptions& options_;
  LinkClearanceResult& r_;
  std::vector<LastSeen> last_;
};

// The belt's travel (the part's frame from the robot's, along y) at fraction f of the move to
// motion k's target, mm; 0 without tracking.
double shiftAt(const std::optional<BeltTiming>& belt, std::size_t k, double f) {
  if (!belt) return 0;
  const double t0 = belt->arrival_s[k > 0 ? k - 1 : 0], t1 = belt->arrival_s[k];
  return belt->trigger_mm + belt->pickup_mm + belt->speed_mm_s * (t0 + f * (t1 - t0));
}

std::string summary(const LinkClearanceResult& r, const RobotModel& robot) {
  if (!r.checked) return fmt::format("{} has no link geometry: links not checked", robot.name);
  return fmt::format("{} links, closest {:.1f} mm ({}, {} move of pass {}), {:.1f} mm required; {} samples, {} evaluated",
                     r.links, r.closest.clearance_mm, r.closest.link, toString(r.closest.role), r.closest.pass + 1, r.required_mm,
                     r.samples, r.evaluations);
}

}  // namespace

std::vector<JointSample> jointSamples(const ProgramJoints& j, std::size_t k, double step) {
  if (k == 0) return {{j.joints[0], 0.0}};
  std::vector<const Joints*> chain{&j.joints[k - 1]};
  if (k < j.via.size())
    for (const Joints& v : j.via[k]) chain.push_back(&v);
  chain.push_back(&j.joints[k]);
  const double pieces = static_cast<double>(chain.size() - 1);
  std::vector<JointSample> out;
  for (std::size_t i = 1; i < chain.size(); ++i) {
    const Joints &a = *chain[i - 1], &b = *chain[i];
    double turn = 0;
    for (int n = 0; n < 6; ++n) turn = std::max(turn, std::abs(b[n] - a[n]));
    const int parts = std::max(1, static_cast<int>(std::ceil(turn / step)));
    for (int s = 1; s <= parts; ++s) {
      const double f = static_cast<double>(s) / parts;
      JointSample& sample = out.emplace_back();
      for (int n = 0; n < 6; ++n) sample.q[n] = a[n] + f * (b[n] - a[n]);
      sample.fraction = (static_cast<double>(i - 1) + f) / pieces;
    }
  }
  return out;
}

LinkClearanceResult checkLinkClearance(const std::vector<Motion>& motions, const ProgramJoints& joints, const RobotModel& robot,
                                       const Obstacles& obstacles, const std::optional<BeltTiming>& belt,
                                       const LinkClearanceOptions& options) {
  options.validate();
  const Stopwatch clock;
  LinkClearanceResult r;
  r.required_mm = robot.link_clearance_mm;
  r.links = robot.links.size();
  r.checked = !robot.links.empty() && !motions.empty();
  if (r.checked) {
    if (joints.joints.size() != motions.size())
      throw Error(ErrorKind::usage,
                  fmt::format("link clearance: {} joint sets for {} motions", joints.joints.size(), motions.size()));
    if (belt && belt->arrival_s.size() != motions.size())
      throw Error(ErrorKind::usage,
                  fmt::format("link clearance: {} arrivals for {} motions", belt->arrival_s.size(), motions.size()));
    LinkCheck check(motions, robot, obstacles, options, r);
    const double step = options.max_joint_step_deg * std::numbers::pi / 180;
    for (std::size_t k = 0; k < motions.size(); ++k)
      for (const JointSample& s : jointSamples(joints, k, step)) check.at(s.q, k, shiftAt(belt, k, s.fraction));
  }
  if (!r.safe)
    r.diagnostics.push_back(
        {DiagnosticCode::link_too_close,
         fmt::format("{}'s {} comes {:.1f} mm from the part or the belt (at least {:.1f} mm) on {} motion(s), first: {}; no "
                     "program is written (a robot base farther from the part, a higher travel plane or the link's true "
                     "radius in the robot file clears it)",
                     robot.name, r.closest.link, r.closest.clearance_mm, r.required_mm, r.unsafe_motions.size(),
                     r.problems.front()),
         {{"motions", static_cast<double>(r.unsafe_motions.size())},
          {"closest_mm", r.closest.clearance_mm},
          {"required_mm", r.required_mm}}});
  r.stages.push_back({StageId::link_clearance, clock.ms(), motions.size(), r.evaluations, summary(r, robot)});
  return r;
}

}  // namespace spraypath
