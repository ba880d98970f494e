#include "spraypath/scan_neighbours.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"

namespace spraypath {

void ScanNeighbourOptions::validate() const {
  auto usage = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(radius_spacings > 0) || !std::isfinite(radius_spacings))
    usage(fmt::format("neighbours while scanning: radius must be > 0 point spacings, got {}", radius_spacings));
  if (min_neighbors < 1 || min_neighbors > 64)
    usage(fmt::format("neighbours while scanning: neighbours must be in [1, 64], got {}", min_neighbors));
  if (!(piece_spacings > 0) || !std::isfinite(piece_spacings))
    usage(fmt::format("neighbours while scanning: piece distance must be > 0 point spacings, got {}", piece_spacings));
  if (!(band > 1) || !std::isfinite(band)) usage(fmt::format("neighbours while scanning: band must be > 1, got {}", band));
  if (estimate_points < 2) usage("neighbours while scanning: the estimate needs at least 2 points");
}

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
// Row and belt bounds are compared with this much to spare (mm): a little more work, never a
// neighbour missed to rounding.
constexpr double kSlack = 1e-3;

// The squared distance as nanoflann sums it (x, y, z in turn): what radiusInliers and
// medianSpacing compare, to the last bit.
float treeDistance2(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  float r = 0;
  for (int d = 0; d < 3; ++d) {
    const float diff = a[d] - b[d];
    r += diff * diff;
  }
  return r;
}
// ... and as euclideanClusters compares it (Eigen's squaredNorm).
float gridDistance2(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return (a - b).squaredNorm(); }
}  // namespace

ScanNeighbours::ScanNeighbours(const ScanNeighbourOptions& options) : o_(options) { o_.validate(); }

std::size_t ScanNeighbours::pendingPoints() const noexcept {
  std::size_t n = 0;
  for (std::size_t r = done2_; r < rows_.size(); ++r) n += rows_[r].idx.size();
  return n;
}

void ScanNeighbours::abandon(std::string why) {
  if (abandoned_.empty()) abandoned_ = why.empty() ? "abandoned" : std::move(why);
  rows_ = {}, row_of_ = {}, nearest2_ = {}, kth2_ = {}, kind_ = {}, paired_ = {}, parent_ = {}, candidates_ = {}, waiting_ = {};
}

bool ScanNeighbours::takes(float y_lo) const noexcept {
  return !abandoned_.empty() || finished_ || static_cast<double>(y_lo) > done1_y_ + reach_ + kSlack;
}

void ScanNeighbours::addRow(const std::vector<Eigen::Vector3f>& points, std::size_t begin, std::size_t end, double belt_mm) {
  if (!abandoned_.empty() || begin == end) return;
  if (finished_) return abandon("a row came after the end");
  if (begin != row_of_.size() || end > points.size() || end < begin || points.size() != end)
    return abandon(fmt::format("rows out of step with the cloud: points [{}, {}) of {} after {}", begin, end, points.size(),
                               row_of_.size()));
  if (end > std::numeric_limits<std::uint32_t>::max()) return abandon("more than 2^32 points");
  if (!rows_.empty() && belt_mm < rows_.back().belt) return abandon("the belt went back");
  Row row;
  row.belt = belt_mm;
  row.idx.resize(end - begin);
  for (std::size_t i = begin; i < end; ++i) row.idx[i - begin] = static_cast<std::uint32_t>(i);
  std::sort(row.idx.begin(), row.idx.end(), [&](std::uint32_t a, std::uint32_t b) {
    return points[a].x() != points[b].x() ? points[a].x() < points[b].x() : a < b;
  });
  row.xs.resize(row.idx.size());
  row.y_lo = row.y_hi = points[begin].y();
  for (std::size_t t = 0; t < row.idx.size(); ++t) {
    const Eigen::Vector3f& p = points[row.idx[t]];
    row.xs[t] = p.x();
    row.y_lo = std::min(row.y_lo, p.y()), row.y_hi = std::max(row.y_hi, p.y());
  }
  if (!std::isfinite(row.y_lo) || !std::isfinite(row.y_hi)) return abandon("a point that is not finite");
  if (static_cast<double>(row.y_lo) <= done1_y_ + reach_ + kSlack)
    return abandon(fmt::format("a profile at belt {:.3f} mm reaches back to points already done", belt_mm));
  const double lo = row.y_lo - belt_mm, hi = row.y_hi - belt_mm;
  if (rows_.empty())
    off_lo_ = lo, off_hi_ = hi;
  else
    off_lo_ = std::min(off_lo_, lo), off_hi_ = std::max(off_hi_, hi);
  const auto r = static_cast<std::uint32_t>(rows_.size());
  rows_.push_back(std::move(row));
  row_of_.resize(end, r);
  nearest2_.resize(end, kInf);
  kth2_.resize(end, kInf);
  kind_.resize(end, undecided);
  paired_.resize(end, 0);
  parent_.resize(end);
  for (std::size_t i = begin; i < end; ++i) parent_[i] = static_cast<std::uint32_t>(i);
  if (s0_ == 0 && end >= o_.estimate_points) estimate(points);
  if (abandoned_.empty() && s0_ > 0) advance(points, false);
}

