#include "spraypath/boundary.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <array>
#include <limits>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/normals.hpp"

namespace spraypath {

void BoundaryOptions::validate() const {
  if (k < 4 || k > 256) throw Error(ErrorKind::usage, fmt::format("boundary k must be in [4, 256], got {}", k));
  if (!(angle_threshold_deg > 0 && angle_threshold_deg < 360))
    throw Error(ErrorKind::usage,
                fmt::format("boundary angle threshold must be in (0, 360) degrees, got {}", angle_threshold_deg));
  if (!(radius_mm >= 0) || !std::isfinite(radius_mm))
    throw Error(ErrorKind::usage, fmt::format("boundary radius must be >= 0 mm, got {}", radius_mm));
  if (!(inlier_sigmas >= 0 && inlier_sigmas <= 20))
    throw Error(ErrorKind::usage, fmt::format("boundary inlier sigmas must be in [0, 20], got {}", inlier_sigmas));
  if (!(consensus >= 0 && consensus <= 4))
    throw Error(ErrorKind::usage, fmt::format("boundary consensus ratio must be in [0, 4], got {}", consensus));
}

namespace {

// Marks 2 (occupied) every empty cell of a W × H grid whose eight neighbours are all occupied (1).
void fillMissingSamples(std::vector<std::uint8_t>& occupied, std::int64_t W, std::int64_t H) {
  auto at = [&](std::int64_t x, std::int64_t y) { return occupied[static_cast<std::size_t>(y * W + x)]; };
  for (std::int64_t y = 1; y + 1 < H; ++y)
    for (std::int64_t x = 1; x + 1 < W; ++x) {
      if (at(x, y) != 0) continue;
      bool lone = true;
      for (std::int64_t dy = -1; dy <= 1 && lone; ++dy)
        for (std::int64_t dx = -1; dx <= 1 && lone; ++dx) lone = (dx == 0 && dy == 0) || at(x + dx, y + dy) == 1;
      if (lone) occupied[static_cast<std::size_t>(y * W + x)] = 2;
    }
}

// Points whose 2-D cell (in the plane ⟂ up, cell = 1.5 spacings) has an empty cell within two
// cells: every boundary point is among them, while interior points of a dense scan are not. An
// empty cell whose eight neighbours all hold points is one missing sample (a pixel an outlier took,
// a point dropped as isolated): no gap of eq. 12 opens there, so it counts as occupied (in line
// mode the cells round the outliers a plan dropped had made a third of its candidates).
// A dense occupancy grid over the projected bounding box (at most 64 M cells; beyond that every
// point is a candidate).
std::vector<std::uint32_t> candidates(const PointCloud& cloud, const Eigen::Vector3d& up, double spacing) {
  const Eigen::Vector3f a = up.unitOrthogonal().cast<float>(), b = up.cross(up.unitOrthogonal()).cast<float>();
  const double cell = std::max(spacing, 1e-6) * 1.5;
  const std::size_t n = cloud.size();
  std::vector<std::uint32_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = static_cast<std::uint32_t>(i);
  if (n == 0) return all;
  float lo0 = 3e38f, lo1 = 3e38f, hi0 = -3e38f, hi1 = -3e38f;
  for (const auto& p : cloud.points) {
    const float u = p.dot(a), v = p.dot(b);
    lo0 = std::min(lo0, u), hi0 = std::max(hi0, u), lo1 = std::min(lo1, v), hi1 = std::max(hi1, v);
  }
  const double wx = (hi0 - lo0) / cell + 5, wy = (hi1 - lo1) / cell + 5;
  if (wx * wy > 64e6) return all;
  const auto W = static_cast<std::int64_t>(wx), H = static_cast<std::int64_t>(wy);
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(W * H), 0);
  std::vector<std::uint32_t> at(n);  // each point's cell
  for (std::size_t i = 0; i < n; ++i) {
    const auto x = static_cast<std::int64_t>((cloud.points[i].dot(a) - lo0) / cell) + 2;
    const auto y = static_cast<std::int64_t>((cloud.points[i].dot(b) - lo1) / cell) + 2;
    at[i] = static_cast<std::uint32_t>(y * W + x);
    occupied[at[i]] = 1;
  }
  fillMissingSamples(occupied, W, H);
  std::vector<std::uint8_t> near_empty(occupied.size(), 0);
#pragma omp parallel for schedule(dynamic, 16)
  for (std::int64_t y = 2; y < H - 2; ++y)
    for (std::int64_t x = 2; x < W - 2; ++x) {
      if (!occupied[static_cast<std::size_t>(y * W + x)]) continue;
      bool empty = false;
      for (std::int64_t dy = -2; dy <= 2 && !empty; ++dy)
        for (std::int64_t dx = -2; dx <= 2 && !empty; ++dx) empty = !occupied[static_cast<std::size_t>((y + dy) * W + x + dx)];
      near_empty[static_cast<std::size_t>(y * W + x)] = empty;
    }
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < n; ++i)
    if (near_empty[at[i]]) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

// The verdict of eq. 11–13 on the point p of `pts` from its neighbours idx[0..got) (nearest
// first; p among them), with the robust fit's floor anywhere in [floor_lo, floor_hi]: unknown where
// the fit's path depends on where (fitLocalPlaneRobust's `stable`).
BoundaryVerdict verdictOf(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& p, std::uint32_t* idx, std::size_t got,
                          double floor_lo, double floor_hi, double threshold, const BoundaryOptions& o, std::vector<double>& ang,
                          const std::vector<Eigen::Vector3d>& across = {}) {
  if (got < 4) return BoundaryVerdict::edge;  // isolated: nothing around it
  bool stable = true;
  const Eigen::Vector3d n = fitLocalPlaneRobust(pts, idx, got, o.inlier_sigmas, floor_lo, floor_hi, o.consensus, stable).normal;
  if (!stable) return BoundaryVerdict::unknown;
  if (std::none_of(idx, idx + got, [&](std::uint32_t j) { return (pts[j] - p).squaredNorm() < 1e-12f; }))
    return BoundaryVerdict::interior;                            // the point lies off its neighbours' surface: no part of the rim
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);  // eq. 11's (u, v) frame
  ang.clear();
  for (std::size_t j = 0; j < got; ++j) {
    const Eigen::Vector3d d = pts[idx[j]].cast<double>() - p.cast<double>();
    if (d.squaredNorm() < 1e-18) continue;  // the point itself (or a duplicate)
    ang.push_back(std::atan2(v.dot(d), u.dot(d)));
  }
  for (const Eigen::Vector3d& d : across) ang.push_back(std::atan2(v.dot(d), u.dot(d)));  // the surface under a scan gap
  if (ang.size() < 3) return BoundaryVerdict::edge;
  std::sort(ang.begin(), ang.end());
  double gap = ang.front() - ang.back() + 2 * std::numbers::pi;                           // eq. 13: the wrap-around gap
  for (std::size_t j = 1; j < ang.size(); ++j) gap = std::max(gap, ang[j] - ang[j - 1]);  // eq. 12
  return gap > threshold ? BoundaryVerdict::edge : BoundaryVerdict::interior;
}

