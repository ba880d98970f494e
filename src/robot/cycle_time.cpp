#include "spraypath/cycle_time.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "spraypath/belt_reach.hpp"
#include "spraypath/error.hpp"

namespace spraypath {

namespace {

constexpr double kPi = std::numbers::pi, kDeg = kPi / 180;
constexpr double kFollowMm = 25, kFollowRad = 5 * kDeg;  // linear moves are followed this finely
constexpr double kMaxFollowStep = 60 * kDeg;  // a joint jumping further between two of those points has wrapped within its limits

// The solution for `tcp` on `branch` (else on any: `got` says which) with each joint's turn
// nearest `near`, the one nearest `near` of those; false where none lies within the limits (`why`
// says what stops the solution on `branch`).
bool solveNear(const RobotModel& robot, const Eigen::Isometry3d& tcp, const Joints& near, std::uint8_t branch, Joints& q,
               std::uint8_t& got, std::string& why) {
  const std::vector<IkSolution> sols = inverseKinematics(robot.arm, robot.flangeFor(tcp), near[3]);
  double best = std::numeric_limits<double>::infinity();
  bool on_branch = false;
  why = sols.empty() ? "out of reach" : fmt::format("not reachable in configuration {}", branch);
  for (const IkSolution& s : sols) {
    Joints c{};
    double gap = 0;
    bool ok = true;
    for (int i = 0; i < 6 && ok; ++i) {
      c[i] = robot.turnNear(i, s.joints[i], near[i]);
      ok = !std::isnan(c[i]);
      if (ok) gap = std::max(gap, std::abs(c[i] - near[i]));
      if (!ok && s.branch == branch)
        why = fmt::format("joint {} at {:.1f}° is outside [{:.1f}°, {:.1f}°]", i + 1, s.joints[i] / kDeg,
                          robot.joints[i].min_rad / kDeg, robot.joints[i].max_rad / kDeg);
    }
    if (!ok) continue;
    const bool same = s.branch == branch;
    if ((same && !on_branch) || (same == on_branch && gap < best)) best = gap, q = c, got = s.branch, on_branch = same;
  }
  return best < std::numeric_limits<double>::infinity();
}

// The pose a fraction t of the way from a to b: position along the line, orientation slerped.
Eigen::Isometry3d between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = a.translation() + t * (b.translation() - a.translation());
  p.linear() = Eigen::Quaterniond(a.linear()).slerp(t, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return p;
}

double turnAngle(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

// Pieces a linear move is followed in.
std::size_t followPieces(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const double n = std::max((b.translation() - a.translation()).norm() / kFollowMm, turnAngle(a, b) / kFollowRad);
  return static_cast<std::size_t>(std::clamp(std::ceil(n), 1.0, 400.0));
}

// Time to move distance d from rest to rest with speed v and acceleration a at most.
double restToRest(double d, double v, double a) { return d <= v * v / a ? 2 * std::sqrt(d / a) : d / v + v / a; }

// Time over length L from speed v0 to v1 (each reachable from the other within L), the speed at
// most `cap`, accelerating and braking at a.
double pieceTime(double L, double v0, double v1, double cap, double a) {
  v0 = std::min(v0, cap), v1 = std::min(v1, cap);
  const double up = (cap * cap - v0 * v0) / (2 * a), down = (cap * cap - v1 * v1) / (2 * a);
  if (up + down <= L) return (cap - v0) / a + (cap - v1) / a + (L - up - down) / cap;
  const double peak = std::sqrt(std::max(0.0, (2 * a * L + v0 * v0 + v1 * v1) / 2));
  return (std::max(peak, v0) - v0) / a + (std::max(peak, v1) - v1) / a;
}

}  // namespace

void CycleTimeOptions::validate() const {
  if (!(zone_mm >= 0) || !std::isfinite(zone_mm))
    throw Error(ErrorKind::usage, fmt::format("cycle time zone must be >= 0 mm, got {}", zone_mm));
}

namespace {

// The joint values of a program's motions, motion by motion (programJoints).
class JointPlanner {
 public:
  JointPlanner(const std::vector<Motion>& m, const FeasibilityResult& f, const RobotModel& robot, const JointMoveCheck& check)
      : m_(m), f_(f), robot_(robot), check_(check), n_(m.size()), have_(m.size(), false) {
    out_.joints.assign(n_, {}), out_.branch.assign(n_, 0), out_.via.assign(n_, {});
  }

