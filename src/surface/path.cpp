#include "spraypath/path.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "spraypath/error.hpp"

namespace spraypath {

void PoseOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(standoff_mm > 0) || !std::isfinite(standoff_mm)) bad(fmt::format("standoff must be > 0 mm, got {}", standoff_mm));
  if (!(normal_smoothing_mm >= 0) || !std::isfinite(normal_smoothing_mm))
    bad(fmt::format("normal smoothing must be >= 0 mm, got {}", normal_smoothing_mm));
  if (!(margin_mm >= 0) || !std::isfinite(margin_mm)) bad(fmt::format("margin must be >= 0 mm, got {}", margin_mm));
  if (!(gap_margin_share >= 0 && gap_margin_share < 0.5)) bad("gap_margin_share must be in [0, 0.5)");
  if (!(max_axis_turn_deg_per_mm >= 0) || !std::isfinite(max_axis_turn_deg_per_mm))
    bad(fmt::format("the axis turn bound must be >= 0 deg/mm (0: none), got {}", max_axis_turn_deg_per_mm));
  if (!(max_axis_smoothing_deg >= 0 && max_axis_smoothing_deg <= 45))
    bad(fmt::format("max_axis_smoothing_deg must be in [0, 45], got {}", max_axis_smoothing_deg));
}

namespace {

double degBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi;
}

// The turn per mm of gun travel from point i to point j.
double turnRate(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& a, double standoff, std::size_t i,
                std::size_t j) {
  const double gun = ((p[j] + standoff * a[j]) - (p[i] + standoff * a[i])).norm();
  return degBetween(a[i], a[j]) / std::max(gun, 1e-3);
}

}  // namespace

AxisTurn limitAxisTurn(const std::vector<Eigen::Vector3d>& points, std::vector<Eigen::Vector3d>& axis, double standoff,
                       double max_deg_per_mm, double max_change_deg, bool closed) {
  AxisTurn t;
  const auto n = static_cast<std::ptrdiff_t>(axis.size());
  const std::ptrdiff_t steps = n < 2 ? 0 : (closed ? n : n - 1);
  auto at = [&](std::ptrdiff_t k) { return static_cast<std::size_t>(closed ? ((k % n) + n) % n : k); };
  auto rate = [&](std::ptrdiff_t i) { return turnRate(points, axis, standoff, at(i), at(i + 1)); };
  auto fastest = [&](std::ptrdiff_t from, std::ptrdiff_t to) {  // over the steps from..to (clamped to the curve)
    double w = 0;
    if (!closed) from = std::max<std::ptrdiff_t>(from, 0), to = std::min(to, steps - 1);
    for (std::ptrdiff_t i = from; i <= to; ++i) w = std::max(w, rate(i));
    return w;
  };
  t.before_deg_per_mm = t.after_deg_per_mm = fastest(0, steps - 1);
  if (max_deg_per_mm <= 0 || t.before_deg_per_mm <= max_deg_per_mm) return t;
  const std::vector<Eigen::Vector3d> start = axis;
  const double limit = max_change_deg * std::numbers::pi / 180;
  std::vector<char> fast(static_cast<std::size_t>(steps), 0);
  for (std::ptrdiff_t i = 0; i < steps; ++i) fast[static_cast<std::size_t>(i)] = rate(i) > max_deg_per_mm;
  // Each stretch of fast steps, and `pad` points either side, leans its axes towards their common
  // mean: by share w (a raised cosine over the pad), the least w of 0.05, 0.10, … that brings
  // every step there within the bound, else the one that comes nearest; each axis at most `limit`
  // from its own. That keeps the turn monotonic and smooth (no zigzag that a per-step bound would
  // let through). The pads double where a stretch is still too fast.
  for (int attempt = 0; attempt < 6; ++attempt) {
    axis = start;
    for (std::ptrdiff_t i = 0; i < steps;) {
      if (!fast[static_cast<std::size_t>(i)]) {
        ++i;
        continue;
      }
      std::ptrdiff_t j = i;
      while (j + 1 < steps && fast[static_cast<std::size_t>(j + 1)]) ++j;
      const std::ptrdiff_t pad = std::max<std::ptrdiff_t>(j - i + 2, 4) << attempt;
      std::ptrdiff_t lo = i - pad, hi = j + 1 + pad;
      if (closed && hi - lo + 1 >= n) lo = 0, hi = n - 1;
      if (!closed) lo = std::max<std::ptrdiff_t>(lo, 0), hi = std::min(hi, n - 1);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::ptrdiff_t k = lo; k <= hi; ++k) mean += start[at(k)];
      if (mean.norm() < 1e-9) {
        i = j + 1;
        continue;
      }
      mean.normalize();
      auto lean = [&](double w) {
        for (std::ptrdiff_t k = lo; k <= hi; ++k) {
          const double edge = k < i       ? double(k - lo + 1) / double(i - lo + 1)
                              : k > j + 1 ? double(hi - k + 1) / double(hi - j)
                                          : 1;
          const double share = w * 0.5 * (1 - std::cos(std::numbers::pi * std::clamp(edge, 0.0, 1.0)));
          const Eigen::Vector3d& a = start[at(k)];
          const double off = std::atan2(a.cross(mean).norm(), a.dot(mean));
          const double turn = std::min(share * off, limit);
          axis[at(k)] =
              off > 1e-12 ? Eigen::Vector3d(
                                Eigen::Quaterniond::Identity().slerp(turn / off, Eigen::Quaterniond::FromTwoVectors(a, mean)) * a)
                          : a;
        }
        return fastest(lo - 1, hi);
      };
      double best_w = 0, best = std::numeric_limits<double>::infinity();
      for (int k = 1; k <= 20; ++k) {
        const double got = lean(0.05 * k);
        if (got < best - 1e-12) best = got, best_w = 0.05 * k;
        if (got <= max_deg_per_mm) break;
      }
      (void)lean(best_w);
      i = j + 1;
    }
    bool still = false;
    for (std::ptrdiff_t s2 = 0; s2 < steps; ++s2)
      if (rate(s2) > max_deg_per_mm * (1 + 1e-9)) still = true, fast[static_cast<std::size_t>(s2)] = 1;
    if (!still) break;
  }
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const double d = degBetween(start[at(i)], axis[at(i)]);
    t.changed += d > 1e-9;
    t.max_change_deg = std::max(t.max_change_deg, d);
  }
  t.after_deg_per_mm = fastest(0, steps - 1);
  return t;
}

