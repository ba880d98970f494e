#pragma once
// Ground-truth helpers shared by the planner tests: distances to a synthetic part's true rims.
#include <algorithm>
#include <vector>

#include "spraypath/synth.hpp"

namespace part_truth {

/// In-plane (xy) distance from p to the nearest true rim of a simulated scan.
inline double rimDistance(const spraypath::SynthScan& scan, const Eigen::Vector3d& p) {
  double best = 1e300;
  for (const auto& rim : scan.rims)
    for (std::size_t i = 0; i < rim.size(); ++i) {
      const Eigen::Vector2d a = rim[i].head<2>(), b = rim[(i + 1) % rim.size()].head<2>(), q = p.head<2>();
      const double t = std::clamp((q - a).dot(b - a) / std::max(1e-12, (b - a).squaredNorm()), 0.0, 1.0);
      best = std::min(best, (a + t * (b - a) - q).norm());
    }
  return best;
}

/// The q-quantile (0..1) of v, nearest rank.
inline double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

}  // namespace part_truth
