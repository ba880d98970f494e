#include "spraypath/clearance.hpp"

#include "clearance_internal.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>

#include "spraypath/error.hpp"

namespace spraypath {

void ClearanceOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(travel_margin_mm >= 0) || !std::isfinite(travel_margin_mm))
    bad(fmt::format("travel margin must be >= 0 mm, got {}", travel_margin_mm));
  if (!(max_backoff_mm >= 0) || !std::isfinite(max_backoff_mm))
    bad(fmt::format("largest back-off must be >= 0 mm, got {}", max_backoff_mm));
  if (!(cell_mm >= 0) || !std::isfinite(cell_mm)) bad(fmt::format("clearance cell must be >= 0 mm, got {}", cell_mm));
  if (!(repair_margin_mm >= 0) || !std::isfinite(repair_margin_mm))
    bad(fmt::format("repair margin must be >= 0 mm, got {}", repair_margin_mm));
  if (!(max_tilt_deg >= 0 && max_tilt_deg <= 60))
    bad(fmt::format("largest repair tilt must be in [0, 60] deg, got {}", max_tilt_deg));
  if (!(tilt_rate_deg_per_mm > 0) || !std::isfinite(tilt_rate_deg_per_mm))
    bad(fmt::format("repair tilt rate must be > 0 deg/mm, got {}", tilt_rate_deg_per_mm));
}

namespace {
constexpr float kEmpty = -std::numeric_limits<float>::infinity();

// Distance from v to the interval [lo, hi].
double gap(double v, double lo, double hi) { return v < lo ? lo - v : v > hi ? v - hi : 0.0; }
}  // namespace

Obstacles::Obstacles(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& up, const std::optional<Plane>& belt,
                     double cell_mm)
    : up_(up.normalized()), belt_(belt) {
  if (points.empty()) throw Error(ErrorKind::bad_input, "clearance: no points to keep clear of");
  if (!(cell_mm > 0)) throw Error(ErrorKind::usage, fmt::format("clearance cell must be > 0 mm, got {}", cell_mm));
  Eigen::Vector3d u1 = std::abs(up_.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  u1 = (u1 - u1.dot(up_) * up_).normalized();
  basis_.row(0) = u1;
  basis_.row(1) = up_.cross(u1);
  basis_.row(2) = up_;
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  top_ = -1e300;
  for (const auto& p : points) {
    const Eigen::Vector3d q = local(p.cast<double>());
    lo_x = std::min(lo_x, q.x()), hi_x = std::max(hi_x, q.x());
    lo_y = std::min(lo_y, q.y()), hi_y = std::max(hi_y, q.y());
    top_ = std::max(top_, q.z());
  }
  cell_ = cell_mm;
  // Keep the map to at most ~16 M cells (a 4 m × 4 m scene at 1 mm).
  while ((hi_x - lo_x) / cell_ * (hi_y - lo_y) / cell_ > 16e6) cell_ *= 2;
  x0_ = lo_x, y0_ = lo_y;
  nx_ = static_cast<int>((hi_x - lo_x) / cell_) + 1;
  ny_ = static_cast<int>((hi_y - lo_y) / cell_) + 1;
  height_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), kEmpty);
  for (const auto& p : points) {
    const Eigen::Vector3d q = local(p.cast<double>());
    const int i = std::min(nx_ - 1, static_cast<int>((q.x() - x0_) / cell_));
    const int j = std::min(ny_ - 1, static_cast<int>((q.y() - y0_) / cell_));
    float& h = height_[static_cast<std::size_t>(j) * nx_ + i];
    h = std::max(h, static_cast<float>(q.z()));
  }
  bx_ = (nx_ + kBlock - 1) / kBlock, by_ = (ny_ + kBlock - 1) / kBlock;
  block_height_.assign(static_cast<std::size_t>(bx_) * static_cast<std::size_t>(by_), kEmpty);
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) {
      float& b = block_height_[static_cast<std::size_t>(j / kBlock) * bx_ + i / kBlock];
      b = std::max(b, height_[static_cast<std::size_t>(j) * nx_ + i]);
    }
}

