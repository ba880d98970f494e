#include "spraypath/boundary.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <array>

#include "spraypath/error.hpp"
#include "spraypath/normals.hpp"

namespace spraypath {

void BoundaryOptions::validate() const {
  if (k < 4 || k > 256) throw Error(ErrorKind::usage, fmt::format("boundary k must be in [4, 256], got {}", k));
  if (!(angle_threshold_deg > 0 && angle_threshold_deg < 360))
    throw Error(ErrorKind::usage,
                fmt::format("boundary angle threshold must be in (0, 360) degrees, got {}", angle_threshold_deg));
  if (!(radius_mm >= 0) || !std::isfinite(radius_mm))
    throw Error(ErrorKind::usage, fmt::format("boundary radius must be >= 0 mm, got {}", radius_mm));
  if (!(inlier_sigmas >= 0 && inlier_sigmas <= 20))
    throw Error(ErrorKind::usage, fmt::format("boundary inlier sigmas must be in [0, 20], got {}", inlier_sigmas));
  if (!(consensus >= 0 && consensus <= 4))
    throw Error(ErrorKind::usage, fmt::format("boundary consensus ratio must be in [0, 4], got {}", consensus));
}

namespace {

// Points whose 2-D cell (in the plane ⟂ up, cell = 1.5 spacings) has an empty cell within two
// cells: every boundary point is among them, while interior points of a dense scan are not.
// A dense occupancy grid over the projected bounding box (at most 64 M cells; beyond that every
// point is a candidate).
std::vector<std::uint32_t> candidates(const PointCloud& cloud, const Eigen::Vector3d& up, double spacing) {
  const Eigen::Vector3f a = up.unitOrthogonal().cast<float>(), b = up.cross(up.unitOrthogonal()).cast<float>();
  const double cell = std::max(spacing, 1e-6) * 1.5;
  const std::size_t n = cloud.size();
  std::vector<std::uint32_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = static_cast<std::uint32_t>(i);
  if (n == 0) return all;
  float lo0 = 3e38f, lo1 = 3e38f, hi0 = -3e38f, hi1 = -3e38f;
  for (const auto& p : cloud.points) {
    const float u = p.dot(a), v = p.dot(b);
    lo0 = std::min(lo0, u), hi0 = std::max(hi0, u), lo1 = std::min(lo1, v), hi1 = std::max(hi1, v);
  }
  const double wx = (hi0 - lo0) / cell + 5, wy = (hi1 - lo1) / cell + 5;
  if (wx * wy > 64e6) return all;
  const auto W = static_cast<std::int64_t>(wx), H = static_cast<std::int64_t>(wy);
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(W * H), 0);
  std::vector<std::uint32_t> at(n);  // each point's cell
  for (std::size_t i = 0; i < n; ++i) {
    const auto x = static_cast<std::int64_t>((cloud.points[i].dot(a) - lo0) / cell) + 2;
    const auto y = static_cast<std::int64_t>((cloud.points[i].dot(b) - lo1) / cell) + 2;
    at[i] = static_cast<std::uint32_t>(y * W + x);
    occupied[at[i]] = 1;
  }
  std::vector<std::uint8_t> near_empty(occupied.size(), 0);
#pragma omp parallel for schedule(dynamic, 16)
  for (std::int64_t y = 2; y < H - 2; ++y)
    for (std::int64_t x = 2; x < W - 2; ++x) {
      if (!occupied[static_cast<std::size_t>(y * W + x)]) continue;
      bool empty = false;
      for (std::int64_t dy = -2; dy <= 2 && !empty; ++dy)
        for (std::int64_t dx = -2; dx <= 2 && !empty; ++dx) empty = !occupied[static_cast<std::size_t>((y + dy) * W + x + dx)];
      near_empty[static_cast<std::size_t>(y * W + x)] = empty;
    }
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < n; ++i)
    if (near_empty[at[i]]) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

}  // namespace

BoundaryResult detectBoundary(const PointCloud& cloud, const KdTree& tree, const Eigen::Vector3d& up, double spacing,
                              const BoundaryOptions& o) {
  o.validate();
  const double threshold = o.angle_threshold_deg * std::numbers::pi / 180;
  BoundaryResult r;
  std::vector<std::uint32_t> test;
  if (o.prefilter && spacing > 0) {
    test = candidates(cloud, up, spacing);
  } else {
    test.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) test[i] = static_cast<std::uint32_t>(i);
  }
  r.tested = test.size();
  std::vector<char> edge(test.size(), 0);
  const auto k = static_cast<std::size_t>(o.k) + 1;
  const auto& pts = tree.points();
#pragma omp parallel
  {
    std::vector<std::uint32_t> idx(k);
    std::vector<float> d2(k);
    std::vector<double> ang;
    std::vector<std::pair<std::uint32_t, float>> hits;
#pragma omp for schedule(dynamic, 64)  // dynamic: line mode shares the cores with ingestion
    for (std::size_t t = 0; t < test.size(); ++t) {
      const Eigen::Vector3f& p = cloud.points[test[t]];
      std::size_t got = 0;
      if (o.radius_mm > 0) {
        tree.radius(p, static_cast<float>(o.radius_mm), hits, false);
        idx.resize(std::max(idx.size(), hits.size()));
        for (const auto& h : hits) idx[got++] = h.first;
      } else {
        got = tree.knn(p, k, idx.data(), d2.data());
      }
      if (got < 4) {
        edge[t] = 1;  // isolated: nothing around it
        continue;
      }
      const Eigen::Vector3d n = fitLocalPlaneRobust(pts, idx.data(), got, o.inlier_sigmas, 0.25 * spacing, o.consensus).normal;
      if (std::none_of(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(got),
                       [&](std::uint32_t j) { return (pts[j] - p).squaredNorm() < 1e-12f; }))
        continue;  // the point lies off its neighbours' surface: no part of the rim
      const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);  // eq. 11's (u, v) frame
      ang.clear();
      for (std::size_t j = 0; j < got; ++j) {
        const Eigen::Vector3d d = pts[idx[j]].cast<double>() - p.cast<double>();
        if (d.squaredNorm() < 1e-18) continue;  // the point itself (or a duplicate)
        ang.push_back(std::atan2(v.dot(d), u.dot(d)));
      }
      if (ang.size() < 3) {
        edge[t] = 1;
        continue;
      }
      std::sort(ang.begin(), ang.end());
      double gap = ang.front() - ang.back() + 2 * std::numbers::pi;                           // eq. 13: the wrap-around gap
      for (std::size_t j = 1; j < ang.size(); ++j) gap = std::max(gap, ang[j] - ang[j - 1]);  // eq. 12
      edge[t] = gap > threshold;
    }
  }
  for (std::size_t t = 0; t < test.size(); ++t)
    if (edge[t]) r.indices.push_back(test[t]);
  return r;
}

}  // namespace spraypath
