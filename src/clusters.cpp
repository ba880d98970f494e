#include "spraypath/clusters.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"

namespace spraypath {

ClusterResult euclideanClusters(const std::vector<Eigen::Vector3f>& points, double distance, std::size_t min_points) {
  return euclideanClusters(KdTree(points), distance, min_points);  // an empty tree answers nothing
}

ClusterResult euclideanClusters(const KdTree& tree, double distance, std::size_t min_points) {
  if (!(distance > 0) || !std::isfinite(distance))
    throw Error(ErrorKind::usage, fmt::format("cluster distance must be > 0 mm, got {}", distance));
  ClusterResult r;
  const std::vector<Eigen::Vector3f>& points = tree.points();
  if (points.empty()) return r;
  std::vector<char> seen(points.size(), 0);
  std::vector<std::pair<std::uint32_t, float>> hits;
  for (std::uint32_t seed = 0; seed < points.size(); ++seed) {
    if (seen[seed]) continue;
    std::vector<std::uint32_t> cluster{seed};
    seen[seed] = 1;
    for (std::size_t head = 0; head < cluster.size(); ++head) {
      tree.radius(points[cluster[head]], static_cast<float>(distance), hits, false);
      for (const auto& [j, d2] : hits)
        if (!seen[j]) seen[j] = 1, cluster.push_back(j);
    }
    if (cluster.size() < min_points) {
      ++r.dropped_clusters;
      r.dropped_points += cluster.size();
      continue;
    }
    std::sort(cluster.begin(), cluster.end());
    r.clusters.push_back(std::move(cluster));
  }
  std::stable_sort(r.clusters.begin(), r.clusters.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return r;
}

}  // namespace spraypath