double fastestAxisTurn(const Pass& pass) {
  double w = 0;
  for (std::size_t i = 1; i < pass.waypoints.size(); ++i) {
    const Waypoint& a = pass.waypoints[i - 1];
    const Waypoint& b = pass.waypoints[i];
    if (!a.spray) continue;
    const double turn = degBetween(a.orientation * Eigen::Vector3d::UnitZ(), b.orientation * Eigen::Vector3d::UnitZ());
    w = std::max(w, turn / std::max((b.position - a.position).norm(), 1e-3));
  }
  return w;
}

namespace {

// Gaussian smoothing of normals by arc length along one segment.
std::vector<Eigen::Vector3d> smoothNormals(const SurfaceCurve& c, double sigma) {
  const std::size_t n = c.points.size();
  if (sigma <= 0 || n < 2) return c.normals;
  std::vector<double> arc(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) arc[i] = arc[i - 1] + (c.points[i] - c.points[i - 1]).norm();
  std::vector<Eigen::Vector3d> out(n);
  const double reach = 3 * sigma;
  std::size_t lo = 0;
  for (std::size_t i = 0; i < n; ++i) {
    while (arc[i] - arc[lo] > reach) ++lo;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t j = lo; j < n && arc[j] - arc[i] <= reach; ++j) {
      const double d = (arc[j] - arc[i]) / sigma;
      sum += std::exp(-0.5 * d * d) * c.normals[j];
    }
    out[i] = sum.norm() > 1e-12 ? Eigen::Vector3d(sum.normalized()) : c.normals[i];
  }
  return out;
}

Eigen::Quaterniond toolFrame(const Eigen::Vector3d& spray, const Eigen::Vector3d& travel, const Eigen::Vector3d& fallback_x) {
  const Eigen::Vector3d z = spray.normalized();
  Eigen::Vector3d x = travel - z * z.dot(travel);
  if (x.norm() < 1e-9) x = fallback_x - z * z.dot(fallback_x);
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return Eigen::Quaterniond(R).normalized();
}

}  // namespace

