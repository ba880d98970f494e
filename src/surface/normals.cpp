#include "spraypath/normals.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>

#include "spraypath/error.hpp"

namespace spraypath {

void NormalOptions::validate() const {
  if (k < 3 || k > 512) throw Error(ErrorKind::usage, fmt::format("normal neighbours k must be in [3, 512], got {}", k));
  if (!(radius_factor > 0) || !std::isfinite(radius_factor))
    throw Error(ErrorKind::usage, fmt::format("normal radius factor must be > 0, got {}", radius_factor));
  if (!(inlier_sigmas >= 0 && inlier_sigmas <= 20))
    throw Error(ErrorKind::usage, fmt::format("normal inlier sigmas must be in [0, 20], got {}", inlier_sigmas));
  if (!(consensus >= 0 && consensus <= 4))
    throw Error(ErrorKind::usage, fmt::format("normal consensus ratio must be in [0, 4], got {}", consensus));
}

LocalPlane fitLocalPlane(const std::vector<Eigen::Vector3f>& pts, const std::uint32_t* idx, std::size_t got) {
  LocalPlane l;
  if (got == 0) return l;
  // One pass: sums of d and d dᵀ, d taken from the first point (a neighbourhood is small, so the
  // covariance S − s sᵀ / n loses nothing that matters in double).
  const Eigen::Vector3f o = pts[idx[0]];
  double sx = 0, sy = 0, sz = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  for (std::size_t j = 0; j < got; ++j) {
    const Eigen::Vector3f& p = pts[idx[j]];
    const double x = static_cast<double>(p.x()) - o.x(), y = static_cast<double>(p.y()) - o.y(),
                 z = static_cast<double>(p.z()) - o.z();
    sx += x, sy += y, sz += z;
    xx += x * x, xy += x * y, xz += x * z, yy += y * y, yz += y * z, zz += z * z;
  }
  const double n = static_cast<double>(got);
  const Eigen::Vector3d mean(sx / n, sy / n, sz / n);
  l.centroid = o.cast<double>() + mean;
  Eigen::Matrix3d cov;
  cov << xx - sx * mean.x(), xy - sx * mean.y(), xz - sx * mean.z(),  //
      0, yy - sy * mean.y(), yz - sy * mean.z(),                      //
      0, 0, zz - sz * mean.z();
  cov(1, 0) = cov(0, 1), cov(2, 0) = cov(0, 2), cov(2, 1) = cov(1, 2);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  l.normal = es.eigenvectors().col(0).normalized();
  l.smallest_eigenvalue = std::max(0.0, es.eigenvalues()(0));
  return l;
}

LocalPlane fitLocalPlaneRobust(const std::vector<Eigen::Vector3f>& pts, std::uint32_t* idx, std::size_t& got, double sigmas,
                               double floor_mm, double consensus) {
  bool stable = true;
  return fitLocalPlaneRobust(pts, idx, got, sigmas, floor_mm, floor_mm, consensus, stable);
}

LocalPlane fitLocalPlaneRobust(const std::vector<Eigen::Vector3f>& pts, std::uint32_t* idx, std::size_t& got, double sigmas,
                               double floor_mm, double floor_hi_mm, double consensus, bool& stable) {
  LocalPlane plane = fitLocalPlane(pts, idx, got);
  std::array<std::uint32_t, 512> all;  // k is capped at 512 (NormalOptions); more neighbours (a radius search) fit once
  if (!(sigmas > 0) || got <= 6 || got > all.size()) return plane;
  const std::size_t m = got;
  std::copy(idx, idx + m, all.begin());
  std::array<std::uint32_t, 512> cur;
  std::array<float, 512> res, sorted;
  // Up to three rounds, each judging every neighbour against the last plane: a first plane tilted
  // by many outliers has a wide median distance, the next one, less tilted, tells them apart.
  for (int round = 0; round < 3; ++round) {
    for (std::size_t j = 0; j < m; ++j)
      res[j] = sorted[j] = static_cast<float>(std::abs(plane.normal.dot(pts[all[j]].cast<double>() - plane.centroid)));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(m / 2),
                     sorted.begin() + static_cast<std::ptrdiff_t>(m));
    const double sigma_limit = sigmas * 1.4826 * sorted[m / 2];
    const double limit = std::max(sigma_limit, floor_mm), limit_hi = std::max(sigma_limit, floor_hi_mm);
    std::size_t in = 0;
    for (std::size_t j = 0; j < m; ++j) {
      if (res[j] <= limit)
        cur[in++] = all[j];
      else if (res[j] <= limit_hi)
        stable = false;  // kept at a higher floor
    }
    if (in < 6) break;
    const bool same = in == got && std::equal(cur.begin(), cur.begin() + static_cast<std::ptrdiff_t>(in), idx);
    std::copy(cur.begin(), cur.begin() + static_cast<std::ptrdiff_t>(in), idx);
    got = in;
    if (same) break;  // the set the plane was fitted to
    plane = fitLocalPlane(pts, idx, got);
  }
  // A few outliers in a small neighbourhood (mixed pixels below a rim among 16) can tilt every
  // plane above so far that the median does not single them out. Where the plane fits its points
  // worse than the floor (RMS), the planes through three of the 8 nearest neighbours compete with
  // it by consensus (neighbours within floor_mm): one with more than `consensus` times as many
  // wins, and is fitted to its consensus.
  // (The contest's test is monotone in the floor: run at the lowest floor or at none.)
  if (consensus > 0 && m >= 8 && plane.smallest_eigenvalue > floor_mm * floor_mm * static_cast<double>(got)) {
    if (floor_hi_mm != floor_mm) stable = false;
    auto agreeing = [&](const Eigen::Vector3d& n, const Eigen::Vector3d& at) {
      std::size_t c = 0;
      for (std::size_t j = 0; j < m; ++j) c += std::abs(n.dot(pts[all[j]].cast<double>() - at)) <= floor_mm ? 1 : 0;
      return c;
    };
    const std::size_t fitted = agreeing(plane.normal, plane.centroid);
    auto best = std::max<std::size_t>(5, static_cast<std::size_t>(std::floor(consensus * static_cast<double>(fitted))));
    Eigen::Vector3d best_n, best_at;
    bool found = false;
    for (std::size_t a = 0; a < 8; ++a)
      for (std::size_t b = a + 1; b < 8; ++b)
        for (std::size_t c = b + 1; c < 8; ++c) {
          const Eigen::Vector3d pa = pts[all[a]].cast<double>(), ab = pts[all[b]].cast<double>() - pa,
                                ac = pts[all[c]].cast<double>() - pa, n = ab.cross(ac);
          if (n.squaredNorm() <= 1e-4 * ab.squaredNorm() * ac.squaredNorm()) continue;  // (nearly) in a line
          const std::size_t got_here = agreeing(n.normalized(), pa);
          if (got_here > best) best = got_here, best_n = n.normalized(), best_at = pa, found = true;
        }
    if (found) {
      got = 0;
      for (std::size_t j = 0; j < m; ++j)
        if (std::abs(best_n.dot(pts[all[j]].cast<double>() - best_at)) <= floor_mm) idx[got++] = all[j];
      plane = fitLocalPlane(pts, idx, got);
    }
  }
  return plane;
}