void ScanNeighbours::finish(const std::vector<Eigen::Vector3f>& points) {
  if (finished_) return;
  finished_ = true;
  finished_on_ = points.data();
  if (!abandoned_.empty()) return;
  if (points.size() != row_of_.size())
    return abandon(fmt::format("the cloud has {} points, the rows {}", points.size(), row_of_.size()));
  if (row_of_.size() < 2) return abandon("fewer than 2 points");
  if (s0_ == 0) estimate(points);
  if (abandoned_.empty()) advance(points, true);
}

void ScanNeighbours::estimate(const std::vector<Eigen::Vector3f>& points) {
  const KdTree tree(points);
  s0_ = spraypath::medianSpacing(tree);
  if (!(s0_ > 0) || !std::isfinite(s0_)) {
    s0_ = 0;
    return abandon("the first points repeat each other: no spacing to estimate");
  }
  const double b = o_.band;
  iso_lo_ = static_cast<float>(o_.radius_spacings * s0_ / b);
  iso_hi_ = static_cast<float>(o_.radius_spacings * s0_ * b);
  const double p_lo = o_.piece_spacings * s0_ / b, p_hi = o_.piece_spacings * s0_ * b;
  piece_lo2_ = static_cast<float>(p_lo * p_lo);
  piece_hi2_ = static_cast<float>(p_hi * p_hi);
  reach_ = std::max(iso_hi_, std::sqrt(piece_hi2_));
}

void ScanNeighbours::nearest(const std::vector<Eigen::Vector3f>& points, std::uint32_t i) {
  const std::size_t k = static_cast<std::size_t>(o_.min_neighbors);
  std::array<float, 64> best;  // its k nearest others so far, squared, ascending
  std::fill_n(best.begin(), k, kInf);
  const Eigen::Vector3f& p = points[i];
  float bound = iso_hi_ * iso_hi_;  // only others closer than the band's largest radius matter
  auto offer = [&](std::uint32_t j) {
    const float d2 = treeDistance2(p, points[j]);
    if (d2 >= bound || j == i) return;
    std::size_t at = k - 1;
    while (at > 0 && best[at - 1] > d2) best[at] = best[at - 1], --at;
    best[at] = d2;
    if (best[k - 1] < bound) bound = best[k - 1];
  };
  auto scan = [&](const Row& r) {
    const double dy = std::max({0.0, static_cast<double>(r.y_lo) - p.y(), static_cast<double>(p.y()) - r.y_hi});
    if (dy - kSlack > std::sqrt(static_cast<double>(bound))) return;
    const std::size_t mid = cursor(r, p.x());
    for (std::size_t t = mid; t < r.xs.size(); ++t) {
      const float dx = r.xs[t] - p.x();
      if (dx * dx >= bound) break;  // the whole distance is at least this
      offer(r.idx[t]);
    }
    for (std::size_t t = mid; t-- > 0;) {
      const float dx = p.x() - r.xs[t];
      if (dx * dx >= bound) break;
      offer(r.idx[t]);
    }
  };
  // Its own row first, then the others nearest first along the belt, while a row's points can
  // still be closer than the bound (which shrinks as the k nearest fill).
  const std::size_t own = row_of_[i];
  const double belt = rows_[own].belt, spread = off_hi_ - off_lo_;
  scan(rows_[own]);
  std::size_t up = own + 1, down = own;  // next rows above and (down - 1) below
  for (;;) {
    const double limit = std::sqrt(static_cast<double>(bound)) + spread + kSlack;
    const bool can_up = up < rows_.size() && rows_[up].belt - belt <= limit;
    const bool can_down = down > 0 && belt - rows_[down - 1].belt <= limit;
    if (!can_up && !can_down) break;
    if (can_up && (!can_down || rows_[up].belt - belt <= belt - rows_[down - 1].belt))
      scan(rows_[up++]);
    else
      scan(rows_[--down]);
  }
  const float kth = best[k - 1];
  nearest2_[i] = best[0], kth2_[i] = kth;
  kind_[i] = kth < iso_lo_ * iso_lo_ ? kept_always : kth >= iso_hi_ * iso_hi_ ? isolated_always : undecided;
}

