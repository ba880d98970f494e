#include "spraypath/clusters.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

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

// The clusters of `comp` (over positions of `at`, the points' sorted order: point i is position
// at[i]) by clustersOfLabels.
ClusterResult collect(Components& comp, const std::vector<std::uint32_t>& at, std::size_t min_points) {
  std::vector<std::uint32_t> root(at.size());
  for (std::size_t i = 0; i < at.size(); ++i) root[i] = comp.find(at[i]);
  return clustersOfLabels(root, at.size(), min_points);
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
  std::vector<std::uint32_t> at(points.size());
  std::iota(at.begin(), at.end(), 0u);
  return collect(comp, at, min_points);
}

}  // namespace

ClusterResult clustersOfLabels(const std::vector<std::uint32_t>& label_of, std::size_t labels, std::size_t min_points) {
  const std::size_t n = label_of.size();
  constexpr auto none = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> slot(labels, none), label(n), sizes;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t root = label_of[i];
    if (root >= labels)
      throw Error(ErrorKind::usage, fmt::format("cluster label {} of point {} is not below {}", root, i, labels));
    if (slot[root] == none) slot[root] = static_cast<std::uint32_t>(sizes.size()), sizes.push_back(0);
    label[i] = slot[root];
    ++sizes[label[i]];
  }
  ClusterResult r;
  std::vector<std::uint32_t> into(sizes.size(), none);  // cluster of each label, none when dropped
  std::vector<std::uint32_t> kept;                      // labels kept, largest first, ties by first point
  for (std::uint32_t l = 0; l < sizes.size(); ++l) {
    if (sizes[l] < min_points)
      ++r.dropped_clusters, r.dropped_points += sizes[l];
    else
      kept.push_back(l);
  }
  std::stable_sort(kept.begin(), kept.end(), [&](std::uint32_t a, std::uint32_t b) { return sizes[a] > sizes[b]; });
  r.clusters.resize(kept.size());
  for (std::uint32_t c = 0; c < kept.size(); ++c) into[kept[c]] = c, r.clusters[c].reserve(sizes[kept[c]]);
  for (std::uint32_t i = 0; i < n; ++i)
    if (into[label[i]] != none) r.clusters[into[label[i]]].push_back(i);
  return r;
}

namespace {

// A cell's key: its coordinates in cells of side `distance` from the box's corner, 21 bits each.
std::uint64_t cellKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  return (static_cast<std::uint64_t>(z) << 42) | (static_cast<std::uint64_t>(y) << 21) | static_cast<std::uint64_t>(x);
}

// Occupied cells numbered in order of first point (an open-addressing hash of their keys): each
// point's cell, and `keys` per cell. The table starts at a slot per 4 points (a cell holds several)
// and doubles at half full.
template <class KeyOf>
std::vector<std::uint32_t> numberCells(const std::vector<Eigen::Vector3f>& points, const KeyOf& keyOf,
                                       std::vector<std::uint64_t>& keys) {
  const std::size_t n = points.size();
  std::size_t slots = 64;
  int bits = 6;
  while (slots < n / 4) slots *= 2, ++bits;
  constexpr std::uint64_t empty = ~std::uint64_t{0};
  std::vector<std::uint64_t> table_key(slots, empty);
  std::vector<std::uint32_t> table_cell(slots);
  auto slotOf = [&](std::uint64_t k) {
    std::size_t h = static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ULL) >> (64 - bits));  // the product's top bits
    while (table_key[h] != empty && table_key[h] != k) h = (h + 1) & (slots - 1);
    return h;
  };
  std::vector<std::uint32_t> cell_of(n);
  auto rehash = [&] {
    slots *= 2, ++bits;
    table_key.assign(slots, empty);
    table_cell.resize(slots);
    for (std::uint32_t c = 0; c < keys.size(); ++c) {
      const std::size_t h = slotOf(keys[c]);
      table_key[h] = keys[c], table_cell[h] = c;
    }
  };
  std::uint64_t last = empty;  // scans come in order: the previous point's cell is often this one's
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t k = keyOf(points[i]);
    if (k == last) {
      cell_of[i] = cell_of[i - 1];
      continue;
    }
    const std::size_t h = slotOf(k);
    if (table_key[h] == empty) {
      table_key[h] = k, table_cell[h] = static_cast<std::uint32_t>(keys.size()), keys.push_back(k);
      cell_of[i] = table_cell[h];
      if (2 * keys.size() > slots) rehash();
    } else {
      cell_of[i] = table_cell[h];
    }
    last = k;
  }
  return cell_of;
}