std::vector<SurfaceEstimate> estimateSurface(const KdTree& tree, const std::vector<Eigen::Vector3d>& queries,
                                             const Eigen::Vector3d& outward, double spacing, const NormalOptions& o) {
  o.validate();
  std::vector<SurfaceEstimate> out(queries.size());
  const auto& pts = tree.points();
  const auto k = static_cast<std::size_t>(o.k);
  const float max_d2 =
      spacing > 0 ? static_cast<float>(std::pow(o.radius_factor * spacing, 2)) : std::numeric_limits<float>::max();
#pragma omp parallel
  {
    std::vector<std::uint32_t> idx(k);
    std::vector<float> d2(k);
    std::vector<std::pair<std::uint32_t, float>> hits;
#pragma omp for schedule(dynamic, 16)  // dynamic: line mode shares the cores with ingestion
    for (std::size_t q = 0; q < queries.size(); ++q) {
      // The k nearest within the radius, nearest first (ties by index), at least the 6 nearest:
      // all within the radius (a ball search is cheaper than k nearest for a k this large), else
      // the k nearest trimmed to the radius.
      std::size_t got = 0;
      if (spacing > 0 && tree.radius(queries[q].cast<float>(), std::sqrt(max_d2), hits, false) >= 6) {
        auto nearer = [](const auto& a, const auto& b) { return a.second != b.second ? a.second < b.second : a.first < b.first; };
        // The k nearest first, and of them the 8 nearest in order (the robust fit's contest takes
        // its planes through those); the rest in no particular order.
        got = std::min(k, hits.size());
        if (hits.size() > got)
          std::nth_element(hits.begin(), hits.begin() + static_cast<std::ptrdiff_t>(got - 1), hits.end(), nearer);
        std::partial_sort(hits.begin(), hits.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(8, got)),
                          hits.begin() + static_cast<std::ptrdiff_t>(got), nearer);
        for (std::size_t j = 0; j < got; ++j) idx[j] = hits[j].first;
      } else {
        got = tree.knn(queries[q].cast<float>(), k, idx.data(), d2.data());
        while (got > 6 && d2[got - 1] > max_d2) --got;  // sorted nearest first
      }
      SurfaceEstimate& e = out[q];
      e.point = queries[q];
      if (got < 3) continue;
      const LocalPlane plane = fitLocalPlaneRobust(pts, idx.data(), got, o.inlier_sigmas, 0.25 * spacing, o.consensus);
      const Eigen::Vector3d n = plane.normal.dot(outward) < 0 ? Eigen::Vector3d(-plane.normal) : plane.normal;
      e.normal = n;
      e.point = queries[q] - n * n.dot(queries[q] - plane.centroid);
      e.rms_mm = std::sqrt(plane.smallest_eigenvalue / static_cast<double>(got));
    }
  }
  return out;
}

}  // namespace spraypath