// Points within this many spacings of a scan gap count the surface under it (acrossGaps).
constexpr double kGapReach = 4;

bool nearAGap(const Eigen::Vector3f& p, const std::vector<ScanGap>& gaps, double reach) {
  return std::any_of(gaps.begin(), gaps.end(),
                     [&](const ScanGap& g) { return p.y() >= g.from_mm - reach && p.y() <= g.to_mm + reach; });
}

// Directions from p to the surface under the scan gaps near it (within `reach`): to the gap's
// middle at p's x and one spacing either side, where the tree has surface at both sides of the gap
// there (a point within 1.5 spacings across the belt and along it of the frame before and after).
std::vector<Eigen::Vector3d> acrossGaps(const KdTree& tree, const Eigen::Vector3f& p, const std::vector<ScanGap>& gaps,
                                        double spacing, double reach) {
  std::vector<Eigen::Vector3d> out;
  const auto near = static_cast<float>(1.5 * spacing);
  auto surfaceAt = [&](float x, double y) {
    std::array<std::uint32_t, 4> idx{};
    std::array<float, 4> d2{};
    const Eigen::Vector3f q(x, static_cast<float>(y), p.z());
    const std::size_t got = tree.knn(q, idx.size(), idx.data(), d2.data());
    for (std::size_t j = 0; j < got; ++j) {
      const Eigen::Vector3f& a = tree.points()[idx[j]];
      if (std::abs(a.x() - q.x()) <= near && std::abs(a.y() - q.y()) <= near) return true;
    }
    return false;
  };
  for (const ScanGap& g : gaps) {
    if (p.y() < g.from_mm - reach || p.y() > g.to_mm + reach) continue;
    const double mid = (g.from_mm + g.to_mm) / 2;
    for (int j = -1; j <= 1; ++j) {
      const float x = p.x() + static_cast<float>(j * spacing);
      if (surfaceAt(x, g.from_mm) && surfaceAt(x, g.to_mm)) out.emplace_back(j * spacing, mid - p.y(), 0.0);
    }
  }
  return out;
}

}  // namespace

