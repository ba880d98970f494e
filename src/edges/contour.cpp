#include "spraypath/contour.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <numeric>

#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"

namespace spraypath {

void ContourOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(thin_factor >= 1 && thin_factor <= 20)) bad(fmt::format("contour thin factor must be in [1, 20], got {}", thin_factor));
  if (!(link_factor >= 1.5 && link_factor <= 20))
    bad(fmt::format("contour link factor must be in [1.5, 20], got {}", link_factor));
  if (!(close_factor >= 1 && close_factor <= 50))
    bad(fmt::format("contour close factor must be in [1, 50], got {}", close_factor));
  if (!(bridge_mm >= 0) || !std::isfinite(bridge_mm)) bad(fmt::format("contour bridge must be >= 0 mm, got {}", bridge_mm));
}

namespace {
double polylineLength(const std::vector<Eigen::Vector3d>& p, bool closed) {
  double L = 0;
  for (std::size_t i = 1; i < p.size(); ++i) L += (p[i] - p[i - 1]).norm();
  if (closed && p.size() > 2) L += (p.front() - p.back()).norm();
  return L;
}
}  // namespace

Contour orderByGrowth(const std::vector<Eigen::Vector3f>& pts) {
  Contour c;
  if (pts.empty()) return c;
  std::deque<std::size_t> order{0};
  std::vector<char> used(pts.size(), 0);
  used[0] = 1;
  for (std::size_t step = 1; step < pts.size(); ++step) {
    const Eigen::Vector3f& head = pts[order.front()];
    const Eigen::Vector3f& tail = pts[order.back()];
    std::size_t best = 0;
    float bd = std::numeric_limits<float>::max();
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (!used[i] && (pts[i] - head).squaredNorm() < bd) bd = (pts[i] - head).squaredNorm(), best = i;
    used[best] = 1;
    if ((pts[best] - head).squaredNorm() < (pts[best] - tail).squaredNorm())
      order.push_front(best);
    else
      order.push_back(best);
  }
  for (auto i : order) c.points.push_back(pts[i].cast<double>());
  c.closed = false;
  c.length_mm = polylineLength(c.points, false);
  return c;
}

Contour orderContour(const std::vector<Eigen::Vector3f>& pts, double spacing, const ContourOptions& o) {
  o.validate();
  Contour c;
  if (pts.size() < 2 || !(spacing > 0)) return c;
  // 1. Thinning: centroid per grid cell, in key order (deterministic).
  const double cell = o.thin_factor * spacing;
  std::map<std::array<std::int64_t, 3>, std::pair<Eigen::Vector3d, int>> grid;
  for (const auto& p : pts) {
    const std::array<std::int64_t, 3> k{static_cast<std::int64_t>(std::floor(p.x() / cell)),
                                        static_cast<std::int64_t>(std::floor(p.y() / cell)),
                                        static_cast<std::int64_t>(std::floor(p.z() / cell))};
    auto& g = grid.try_emplace(k, Eigen::Vector3d::Zero(), 0).first->second;
    g.first += p.cast<double>();
    ++g.second;
  }
  std::vector<Eigen::Vector3f> thin;
  thin.reserve(grid.size());
  for (const auto& [k, g] : grid) thin.push_back((g.first / g.second).cast<float>());
  const std::size_t n = thin.size();
  if (n < 2) return c;
  // 2. Neighbour graph and 3. its minimum spanning forest (Kruskal).
  const KdTree tree(thin);
  struct Edge {
    float w;
    std::uint32_t a, b;
  };
  std::vector<Edge> edges;
  std::vector<std::pair<std::uint32_t, float>> hits;
  const auto link = static_cast<float>(std::max(o.link_factor * cell, o.bridge_mm));
  for (std::uint32_t i = 0; i < n; ++i) {
    tree.radius(thin[i], link, hits, false);
    for (const auto& [j, d2] : hits)
      if (j > i) edges.push_back({std::sqrt(d2), i, j});
  }
  std::sort(edges.begin(), edges.end(),
            [](const Edge& x, const Edge& y) { return std::tie(x.w, x.a, x.b) < std::tie(y.w, y.a, y.b); });
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<std::vector<std::pair<std::uint32_t, float>>> adj(n);
  for (const Edge& e : edges) {
    const auto ra = find(e.a), rb = find(e.b);
    if (ra == rb) continue;
    parent[ra] = rb;
    adj[e.a].push_back({e.b, e.w});
    adj[e.b].push_back({e.a, e.w});
  }
  // 4. The largest tree, 5. its longest path (two farthest-point sweeps).
  std::vector<std::size_t> size(n, 0);
  for (std::uint32_t i = 0; i < n; ++i) ++size[find(i)];
  const auto root = static_cast<std::uint32_t>(std::max_element(size.begin(), size.end()) - size.begin());
  std::uint32_t start = 0;
  while (find(start) != root) ++start;
  std::vector<double> dist(n);
  std::vector<std::uint32_t> from(n);
  auto sweep = [&](std::uint32_t s) {
    std::fill(dist.begin(), dist.end(), -1.0);
    dist[s] = 0;
    from[s] = s;
    std::vector<std::uint32_t> stack{s};
    std::uint32_t far = s;
    while (!stack.empty()) {
      const auto u = stack.back();
      stack.pop_back();
      if (dist[u] > dist[far]) far = u;
      for (const auto& [v, w] : adj[u])
        if (dist[v] < 0) dist[v] = dist[u] + w, from[v] = u, stack.push_back(v);
    }
    return far;
  };
  const auto a = sweep(start);
  const auto b = sweep(a);
  for (std::uint32_t v = b;; v = from[v]) {
    c.points.push_back(thin[v].cast<double>());
    if (v == a) break;
  }
  const double gap = (c.points.front() - c.points.back()).norm();
  c.closed =
      c.points.size() > 4 && gap <= std::max(o.close_factor * cell, o.bridge_mm) && polylineLength(c.points, false) > 4 * gap;
  // 6. Two passes of a 3-point moving average (cyclic on loops) take out the jitter of cell
  //    centroids across a band several points wide; the ends of an open contour stay put.
  const std::size_t m = c.points.size();
  for (int pass = 0; pass < 2 && m > 4; ++pass) {
    std::vector<Eigen::Vector3d> q = c.points;
    for (std::size_t i = 0; i < m; ++i) {
      if (!c.closed && (i == 0 || i + 1 == m)) continue;
      q[i] = (c.points[(i + m - 1) % m] + 2 * c.points[i] + c.points[(i + 1) % m]) / 4;
    }
    c.points = std::move(q);
  }
  c.length_mm = polylineLength(c.points, c.closed);
  return c;
}

}  // namespace spraypath
