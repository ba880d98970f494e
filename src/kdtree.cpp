#include "spraypath/kdtree.hpp"

#include <nanoflann.hpp>
#include <omp.h>

#include <algorithm>
#include <array>
#include <limits>
#include <numeric>

namespace spraypath {

// nanoflann 1.4.3 (Debian 12) builds a tree on one thread, and that build is the largest single
// stage of a plan (README, "Line mode"). So a large cloud is cut into 2^j spatial blocks (split at
// the median of a sample along the widest axis, one std::partition pass each), one nanoflann tree
// per block built in parallel, and a query visits the blocks nearest first, skipping any block
// farther than the current k-th distance or the radius. Results are the same as one tree's.
namespace {
struct Block {
  std::vector<Eigen::Vector3f> pts;
  std::vector<std::uint32_t> ids;  // index in the caller's array of pts[i]
  Eigen::Vector3f lo{0, 0, 0}, hi{0, 0, 0};
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return pts.size(); }
  [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][static_cast<Eigen::Index>(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
  [[nodiscard]] float distance2(const Eigen::Vector3f& q) const {
    return (q - q.cwiseMax(lo).cwiseMin(hi)).squaredNorm();
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Block>, Block, 3, std::uint32_t>;

// A result set that hands the caller's indices to nanoflann's own result sets.
template <class Inner>
struct Mapped {
  Inner& inner;
  const std::uint32_t* ids;
  [[nodiscard]] float worstDist() const { return inner.worstDist(); }
  bool addPoint(float d, std::uint32_t i) { return inner.addPoint(d, ids[i]); }
  [[nodiscard]] bool full() const { return inner.full(); }
};

constexpr std::size_t kMinBlock = 40000;  // smaller clouds stay one tree
constexpr std::size_t kMaxBlocks = 8;
}  // namespace

struct KdTree::Impl {
  const std::vector<Eigen::Vector3f>* source;
  std::vector<Block> blocks;
  std::vector<std::unique_ptr<Tree>> trees;

  explicit Impl(const std::vector<Eigen::Vector3f>& pts) : source(&pts) {
    const std::size_t n = pts.size();
    std::size_t want = 1;
    while (want * 2 <= kMaxBlocks && want * 2 <= static_cast<std::size_t>(std::max(1, omp_get_max_threads())) &&
           n / (want * 2) >= kMinBlock)
      want *= 2;
    // Cut [0, n) of `order` into `want` ranges, halving each range along its widest axis.
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::vector<std::pair<std::size_t, std::size_t>> ranges{{0, n}};
    while (ranges.size() < want) {
      std::vector<std::pair<std::size_t, std::size_t>> next;
      for (const auto& [b, e] : ranges) {
        Eigen::Vector3f lo = pts[order[b]], hi = lo;
        for (std::size_t i = b; i < e; ++i) lo = lo.cwiseMin(pts[order[i]]), hi = hi.cwiseMax(pts[order[i]]);
        int a = 0;
        (hi - lo).maxCoeff(&a);
        std::array<float, 63> sample{};
        for (std::size_t i = 0; i < sample.size(); ++i) sample[i] = pts[order[b + (2 * i + 1) * (e - b) / (2 * sample.size())]][a];
        std::nth_element(sample.begin(), sample.begin() + 31, sample.end());
        const float s = sample[31];
        auto m = static_cast<std::size_t>(
            std::partition(order.begin() + static_cast<std::ptrdiff_t>(b), order.begin() + static_cast<std::ptrdiff_t>(e),
                           [&](std::uint32_t i) { return pts[i][a] < s; }) -
            order.begin());
        if (m == b || m == e) m = b + (e - b) / 2;  // a sample of equal values: any cut is correct
        next.emplace_back(b, m), next.emplace_back(m, e);
      }
      ranges = std::move(next);
    }
    blocks.resize(ranges.size());
    trees.resize(ranges.size());
    const auto count = static_cast<std::ptrdiff_t>(ranges.size());
#pragma omp parallel for schedule(static, 1) if (count > 1)
    for (std::ptrdiff_t r = 0; r < count; ++r) {
      const auto [b, e] = ranges[static_cast<std::size_t>(r)];
      Block& blk = blocks[static_cast<std::size_t>(r)];
      blk.ids.assign(order.begin() + static_cast<std::ptrdiff_t>(b), order.begin() + static_cast<std::ptrdiff_t>(e));
      if (count == 1) std::sort(blk.ids.begin(), blk.ids.end());  // one block: the caller's order
      blk.pts.resize(blk.ids.size());
      for (std::size_t i = 0; i < blk.ids.size(); ++i) blk.pts[i] = pts[blk.ids[i]];
      if (!blk.pts.empty()) {
        blk.lo = blk.hi = blk.pts[0];
        for (const auto& p : blk.pts) blk.lo = blk.lo.cwiseMin(p), blk.hi = blk.hi.cwiseMax(p);
      }
      auto tree = std::make_unique<Tree>(3, blk, nanoflann::KDTreeSingleIndexAdaptorParams(16));
      tree->buildIndex();
      trees[static_cast<std::size_t>(r)] = std::move(tree);
    }
  }

  // The blocks by distance from q, nearest first (at most kMaxBlocks).
  [[nodiscard]] std::size_t byDistance(const Eigen::Vector3f& q, std::array<std::pair<float, std::size_t>, kMaxBlocks>& out) const {
    for (std::size_t i = 0; i < blocks.size(); ++i) out[i] = {blocks[i].distance2(q), i};
    std::sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(blocks.size()));
    return blocks.size();
  }
};

KdTree::KdTree(const std::vector<Eigen::Vector3f>& points) : impl_(std::make_unique<Impl>(points)) {}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

std::size_t KdTree::knn(const Eigen::Vector3f& query, std::size_t k, std::uint32_t* indices,
                        float* squared_distances) const {
  const std::size_t n = impl_->source->size();
  if (k == 0 || n == 0) return 0;
  k = std::min(k, n);
  nanoflann::KNNResultSet<float, std::uint32_t, std::size_t> found(k);
  found.init(indices, squared_distances);
  std::array<std::pair<float, std::size_t>, kMaxBlocks> order{};
  const std::size_t blocks = impl_->byDistance(query, order);
  const nanoflann::SearchParams params;
  for (std::size_t j = 0; j < blocks; ++j) {
    if (found.full() && order[j].first > found.worstDist()) break;
    const std::size_t b = order[j].second;
    if (impl_->blocks[b].pts.empty()) continue;
    Mapped<decltype(found)> to{found, impl_->blocks[b].ids.data()};
    impl_->trees[b]->findNeighbors(to, query.data(), params);
  }
  return found.size();
}

std::size_t KdTree::radius(const Eigen::Vector3f& query, float r, std::vector<std::pair<std::uint32_t, float>>& out,
                           bool sorted) const {
  out.clear();
  if (impl_->source->empty()) return 0;
  const float r2 = r * r;
  nanoflann::RadiusResultSet<float, std::uint32_t> found(r2, out);
  std::array<std::pair<float, std::size_t>, kMaxBlocks> order{};
  const std::size_t blocks = impl_->byDistance(query, order);
  const nanoflann::SearchParams params;
  for (std::size_t j = 0; j < blocks && order[j].first <= r2; ++j) {
    const std::size_t b = order[j].second;
    if (impl_->blocks[b].pts.empty()) continue;
    Mapped<decltype(found)> to{found, impl_->blocks[b].ids.data()};
    impl_->trees[b]->findNeighbors(to, query.data(), params);
  }
  if (sorted)
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second != b.second ? a.second < b.second : a.first < b.first; });
  return out.size();
}

std::size_t KdTree::size() const noexcept { return impl_->source->size(); }
const std::vector<Eigen::Vector3f>& KdTree::points() const noexcept { return *impl_->source; }

}  // namespace spraypath
