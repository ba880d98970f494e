#pragma once
// The spray model as the film simulation (coating.cpp) and the film model for optimisation
// (film_optimisation.cpp) both integrate it: one source of truth. Internal to the coating module.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "spraypath/path.hpp"
#include "spraypath/spray_model.hpp"

namespace spraypath::detail {

/// Points bucketed into cubic tiles (counting sort over a dense grid).
struct Tiles {
  std::vector<std::uint32_t> order;     // point indices grouped by tile
  std::vector<std::size_t> begin;       // tile t holds order[begin[t] .. begin[t+1])
  std::vector<Eigen::Vector3f> centre;  // per non-empty tile
  float half_diagonal = 0;
};

/// The points in tiles of about `size_hint` (larger where the box would need more than ~2 million). O(n).
Tiles makeTiles(const std::vector<Eigen::Vector3f>& points, double size_hint);

/// One gun pose of the integration: position, tool axes, time weight.
struct GunSample {
  Eigen::Vector3f g, x, y, z;
  float dt = 0;               // s
  std::uint32_t segment = 0;  // the spraying segment it lies on, in path order (FilmModel's column)
};

/// The footprint with its powers tabulated: (1 − t)^(e) for t in [0, 1], linear interpolation.
class Footprint {
 public:
  explicit Footprint(const SprayModel& m) : m_(m) {
    const double q = m.flowMm3PerS();
    if (m.kind == SprayModelKind::beta) {
      k_ = q * m.beta / (std::numbers::pi * m.radius_mm * m.radius_mm);
      inv_a2_ = static_cast<float>(1 / (m.radius_mm * m.radius_mm));
      fill(t1_, m.beta - 1);
    } else {
      k_ = q / (m.semi_axis_y_mm * m.semi_axis_x_mm * std::beta(0.5, m.beta1 + 0.5) * std::beta(0.5, m.beta2));
      inv_a2_ = static_cast<float>(1 / (m.semi_axis_y_mm * m.semi_axis_y_mm));
      inv_b2_ = static_cast<float>(1 / (m.semi_axis_x_mm * m.semi_axis_x_mm));
      fill(t1_, m.beta1 - 1);
      fill(t2_, m.beta2 - 1);
    }
  }
  /// Rate at (x along travel, y across) on the standoff plane, mm/s.
  [[nodiscard]] double operator()(float x, float y) const {
    if (m_.kind == SprayModelKind::beta) {
      const float s = (x * x + y * y) * inv_a2_;
      return s >= 1 ? 0.0 : k_ * lookup(t1_, s);
    }
    const float s1 = y * y * inv_a2_;
    if (s1 >= 1) return 0;
    const float s2 = x * x * inv_b2_ / (1 - s1);
    if (s2 >= 1) return 0;
    return k_ * lookup(t1_, s1) * lookup(t2_, s2);
  }

 private:
  static constexpr std::size_t kSize = 4096;
  static void fill(std::vector<float>& t, double e) {
    t.resize(kSize + 2);
    for (std::size_t i = 0; i <= kSize; ++i) t[i] = static_cast<float>(std::pow(1 - static_cast<double>(i) / kSize, e));
    t[kSize + 1] = t[kSize];
  }
  static float lookup(const std::vector<float>& t, float s) {
    const float f = s * kSize;
    const auto i = static_cast<std::size_t>(f);
    const float w = f - static_cast<float>(i);
    return t[i] + w * (t[i + 1] - t[i]);
  }
  SprayModel m_;
  double k_ = 0;
  float inv_a2_ = 0, inv_b2_ = 0;
  std::vector<float> t1_, t2_;
};

/// Gun samples at the midpoints of step-long pieces of every spraying segment; each one's dwell
/// weighed by its pass's flow scale (surface, edge, hole edge: CoatingOptions::flow_scale).
/// `spray_time`: the gun-on time; `flow_time`, where given: the same weighed by the flow scales.
inline std::vector<GunSample> sampleGun(const ToolPath& path, double step, double default_speed, double& spray_time,
                                        const std::array<double, 3>& flow_scale, double* flow_time = nullptr) {
  std::vector<GunSample> out;
  spray_time = 0;
  if (flow_time) *flow_time = 0;
  std::uint32_t segment = 0;
  for (const Pass& p : path.passes) {
    const double flow = flow_scale[p.kind == PassKind::surface ? 0 : p.hole ? 2 : 1];
    for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i) {
      const Waypoint& a = p.waypoints[i];
      const Waypoint& b = p.waypoints[i + 1];
      if (!a.spray) continue;
      const double len = (b.position - a.position).norm();
      if (!(len > 1e-9)) continue;
      const double v = a.speed_mm_s > 0 ? a.speed_mm_s : default_speed;
      const auto m = static_cast<std::size_t>(std::ceil(len / step));
      const double dt = flow * len / static_cast<double>(m) / v;
      for (std::size_t k = 0; k < m; ++k) {
        const double t = (static_cast<double>(k) + 0.5) / static_cast<double>(m);
        const Eigen::Quaterniond q = a.orientation.slerp(t, b.orientation).normalized();
        const Eigen::Matrix3d r = q.toRotationMatrix();
        out.push_back({(a.position + t * (b.position - a.position)).cast<float>(), r.col(0).cast<float>(), r.col(1).cast<float>(),
                       r.col(2).cast<float>(), static_cast<float>(dt), segment});
      }
      spray_time += len / v;
      if (flow_time) *flow_time += flow * len / v;
      ++segment;
    }
  }
  return out;
}

/// Film rate at surface point p with unit normal n from gun sample g, mm of film per s:
/// q(x′, y′)·h²·(−l·n) / d³ with l = p − gun, d = l·z_gun and (x′, y′) = h/d·(l·x_gun, l·y_gun) on
/// the standoff plane; 0 behind the gun, beyond h + depth (d > dmax), or on a face turned away.
inline double depositRate(const Footprint& foot, const GunSample& g, const Eigen::Vector3f& p, const Eigen::Vector3f& n, float h,
                          float dmax) {
  const Eigen::Vector3f l = p - g.g;
  const float d = l.dot(g.z);
  if (d <= 1e-6f || d > dmax) return 0;
  const float facing = -l.dot(n);
  if (facing <= 0) return 0;
  const float inv = h / d;
  const double q = foot(l.dot(g.x) * inv, l.dot(g.y) * inv);
  if (q <= 0) return 0;
  const float h2 = h * h;
  return q * h2 * facing / (static_cast<double>(d) * d * d);
}

}  // namespace spraypath::detail