BoundaryResult detectBoundary(const PointCloud& cloud, const KdTree& tree, const Eigen::Vector3d& up, double spacing,
                              const BoundaryOptions& o, const std::vector<BoundaryVerdict>* known) {
  o.validate();
  const double threshold = o.angle_threshold_deg * std::numbers::pi / 180;
  BoundaryResult r;
  std::vector<std::uint32_t> test;
  if (o.prefilter && spacing > 0) {
    test = candidates(cloud, up, spacing);
  } else {
    test.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) test[i] = static_cast<std::uint32_t>(i);
  }
  r.tested = test.size();
  if (known && known->size() != cloud.size()) known = nullptr;
  std::vector<char> edge(test.size(), 0);
  const auto k = static_cast<std::size_t>(o.k) + 1;
  const auto& pts = tree.points();
  std::size_t reused = 0;
#pragma omp parallel reduction(+ : reused)
  {
    std::vector<std::uint32_t> idx(k);
    std::vector<float> d2(k);
    std::vector<double> ang;
    std::vector<std::pair<std::uint32_t, float>> hits;
#pragma omp for schedule(dynamic, 64)  // dynamic: line mode shares the cores with ingestion
    for (std::size_t t = 0; t < test.size(); ++t) {
      if (known && (*known)[test[t]] != BoundaryVerdict::unknown) {
        edge[t] = (*known)[test[t]] == BoundaryVerdict::edge;
        ++reused;
        continue;
      }
      const Eigen::Vector3f& p = cloud.points[test[t]];
      std::size_t got = 0;
      if (o.radius_mm > 0) {
        tree.radius(p, static_cast<float>(o.radius_mm), hits, false);
        idx.resize(std::max(idx.size(), hits.size()));
        for (const auto& h : hits) idx[got++] = h.first;
      } else {
        got = tree.knn(p, k, idx.data(), d2.data());
      }
      const std::vector<Eigen::Vector3d> across =
          o.scan_gaps.empty() ? std::vector<Eigen::Vector3d>{} : acrossGaps(tree, p, o.scan_gaps, spacing, kGapReach * spacing);
      edge[t] =
          verdictOf(pts, p, idx.data(), got, 0.25 * spacing, 0.25 * spacing, threshold, o, ang, across) == BoundaryVerdict::edge;
    }
  }
  r.known = reused;
  for (std::size_t t = 0; t < test.size(); ++t)
    if (edge[t]) r.indices.push_back(test[t]);
  return r;
}

ScanBoundary::ScanBoundary(const BoundaryOptions& options, double band) : o_(options), band_(band) {
  o_.validate();
  if (!(band > 1) || !std::isfinite(band)) throw Error(ErrorKind::usage, fmt::format("boundary band must be > 1, got {}", band));
  if (o_.radius_mm > 0) abandon("neighbours within a radius: found at the end only");
}

void ScanBoundary::abandon(std::string why) {
  if (abandoned_.empty()) abandoned_ = why.empty() ? "abandoned" : std::move(why);
  rows_ = {}, at_ = {}, verdict_ = {}, neighbours_ = {};
}

