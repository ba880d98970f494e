#include "spraypath/kinematics.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "spraypath/error.hpp"

namespace spraypath {

namespace {

constexpr double kPi = std::numbers::pi;

// Angle in (−π, π].
double wrap(double a) {
  a = std::remainder(a, 2 * kPi);
  return a <= -kPi ? a + 2 * kPi : a;
}

Eigen::Matrix3d rotZ(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d rotY(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

bool finite(const Joints& q) {
  for (double v : q)
    if (!std::isfinite(v)) return false;
  return true;
}

// acos of a cosine that rounding pushed just past ±1; NaN where it is really out of range.
double safeAcos(double c) {
  if (c > 1 && c < 1 + 1e-12) c = 1;
  if (c < -1 && c > -1 - 1e-12) c = -1;
  return std::acos(c);
}

// --- OPW -------------------------------------------------------------------------------------

Eigen::Isometry3d opwForward(const OpwParameters& p, const Joints& q) {
  Joints t;
  for (int i = 0; i < 6; ++i) t[i] = p.signs[i] * q[i] - p.offsets[i];
  const double psi3 = std::atan2(p.a2, p.c3), k = std::hypot(p.a2, p.c3);
  const double cx1 = p.c2 * std::sin(t[1]) + k * std::sin(t[1] + t[2] + psi3) + p.a1;
  const double cz1 = p.c2 * std::cos(t[1]) + k * std::cos(t[1] + t[2] + psi3);
  const Eigen::Vector3d c(cx1 * std::cos(t[0]) - p.b * std::sin(t[0]), cx1 * std::sin(t[0]) + p.b * std::cos(t[0]), cz1 + p.c1);
  const Eigen::Matrix3d r = rotZ(t[0]) * rotY(t[1] + t[2]) * rotZ(t[3]) * rotY(t[4]) * rotZ(t[5]);
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() = r;
  x.translation() = c + p.c4 * r.col(2);
  return x;
}

// The OPW chain's points (chainPoints): the base, the shoulder and elbow on the plane that turns
// with joint 1 (b across it), the wrist centre, the flange.
std::vector<Eigen::Vector3d> opwChain(const OpwParameters& p, const Joints& q) {
  Joints t;
  for (int i = 0; i < 6; ++i) t[i] = p.signs[i] * q[i] - p.offsets[i];
  const auto onThePlane = [&](double x, double z) {
    return Eigen::Vector3d(x * std::cos(t[0]) - p.b * std::sin(t[0]), x * std::sin(t[0]) + p.b * std::cos(t[0]), z);
  };
  const Eigen::Isometry3d flange = opwForward(p, q);
  return {Eigen::Vector3d::Zero(), onThePlane(p.a1, p.c1), onThePlane(p.a1 + p.c2 * std::sin(t[1]), p.c1 + p.c2 * std::cos(t[1])),
          flange.translation() - p.c4 * flange.linear().col(2), flange.translation()};
}

ArmPosture opwPosture(const OpwParameters& p, const Joints& q) {
  Joints t;
  for (int i = 0; i < 6; ++i) t[i] = p.signs[i] * q[i] - p.offsets[i];
  const double psi3 = std::atan2(p.a2, p.c3), k = std::hypot(p.a2, p.c3);
  ArmPosture a;
  a.behind_axis1 = p.c2 * std::sin(t[1]) + k * std::sin(t[1] + t[2] + psi3) + p.a1 < 0;  // as opwForward's cx1
  a.elbow_down = std::sin(t[2] + psi3) < 0;
  a.wrist_negative = q[4] < 0;
  return a;
}

// The wrist angles (θ4, θ5, θ6) of Rz(θ4)·Ry(θ5)·Rz(θ6) = m, θ5 >= 0 (flip: the other), with
// θ4 = hint where θ5 is 0 or π and only θ4 ± θ6 is defined.
void zyz(const Eigen::Matrix3d& m, bool flip, double hint, double& t4, double& t5, double& t6) {
  const double s5 = std::hypot(m(0, 2), m(1, 2));
  if (s5 < 1e-12) {
    t4 = hint;
    if (m(2, 2) > 0) {  // Rz(θ4 + θ6)
      t5 = 0, t6 = std::atan2(m(1, 0), m(0, 0)) - t4;
    } else {  // Rz(θ4)·Ry(π)·Rz(θ6): the top left block is −Rot(θ4 − θ6) mirrored
      t5 = kPi, t6 = t4 - std::atan2(-m(1, 0), -m(0, 0));
    }
    return;
  }
  t5 = std::atan2(s5, m(2, 2));
  t4 = std::atan2(m(1, 2), m(0, 2));
  t6 = std::atan2(m(2, 1), -m(2, 0));
  if (flip) t4 += kPi, t5 = -t5, t6 += kPi;
}

std::vector<IkSolution> opwInverse(const OpwParameters& p, const Eigen::Isometry3d& x, double hint) {
  std::vector<IkSolution> out;
  const Eigen::Matrix3d& r = x.linear();
  const Eigen::Vector3d c = x.translation() - p.c4 * r.col(2);
  const double rho2 = c.x() * c.x() + c.y() * c.y() - p.b * p.b;
  if (rho2 < 0) return out;
  const double nx1 = std::sqrt(rho2) - p.a1;
  const double t1_front = std::atan2(c.y(), c.x()) - std::atan2(p.b, nx1 + p.a1);
  const double t1_back = std::atan2(c.y(), c.x()) + std::atan2(p.b, nx1 + p.a1) - kPi;
  const double h = c.z() - p.c1, kk = p.a2 * p.a2 + p.c3 * p.c3, k = std::sqrt(kk);
  const double psi3 = std::atan2(p.a2, p.c3);
  // The shoulder-to-wrist distance in the arm's plane, reaching forward (front) or over the back.
  const double s_front = std::hypot(nx1, h), s_back = std::hypot(nx1 + 2 * p.a1, h);
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    const double s = shoulder ? s_back : s_front;
    const double reach = shoulder ? -std::atan2(nx1 + 2 * p.a1, h) : std::atan2(nx1, h);
    const double at_shoulder = safeAcos((s * s + p.c2 * p.c2 - kk) / (2 * s * p.c2));
    const double at_elbow = safeAcos((s * s - p.c2 * p.c2 - kk) / (2 * p.c2 * k));
    if (!std::isfinite(at_shoulder) || !std::isfinite(at_elbow)) continue;
    for (int elbow = 0; elbow < 2; ++elbow) {
      Joints t{};
      t[0] = shoulder ? t1_back : t1_front;
      const double sign = elbow ? -1.0 : 1.0;
      t[1] = -sign * at_shoulder + reach;
      t[2] = sign * at_elbow - psi3;
      const Eigen::Matrix3d wrist = (rotZ(t[0]) * rotY(t[1] + t[2])).transpose() * r;
      for (int flip = 0; flip < 2; ++flip) {
        zyz(wrist, flip != 0, hint, t[3], t[4], t[5]);
        IkSolution sol;
        for (int i = 0; i < 6; ++i) sol.joints[i] = wrap(p.signs[i] * (t[i] + p.offsets[i]));
        sol.branch = static_cast<std::uint8_t>(shoulder | (elbow << 1) | (flip << 2));
        out.push_back(sol);
      }
    }
  }
  return out;
}

// --- UR (DH) ---------------------------------------------------------------------------------

// The DH link transform: Rz(θ)·Tz(d)·Tx(a)·Rx(α).
Eigen::Isometry3d dh(double theta, double d, double a, double alpha) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotZ(theta) * Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()).toRotationMatrix();
  t.translation() = rotZ(theta) * Eigen::Vector3d(a, 0, d);
  return t;
}

struct UrChain {
  std::array<double, 6> d, a, alpha;
  explicit UrChain(const UrParameters& p)
      : d{p.d1, 0, 0, p.d4, p.d5, p.d6}, a{0, p.a2, p.a3, 0, 0, 0}, alpha{kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0} {}
  [[nodiscard]] Eigen::Isometry3d link(int i, double theta) const { return dh(theta, d[i], a[i], alpha[i]); }
};

Eigen::Isometry3d urForward(const UrParameters& p, const Joints& q) {
  const UrChain ch(p);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) t = t * ch.link(i, q[i]);
  return t;
}