Pass gunPass(const std::vector<SurfaceCurve>& segments, PassKind kind, const PoseOptions& o) {
  o.validate();
  Pass pass;
  pass.kind = kind;
  Eigen::Vector3d last_x = Eigen::Vector3d::UnitX();
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const SurfaceCurve& c = segments[k];
    const std::size_t n = c.points.size();
    if (n < 2 || c.normals.size() != n) continue;
    std::vector<Eigen::Vector3d> axis = smoothNormals(c, o.normal_smoothing_mm);
    (void)limitAxisTurn(c.points, axis, o.standoff_mm, o.max_axis_turn_deg_per_mm, o.max_axis_smoothing_deg);
    auto gapTo = [&](std::size_t other, bool before) {
      if (other >= segments.size() || segments[other].points.empty()) return o.margin_mm;
      const Eigen::Vector3d& a = before ? segments[other].points.back() : segments[other].points.front();
      const Eigen::Vector3d& b = before ? c.points.front() : c.points.back();
      return std::min(o.margin_mm, o.gap_margin_share * (a - b).norm());
    };
    const double m_start = k == 0 ? o.margin_mm : gapTo(k - 1, true);
    const double m_end = k + 1 == segments.size() ? o.margin_mm : gapTo(k + 1, false);
    auto travelAt = [&](std::size_t i) {
      const std::size_t a = i > 0 ? i - 1 : 0, b = std::min(i + 1, n - 1);
      return Eigen::Vector3d((c.points[b] - c.points[a]).normalized());
    };
    auto make = [&](const Eigen::Vector3d& surface, const Eigen::Vector3d& normal, const Eigen::Vector3d& ax,
                    const Eigen::Vector3d& travel, bool spray, bool on_part) {
      Waypoint w;
      w.surface_point = surface;
      w.normal = normal;
      const Eigen::Vector3d spray_dir = -ax;
      w.position = surface - o.standoff_mm * spray_dir;
      w.orientation = toolFrame(spray_dir, travel, last_x);
      last_x = w.orientation * Eigen::Vector3d::UnitX();
      w.spray = spray;
      w.on_part = on_part;
      pass.waypoints.push_back(w);
    };
    // Margin before the segment: back along the start tangent, in the tangent plane of the axis.
    auto tangentOut = [&](std::size_t end, const Eigen::Vector3d& dir) {
      Eigen::Vector3d t = dir - axis[end] * axis[end].dot(dir);
      return t.norm() > 1e-9 ? Eigen::Vector3d(t.normalized()) : dir;
    };
    const Eigen::Vector3d t0 = travelAt(0), t1 = travelAt(n - 1);
    if (m_start > 0) make(c.points[0] - m_start * tangentOut(0, t0), c.normals[0], axis[0], t0, true, false);
    for (std::size_t i = 0; i < n; ++i) make(c.points[i], c.normals[i], axis[i], travelAt(i), i + 1 < n || m_end > 0, true);
    if (m_end > 0) make(c.points[n - 1] + m_end * tangentOut(n - 1, t1), c.normals[n - 1], axis[n - 1], t1, false, false);
  }
  return pass;
}

Pass gunLoop(const SurfaceCurve& loop, const std::vector<Eigen::Vector3d>& outward, double tilt_rad, bool on_part,
             const PoseOptions& o) {
  o.validate();
  Pass pass;
  pass.kind = PassKind::edge;
  pass.closed = true;
  const std::size_t n = loop.points.size();
  if (n < 3 || loop.normals.size() != n || outward.size() != n) return pass;
  // Gaussian smoothing of the normals around the loop (cyclic arc length).
  std::vector<double> arc(n + 1, 0.0);
  for (std::size_t i = 1; i <= n; ++i) arc[i] = arc[i - 1] + (loop.points[i % n] - loop.points[i - 1]).norm();
  const double L = arc[n], sigma = o.normal_smoothing_mm;
  std::vector<Eigen::Vector3d> axis(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (sigma <= 0) {
      axis[i] = loop.normals[i];
      continue;
    }
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t j = 0; j < n; ++j) {
      double d = std::abs(arc[j] - arc[i]);
      d = std::min(d, L - d);
      if (d > 3 * sigma) continue;
      sum += std::exp(-0.5 * (d / sigma) * (d / sigma)) * loop.normals[j];
    }
    axis[i] = sum.norm() > 1e-12 ? Eigen::Vector3d(sum.normalized()) : loop.normals[i];
  }
  // Towards the gun: the axis tilted out over the rim; its turn bounded around the loop.
  std::vector<Eigen::Vector3d> gun(n);
  for (std::size_t i = 0; i < n; ++i) gun[i] = (std::cos(tilt_rad) * axis[i] + std::sin(tilt_rad) * outward[i]).normalized();
  (void)limitAxisTurn(loop.points, gun, o.standoff_mm, o.max_axis_turn_deg_per_mm, o.max_axis_smoothing_deg, true);
  Eigen::Vector3d last_x = Eigen::Vector3d::UnitX();
  for (std::size_t k = 0; k <= n; ++k) {
    const std::size_t i = k % n;
    const Eigen::Vector3d travel = (loop.points[(i + 1) % n] - loop.points[(i + n - 1) % n]).normalized();
    const Eigen::Vector3d spray = -gun[i];
    Waypoint w;
    w.surface_point = loop.points[i];
    w.normal = loop.normals[i];
    w.position = w.surface_point - o.standoff_mm * spray;
    w.orientation = toolFrame(spray, travel, last_x);
    last_x = w.orientation * Eigen::Vector3d::UnitX();
    w.spray = k < n;
    w.on_part = on_part;
    pass.waypoints.push_back(w);
  }
  return pass;
}

void makeQuaternionsContinuous(ToolPath& path) {
  const Eigen::Quaterniond* prev = nullptr;
  for (auto& pass : path.passes)
    for (auto& w : pass.waypoints) {
      if (prev && prev->coeffs().dot(w.orientation.coeffs()) < 0) w.orientation.coeffs() *= -1;
      prev = &w.orientation;
    }
}

}  // namespace spraypath