void ScanBoundary::addRow(const std::vector<Eigen::Vector3f>& points, std::size_t begin, std::size_t end, double belt_mm) {
  if (!abandoned_.empty() || begin == end) return;
  if (finished_on_) return abandon("a row came after the end");
  if (begin != size_ || end > points.size() || end < begin)
    return abandon(fmt::format("rows out of step with the cloud: points [{}, {}) after {}", begin, end, size_));
  if (end > std::numeric_limits<std::uint32_t>::max()) return abandon("more than 2^32 points");
  if (!rows_.empty() && belt_mm < rows_.back().belt) return abandon("the belt went back");
  Row row{begin, end, belt_mm, points[begin].y(), points[begin].y()};
  for (std::size_t i = begin; i < end; ++i)
    row.y_lo = std::min(row.y_lo, points[i].y()), row.y_hi = std::max(row.y_hi, points[i].y());
  if (!std::isfinite(row.y_lo) || !std::isfinite(row.y_hi)) return abandon("a point that is not finite");
  if (static_cast<double>(row.y_lo) <= done_y_ + reach_ + 1e-3)
    return abandon(fmt::format("a profile at belt {:.3f} mm reaches back to points already examined", belt_mm));
  off_lo_ = rows_.empty() ? row.y_lo - belt_mm : std::min(off_lo_, row.y_lo - belt_mm);
  off_hi_ = rows_.empty() ? row.y_hi - belt_mm : std::max(off_hi_, row.y_hi - belt_mm);
  rows_.push_back(row);
  size_ = end;
}

void ScanBoundary::advance(const std::vector<Eigen::Vector3f>& points, const std::vector<KdBlock>& blocks, double s0_mm) {
  if (!abandoned_.empty() || finished_on_ || blocks.empty() || rows_.empty()) return;
  if (s0_ == 0) {
    if (!(s0_mm > 0) || !std::isfinite(s0_mm)) return;
    s0_ = s0_mm, reach_ = kScanBoundaryReach * s0_ * band_;
  }
  std::size_t indexed = 0;
  for (const auto& b : blocks) {
    if (b.begin() != indexed) return abandon("the part's blocks are not contiguous from its first point");
    indexed = b.end();
  }
  // The lowest y a point not indexed yet can have: of the rows so far, and of the rows to come.
  double frontier = rows_.back().belt + off_lo_;
  for (std::size_t r = rows_.size(); r-- > done_ && rows_[r].end > indexed;)
    frontier = std::min(frontier, static_cast<double>(rows_[r].y_lo));
  std::size_t r1 = done_;
  while (r1 < rows_.size() && rows_[r1].end <= indexed && rows_[r1].y_hi + reach_ + 1e-3 < frontier) ++r1;
  if (r1 == done_) return;
  examine(points, blocks, done_, r1);
  for (std::size_t r = done_; r < r1; ++r) done_y_ = std::max(done_y_, static_cast<double>(rows_[r].y_hi));
  done_ = r1;
}

void ScanBoundary::examine(const std::vector<Eigen::Vector3f>& points, const std::vector<KdBlock>& blocks, std::size_t r0,
                           std::size_t r1) {
  // Points near an empty cell: the rows within kReach + 1 cells of the batch fill a grid across the belt.
  constexpr std::int64_t kReach = 3;
  const double cell = 1.5 * s0_, margin = (kReach + 1) * cell;
  double y0 = rows_[r0].y_lo, y1 = rows_[r0].y_hi;
  for (std::size_t r = r0; r < r1; ++r)
    y0 = std::min(y0, static_cast<double>(rows_[r].y_lo)), y1 = std::max(y1, static_cast<double>(rows_[r].y_hi));
  std::size_t q0 = r0, q1 = r1;
  while (q0 > 0 && rows_[q0 - 1].belt + off_hi_ >= y0 - margin) --q0;  // rows before may reach up to belt + off_hi
  while (q1 < rows_.size() && rows_[q1].belt + off_lo_ <= y1 + margin) ++q1;
  const std::size_t from = rows_[q0].begin, to = rows_[q1 - 1].end;
  float x_lo = points[from].x(), x_hi = x_lo;
  for (std::size_t i = from; i < to; ++i) x_lo = std::min(x_lo, points[i].x()), x_hi = std::max(x_hi, points[i].x());
  const auto W = static_cast<std::int64_t>((x_hi - x_lo) / cell) + 9,
             H = static_cast<std::int64_t>((y1 - y0 + 2 * margin) / cell) + 9;
  if (W * H > 64'000'000) return;  // left to the end
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(W * H), 0);
  auto cellOf = [&](const Eigen::Vector3f& p, std::int64_t& x, std::int64_t& y) {
    x = static_cast<std::int64_t>(std::floor((p.x() - x_lo) / cell)) + 4;
    y = static_cast<std::int64_t>(std::floor((p.y() - (y0 - margin)) / cell)) + 4;
    return x >= 0 && x < W && y >= 0 && y < H;
  };
  for (std::size_t i = from; i < to; ++i) {
    std::int64_t x = 0, y = 0;
    if (cellOf(points[i], x, y)) occupied[static_cast<std::size_t>(y * W + x)] = 1;
  }
  fillMissingSamples(occupied, W, H);
  const double threshold = o_.angle_threshold_deg * std::numbers::pi / 180;
  const double floor_lo = 0.25 * (s0_ / band_), floor_hi = 0.25 * (s0_ * band_);
  const auto k = static_cast<std::size_t>(o_.k) + 1;
  const auto reach2 = static_cast<float>(reach_ * reach_);
  std::vector<std::uint32_t> idx(k), found(k);
  std::vector<float> d2(k);
  std::vector<double> ang;
  for (std::size_t i = rows_[r0].begin; i < rows_[r1 - 1].end; ++i) {
    std::int64_t x = 0, y = 0;
    if (!cellOf(points[i], x, y)) continue;
    bool empty = false;
    for (std::int64_t dy = -kReach; dy <= kReach && !empty; ++dy)
      for (std::int64_t dx = -kReach; dx <= kReach && !empty; ++dx) {
        const std::int64_t cx = x + dx, cy = y + dy;
        empty = cx < 0 || cy < 0 || cx >= W || cy >= H || !occupied[static_cast<std::size_t>(cy * W + cx)];
      }
    if (!empty) continue;
    const std::size_t got = knn(blocks, points[i], k, idx.data(), d2.data());
    if (got < k || d2[k - 1] > reach2) continue;       // its neighbourhood reaches farther than was waited for
    std::copy(idx.begin(), idx.end(), found.begin());  // the fit reorders idx
    const BoundaryVerdict v = verdictOf(points, points[i], idx.data(), got, floor_lo, floor_hi, threshold, o_, ang);
    if (v == BoundaryVerdict::unknown) continue;
    at_.push_back(static_cast<std::uint32_t>(i));
    verdict_.push_back(v);
    neighbours_.insert(neighbours_.end(), found.begin(), found.end());
  }
}