// The UR chain's points (chainPoints): the DH frames' origins, base to flange.
std::vector<Eigen::Vector3d> urChain(const UrParameters& p, const Joints& q) {
  const UrChain ch(p);
  std::vector<Eigen::Vector3d> out{Eigen::Vector3d::Zero()};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) out.push_back((t = t * ch.link(i, q[i])).translation());
  return out;
}

std::vector<IkSolution> urInverse(const UrParameters& p, const Eigen::Isometry3d& x, double hint) {
  std::vector<IkSolution> out;
  const UrChain ch(p);
  const Eigen::Matrix3d& r = x.linear();
  const Eigen::Vector3d pos = x.translation(), p5 = pos - p.d6 * r.col(2);
  // Joint 1: the axis of joints 2-4, z1 = (sin θ1, −cos θ1, 0), lies d4 from the wrist's line.
  const double rho = std::hypot(p5.x(), p5.y());
  if (rho < std::abs(p.d4)) return out;
  const double phi = safeAcos(p.d4 / rho), psi = std::atan2(p5.y(), p5.x());
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    const double t1 = psi + (shoulder ? -phi : phi) + kPi / 2;
    const Eigen::Vector3d z1(std::sin(t1), -std::cos(t1), 0);
    // Joint 5: z1 seen in the flange frame is (s5 c6, −s5 s6, c5), and pos·z1 = d4 + d6 c5.
    const double c5 = (pos.dot(z1) - p.d4) / p.d6;
    const double a5 = safeAcos(c5);
    if (!std::isfinite(a5)) continue;
    for (int wrist = 0; wrist < 2; ++wrist) {
      const double t5 = wrist ? -a5 : a5, s5 = std::sin(t5);
      const double t6 = std::abs(s5) < 1e-12 ? hint : std::atan2(-r.col(1).dot(z1) / s5, r.col(0).dot(z1) / s5);
      // Joints 2-4: a planar 2R arm in frame 1 to the origin of frame 4, and the rest of the sum.
      const Eigen::Isometry3d t14 = ch.link(0, t1).inverse() * x * (ch.link(4, t5) * ch.link(5, t6)).inverse();
      const double px = t14.translation().x(), py = t14.translation().y();
      const double c3 = (px * px + py * py - p.a2 * p.a2 - p.a3 * p.a3) / (2 * p.a2 * p.a3);
      const double a3 = safeAcos(c3);
      if (!std::isfinite(a3)) continue;
      for (int elbow = 0; elbow < 2; ++elbow) {
        const double t3 = elbow ? -a3 : a3;
        const double t2 = std::atan2(py, px) - std::atan2(p.a3 * std::sin(t3), p.a2 + p.a3 * std::cos(t3));
        const double t234 = std::atan2(t14.linear()(1, 0), t14.linear()(0, 0));
        IkSolution sol;
        sol.joints = {wrap(t1), wrap(t2), wrap(t3), wrap(t234 - t2 - t3), wrap(t5), wrap(t6)};
        sol.branch = static_cast<std::uint8_t>(shoulder | (elbow << 1) | (wrist << 2));
        out.push_back(sol);
      }
    }
  }
  return out;
}

}  // namespace