void ScanNeighbours::startCursors() { cursors_.assign(rows_.size() - cursors_first_, kUnset); }

std::size_t ScanNeighbours::cursor(const Row& r, float x) {
  std::size_t& c = cursors_[static_cast<std::size_t>(&r - rows_.data()) - cursors_first_];
  if (c == kUnset) return c = static_cast<std::size_t>(std::lower_bound(r.xs.begin(), r.xs.end(), x) - r.xs.begin());
  while (c < r.xs.size() && r.xs[c] < x) ++c;
  return c;
}

std::uint32_t ScanNeighbours::find(std::uint32_t x) {
  while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
  return x;
}

void ScanNeighbours::pairsOf(const std::vector<Eigen::Vector3f>& points, std::uint32_t i) {
  paired_[i] = 1;
  if (kind_[i] == isolated_always) return;  // no pair of it counts at any spacing in the band
  const Eigen::Vector3f& p = points[i];
  const float reach = std::sqrt(piece_hi2_) * (1 + 1e-6f);
  std::uint32_t root = kind_[i] == kept_always ? find(i) : i;
  // Rows are paired in order: those before its own are done, so its pairs lie in its row and after.
  const double last_belt = p.y() + reach - off_lo_ + kSlack;
  for (std::size_t q = row_of_[i]; q < rows_.size() && rows_[q].belt <= last_belt; ++q) {
    const Row& r = rows_[q];
    if (static_cast<double>(r.y_lo) - kSlack > p.y() + reach || static_cast<double>(r.y_hi) + kSlack < p.y() - reach) continue;
    std::size_t t = cursor(r, p.x() - reach);
    for (; t < r.xs.size() && r.xs[t] <= p.x() + reach; ++t) {
      const std::uint32_t j = r.idx[t];
      if (paired_[j] || kind_[j] == isolated_always) continue;  // each pair once: from the first of its points done
      const float d2 = gridDistance2(p, points[j]);
      if (d2 >= piece_hi2_) continue;
      if (kind_[i] == kept_always && kind_[j] == kept_always) {
        const std::uint32_t rj = find(j);
        if (rj == root) continue;  // one piece already: the pair adds nothing at any spacing
        if (d2 < piece_lo2_) {     // joined at every spacing in the band
          parent_[std::max(root, rj)] = std::min(root, rj);
          root = std::min(root, rj);
          continue;
        }
        waiting_.push_back({i, j, d2});  // most turn out to lie in one piece once the pairs round them are done
        continue;
      }
      candidates_.push_back({i, j, d2});
    }
  }
}

