#include "spraypath/clusters.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"

namespace spraypath {

namespace {

// Union-find over point indices (path halving, union by index for determinism of roots).
struct Components {
  std::vector<std::uint32_t> parent;
  explicit Components(std::size_t n) : parent(n) {
    for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<std::uint32_t>(i);
  }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// The clusters of `comp` as index lists (each increasing), dropping those under min_points, largest
// first, ties by lowest index.
ClusterResult collect(Components& comp, std::size_t min_points) {
  const std::size_t n = comp.parent.size();
  std::vector<std::uint32_t> slot(n, std::numeric_limits<std::uint32_t>::max());
  std::vector<std::vector<std::uint32_t>> all;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t root = comp.find(i);
    if (slot[root] == std::numeric_limits<std::uint32_t>::max()) slot[root] = static_cast<std::uint32_t>(all.size()), all.emplace_back();
    all[slot[root]].push_back(i);
  }
  ClusterResult r;
  for (auto& c : all) {
    if (c.size() < min_points) {
      ++r.dropped_clusters;
      r.dropped_points += c.size();
      continue;
    }
    r.clusters.push_back(std::move(c));
  }
  std::stable_sort(r.clusters.begin(), r.clusters.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return r;
}

// Region growing over a k-d tree: for clouds whose grid cells would be crowded (many points
// closer than the distance), where pairwise checks inside a cell would be quadratic.
ClusterResult grow(const std::vector<Eigen::Vector3f>& points, double distance, std::size_t min_points) {
  const KdTree tree(points);
  Components comp(points.size());
  std::vector<std::pair<std::uint32_t, float>> hits;
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    tree.radius(points[i], static_cast<float>(distance), hits, false);
    for (const auto& [j, d2] : hits) comp.unite(i, j);
  }
  return collect(comp, min_points);
}

}  // namespace

ClusterResult euclideanClusters(const std::vector<Eigen::Vector3f>& points, double distance, std::size_t min_points) {
  if (!(distance > 0) || !std::isfinite(distance))
    throw Error(ErrorKind::usage, fmt::format("cluster distance must be > 0 mm, got {}", distance));
  const std::size_t n = points.size();
  if (n == 0) return {};
  // Cells of side `distance`: two points closer than it lie in the same or in neighbouring cells.
  const Aabb box = boundingBox(points);
  const Eigen::Array3d cells = ((box.max - box.min).cast<double>().array() / distance).floor() + 1;
  if ((cells > 2e6).any())
    throw Error(ErrorKind::usage, fmt::format("cluster distance {} mm is too small for a cloud spanning {:.0f} mm", distance,
                                              box.extent().maxCoeff()));
  auto cellOf = [&](const Eigen::Vector3f& p) {
    const Eigen::Array3d c = ((p - box.min).cast<double>().array() / distance).floor();
    return Eigen::Array3i(c.cast<int>());
  };
  auto key = [](const Eigen::Array3i& c) {
    return (static_cast<std::uint64_t>(c.z()) << 42) | (static_cast<std::uint64_t>(c.y()) << 21) | static_cast<std::uint64_t>(c.x());
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> order(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) order[i] = {key(cellOf(points[i])), static_cast<std::uint32_t>(i)};
  std::sort(order.begin(), order.end());
  std::vector<std::uint64_t> keys;     // occupied cells, increasing
  std::vector<std::size_t> begin{0};   // their ranges in `order`
  std::size_t crowded = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (i + 1 == n || order[i + 1].first != order[i].first) {
      keys.push_back(order[i].first), begin.push_back(i + 1);
      crowded = std::max(crowded, begin.back() - begin[begin.size() - 2]);
    }
  if (crowded > 512) return grow(points, distance, min_points);
  const auto d2 = static_cast<float>(distance * distance);
  Components comp(n);
  // Points of cells ca and cb closer than the distance are joined; when each cell is one component
  // already, the first such pair is all it takes.
  std::vector<char> whole(keys.size(), 0);
  auto join = [&](std::size_t ca, std::size_t cb) {
    const bool once = ca != cb && whole[ca] && whole[cb];
    if (once && comp.find(order[begin[ca]].second) == comp.find(order[begin[cb]].second)) return;
    for (std::size_t i = begin[ca]; i < begin[ca + 1]; ++i)
      for (std::size_t j = (ca == cb ? i + 1 : begin[cb]); j < begin[cb + 1]; ++j) {
        const std::uint32_t a = order[i].second, b = order[j].second;
        if (comp.find(a) != comp.find(b) && (points[a] - points[b]).squaredNorm() < d2) {
          comp.unite(a, b);
          if (once) return;
        }
      }
  };
  for (std::size_t c = 0; c < keys.size(); ++c) {
    join(c, c);
    const std::uint32_t root = comp.find(order[begin[c]].second);
    whole[c] = 1;
    for (std::size_t i = begin[c] + 1; i < begin[c + 1] && whole[c]; ++i) whole[c] = comp.find(order[i].second) == root;
  }
  for (std::size_t c = 0; c < keys.size(); ++c) {
    const Eigen::Array3i at = cellOf(points[order[begin[c]].second]);
    for (int dz = 0; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dz == 0 && (dy < 0 || (dy == 0 && dx <= 0))) continue;  // each neighbouring pair once
          const Eigen::Array3i nb = at + Eigen::Array3i(dx, dy, dz);
          if ((nb < 0).any()) continue;
          const auto it = std::lower_bound(keys.begin(), keys.end(), key(nb));
          if (it != keys.end() && *it == key(nb)) join(c, static_cast<std::size_t>(it - keys.begin()));
        }
  }
  return collect(comp, min_points);
}

}  // namespace spraypath
