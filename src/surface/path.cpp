#include "spraypath/path.hpp"

#include <fmt/format.h>

#include <cmath>

#include "spraypath/error.hpp"

namespace spraypath {

void PoseOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(standoff_mm > 0) || !std::isfinite(standoff_mm)) bad(fmt::format("standoff must be > 0 mm, got {}", standoff_mm));
  if (!(normal_smoothing_mm >= 0) || !std::isfinite(normal_smoothing_mm))
    bad(fmt::format("normal smoothing must be >= 0 mm, got {}", normal_smoothing_mm));
  if (!(margin_mm >= 0) || !std::isfinite(margin_mm)) bad(fmt::format("margin must be >= 0 mm, got {}", margin_mm));
  if (!(gap_margin_share >= 0 && gap_margin_share < 0.5)) bad("gap_margin_share must be in [0, 0.5)");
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
    const std::vector<Eigen::Vector3d> axis = smoothNormals(c, o.normal_smoothing_mm);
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
  Eigen::Vector3d last_x = Eigen::Vector3d::UnitX();
  for (std::size_t k = 0; k <= n; ++k) {
    const std::size_t i = k % n;
    const Eigen::Vector3d travel = (loop.points[(i + 1) % n] - loop.points[(i + n - 1) % n]).normalized();
    const Eigen::Vector3d spray = (std::cos(tilt_rad) * -axis[i] - std::sin(tilt_rad) * outward[i]).normalized();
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