void ScanNeighbours::advance(const std::vector<Eigen::Vector3f>& points, bool all) {
  // The lowest y a later row can bring, as far as the rows so far show (addRow checks it holds).
  const double frontier = rows_.back().belt + off_lo_;
  while (done1_ < rows_.size() && (all || rows_[done1_].y_hi + static_cast<double>(reach_) + kSlack < frontier)) {
    cursors_first_ = 0;  // a row's points go by x: where each search starts in a row only moves on
    startCursors();
    for (const std::uint32_t i : rows_[done1_].idx) nearest(points, i);
    done1_y_ = std::max(done1_y_, static_cast<double>(rows_[done1_].y_hi));
    ++done1_;
  }
  // Pairs need both points' nearest others done: every point within reach of the row.
  double open_lo = frontier;
  for (std::size_t r = done1_; r < rows_.size(); ++r) open_lo = std::min(open_lo, static_cast<double>(rows_[r].y_lo));
  while (done2_ < done1_ && (all || rows_[done2_].y_hi + static_cast<double>(reach_) + kSlack < open_lo)) {
    cursors_first_ = done2_;
    startCursors();
    for (const std::uint32_t i : rows_[done2_].idx) pairsOf(points, i);
    ++done2_;
  }
  // Rows no search visits again (nearest others look back at most the largest radius and the
  // offsets' spread; pairs only look forward) keep only their place.
  const double behind = (done1_ < rows_.size() ? rows_[done1_].belt : rows_.back().belt) - reach_ - (off_hi_ - off_lo_) - 1;
  for (; freed_ < done2_ && rows_[freed_].belt < behind; ++freed_) rows_[freed_].idx = {}, rows_[freed_].xs = {};
  // Pairs in the band wait until every pair round their first point is done: then those in one
  // piece already are dropped, the others kept.
  const double ready = (all || done2_ == rows_.size() ? 1e300 : static_cast<double>(rows_[done2_].y_lo)) - reach_ - kSlack;
  for (; waiting_from_ < waiting_.size() && points[waiting_[waiting_from_].a].y() < ready; ++waiting_from_) {
    const Pair& w = waiting_[waiting_from_];
    if (find(w.a) != find(w.b)) candidates_.push_back(w);
  }
  if (waiting_from_ == waiting_.size() || waiting_from_ > 65536)
    waiting_.erase(waiting_.begin(), waiting_.begin() + static_cast<std::ptrdiff_t>(waiting_from_)), waiting_from_ = 0;
  if (all) {  // the rows' order is no longer needed: keep only what the answers read
    for (std::uint32_t i = 0; i < parent_.size(); ++i) parent_[i] = find(i);  // one step to each root
    rows_ = {};
    paired_ = {};
    kind_ = {};
  }
}

std::optional<double> ScanNeighbours::medianSpacing(std::size_t samples) const {
  if (!usable()) return std::nullopt;
  const double s = spraypath::medianSpacing(row_of_.size(), samples, [&](std::size_t i) { return nearest2_[i]; });
  if (!std::isfinite(s)) return std::nullopt;
  return s;
}

std::optional<std::vector<bool>> ScanNeighbours::inliers(double radius_mm, int min_neighbors) const {
  if (!usable() || min_neighbors != o_.min_neighbors) return std::nullopt;
  const auto r = static_cast<float>(radius_mm);
  if (!(r >= iso_lo_ && r <= iso_hi_)) return std::nullopt;
  const std::size_t n = row_of_.size();
  std::vector<bool> keep(n);
  const float r2 = r * r;
  for (std::size_t i = 0; i < n; ++i) keep[i] = kth2_[i] < r2;
  return keep;
}

std::optional<ClusterResult> ScanNeighbours::pieces(double radius_mm, double distance_mm) const {
  const auto d2 = static_cast<float>(distance_mm * distance_mm);
  if (!(d2 >= piece_lo2_ && d2 <= piece_hi2_)) return std::nullopt;
  const std::optional<std::vector<bool>> keep = inliers(radius_mm, o_.min_neighbors);
  if (!keep) return std::nullopt;
  std::vector<std::uint32_t> parent = parent_;
  auto find = [&parent](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Pair& c : candidates_)
    if (c.d2 < d2 && (*keep)[c.a] && (*keep)[c.b]) {
      const std::uint32_t a = find(c.a), b = find(c.b);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<std::uint32_t> label;
  label.reserve(parent.size());
  for (std::uint32_t i = 0; i < parent.size(); ++i)
    if ((*keep)[i]) label.push_back(find(i));
  return clustersOfLabels(label, parent.size(), 1);
}

}  // namespace spraypath
