#include "spraypath/normals.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "spraypath/error.hpp"

namespace spraypath {

void NormalOptions::validate() const {
  if (k < 3 || k > 512) throw Error(ErrorKind::usage, fmt::format("normal neighbours k must be in [3, 512], got {}", k));
  if (!(radius_factor > 0) || !std::isfinite(radius_factor))
    throw Error(ErrorKind::usage, fmt::format("normal radius factor must be > 0, got {}", radius_factor));
}

LocalPlane fitLocalPlane(const std::vector<Eigen::Vector3f>& pts, const std::uint32_t* idx, std::size_t got) {
  LocalPlane l;
  if (got == 0) return l;
  for (std::size_t j = 0; j < got; ++j) l.centroid += pts[idx[j]].cast<double>();
  l.centroid /= static_cast<double>(got);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t j = 0; j < got; ++j) {
    const Eigen::Vector3d d = pts[idx[j]].cast<double>() - l.centroid;
    cov.noalias() += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  l.normal = es.eigenvectors().col(0).normalized();
  l.smallest_eigenvalue = std::max(0.0, es.eigenvalues()(0));
  return l;
}

std::vector<SurfaceEstimate> estimateSurface(const KdTree& tree, const std::vector<Eigen::Vector3d>& queries,
                                             const Eigen::Vector3d& outward, double spacing, const NormalOptions& o) {
  o.validate();
  std::vector<SurfaceEstimate> out(queries.size());
  const auto& pts = tree.points();
  const auto k = static_cast<std::size_t>(o.k);
  const float max_d2 = spacing > 0 ? static_cast<float>(std::pow(o.radius_factor * spacing, 2)) : std::numeric_limits<float>::max();
#pragma omp parallel
  {
    std::vector<std::uint32_t> idx(k);
    std::vector<float> d2(k);
#pragma omp for schedule(dynamic, 16)  // dynamic: line mode shares the cores with ingestion
    for (std::size_t q = 0; q < queries.size(); ++q) {
      std::size_t got = tree.knn(queries[q].cast<float>(), k, idx.data(), d2.data());
      while (got > 6 && d2[got - 1] > max_d2) --got;  // sorted nearest first
      SurfaceEstimate& e = out[q];
      e.point = queries[q];
      if (got < 3) continue;
      const LocalPlane plane = fitLocalPlane(pts, idx.data(), got);
      const Eigen::Vector3d n = plane.normal.dot(outward) < 0 ? Eigen::Vector3d(-plane.normal) : plane.normal;
      e.normal = n;
      e.point = queries[q] - n * n.dot(queries[q] - plane.centroid);
      e.rms_mm = std::sqrt(plane.smallest_eigenvalue / static_cast<double>(got));
    }
  }
  return out;
}

double medianSpacing(const KdTree& tree, std::size_t samples) {
  const auto& pts = tree.points();
  if (pts.size() < 2 || samples == 0) return 0;
  const std::size_t m = std::min(samples, pts.size());
  std::vector<float> d(m);
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t at = i * pts.size() / m;
    std::uint32_t idx[2];
    float dd[2];
    tree.knn(pts[at], 2, idx, dd);
    d[i] = std::sqrt(dd[1]);
  }
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(m / 2), d.end());
  return d[m / 2];
}

}  // namespace spraypath