  ProgramJoints run() {
    pathJoints();
    const auto first = std::find(have_.begin(), have_.end(), true);
    if (first == have_.end()) {
      if (out_.problem.empty()) out_.problem = "no waypoint has joint values";
      return std::move(out_);
    }
    // Backward from the first waypoint, each motion next to the one after it.
    for (auto k = static_cast<std::size_t>(first - have_.begin()); k-- > 0;) place(k, out_.joints[k + 1], out_.branch[k + 1]);
    // Forward: each linear move followed on its start's configuration; its end, where the path does
    // not fix it, next to the pass it leads into (an approach) or else to where the move arrives.
    for (std::size_t k = 1; k < n_; ++k) forward(k);
    out_.complete = out_.problem.empty();
    return std::move(out_);
  }

 private:
  void fail(std::size_t k, const std::string& why) {
    if (!out_.problem.empty()) return;
    out_.problem_motion = k;
    if (m_[k].role == Motion::Role::path)
      out_.problem = fmt::format("the move to waypoint {} of pass {}: {}", m_[k].waypoint, m_[k].pass + 1, why);
    else
      out_.problem = fmt::format("motion {} ({} of pass {}): {}", k + 1, toString(m_[k].role), m_[k].pass + 1, why);
  }

  // The waypoints' joint values, as the feasibility stage solved them.
  void pathJoints() {
    for (std::size_t k = 0; k < n_; ++k) {
      if (m_[k].role != Motion::Role::path) continue;
      const auto it = std::find_if(f_.passes.begin(), f_.passes.end(), [&](const PassJoints& p) { return p.pass == m_[k].pass; });
      if (it == f_.passes.end() || !it->feasible || m_[k].waypoint >= it->joints.size()) {
        fail(k, "its pass is not feasible");
        continue;
      }
      out_.joints[k] = it->joints[m_[k].waypoint], out_.branch[k] = it->branch, have_[k] = true;
      const Eigen::Isometry3d at = robot_.tcpAt(out_.joints[k]);
      if ((at.translation() - m_[k].pose.translation()).norm() > 1e-3 || turnAngle(at, m_[k].pose) > 1e-6)
        fail(k, "its pose is not the one the feasibility stage solved (the path without the orientations it chose?)");
    }
  }

  // Motion k next to `near`, on `branch` where it can be.
  void place(std::size_t k, const Joints& near, std::uint8_t branch) {
    std::string why;
    if (!solveNear(robot_, m_[k].pose, near, branch, out_.joints[k], out_.branch[k], why)) fail(k, why);
    have_[k] = true;
  }

  // The linear move k followed piece by piece on its start's configuration: the joint values on the
  // way (out_.via[k]) and where it arrives (`near`); why it cannot be followed, empty where it can.
  std::string followLine(std::size_t k, Joints& near) {
    const std::size_t pieces = followPieces(m_[k - 1].pose, m_[k].pose);
    for (std::size_t j = 1; j < pieces; ++j) {
      Joints q{};
      std::uint8_t b = 0;
      std::string why;
      const double t = static_cast<double>(j) / static_cast<double>(pieces);
      bool ok = solveNear(robot_, between(m_[k - 1].pose, m_[k].pose, t), near, out_.branch[k - 1], q, b, why) &&
                b == out_.branch[k - 1];
      for (std::size_t i = 0; i < 6 && ok; ++i)
        if (std::abs(q[i] - near[i]) > kMaxFollowStep) {  // it would have to pass its limit: the nearest turn within is far
          ok = false;
          why = fmt::format("joint {} would pass its limit ({:.1f}°)", i + 1,
                            (std::abs(robot_.joints[i].max_rad - near[i]) < std::abs(robot_.joints[i].min_rad - near[i])
                                 ? robot_.joints[i].max_rad
                                 : robot_.joints[i].min_rad) /
                                kDeg);
        }
      if (!ok) {
        out_.via[k].clear(), near = out_.joints[k - 1];
        return fmt::format("{:.0f} % of the way along the linear move, {}", 100 * t, why);
      }
      out_.via[k].push_back(q), near = q;
    }
    return {};
  }

