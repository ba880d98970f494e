#include "spraypath/kdtree.hpp"

#include <nanoflann.hpp>

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace spraypath {

// nanoflann 1.4.3 (Debian 12) builds a tree on one thread, and that build was the largest single
// stage of a plan (README, "Line mode"). So the index is a set of blocks, each its own nanoflann
// tree over a copy of its points (a cloud small enough for one tree is indexed in place): a large
// cloud is cut into 2^j spatial blocks (split at the median of a sample along the widest axis, one
// std::partition pass each; j set by the cloud's size alone, so one cloud gets the same tree on any
// number of threads) built in parallel, and line mode hands in blocks it built while the part was
// scanned. A query visits the blocks nearest first and skips any block farther than the current
// k-th distance or the radius: the answers are one tree's.
namespace {
struct Points {
  std::vector<Eigen::Vector3f> own;                    // a copy of the block's points, or
  const std::vector<Eigen::Vector3f>* view = nullptr;  // the caller's whole cloud, indexed in place
  [[nodiscard]] const std::vector<Eigen::Vector3f>& pts() const { return view ? *view : own; }
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return pts().size(); }
  [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts()[i][static_cast<Eigen::Index>(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Points>, Points, 3, std::uint32_t>;

// A result set that hands the caller's indices to nanoflann's own result sets.
template <class Inner>
struct Mapped {
  Inner& inner;
  const std::uint32_t* ids;  // nullptr: index = offset + local
  std::uint32_t offset;
  [[nodiscard]] float worstDist() const { return inner.worstDist(); }
  bool addPoint(float d, std::uint32_t i) { return inner.addPoint(d, ids ? ids[i] : offset + i); }
  [[nodiscard]] bool full() const { return inner.full(); }
};

// A result set that takes a view's points only, under the view's indices (KdTree over another's
// blocks): a point the view leaves out is passed over, and the search goes on.
constexpr std::uint32_t kNotHere = ~std::uint32_t{0};
template <class Inner>
struct Remapped {
  Inner& inner;
  const std::uint32_t* to_here;  // nullptr: the indices as they are
  [[nodiscard]] float worstDist() const { return inner.worstDist(); }
  bool addPoint(float d, std::uint32_t i) {
    if (!to_here) return inner.addPoint(d, i);
    const std::uint32_t j = to_here[i];
    return j == kNotHere || inner.addPoint(d, j);
  }
  [[nodiscard]] bool full() const { return inner.full(); }
};

// Counts points strictly inside a ball and stops the search at `need` of them.
struct CountInside {
  float r2;
  std::size_t need, got = 0;
  [[nodiscard]] float worstDist() const { return r2; }
  bool addPoint(float d2, std::uint32_t) {
    got += d2 < r2;
    return got < need;
  }
  [[nodiscard]] bool full() const { return got >= need; }
};

constexpr std::size_t kMinBlock = 40000;  // smaller clouds stay one tree
constexpr std::size_t kMaxSplit = 2;      // at most this many spatial blocks (more cost each query a block on 2 cores)
}  // namespace

struct KdBlock::Impl {
  Points data;                     // the tree's adaptor: must not move while `tree` lives (Impl is heap-held)
  std::vector<std::uint32_t> ids;  // the caller's index of data.pts()[i]; empty: begin + i
  std::size_t begin = 0, end = 0;  // contiguous blocks: the range
  Eigen::Vector3f lo{0, 0, 0}, hi{0, 0, 0};
  std::unique_ptr<Tree> tree;

  void build() {
    const auto& pts = data.pts();
    if (!pts.empty()) {
      lo = hi = pts[0];
      for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
    tree = std::make_unique<Tree>(3, data, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree->buildIndex();
  }
  [[nodiscard]] float distance2(const Eigen::Vector3f& q) const { return (q - q.cwiseMax(lo).cwiseMin(hi)).squaredNorm(); }
  template <class Result>
  void search(Result& found, const Eigen::Vector3f& q) const {
    if (data.pts().empty()) return;
    Mapped<Result> to{found, ids.empty() ? nullptr : ids.data(), static_cast<std::uint32_t>(begin)};
    tree->findNeighbors(to, q.data(), nanoflann::SearchParams());
  }
};

KdBlock::KdBlock(const std::vector<Eigen::Vector3f>& points, std::size_t begin, std::size_t end)
    : impl_(std::make_unique<Impl>()) {
  end = std::min(end, points.size());
  begin = std::min(begin, end);
  impl_->begin = begin, impl_->end = end;
  impl_->data.own.assign(points.begin() + static_cast<std::ptrdiff_t>(begin), points.begin() + static_cast<std::ptrdiff_t>(end));
  impl_->build();
}
KdBlock::KdBlock(std::unique_ptr<Impl> impl) noexcept : impl_(std::move(impl)) {}
KdBlock::~KdBlock() = default;
KdBlock::KdBlock(KdBlock&&) noexcept = default;
KdBlock& KdBlock::operator=(KdBlock&&) noexcept = default;
std::size_t KdBlock::begin() const noexcept { return impl_->begin; }
std::size_t KdBlock::end() const noexcept { return impl_->end; }
void KdBlock::shift(std::size_t offset) noexcept { impl_->begin += offset, impl_->end += offset; }

struct KdTree::Impl {
  const std::vector<Eigen::Vector3f>* source;
  std::vector<KdBlock> blocks;
  // A view: the blocks of `base` (a tree that is no view), its indices mapped to this tree's.
  const Impl* base = nullptr;
  std::vector<std::uint32_t> to_here;  // base index → index here, kNotHere for a point not here
  [[nodiscard]] const std::vector<KdBlock>& searched() const { return base ? base->blocks : blocks; }
  [[nodiscard]] const std::uint32_t* map() const { return base ? to_here.data() : nullptr; }

  Impl(const std::vector<Eigen::Vector3f>& pts, const Impl& over, const std::vector<std::uint32_t>& from)
      : source(&pts), base(over.base ? over.base : &over) {
    if (from.size() != pts.size()) throw std::invalid_argument("KdTree: a view needs one index for each of its points");
    std::vector<std::uint32_t> over_here(over.source->size(), kNotHere);  // over's index → index here
    for (std::size_t t = 0; t < from.size(); ++t) {
      if (from[t] >= over_here.size() || over_here[from[t]] != kNotHere ||
          std::memcmp(pts[t].data(), (*over.source)[from[t]].data(), sizeof(float) * 3) != 0)
        throw std::invalid_argument("KdTree: a view's points must be distinct points of the tree it views");
      over_here[from[t]] = static_cast<std::uint32_t>(t);
    }
    if (!over.base) {
      to_here = std::move(over_here);
    } else {  // a view of a view: from the base through over
      to_here.assign(over.to_here.size(), kNotHere);
      for (std::size_t b = 0; b < to_here.size(); ++b)
        if (over.to_here[b] != kNotHere) to_here[b] = over_here[over.to_here[b]];
    }
  }

  // Spatial blocks over the whole cloud, built in parallel.
  explicit Impl(const std::vector<Eigen::Vector3f>& pts) : source(&pts) {
    const std::size_t n = pts.size();
    std::size_t want = 1;
    while (want * 2 <= kMaxSplit && n / (want * 2) >= kMinBlock) want *= 2;  // not the thread count: the same tree everywhere
    if (want == 1) {                                                         // one tree over the caller's points, no copy
      auto blk = std::make_unique<KdBlock::Impl>();
      blk->data.view = &pts;
      blk->end = n;
      blk->build();
      blocks.push_back(KdBlock(std::move(blk)));
      return;
    }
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
        for (std::size_t i = 0; i < sample.size(); ++i)
          sample[i] = pts[order[b + (2 * i + 1) * (e - b) / (2 * sample.size())]][a];
        std::nth_element(sample.begin(), sample.begin() + 31, sample.end());
        const float s = sample[31];
        auto m = static_cast<std::size_t>(std::partition(order.begin() + static_cast<std::ptrdiff_t>(b),
                                                         order.begin() + static_cast<std::ptrdiff_t>(e),
                                                         [&](std::uint32_t i) { return pts[i][a] < s; }) -
                                          order.begin());
        if (m == b || m == e) m = b + (e - b) / 2;  // a sample of equal values: any cut is correct
        next.emplace_back(b, m), next.emplace_back(m, e);
      }
      ranges = std::move(next);
    }
    std::vector<std::unique_ptr<KdBlock::Impl>> built(ranges.size());
    const auto count = static_cast<std::ptrdiff_t>(ranges.size());
#pragma omp parallel for schedule(static, 1)
    for (std::ptrdiff_t r = 0; r < count; ++r) {
      const auto [b, e] = ranges[static_cast<std::size_t>(r)];
      auto blk = std::make_unique<KdBlock::Impl>();
      blk->ids.assign(order.begin() + static_cast<std::ptrdiff_t>(b), order.begin() + static_cast<std::ptrdiff_t>(e));
      blk->data.own.resize(blk->ids.size());
      for (std::size_t i = 0; i < blk->ids.size(); ++i) blk->data.own[i] = pts[blk->ids[i]];
      blk->build();
      built[static_cast<std::size_t>(r)] = std::move(blk);
    }
    for (auto& b : built) blocks.push_back(KdBlock(std::move(b)));
  }

  // Given blocks, and blocks for the ranges they leave uncovered.
  Impl(const std::vector<Eigen::Vector3f>& pts, std::vector<KdBlock> given) : source(&pts), blocks(std::move(given)) {
    std::sort(blocks.begin(), blocks.end(), [](const KdBlock& a, const KdBlock& b) { return a.begin() < b.begin(); });
    std::vector<std::pair<std::size_t, std::size_t>> gaps;
    std::size_t at = 0;
    for (const auto& b : blocks) {
      if (b.begin() < at || b.end() > pts.size()) throw std::invalid_argument("KdTree: blocks overlap or lie outside the cloud");
      if (b.begin() > at) gaps.emplace_back(at, b.begin());
      at = b.end();
    }
    if (at < pts.size()) gaps.emplace_back(at, pts.size());
    for (const auto& [b, e] : gaps) blocks.emplace_back(pts, b, e);
  }
};

KdTree::KdTree(const std::vector<Eigen::Vector3f>& points) : impl_(std::make_unique<Impl>(points)) {}
KdTree::KdTree(const std::vector<Eigen::Vector3f>& points, std::vector<KdBlock> blocks)
    : impl_(std::make_unique<Impl>(points, std::move(blocks))) {}
KdTree::KdTree(const std::vector<Eigen::Vector3f>& points, const KdTree& over, const std::vector<std::uint32_t>& from)
    : impl_(std::make_unique<Impl>(points, *over.impl_, from)) {}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

namespace {
// The k nearest over `blocks` (nearest block first, each searched while it may hold a point nearer
// than the k-th so far), indices through `to_here` when given; k no more than the points there.
// `impl` opens a block (a friend's lambda: the blocks' insides are private).
template <class Impl>
std::size_t knnOver(const std::vector<KdBlock>& blocks, Impl impl, const Eigen::Vector3f& query, std::size_t k,
                    std::uint32_t* indices, float* squared_distances, const std::uint32_t* to_here) {
  if (k == 0) return 0;
  nanoflann::KNNResultSet<float, std::uint32_t, std::size_t> inner(k);
  inner.init(indices, squared_distances);
  Remapped<decltype(inner)> found{inner, to_here};
  if (blocks.size() == 1) {
    impl(blocks[0]).search(found, query);
    return inner.size();
  }
  std::vector<std::pair<float, std::size_t>> order(blocks.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) order[i] = {impl(blocks[i]).distance2(query), i};
  std::sort(order.begin(), order.end());
  for (const auto& [d2, b] : order) {
    if (inner.full() && d2 > inner.worstDist()) break;
    impl(blocks[b]).search(found, query);
  }
  return inner.size();
}
}  // namespace

std::size_t KdTree::knn(const Eigen::Vector3f& query, std::size_t k, std::uint32_t* indices, float* squared_distances) const {
  return knnOver(
      impl_->searched(), [](const KdBlock& b) -> const KdBlock::Impl& { return *b.impl_; }, query,
      std::min(k, impl_->source->size()), indices, squared_distances, impl_->map());
}

std::size_t knn(const std::vector<KdBlock>& blocks, const Eigen::Vector3f& query, std::size_t k, std::uint32_t* indices,
                float* squared_distances) {
  std::size_t n = 0;
  for (const auto& b : blocks) n += b.impl_->data.pts().size();
  return knnOver(
      blocks, [](const KdBlock& b) -> const KdBlock::Impl& { return *b.impl_; }, query, std::min(k, n), indices,
      squared_distances, nullptr);
}

std::size_t KdTree::radius(const Eigen::Vector3f& query, float r, std::vector<std::pair<std::uint32_t, float>>& out,
                           bool sorted) const {
  out.clear();
  if (impl_->source->empty()) return 0;
  const float r2 = r * r;
  nanoflann::RadiusResultSet<float, std::uint32_t> inner(r2, out);
  Remapped<decltype(inner)> found{inner, impl_->map()};
  for (const auto& b : impl_->searched())
    if (b.impl_->distance2(query) <= r2) b.impl_->search(found, query);
  if (sorted)
    std::sort(out.begin(), out.end(),
              [](const auto& a, const auto& b) { return a.second != b.second ? a.second < b.second : a.first < b.first; });
  return out.size();
}

std::size_t KdTree::countWithin(const Eigen::Vector3f& query, float r, std::size_t at_most) const {
  if (at_most == 0 || impl_->source->empty()) return 0;
  CountInside inner{r * r, at_most};
  Remapped<CountInside> found{inner, impl_->map()};
  for (const auto& b : impl_->searched())
    if (!inner.full() && b.impl_->distance2(query) < inner.r2) b.impl_->search(found, query);
  return inner.got;
}

double medianSpacing(const KdTree& tree, std::size_t samples) {
  return medianSpacing(tree.size(), samples, [&tree](std::size_t at) {
    std::uint32_t idx[2];
    float dd[2] = {0, 0};
    tree.knn(tree.points()[at], 2, idx, dd);
    return dd[1];
  });
}

double medianSpacingWithin(const KdTree& tree, const std::vector<float>& group, std::size_t samples) {
  const std::size_t n = tree.size();
  if (group.size() != n) throw std::invalid_argument("medianSpacingWithin: one group a point");
  std::vector<float> ids(group.begin(), group.end());
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  double spacing = 0;
  constexpr std::size_t k = 16;
  for (const float id : ids) {
    std::vector<std::uint32_t> members;
    for (std::uint32_t i = 0; i < n; ++i)
      if (group[i] == id) members.push_back(i);
    const double s = medianSpacing(members.size(), samples, [&](std::size_t at) {
      const std::uint32_t i = members[at];
      std::uint32_t idx[k];
      float dd[k];
      const std::size_t got = tree.knn(tree.points()[i], k, idx, dd);
      for (std::size_t j = 0; j < got; ++j)
        if (idx[j] != i && group[idx[j]] == id) return static_cast<double>(dd[j]);
      return std::numeric_limits<double>::infinity();
    });
    if (std::isfinite(s)) spacing = std::max(spacing, s);
  }
  return spacing;
}

std::size_t KdTree::size() const noexcept { return impl_->source->size(); }
const std::vector<Eigen::Vector3f>& KdTree::points() const noexcept { return *impl_->source; }

}  // namespace spraypath
