#pragma once
/// \file kdtree.hpp
/// A 3-D k-d tree over a point array (nanoflann behind a private implementation). Built once per
/// cloud and shared by every stage that needs neighbours. Queries are const and thread-safe.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

namespace spraypath {

/// An index over one range [begin, end) of a cloud, built on its own: line mode builds these
/// while a part is still being scanned, and the part's KdTree is put together from them.
/// Movable, not copyable; keeps a copy of its points.
class KdBlock {
 public:
  KdBlock(const std::vector<Eigen::Vector3f>& points, std::size_t begin, std::size_t end);
  ~KdBlock();
  KdBlock(KdBlock&&) noexcept;
  KdBlock& operator=(KdBlock&&) noexcept;
  [[nodiscard]] std::size_t begin() const noexcept;
  [[nodiscard]] std::size_t end() const noexcept;
  /// The range moved by `offset` (the cloud it indexes was appended to another).
  void shift(std::size_t offset) noexcept;

 private:
  friend class KdTree;
  friend std::size_t knn(const std::vector<KdBlock>&, const Eigen::Vector3f&, std::size_t, std::uint32_t*, float*);
  struct Impl;
  explicit KdBlock(std::unique_ptr<Impl> impl) noexcept;
  std::unique_ptr<Impl> impl_;
};

/// Nearest-neighbour index over `points` (mm). The tree keeps a reference to `points`: the vector
/// must outlive the tree and not change while it is used. Build O(n log n).
class KdTree {
 public:
  explicit KdTree(const std::vector<Eigen::Vector3f>& points);
  /// A temporary would be gone before the first query: rejected at compile time.
  explicit KdTree(std::vector<Eigen::Vector3f>&& points) = delete;
  KdTree(std::vector<Eigen::Vector3f>&& points, std::vector<KdBlock> blocks) = delete;
  KdTree(std::vector<Eigen::Vector3f>&& points, const KdTree& over, const std::vector<std::uint32_t>& from) = delete;
  /// The index over `points` from blocks built earlier over disjoint ranges of it (the same
  /// points at the same indices); the ranges no block covers are indexed here. Queries give the
  /// same answers as KdTree(points).
  KdTree(const std::vector<Eigen::Vector3f>& points, std::vector<KdBlock> blocks);
  /// A view of `over` for some of its points: `points[t]` is over's point `from[t]` (distinct).
  /// Queries search over's blocks and pass over the points left out, answering for `points` (its
  /// indices) as KdTree(points) does but for the order of equally distant points: a cloud that lost
  /// a few points (outliers, debris) keeps its index instead of building another. `over` (and the
  /// tree it views, if it is a view) must outlive this one. O(over's size). Throws
  /// std::invalid_argument where `from` does not name distinct equal points.
  KdTree(const std::vector<Eigen::Vector3f>& points, const KdTree& over, const std::vector<std::uint32_t>& from);
  ~KdTree();
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;

  /// The k nearest points to `query` (the query itself included when it is in the cloud), nearest
  /// first. Writes up to k indices and squared distances; returns how many. O(log n + k).
  std::size_t knn(const Eigen::Vector3f& query, std::size_t k, std::uint32_t* indices, float* squared_distances) const;

  /// Every point within `radius` mm of `query` as (index, squared distance), nearest first when
  /// `sorted`. Clears `out` first; returns out.size().
  std::size_t radius(const Eigen::Vector3f& query, float radius, std::vector<std::pair<std::uint32_t, float>>& out,
                     bool sorted = true) const;

  /// How many points lie strictly within `radius` mm of `query` (the query itself included when it
  /// is in the cloud), counting no further than `at_most`: the search stops at the `at_most`-th
  /// point found, wherever it is in the ball, so a dense neighbourhood costs about one leaf.
  [[nodiscard]] std::size_t countWithin(const Eigen::Vector3f& query, float radius, std::size_t at_most) const;

  /// Number of indexed points.
  [[nodiscard]] std::size_t size() const noexcept;
  /// The indexed points.
  [[nodiscard]] const std::vector<Eigen::Vector3f>& points() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// KdTree::knn over `blocks` alone, as a KdTree put together from them and more blocks answers it
/// wherever the other blocks hold nothing nearer than the k-th point found (line mode: the blocks
/// built so far of a part still being scanned). O(blocks log blocks + k log n).
std::size_t knn(const std::vector<KdBlock>& blocks, const Eigen::Vector3f& query, std::size_t k, std::uint32_t* indices,
                float* squared_distances);

/// Median distance from a point to its nearest neighbour, over up to `samples` evenly spread
/// points of the tree (mm): plan()'s point spacing. 0 for fewer than 2 points. O(samples log n).
[[nodiscard]] double medianSpacing(const KdTree& tree, std::size_t samples = 2000);

/// The point spacing of a cloud merged from several sensors: `group[i]` is point i's sensor, and
/// each sensor's median distance to its nearest neighbour of the same sensor is its own lattice's
/// spacing; the largest of them is returned (interleaved lattices make the nearest neighbour of
/// any sensor far nearer than any one sensor's pitch, and neighbourhoods sized from that drop
/// what one sensor alone sees). Up to `samples` points a sensor; a point whose 16 nearest are all
/// of other sensors is left out. `group` must have tree.size() entries. O(samples × groups log n).
[[nodiscard]] double medianSpacingWithin(const KdTree& tree, const std::vector<float>& group, std::size_t samples = 2000);

/// The same median from nearest-neighbour distances found another way: `nearest_squared(i)` is the
/// squared distance from point i of n to its nearest other point (+inf where unknown). The same
/// points are sampled; NaN when the median is unknown. O(samples).
template <class NearestSquared>
[[nodiscard]] double medianSpacing(std::size_t n, std::size_t samples, NearestSquared nearest_squared) {
  if (n < 2 || samples == 0) return 0;
  const std::size_t m = std::min(samples, n);
  std::vector<float> d(m);
  for (std::size_t i = 0; i < m; ++i) d[i] = std::sqrt(static_cast<float>(nearest_squared(i * n / m)));
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(m / 2), d.end());
  return std::isfinite(d[m / 2]) ? d[m / 2] : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace spraypath