  // A pass's first waypoint: the stage chose each joint's turn without knowing where the arm comes
  // from; the whole pass turns by whole turns of a joint to go on from `near`, where the joint's
  // range allows.
  void turnPassTowards(std::size_t k, const Joints& near) {
    std::size_t end = k;
    while (end < n_ && m_[end].role == Motion::Role::path && m_[end].pass == m_[k].pass) ++end;
    for (std::size_t i = 0; i < 6; ++i) {
      const double turns = std::round((near[i] - out_.joints[k][i]) / (2 * kPi));
      if (turns == 0) continue;
      bool fits = true;
      for (std::size_t j = k; j < end && fits; ++j) {
        const double v = out_.joints[j][i] + 2 * kPi * turns;
        fits = v >= robot_.joints[i].min_rad && v <= robot_.joints[i].max_rad;
      }
      if (fits)
        for (std::size_t j = k; j < end; ++j) out_.joints[j][i] += 2 * kPi * turns;
    }
  }

  // A gun-off move the wrist cannot follow in a straight line runs as a joint move, where its gun
  // path passes the check (else the gun may dip no lower than the move's ends).
  void asJointMove(std::size_t k, const std::string& unfollowed) {
    std::vector<Eigen::Isometry3d> gun;
    for (int j = 0; j <= 32; ++j) {
      Joints q{};
      for (std::size_t i = 0; i < 6; ++i) q[i] = out_.joints[k - 1][i] + (out_.joints[k][i] - out_.joints[k - 1][i]) * j / 32.0;
      gun.push_back(robot_.tcpAt(q));
    }
    std::string why;
    if (check_) {
      why = check_(gun);
    } else {
      const double floor = std::min(m_[k - 1].pose.translation().z(), m_[k].pose.translation().z()) - 1e-6;
      double lowest = std::numeric_limits<double>::infinity();
      for (const auto& t : gun) lowest = std::min(lowest, t.translation().z());
      if (lowest < floor) why = fmt::format("the gun would dip {:.0f} mm below its ends", floor - lowest);
    }
    if (!why.empty()) fail(k, fmt::format("{}; as a joint move {}", unfollowed, why));
    out_.via[k].clear();
    out_.joint_moves.push_back(k);
  }

  void forward(std::size_t k) {
    const bool cyclic = n_ > 1 && m_.back().role == Motion::Role::home && m_.front().role == Motion::Role::home;
    const bool linear = m_[k].kind == Motion::Kind::linear;
    Joints near = out_.joints[k - 1];                                       // where the arm arrives
    std::string unfollowed = linear ? followLine(k, near) : std::string();  // why the straight line cannot be followed
    if (k + 1 == n_ && cyclic) {  // back home as it started: the programs declare home once
      out_.joints[k] = out_.joints.front(), out_.branch[k] = out_.branch.front();
    } else if (!have_[k] && k + 1 < n_ && have_[k + 1] && m_[k + 1].role == Motion::Role::path) {
      place(k, out_.joints[k + 1], out_.branch[k + 1]);  // an approach: on its pass's configuration
    } else if (!have_[k]) {
      place(k, near, out_.branch[k - 1]);
    } else if (linear && m_[k].role == Motion::Role::path && (m_[k].waypoint == 0 || m_[k - 1].role != Motion::Role::path)) {
      turnPassTowards(k, near);
    }
    if (linear && unfollowed.empty())  // the move must arrive at its end's joint values
      for (std::size_t i = 0; i < 6 && unfollowed.empty(); ++i)
        if (std::abs(out_.joints[k][i] - near[i]) > 0.5)
          unfollowed = fmt::format("joint {} arrives {:.0f}° from the value its end needs (it would have to unwind)", i + 1,
                                   std::abs(out_.joints[k][i] - near[i]) / kDeg);
    const bool reconfigures = linear && out_.branch[k] != out_.branch[k - 1];
    if (reconfigures && unfollowed.empty()) unfollowed = "it changes the arm's configuration";
    if (unfollowed.empty()) return;
    if (!linear || m_[k].gun || m_[k].role == Motion::Role::path)  // a move of the pass itself stays straight
      fail(k, unfollowed);
    else
      asJointMove(k, unfollowed);
  }