double Obstacles::distance(const Eigen::Vector3d& p, double cap) const {
  double best = cap;
  if (belt_) best = std::min(best, belt_->normal.dot(p) - belt_->offset);
  if (best <= 0) return best;
  const Eigen::Vector3d q = local(p);
  // Blocks in rings round the one under q (clamped to the map), nearest first, so that the best
  // so far is small early: a block of ring r lies at least (r − 1) blocks from q across, so the
  // rings stop there. A block is searched only where its bound (the gap across, and q's height
  // above its highest cell) is nearer than the best so far. Within it, squared distances (the
  // same minimum: the square root is monotone), and per row only the cells that can be nearer:
  // dx² < best² − dy² − dz² (a relative slack of 1e-9 keeps every cell that rounding could make nearer).
  const double bs = cell_ * kBlock;
  const int ci = std::clamp(static_cast<int>(std::floor((q.x() - x0_) / bs)), 0, bx_ - 1);
  const int cj = std::clamp(static_cast<int>(std::floor((q.y() - y0_) / bs)), 0, by_ - 1);
  double best2 = best * best;
  bool nearer = false;  // a cell nearer than the cap or the belt (else best stays as it was, bit for bit)
  auto search = [&](int bi, int bj) {
    const float bh = block_height_[static_cast<std::size_t>(bj) * bx_ + bi];
    if (bh == kEmpty) return;
    const double bdx = gap(q.x(), x0_ + bi * bs, x0_ + (bi + 1) * bs), bdy = gap(q.y(), y0_ + bj * bs, y0_ + (bj + 1) * bs);
    const double dzb = std::max(0.0, q.z() - bh);
    if (bdx * bdx + bdy * bdy + dzb * dzb >= best2) return;
    const int i0 = bi * kBlock, i1 = std::min(nx_, (bi + 1) * kBlock), j1 = std::min(ny_, (bj + 1) * kBlock);
    for (int j = bj * kBlock; j < j1; ++j) {
      const double dy = gap(q.y(), y0_ + j * cell_, y0_ + (j + 1) * cell_);
      const double room = best2 * (1 + 1e-9) - dy * dy - dzb * dzb;
      if (room <= 0) continue;
      const double r = std::sqrt(room) + 1e-9 * cell_;
      const int lo = std::max(i0, static_cast<int>(std::floor((q.x() - r - x0_) / cell_)));
      const int hi = std::min(i1 - 1, static_cast<int>(std::floor((q.x() + r - x0_) / cell_)));
      for (int i = lo; i <= hi; ++i) {
        const float h = height_[static_cast<std::size_t>(j) * nx_ + i];
        if (h == kEmpty) continue;
        const double dx = gap(q.x(), x0_ + i * cell_, x0_ + (i + 1) * cell_);
        const double dz = std::max(0.0, q.z() - h);
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 < best2) best2 = d2, nearer = true;
      }
    }
    if (nearer) best = std::min(best, std::sqrt(best2));
  };
  const int rings = std::max({ci, bx_ - 1 - ci, cj, by_ - 1 - cj});
  for (int r = 0; r <= rings; ++r) {
    if (r >= 1 && (r - 1) * bs >= best) break;
    const int bi0 = std::max(0, ci - r), bi1 = std::min(bx_ - 1, ci + r);
    for (const int bj : {cj - r, cj + r}) {  // the ring's rows, then its columns between them
      if (bj >= 0 && bj < by_)
        for (int bi = bi0; bi <= bi1; ++bi) search(bi, bj);
      if (r == 0) break;
    }
    for (const int bi : {ci - r, ci + r}) {
      if (r == 0 || bi < 0 || bi >= bx_) continue;
      for (int bj = std::max(0, cj - r + 1); bj <= std::min(by_ - 1, cj + r - 1); ++bj) search(bi, bj);
    }
  }
  return best;
}

double Obstacles::boxDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const Eigen::Vector3d la = local(a), lb = local(b);
  const Eigen::Vector3d llo = la.cwiseMin(lb), lhi = la.cwiseMax(lb);
  double belt = 1e300;
  if (belt_)
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? lhi.x() : llo.x(), (c & 2) ? lhi.y() : llo.y(), (c & 4) ? lhi.z() : llo.z());
      belt = std::min(belt, belt_->normal.dot(basis_.transpose() * corner) - belt_->offset);
    }
  double best = std::max(0.0, belt);
  // Distance from the box's [box_lo, box_hi] to [lo, hi] along one axis.
  auto across = [](double lo, double hi, double box_lo, double box_hi) { return std::max({0.0, lo - box_hi, box_lo - hi}); };
  const double bs = cell_ * kBlock;
  for (int bj = 0; bj < by_; ++bj) {
    const double bdy = across(y0_ + bj * bs, y0_ + (bj + 1) * bs, llo.y(), lhi.y());
    if (bdy >= best + 1e-9) continue;
    for (int bi = 0; bi < bx_; ++bi) {  // a block farther than the best so far holds no nearer cell
      const float bh = block_height_[static_cast<std::size_t>(bj) * bx_ + bi];
      if (bh == kEmpty) continue;
      const double bdx = across(x0_ + bi * bs, x0_ + (bi + 1) * bs, llo.x(), lhi.x()), bdz = std::max(0.0, llo.z() - bh);
      if (std::sqrt(bdx * bdx + bdy * bdy + bdz * bdz) >= best + 1e-9) continue;  // (1e-9: the cells' rounding)
      const int i1 = std::min(nx_, (bi + 1) * kBlock), j1 = std::min(ny_, (bj + 1) * kBlock);
      for (int j = bj * kBlock; j < j1; ++j) {
        const double dy = across(y0_ + j * cell_, y0_ + (j + 1) * cell_, llo.y(), lhi.y());
        if (dy >= best) continue;
        for (int i = bi * kBlock; i < i1; ++i) {
          const float h = height_[static_cast<std::size_t>(j) * nx_ + i];
          if (h == kEmpty) continue;
          const double dx = across(x0_ + i * cell_, x0_ + (i + 1) * cell_, llo.x(), lhi.x());
          const double dz = std::max(0.0, llo.z() - h);
          best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz));
        }
      }
    }
  }
  return best;
}