void ScanBoundary::finish(const std::vector<Eigen::Vector3f>& points) {
  if (finished_on_) return;
  finished_on_ = points.data();
  if (abandoned_.empty() && points.size() != size_)
    abandon(fmt::format("the cloud has {} points, the rows {}", points.size(), size_));
  rows_ = {};
}

std::optional<std::vector<BoundaryVerdict>> ScanBoundary::known(const std::vector<Eigen::Vector3f>& points, double spacing,
                                                                const BoundaryOptions& o,
                                                                const std::vector<std::uint32_t>* planned_from) const {
  if (!usableFor(points) || s0_ == 0) return std::nullopt;
  if (o.k != o_.k || o.radius_mm != o_.radius_mm || o.angle_threshold_deg != o_.angle_threshold_deg ||
      o.inlier_sigmas != o_.inlier_sigmas || o.consensus != o_.consensus)
    return std::nullopt;
  const double floor = 0.25 * spacing;
  if (!(floor >= 0.25 * (s0_ / band_) && floor <= 0.25 * (s0_ * band_))) return std::nullopt;
  const std::size_t n = planned_from ? planned_from->size() : size_;
  std::vector<std::uint8_t> planned;  // per point of the scan
  if (planned_from) {
    planned.assign(size_, 0);
    for (const auto i : *planned_from) planned.at(i) = 1;
  }
  const auto k = static_cast<std::size_t>(o_.k) + 1;
  std::vector<BoundaryVerdict> out(n, BoundaryVerdict::unknown);
  std::size_t e = 0;
  for (std::size_t t = 0; t < n && e < at_.size(); ++t) {
    const std::uint32_t i = planned_from ? (*planned_from)[t] : static_cast<std::uint32_t>(t);
    while (e < at_.size() && at_[e] < i) ++e;
    if (e == at_.size() || at_[e] != i) continue;
    if (nearAGap(points[i], o.scan_gaps, kGapReach * spacing)) continue;  // the scan's verdicts count no surface under a gap
    const auto nb = neighbours_.begin() + static_cast<std::ptrdiff_t>(e * k);
    if (!planned_from || std::all_of(nb, nb + static_cast<std::ptrdiff_t>(k), [&](std::uint32_t j) { return planned[j] != 0; }))
      out[t] = verdict_[e];
  }
  return out;
}

}  // namespace spraypath