// The cells in key order (z, then y, then x), and the points counting-sorted by cell: `sorted`
// holds each cell's points together, in index order.
struct Cells {
  std::vector<std::uint64_t> keys;   // per cell, increasing
  std::vector<std::uint32_t> begin;  // cell c holds sorted[begin[c] .. begin[c + 1])
  std::vector<std::uint32_t> at;     // position of point i in `sorted`
  std::vector<Eigen::Vector3f> sorted;
  std::size_t crowded = 0;  // the most points a cell holds
};

Cells inKeyOrder(const std::vector<Eigen::Vector3f>& points, std::vector<std::uint32_t> cell_of,
                 std::vector<std::uint64_t> keys) {
  const std::size_t n = points.size(), cells = keys.size();
  // In key order the cells of a neighbouring row are found by pointers that only move forward, and
  // the points lie in memory as the cells do.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> by_key(cells);
  for (std::uint32_t c = 0; c < cells; ++c) by_key[c] = {keys[c], c};
  std::sort(by_key.begin(), by_key.end());
  std::vector<std::uint32_t> rank(cells);
  for (std::uint32_t q = 0; q < cells; ++q) rank[by_key[q].second] = q, keys[q] = by_key[q].first;
  by_key = {};
  std::vector<std::uint32_t> begin(cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++begin[(cell_of[i] = rank[cell_of[i]]) + 1];
  std::size_t crowded = 0;
  for (std::size_t c = 0; c < cells; ++c) crowded = std::max<std::size_t>(crowded, begin[c + 1]), begin[c + 1] += begin[c];
  Cells out;
  out.crowded = crowded;
  if (crowded > 512) return out;  // too many to join pairwise
  out.at.resize(n);
  out.sorted.resize(n);
  {
    std::vector<std::uint32_t> fill(begin.begin(), begin.end() - 1);
    for (std::uint32_t i = 0; i < n; ++i) out.at[i] = fill[cell_of[i]]++, out.sorted[out.at[i]] = points[i];
  }
  out.keys = std::move(keys), out.begin = std::move(begin);
  return out;
}

// Points of the same or neighbouring cells closer than the distance joined into components.
void joinCloseCells(const Cells& g, double distance, Components& comp) {
  const std::size_t cells = g.keys.size();
  const auto& begin = g.begin;
  const auto& sorted = g.sorted;
  const auto& keys = g.keys;
  const auto d2 = static_cast<float>(distance * distance);
  // Points of cells ca and cb closer than the distance are joined; when each cell is one component
  // already, the first such pair is all it takes.
  std::vector<char> whole(cells, 0);
  auto join = [&](std::size_t ca, std::size_t cb) {
    const bool once = ca != cb && whole[ca] && whole[cb];
    if (once && comp.find(begin[ca]) == comp.find(begin[cb])) return;
    for (std::uint32_t i = begin[ca]; i < begin[ca + 1]; ++i)
      for (std::uint32_t j = (ca == cb ? i + 1 : begin[cb]); j < begin[cb + 1]; ++j)
        if ((sorted[i] - sorted[j]).squaredNorm() < d2 && comp.find(i) != comp.find(j)) {
          comp.unite(i, j);
          if (once) return;
        }
  };
  for (std::size_t c = 0; c < cells; ++c) {
    join(c, c);
    const std::uint32_t root = comp.find(begin[c]);
    whole[c] = 1;
    for (std::uint32_t i = begin[c] + 1; i < begin[c + 1] && whole[c]; ++i) whole[c] = comp.find(i) == root;
  }
  // Each neighbouring pair once: x + 1 in the same row, and x - 1 .. x + 1 in the rows (y + 1, z),
  // (y - 1, z + 1), (y, z + 1), (y + 1, z + 1). Keys keep the order of (z, y, x) when shifted.
  constexpr std::uint64_t mask = (1u << 21) - 1, ky = std::uint64_t{1} << 21, kz = std::uint64_t{1} << 42;
  struct Row {
    int dy, dz;
  };
  constexpr Row rows[] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  std::size_t ptr[4] = {0, 0, 0, 0};
  for (std::size_t c = 0; c < cells; ++c) {
    const std::uint64_t k = keys[c];
    if (c + 1 < cells && keys[c + 1] == k + 1) join(c, c + 1);
    const std::uint64_t x = k & mask, y = (k >> 21) & mask;
    for (int w = 0; w < 4; ++w) {
      if (rows[w].dy < 0 && y == 0) continue;
      const std::uint64_t base = k + static_cast<std::uint64_t>(rows[w].dz) * kz + (rows[w].dy < 0 ? -ky : rows[w].dy * ky);
      const std::uint64_t lo_key = x > 0 ? base - 1 : base;
      std::size_t& q = ptr[w];
      while (q < cells && keys[q] < lo_key) ++q;
      for (std::size_t t = q; t < cells && keys[t] <= base + 1; ++t) join(c, t);
    }
  }
}

}  // namespace