namespace detail {

CheckKey checkKey(const std::vector<Motion>& m, std::size_t k) {
  const Eigen::Vector3d b = m[k].pose.translation();
  const Eigen::Vector3d a = k > 0 ? m[k - 1].pose.translation() : b;
  const double kind = k == 0 ? 0.0 : m[k].kind == Motion::Kind::joint ? 1.0 : 2.0;
  return {kind, a.x(), a.y(), a.z(), b.x(), b.y(), b.z()};
}

ClearanceResult checkMotionsWith(const Obstacles& obs, const std::vector<Motion>& m, double min_mm, CheckCache* cache) {
  if (!(min_mm > 0) || !std::isfinite(min_mm))
    throw Error(ErrorKind::usage, fmt::format("minimum clearance must be > 0 mm, got {}", min_mm));
  ClearanceResult r;
  r.required_mm = min_mm;
  r.motions = m.size();
  r.belt = obs.belt();
  r.closest.clearance_mm = std::numeric_limits<double>::infinity();
  const double cap = min_mm + 200;
  auto note = [&](std::size_t k, double d, const Eigen::Vector3d& at) {
    if (d < r.closest.clearance_mm) r.closest = {d, k, m[k].role, m[k].pass, m[k].waypoint, at};
  };
  auto problem = [&](std::size_t k, double d, const char* how) {
    r.unsafe_motions.push_back(k);
    if (r.problems.size() < 8)
      r.problems.push_back(fmt::format("{} move {} (pass {}, waypoint {}): {:.1f} mm from the part{}", toString(m[k].role), k,
                                       m[k].pass + 1, m[k].waypoint, d, how));
  };
  // Each motion on its own (in parallel), then noted in order: the same result with any thread
  // count. A motion checked before (same kind and ends) is not checked again.
  std::vector<Checked> checked(m.size());
  std::vector<std::uint8_t> fresh(m.size(), 1);
  const bool lookup = cache && !cache->empty();
  const auto n = static_cast<std::ptrdiff_t>(m.size());
#pragma omp parallel for schedule(dynamic, 16)
  for (std::ptrdiff_t kk = 0; kk < n; ++kk) {
    const auto k = static_cast<std::size_t>(kk);
    Checked& c = checked[k];
    if (lookup) {
      if (const auto seen = cache->find(checkKey(m, k)); seen != cache->end()) {
        c = seen->second, c.queries = 0, fresh[k] = 0;
        continue;
      }
    }
    const Eigen::Vector3d b = m[k].pose.translation();
    if (k == 0) {  // the first pose: a point
      c = {obs.distance(b, cap), b, 1};
      continue;
    }
    const Eigen::Vector3d a = m[k - 1].pose.translation();
    if (m[k].kind == Motion::Kind::joint) {
      c = {obs.boxDistance(a, b), b, 1};
      continue;
    }
    // Samples along the move, each as far on as the last one's distance allows. The distance moves
    // no faster than the point (d(p) <= d(q) + |p - q|), so the last one bounds the next search:
    // the same exact distance from a smaller window.
    const double len = (b - a).norm();
    const Eigen::Vector3d dir = len > 0 ? Eigen::Vector3d((b - a) / len) : Eigen::Vector3d::Zero();
    c.at = b;
    double last_d = cap;
    Eigen::Vector3d last_p = a;
    for (double t = 0;;) {
      const bool end = t >= len;
      const Eigen::Vector3d p = end ? b : Eigen::Vector3d(a + t * dir);
      const double bound = std::min(cap, last_d + (p - last_p).norm() + 1e-6);
      double d = obs.distance(p, bound);
      if (d >= bound && bound < cap) d = obs.distance(p, cap), ++c.queries;  // the last one was at the cap
      ++c.queries;
      last_d = d, last_p = p;
      if (d < c.d) c.d = d, c.at = p;
      if (end) break;
      t = std::min(len, t + std::max(d - min_mm, 0.5));
    }
  }
  for (std::size_t k = 0; k < m.size(); ++k) {
    const Checked& c = checked[k];
    r.queries += c.queries;
    note(k, c.d, c.at);
    if (c.d < min_mm)
      problem(k, c.d, k > 0 && m[k].kind == Motion::Kind::joint ? " (joint move: the box spanned by its ends)" : "");
  }
  r.safe = r.unsafe_motions.empty();
  // Another round follows only an unsafe check: only then are the results worth keeping.
  if (cache && !r.safe)
    for (std::size_t k = 0; k < m.size(); ++k)
      if (fresh[k]) cache->emplace(checkKey(m, k), checked[k]);
  return r;
}

}  // namespace detail

ClearanceResult checkMotions(const Obstacles& obs, const std::vector<Motion>& m, double min_mm) {
  return detail::checkMotionsWith(obs, m, min_mm, nullptr);
}

}  // namespace spraypath