void OpwParameters::validate() const {
  for (double v : {a1, a2, b, c1, c2, c3, c4})
    if (!std::isfinite(v)) throw Error(ErrorKind::usage, "OPW parameters must be finite (mm)");
  if (!(c2 > 0) || !(std::hypot(a2, c3) > 0))
    throw Error(ErrorKind::usage,
                fmt::format("OPW arm lengths c2 ({}) and hypot(a2, c3) ({}) must be > 0 mm", c2, std::hypot(a2, c3)));
  for (int i = 0; i < 6; ++i) {
    if (signs[i] != 1 && signs[i] != -1)
      throw Error(ErrorKind::usage, fmt::format("OPW sign correction of joint {} must be 1 or -1, got {}", i + 1, signs[i]));
    if (!std::isfinite(offsets[i])) throw Error(ErrorKind::usage, fmt::format("OPW offset of joint {} must be finite", i + 1));
  }
}

void UrParameters::validate() const {
  for (double v : {d1, a2, a3, d4, d5, d6})
    if (!std::isfinite(v)) throw Error(ErrorKind::usage, "UR parameters must be finite (mm)");
  if (a2 == 0 || a3 == 0 || d6 == 0)
    throw Error(ErrorKind::usage, fmt::format("UR parameters a2 ({}), a3 ({}) and d6 ({}) must not be 0 mm", a2, a3, d6));
}

void ArmKinematics::validate() const {
  if (kind == KinematicsKind::opw)
    opw.validate();
  else
    ur.validate();
}

std::string_view toString(KinematicsKind kind) { return kind == KinematicsKind::opw ? "opw" : "ur"; }

Eigen::Isometry3d forwardKinematics(const ArmKinematics& arm, const Joints& q) {
  return arm.kind == KinematicsKind::opw ? opwForward(arm.opw, q) : urForward(arm.ur, q);
}

std::vector<Eigen::Vector3d> chainPoints(const ArmKinematics& arm, const Joints& q) {
  return arm.kind == KinematicsKind::opw ? opwChain(arm.opw, q) : urChain(arm.ur, q);
}

std::vector<std::string_view> chainPointNames(KinematicsKind kind) {
  if (kind == KinematicsKind::opw) return {"base", "shoulder", "elbow", "wrist", "flange"};
  return {"base", "shoulder", "elbow", "wrist1", "wrist2", "wrist3", "flange"};
}

std::vector<IkSolution> inverseKinematics(const ArmKinematics& arm, const Eigen::Isometry3d& flange, double wrist_hint,
                                          double tolerance_mm) {
  std::vector<IkSolution> all =
      arm.kind == KinematicsKind::opw ? opwInverse(arm.opw, flange, wrist_hint) : urInverse(arm.ur, flange, wrist_hint);
  // Only what the forward kinematics confirms: rounding at the edge of reach, or a branch that
  // does not exist for this pose, never passes as a solution.
  std::vector<IkSolution> out;
  for (const IkSolution& s : all) {
    if (!finite(s.joints)) continue;
    const Eigen::Isometry3d got = forwardKinematics(arm, s.joints);
    const double angle = Eigen::AngleAxisd(got.linear().transpose() * flange.linear()).angle();
    if ((got.translation() - flange.translation()).norm() <= tolerance_mm && angle <= 1e-6) out.push_back(s);
  }
  return out;
}

ArmPosture armPosture(const ArmKinematics& arm, const Joints& q) {
  if (arm.kind != KinematicsKind::opw)
    throw Error(ErrorKind::usage,
                "configuration flags (RAPID confdata, KRL Status, FANUC CONFIG) need an OPW arm; a UR arm's "
                "program carries its joint values (urscript)");
  return opwPosture(arm.opw, q);
}

}  // namespace spraypath