ClusterResult euclideanClusters(const std::vector<Eigen::Vector3f>& points, double distance, std::size_t min_points) {
  if (!(distance > 0) || !std::isfinite(distance))
    throw Error(ErrorKind::usage, fmt::format("cluster distance must be > 0 mm, got {}", distance));
  const std::size_t n = points.size();
  if (n == 0) return {};
  // Cells of side `distance`: two points closer than it lie in the same or in neighbouring cells.
  const Aabb box = boundingBox(points);
  const Eigen::Array3d lo = box.min.cast<double>().array();
  const double inv = 1 / distance;
  if ((((box.max - box.min).cast<double>().array() * inv) > 2e6).any())
    throw Error(ErrorKind::usage, fmt::format("cluster distance {} mm is too small for a cloud spanning {:.0f} mm", distance,
                                              box.extent().maxCoeff()));
  auto keyOf = [&](const Eigen::Vector3f& p) {
    const Eigen::Array3d c = ((p.cast<double>().array() - lo) * inv).floor();
    return cellKey(static_cast<std::int64_t>(c.x()), static_cast<std::int64_t>(c.y()), static_cast<std::int64_t>(c.z()));
  };
  std::vector<std::uint64_t> keys;
  std::vector<std::uint32_t> cell_of = numberCells(points, keyOf, keys);
  const Cells cells = inKeyOrder(points, std::move(cell_of), std::move(keys));
  if (cells.crowded > 512) return grow(points, distance, min_points);
  Components comp(n);  // over positions in `sorted`
  joinCloseCells(cells, distance, comp);
  return collect(comp, cells.at, min_points);
}

ClusterResult joinAcrossGaps(const std::vector<Eigen::Vector3f>& points, const ClusterResult& clusters,
                             const std::vector<ScanGap>& gaps, double distance, std::size_t min_points) {
  constexpr auto none = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> of(points.size(), none);  // each point's cluster
  for (std::uint32_t c = 0; c < clusters.clusters.size(); ++c)
    for (const auto i : clusters.clusters[c]) of.at(i) = c;
  Components comp(clusters.clusters.size());
  const auto d = static_cast<float>(distance);
  for (const ScanGap& g : gaps) {
    const auto from = static_cast<float>(g.from_mm), to = static_cast<float>(g.to_mm), length = to - from;
    // The points past the gap by their cell across the belt (cells of `distance`).
    std::vector<std::pair<std::int64_t, std::uint32_t>> past;
    std::vector<std::uint32_t> before;
    for (std::uint32_t i = 0; i < points.size(); ++i) {
      if (of[i] == none) continue;
      const float y = points[i].y();
      if (y >= from - 2 * d && y < from + length / 2) before.push_back(i);
      if (y >= from + length / 2 && y <= to + 2 * d)
        past.emplace_back(static_cast<std::int64_t>(std::floor(points[i].x() / d)), i);
    }
    std::sort(past.begin(), past.end());
    for (const auto i : before) {
      const Eigen::Vector3f& a = points[i];
      const auto cx = static_cast<std::int64_t>(std::floor(a.x() / d));
      auto it = std::lower_bound(past.begin(), past.end(), std::pair{cx - 1, std::uint32_t{0}});
      for (; it != past.end() && it->first <= cx + 1; ++it) {
        const Eigen::Vector3f& b = points[it->second];
        const float dy = b.y() - a.y();
        if (dy > length + d || std::abs(b.x() - a.x()) > d || std::abs(b.z() - a.z()) > d + dy) continue;
        comp.unite(of[i], of[it->second]);
      }
    }
  }
  std::vector<std::uint32_t> label(points.size());
  std::vector<std::uint32_t> kept;  // the points clustered, in index order
  for (std::uint32_t i = 0; i < points.size(); ++i)
    if (of[i] != none) label[kept.size()] = comp.find(of[i]), kept.push_back(i);
  label.resize(kept.size());
  ClusterResult joined = clustersOfLabels(label, clusters.clusters.size(), min_points);
  for (auto& c : joined.clusters)
    for (auto& i : c) i = kept[i];
  joined.dropped_clusters += clusters.dropped_clusters, joined.dropped_points += clusters.dropped_points;
  return joined;
}

}  // namespace spraypath