  const std::vector<Motion>& m_;
  const FeasibilityResult& f_;
  const RobotModel& robot_;
  const JointMoveCheck& check_;
  std::size_t n_;
  ProgramJoints out_;
  std::vector<bool> have_;
};

}  // namespace

ProgramJoints programJoints(const std::vector<Motion>& m, const FeasibilityResult& f, const RobotModel& robot,
                            const JointMoveCheck& check) {
  return JointPlanner(m, f, robot, check).run();
}

std::string whyNotTheseJoints(const std::vector<Motion>& motions, const CheckedJoints& checked, const RobotModel& robot) {
  if (checked.belt && checked.belt->arrival_s.size() != motions.size())
    return fmt::format("their belt timing is for {} motions, this program has {}", checked.belt->arrival_s.size(),
                       motions.size());
  std::vector<Motion> on_belt;  // on the moving belt: the targets where the robot meets them
  if (checked.belt) on_belt = motionsOnTheBelt(motions, *checked.belt);
  const std::vector<Motion>& m = checked.belt ? on_belt : motions;
  if (checked.fingerprint != robotFingerprint(robot))
    return fmt::format(
        "they were checked on {} of fingerprint {}, this robot file's is {} (another robot, or another base, "
        "tool or limits)",
        checked.robot, checked.fingerprint, robotFingerprint(robot));
  const ProgramJoints& pj = checked.joints;
  if (!pj.complete) return "their check did not reach every motion";
  if (pj.joints.size() != m.size() || pj.branch.size() != m.size())
    return fmt::format("they are for {} motions, this program has {}", pj.joints.size(), m.size());
  if (std::any_of(pj.joint_moves.begin(), pj.joint_moves.end(), [&m](std::size_t k) { return k >= m.size(); }))
    return "a joint move they name is not a motion of this program";
  for (std::size_t k = 0; k < m.size(); ++k) {
    if (!robot.withinLimits(pj.joints[k])) return fmt::format("motion {}'s joint values are past the robot's limits", k + 1);
    const Eigen::Isometry3d at = robot.tcpAt(pj.joints[k]);
    const double off_mm = (at.translation() - m[k].pose.translation()).norm();
    const double off_deg = Eigen::AngleAxisd(at.linear().transpose() * m[k].pose.linear()).angle() / kDeg;
    if (!(off_mm <= 0.01 && off_deg <= 0.01))
      return fmt::format(
          "motion {}'s joint values put the gun {:.3f} mm and {:.3f}° from its target (another home, approach "
          "or path)",
          k + 1, off_mm, off_deg);
  }
  return {};
}

namespace {

// The motions as profile pieces: a joint move whole (each joint from rest to rest), a linear
// move in the pieces it is followed in, each capped by the TCP's and the joints' speeds;
// `limiter` gets what caps each piece (a joint, -1 the TCP speed, -2 none).
void profilePieces(const std::vector<Motion>& m, const ProgramJoints& pj, const RobotModel& robot, CycleTimeResult& r,
                   std::vector<int>& limiter) {
  const double tcp_v = robot.max_tcp_speed_mm_s, tcp_a = robot.max_tcp_accel_mm_s2;
  std::vector<bool> as_joint(m.size(), false);  // gun-off moves the program runs as joint moves
  for (std::size_t k : pj.joint_moves) as_joint[k] = true;
  auto jointMove = [&](std::size_t k, const Joints& a, const Joints& b, double length) {
    ProfilePiece p;
    p.motion = k, p.joint_move = true;
    for (std::size_t i = 0; i < 6; ++i) {
      p.travel_rad[i] = std::abs(b[i] - a[i]);
      p.time_s =
          std::max(p.time_s, restToRest(p.travel_rad[i], robot.joints[i].max_speed_rad_s, robot.joints[i].max_accel_rad_s2));
    }
    p.length_mm = length;
    r.profile.push_back(p), limiter.push_back(-2);
  };
  for (std::size_t k = 1; k < m.size(); ++k) {
    if (m[k].kind == Motion::Kind::joint || as_joint[k]) {
      jointMove(k, pj.joints[k - 1], pj.joints[k], (m[k].pose.translation() - m[k - 1].pose.translation()).norm());
      continue;
    }
    std::vector<Joints> at{pj.joints[k - 1]};
    at.insert(at.end(), pj.via[k].begin(), pj.via[k].end());
    at.push_back(pj.joints[k]);
    const double L = (m[k].pose.translation() - m[k - 1].pose.translation()).norm() / static_cast<double>(at.size() - 1);
    for (std::size_t j = 1; j < at.size(); ++j) {
      if (L < 1e-9) {  // a turn on the spot: the joints alone
        jointMove(k, at[j - 1], at[j], 0);
        continue;
      }
      ProfilePiece p;
      p.motion = k, p.length_mm = L;
      p.cap_mm_s = std::min(m[k].speed_mm_s, tcp_v);
      p.accel_mm_s2 = tcp_a;
      int lim = p.cap_mm_s < m[k].speed_mm_s ? -1 : -2;
      for (std::size_t i = 0; i < 6; ++i) {
        const double dq = p.travel_rad[i] = std::abs(at[j][i] - at[j - 1][i]);
        if (dq < 1e-12) continue;
        if (const double v = L * robot.joints[i].max_speed_rad_s / dq; v < p.cap_mm_s) p.cap_mm_s = v, lim = static_cast<int>(i);
        p.accel_mm_s2 = std::min(p.accel_mm_s2, L * robot.joints[i].max_accel_rad_s2 / dq);
      }
      r.profile.push_back(p), limiter.push_back(lim);
    }
  }
}

// The speed at each piece boundary: at rest beside a joint move and at the ends, through a target
// no faster than its blend arc allows, then forward (accelerating) and backward (braking) within
// each piece's acceleration.
std::vector<double> boundarySpeeds(const std::vector<Motion>& m, const CycleTimeResult& r, const CycleTimeOptions& o) {
  const std::size_t np = r.profile.size();
  std::vector<double> v(np + 1, 0);  // v[j]: speed at the start of piece j
  for (std::size_t j = 1; j < np; ++j) {
    const ProfilePiece &a = r.profile[j - 1], &b = r.profile[j];
    if (a.joint_move || b.joint_move) continue;
    double lim = std::min(a.cap_mm_s, b.cap_mm_s);
    if (a.motion != b.motion) {  // a programmed target: blended at the zone, or a stop
      const Eigen::Vector3d d1 = m[a.motion].pose.translation() - m[a.motion - 1].pose.translation();
      const Eigen::Vector3d d2 = m[b.motion].pose.translation() - m[b.motion - 1].pose.translation();
      const double zone = std::min({o.zone_mm, 0.5 * d1.norm(), 0.5 * d2.norm()});
      const double turn = std::acos(std::clamp(d1.normalized().dot(d2.normalized()), -1.0, 1.0));
      if (zone <= 0 || turn > kPi - 1e-6)
        lim = 0;
      else if (turn > 1e-9)
        lim = std::min(lim, std::sqrt(std::min(a.accel_mm_s2, b.accel_mm_s2) * zone / std::tan(turn / 2)));
    }
    v[j] = lim;
  }
  for (std::size_t j = 0; j < np; ++j)
    if (!r.profile[j].joint_move)
      v[j + 1] = std::min(v[j + 1], std::sqrt(v[j] * v[j] + 2 * r.profile[j].accel_mm_s2 * r.profile[j].length_mm));
  for (std::size_t j = np; j-- > 0;)
    if (!r.profile[j].joint_move)
      v[j] = std::min(v[j], std::sqrt(v[j + 1] * v[j + 1] + 2 * r.profile[j].accel_mm_s2 * r.profile[j].length_mm));
  return v;
}

// Per motion: its time, and the least cap of its pieces with what caps it.
struct MotionTimes {
  std::vector<double> motion_s, cap_min;
  std::vector<int> motion_lim;
};
MotionTimes motionTimes(const std::vector<Motion>& m, const std::vector<double>& v, const std::vector<int>& limiter,
                        CycleTimeResult& r) {
  const std::size_t np = r.profile.size();
  std::vector<double> motion_s(m.size(), 0), cap_min(m.size(), std::numeric_limits<double>::infinity());
  std::vector<int> motion_lim(m.size(), -2);
  for (std::size_t j = 0; j < np; ++j) {
    ProfilePiece& p = r.profile[j];
    if (!p.joint_move) {
      p.v_in_mm_s = v[j], p.v_out_mm_s = v[j + 1];
      p.time_s = pieceTime(p.length_mm, v[j], v[j + 1], p.cap_mm_s, p.accel_mm_s2);
      if (p.cap_mm_s < cap_min[p.motion]) cap_min[p.motion] = p.cap_mm_s, motion_lim[p.motion] = limiter[j];
    } else {
      r.joint_moves_s += p.time_s;
    }
    motion_s[p.motion] += p.time_s;
  }
  return {std::move(motion_s), std::move(cap_min), std::move(motion_lim)};
}

// The program's time, each pass's start and duration, its gun-on time against the planned, and
// the gun-on moves that run slower than planned; how many did.
std::size_t totals(const std::vector<Motion>& m, const MotionTimes& t, CycleTimeResult& r) {
  const auto& motion_s = t.motion_s;
  const auto& cap_min = t.cap_min;
  const auto& motion_lim = t.motion_lim;
  double clock = 0;
  std::size_t slow_count = 0;
  for (std::size_t k = 1; k < m.size(); ++k) {
    const Motion& mo = m[k];
    const bool in_pass = mo.role == Motion::Role::approach || mo.role == Motion::Role::path || mo.role == Motion::Role::retract;
    if (in_pass) {
      if (r.passes.empty() || r.passes.back().pass != mo.pass) {
        r.passes.push_back({});
        r.passes.back().pass = mo.pass, r.passes.back().start_s = clock;
      }
      r.passes.back().duration_s += motion_s[k];
    }
    if (mo.gun) {
      const double len = (mo.pose.translation() - m[k - 1].pose.translation()).norm(), planned = len / mo.speed_mm_s;
      r.gun_on_s += motion_s[k], r.planned_gun_on_s += planned;
      if (in_pass) r.passes.back().gun_on_s += motion_s[k], r.passes.back().planned_gun_on_s += planned;
      if (motion_s[k] > 1.01 * planned && len > 1e-9) {
        ++slow_count;
        if (r.slow.size() < 1000) {
          const int lim = cap_min[k] < 0.99 * mo.speed_mm_s ? motion_lim[k] : -2;
          r.slow.push_back({mo.pass, mo.waypoint, mo.speed_mm_s, len / motion_s[k],
                            lim >= 0    ? fmt::format("joint {} speed", lim + 1)
                            : lim == -1 ? std::string("TCP speed")
                                        : std::string("acceleration")});
        }
      }
    }
    clock += motion_s[k];
  }
  r.total_s = clock;
  return slow_count;
}

void timingDiagnostics(const std::vector<Motion>& m, const ProgramJoints& pj, std::size_t slow_count, CycleTimeResult& r) {
  if (slow_count > 0) {
    const SlowMove& s = r.slow.front();
    r.diagnostics.push_back(
        {DiagnosticCode::robot_speed_limited,
         fmt::format("{} gun-on move(s) run more than 1 % slower than planned, {:.2f} s gun on instead of {:.2f} s (the film is "
                     "thicker there); first: pass {} waypoint {}, {:.0f} of {:.0f} mm/s, limited by {}",
                     slow_count, r.gun_on_s, r.planned_gun_on_s, s.pass + 1, s.waypoint, s.mean_mm_s, s.planned_mm_s,
                     s.limited_by),
         {{"moves", static_cast<double>(slow_count)}, {"gun_on_s", r.gun_on_s}, {"planned_gun_on_s", r.planned_gun_on_s}}});
  }
  if (!pj.joint_moves.empty())
    r.diagnostics.push_back({DiagnosticCode::robot_joint_move,
                             fmt::format("{} gun-off move(s) run as joint moves (the wrist cannot follow the straight line, or "
                                         "the arm changes configuration), first motion {} ({} of pass {}); the gun stays no "
                                         "lower than the ends of each",
                                         pj.joint_moves.size(), pj.joint_moves.front() + 1,
                                         toString(m[pj.joint_moves.front()].role), m[pj.joint_moves.front()].pass + 1),
                             {{"moves", static_cast<double>(pj.joint_moves.size())}}});
}

}  // namespace

CycleTimeResult cycleTime(const std::vector<Motion>& m, const ProgramJoints& pj, const RobotModel& robot,
                          const CycleTimeOptions& o) {
  o.validate();
  robot.validate();
  if (pj.joints.size() != m.size() || pj.via.size() != m.size())
    throw Error(ErrorKind::usage, "cycle time: the joint values are not those of this motion list");
  const Stopwatch t0;
  CycleTimeResult r;
  std::vector<int> limiter;
  profilePieces(m, pj, robot, r, limiter);
  const std::vector<double> v = boundarySpeeds(m, r, o);
  const std::size_t slow_count = totals(m, motionTimes(m, v, limiter, r), r);
  timingDiagnostics(m, pj, slow_count, r);
  r.stages.push_back({StageId::cycle_time, t0.ms(), m.size(), r.profile.size(),
                      fmt::format("{:.2f} s home to home on {}, gun on {:.2f} s (planned {:.2f} s), {} slower gun-on move(s)",
                                  r.total_s, robot.name, r.gun_on_s, r.planned_gun_on_s, slow_count)});
  return r;
}

}  // namespace spraypath
