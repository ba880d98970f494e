// A wall's bands: how many passes run along a wall, at which heights, tilted how far and at which
// speeds, so that the wall gets the film the top does, flat from its foot to its top edge.
//
// The spray fan is wider than most walls are high (R = 125 mm against a 120 mm box wall): bands
// inside the wall pile paint up at mid-height. The bands are therefore laid by the film model on a
// probe up the wall and on across the top (points on its plane, then on the top's): every layout
// of one to a few equally spaced bands, the lowest down to half a footprint below the foot, the
// highest up to half a footprint above the top edge, each band the sliced one nearest it moved
// along the wall, is figured with the film the top and the other walls lay on the probe and with
// per-band speeds by least squares; the flattest wins, fewer bands where they do nearly as well.
// A band whose gun would come within the minimum clearance of the belt or of the part under it is
// tilted about its aim point, up and away, as the clearance stage would; the film model sees it
// tilted.
#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <tuple>

#include "plan_steps.hpp"
#include "spraypath/coating.hpp"

namespace spraypath::detail {
namespace {

constexpr double kProbeStepMm = 2;   // probe points up the wall
constexpr double kLayoutStepMm = 5;  // band heights tried
constexpr double kTieShare = 0.003;  // a layout this close (relative RMS) to the best does as well

// The passes of one band (passes at one height: a band split at a gap is one band).
struct Band {
  double height = 0;  // mean aim height along up, mm
  std::vector<std::size_t> passes;
};

std::vector<Band> bandsOf(const std::vector<Pass>& passes, const Eigen::Vector3d& up, double tolerance) {
  std::vector<Band> bands;
  for (std::size_t k = 0; k < passes.size(); ++k) {
    double sum = 0;
    std::size_t n = 0;
    for (const Waypoint& w : passes[k].waypoints)
      if (w.spray) sum += up.dot(w.surface_point), ++n;
    if (n == 0) continue;
    const double h = sum / static_cast<double>(n);
    auto it = std::find_if(bands.begin(), bands.end(), [&](const Band& b) { return std::abs(b.height - h) < tolerance; });
    if (it == bands.end()) it = bands.insert(bands.end(), Band{.height = h, .passes = {}});
    it->passes.push_back(k);
  }
  std::sort(bands.begin(), bands.end(), [](const Band& a, const Band& b) { return a.height < b.height; });
  return bands;
}

// The wall's extent along up, its few stray points off either end left out.
std::pair<double, double> heightRange(const PointCloud& cloud, const Eigen::Vector3d& up) {
  std::vector<double> h(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) h[i] = up.dot(cloud.points[i].cast<double>());
  const std::size_t cut = h.size() / 500;
  std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(cut), h.end());
  const double lo = h[cut];
  std::nth_element(h.begin(), h.end() - 1 - static_cast<std::ptrdiff_t>(cut), h.end());
  return {lo, h[h.size() - 1 - cut]};
}

// The gun turned about its aim point towards up by the least angle that puts it at `lowest` or
// higher (none needed: 0), at most `max_tilt`; nullopt when even that leaves it lower.
std::optional<double> tiltToClear(const Eigen::Vector3d& aim, const Eigen::Vector3d& offset, const Eigen::Vector3d& up,
                                  double lowest, double max_tilt) {
  if (up.dot(aim + offset) >= lowest) return 0.0;
  const Eigen::Vector3d k = offset.cross(up).normalized();
  auto height = [&](double t) { return up.dot(aim + Eigen::AngleAxisd(t, k) * offset); };
  if (height(max_tilt) < lowest) return std::nullopt;
  double a = 0, b = max_tilt;
  for (int i = 0; i < 40; ++i) (height((a + b) / 2) < lowest ? a : b) = (a + b) / 2;
  return b;
}

// `pass` run the other way: its waypoints reversed, each segment's gun state and speed kept with
// it, the tool frame turned half about its axis (its x along the travel).
void reverse(Pass& pass) {
  auto& w = pass.waypoints;
  std::reverse(w.begin(), w.end());
  for (std::size_t i = 0; i + 1 < w.size(); ++i) w[i].spray = w[i + 1].spray, w[i].speed_mm_s = w[i + 1].speed_mm_s;
  const Eigen::Quaterniond half(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()));
  for (Waypoint& x : w) x.orientation = (x.orientation * half).normalized();
}

// A copy of `pass` aimed `dh` higher along up (each waypoint moved up its wall), tilted about its
// aim point as far as the gun must to keep `lowest`, every segment at `speed`.
Pass moved(const Pass& pass, double dh, const Eigen::Vector3d& up, double lowest, double max_tilt, double speed) {
  Pass p = pass;
  for (Waypoint& w : p.waypoints) {
    const Eigen::Vector3d n = -w.sprayDirection();
    const Eigen::Vector3d rise = (up - up.dot(n) * n).normalized();
    const Eigen::Vector3d shift = dh / rise.dot(up) * rise;
    w.surface_point += shift, w.position += shift;
    const Eigen::Vector3d offset = w.position - w.surface_point;
    const double tilt = tiltToClear(w.surface_point, offset, up, lowest, max_tilt).value_or(max_tilt);
    if (tilt > 0) {
      const Eigen::AngleAxisd turn(tilt, offset.cross(up).normalized());
      w.position = w.surface_point + turn * offset;
      w.orientation = (Eigen::Quaterniond(turn) * w.orientation).normalized();
    }
    w.speed_mm_s = speed;
  }
  return p;
}

// The sliced band nearest `height`.
const Band& nearestBand(const std::vector<Band>& sliced, double height) {
  return *std::min_element(sliced.begin(), sliced.end(), [&](const Band& a, const Band& b) {
    return std::abs(a.height - height) < std::abs(b.height - height);
  });
}

// A band aimed at `height`: the passes of the sliced band nearest it (of `passes`) moved there.
std::vector<Pass> bandAt(const std::vector<Pass>& passes, const std::vector<Band>& sliced, double height,
                         const Eigen::Vector3d& up, double lowest, double max_tilt, double speed) {
  const Band& from = nearestBand(sliced, height);
  std::vector<Pass> band;
  for (const std::size_t k : from.passes) band.push_back(moved(passes[k], height - from.height, up, lowest, max_tilt, speed));
  return band;
}

// A probe up the wall and the film model on it.
class WallProbe {
 public:
  // Up the wall from `lo` to `hi` through `at`; with `over_the_top` > 0 on across the top from the
  // wall's top edge that far inwards (the bands' overspray lands there too).
  // The bands to move are `sliced`, of `passes`.
  WallProbe(std::vector<Pass> passes, std::vector<Band> sliced, const Waypoint& at, const Eigen::Vector3d& up, double lo,
            double hi, double over_the_top, double lowest, const PlanOptions& o)
      : passes_(std::move(passes)), sliced_(std::move(sliced)), up_(up), lowest_(lowest), o_(o) {
    n_ = -at.sprayDirection();
    rise_ = (up - up.dot(n_) * n_).normalized();
    at_ = at.surface_point, h0_ = up.dot(at_);
    const auto steps = std::max<std::size_t>(2, static_cast<std::size_t>(std::ceil((hi - lo) / kProbeStepMm)));
    for (std::size_t k = 0; k <= steps; ++k) {
      points_.push_back(aimAt(lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(steps)));
      normals_.push_back(n_);
    }
    const Eigen::Vector3d inwards = -(n_ - up.dot(n_) * up).normalized();
    for (double d = kProbeStepMm; d <= over_the_top; d += kProbeStepMm) {
      points_.push_back(aimAt(hi) + d * inwards);
      normals_.push_back(up);
      ++on_top_;
    }
  }
  [[nodiscard]] Eigen::Vector3d aimAt(double height) const { return at_ + (height - h0_) / rise_.dot(up_) * rise_; }
  [[nodiscard]] std::size_t size() const { return points_.size(); }
  // The film wanted at probe point i where the top's passes lay `base` there: `wanted` up the
  // wall; on the top no less than it has (the bands' overspray must not make it thicker still).
  [[nodiscard]] double wantedAt(std::size_t i, double wanted, double base) const {
    return i + on_top_ >= size() ? std::max(wanted, base) : wanted;
  }
  // The film `passes` lay on the probe, µm.
  [[nodiscard]] std::vector<double> film(const std::vector<Pass>& passes, double speed) const {
    ToolPath path;
    path.passes = passes;
    return filmAt(points_, normals_, path, o_.spray, coatingOptionsFor(o_, speed));
  }
  // The film at 1 mm/s of a band aimed at `height`: the sliced band nearest it moved there along
  // the wall (tilted where it must be; the wall's own curvature and ends in it), µm; empty where no
  // tilt within the clearance stage's clears the belt.
  [[nodiscard]] const std::vector<double>& band(double height) {
    const auto key = static_cast<long>(std::lround(height * 8));
    if (auto it = cache_.find(key); it != cache_.end()) return it->second;
    std::vector<double>& u = cache_[key];
    const double max_tilt = o_.clearance.max_tilt_deg * std::numbers::pi / 180;
    if (!tiltToClear(aimAt(height), o_.pose.standoff_mm * n_, up_, lowest_, max_tilt)) return u;
    u = film(bandAt(passes_, sliced_, height, up_, lowest_, max_tilt, 1), 1);
    return u;
  }

  [[nodiscard]] const std::vector<Pass>& passes() const { return passes_; }
  [[nodiscard]] const std::vector<Band>& sliced() const { return sliced_; }

 private:
  std::vector<Pass> passes_;
  std::vector<Band> sliced_;
  Eigen::Vector3d up_, n_, rise_, at_;
  double h0_ = 0, lowest_ = 0;
  const PlanOptions& o_;
  std::vector<Eigen::Vector3d> points_, normals_;
  std::size_t on_top_ = 0;  // the last this many points lie on the top
  std::map<long, std::vector<double>> cache_;
};

// A layout: band heights (ascending), their speeds, and how flat it lays the film.
struct Layout {
  std::vector<double> heights, speeds;
  double rms = std::numeric_limits<double>::infinity();  // relative to the wanted film
  double mean_um = 0;
};

// Per-band speeds for `heights` by least squares against `wanted` over the probe (with the top's
// `base` film), within the speed range; nullopt where a band cannot clear the belt.
std::optional<Layout> fitSpeeds(WallProbe& probe, const std::vector<double>& heights, const std::vector<double>& base,
                                double wanted, const SpeedOptions& s) {
  const auto rows = static_cast<Eigen::Index>(probe.size()), cols = static_cast<Eigen::Index>(heights.size());
  Eigen::MatrixXd a(rows, cols);
  Eigen::VectorXd b(rows);
  for (Eigen::Index j = 0; j < cols; ++j) {
    const std::vector<double>& u = probe.band(heights[static_cast<std::size_t>(j)]);
    if (u.empty()) return std::nullopt;
    for (Eigen::Index i = 0; i < rows; ++i) a(i, j) = u[static_cast<std::size_t>(i)];
  }
  Eigen::VectorXd target(rows);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const auto k = static_cast<std::size_t>(i);
    target(i) = probe.wantedAt(k, wanted, base[k]), b(i) = target(i) - base[k];
  }
  Eigen::VectorXd w = (a.transpose() * a).ldlt().solve(a.transpose() * b);  // 1 / speed
  Layout l{.heights = heights, .speeds = {}};
  for (Eigen::Index j = 0; j < cols; ++j) {  // a band the fit does not want (w <= 0) goes at the fastest
    const double v = w(j) > 0 ? std::clamp(1 / w(j), s.min_speed_mm_s, s.max_speed_mm_s) : s.max_speed_mm_s;
    w(j) = 1 / v, l.speeds.push_back(v);
  }
  const Eigen::VectorXd f = a * w - b;  // film − wanted
  l.rms = std::sqrt(f.cwiseQuotient(target).squaredNorm() / static_cast<double>(rows));
  l.mean_um = (target + f).mean();
  return l;
}

// The flattest layout of one to `most` equally spaced bands within [lo − reach, hi + reach].
std::optional<Layout> bestLayout(WallProbe& probe, double lo, double hi, double reach, std::size_t most,
                                 const std::vector<double>& base, double wanted, const SpeedOptions& s) {
  std::optional<Layout> best;
  auto consider = [&](const std::vector<double>& heights) {
    std::optional<Layout> l = fitSpeeds(probe, heights, base, wanted, s);
    if (!l) return;
    const bool better = !best || l->rms < best->rms - kTieShare ||
                        (l->rms < best->rms + kTieShare && (l->heights.size() < best->heights.size() ||
                                                            (l->heights.size() == best->heights.size() && l->rms < best->rms)));
    if (better) best = std::move(*l);
  };
  const auto steps = static_cast<int>(std::ceil((hi - lo + 2 * reach) / kLayoutStepMm));
  auto at = [&](int k) { return lo - reach + kLayoutStepMm * k; };
  for (int k = 0; k <= steps; ++k) consider({at(k)});
  for (std::size_t n = 2; n <= most; ++n)
    for (int first = 0; first <= steps / 2; ++first)  // the lowest band in the lower half, the highest in the upper
      for (int last = std::max(first + 1, steps / 2); last <= steps; ++last) {
        std::vector<double> heights;
        for (std::size_t j = 0; j < n; ++j)
          heights.push_back(at(first) + (at(last) - at(first)) * static_cast<double>(j) / static_cast<double>(n - 1));
        consider(heights);
      }
  return best;
}

// `l` with its bands moved one at a time, by 4, 2 and 1 mm, while that makes the film flatter.
Layout refined(WallProbe& probe, Layout l, const std::vector<double>& base, double wanted, const SpeedOptions& s) {
  for (const double step : {4.0, 2.0, 1.0})
    for (bool moved = true; moved;) {
      moved = false;
      for (std::size_t j = 0; j < l.heights.size(); ++j)
        for (const double d : {-step, step}) {
          std::vector<double> h = l.heights;
          h[j] += d;
          if ((j > 0 && h[j] <= h[j - 1]) || (j + 1 < h.size() && h[j] >= h[j + 1])) continue;
          std::optional<Layout> m = fitSpeeds(probe, h, base, wanted, s);
          if (m && m->rms < l.rms - 1e-5) l = std::move(*m), moved = true;
        }
    }
  return l;
}

// The lowest the gun may run along `band`: the belt plus the minimum clearance (with no belt
// known, the wall's foot `foot`), and above the part's own surface under the gun by the same
// (a tray's floor under the gun at its inner walls); plus the clearance stage's repair margin.
// The part's points are taken every fourth (its surface is sampled far finer than the clearance).
double lowestGun(const PointCloud& part, const std::vector<Waypoint>& band, const Eigen::Vector3d& up, std::optional<double> belt,
                 double foot, const PlanOptions& o) {
  const double c = o.minClearance(), c2 = c * c;
  double lowest = belt ? *belt + c : foot;
  const std::size_t every = std::max<std::size_t>(1, band.size() / 16);
  std::vector<Eigen::Vector3d> guns;
  for (std::size_t k = 0; k < band.size(); k += every) guns.push_back(band[k].position);
  for (std::size_t i = 0; i < part.size(); i += 4) {
    const Eigen::Vector3d p = part.points[i].cast<double>();
    for (const Eigen::Vector3d& g : guns) {
      const Eigen::Vector3d v = p - g;
      const double d2 = (v - v.dot(up) * up).squaredNorm();
      if (d2 < c2) lowest = std::max(lowest, up.dot(p) + std::sqrt(c2 - d2));
    }
  }
  return lowest + o.clearance.repair_margin_mm;
}

// One wall to lay: its extent along up, the lowest its gun may run and the probe up it (which
// holds its passes as sliced and keeps its band films from one round to the next).
struct Wall {
  double lo = 0, hi = 0;
  double lowest = 0;
  std::unique_ptr<WallProbe> probe;  // null: no band to lay
};

Wall prepareWall(std::vector<Pass> sliced_passes, const PointCloud& cloud, bool top_beyond, const PointCloud& part,
                 const Eigen::Vector3d& up, std::optional<double> belt_height, const PlanOptions& o) {
  Wall w;
  std::vector<Band> sliced = bandsOf(sliced_passes, up, std::min(10.0, o.slice.interval_mm / 4));
  if (sliced.empty()) return w;
  std::tie(w.lo, w.hi) = heightRange(cloud, up);
  // The probe through the middle waypoint of the band nearest mid-height.
  const Waypoint at = [&] {
    const auto& ws = sliced_passes[nearestBand(sliced, (w.lo + w.hi) / 2).passes.front()].waypoints;
    w.lowest = lowestGun(part, ws, up, belt_height, w.lo, o);
    return ws[ws.size() / 2];
  }();
  w.probe = std::make_unique<WallProbe>(std::move(sliced_passes), std::move(sliced), at, up, w.lo, w.hi,
                                        top_beyond ? o.spray.acrossRadius() / 2 : 0.0, w.lowest, o);
  return w;
}

// The bands laid on one wall: its sliced bands moved, tilted and timed with the film of `others`
// (the top's and the other walls' passes, at `others_speed` where they carry none) on the probe;
// its passes, speed and stage row.
struct LaidWall {
  std::vector<Pass> passes;
  double speed_mm_s = 0;  // the top band's
  StageReport row;
};
LaidWall layWall(Wall& w, const std::vector<Pass>& others, double others_speed, double wanted_um, const Eigen::Vector3d& up,
                 const PlanOptions& o) {
  const Stopwatch clock;
  if (!w.probe) return {.passes = {}, .speed_mm_s = 0, .row = {}};
  WallProbe& probe = *w.probe;
  const auto& sliced = probe.sliced();
  const auto& sliced_passes = probe.passes();
  const double lo = w.lo, hi = w.hi;
  const double lowest = w.lowest;
  const std::vector<double> base = others.empty() ? std::vector<double>(probe.size(), 0.0) : probe.film(others, others_speed);
  const std::size_t most = 2 + static_cast<std::size_t>(std::ceil((hi - lo) / o.spray.acrossRadius()));
  std::optional<Layout> best = bestLayout(probe, lo, hi, o.spray.acrossRadius() / 2, most, base, wanted_um, o.speeds);
  if (best) best = refined(probe, std::move(*best), base, wanted_um, o.speeds);
  if (!best) {  // no layout clears the belt: the bands as sliced, the clearance stage tilts them
    std::vector<double> heights(sliced.size());
    std::transform(sliced.begin(), sliced.end(), heights.begin(), [](const Band& b) { return b.height; });
    best = Layout{.heights = heights, .speeds = std::vector<double>(heights.size(), o.gun_speed_mm_s)};
  }
  // The bands top first, each from the sliced band nearest its height, every other one reversed.
  LaidWall laid{.passes = {}, .speed_mm_s = best->speeds.back(), .row = {}};
  const double max_tilt = o.clearance.max_tilt_deg * std::numbers::pi / 180;
  std::optional<Eigen::Vector3d> last_travel;
  for (std::size_t j = best->heights.size(); j-- > 0;) {
    const double h = best->heights[j];
    std::vector<Pass> band = bandAt(sliced_passes, sliced, h, up, lowest, max_tilt, best->speeds[j]);
    const Eigen::Vector3d travel = band.back().waypoints.back().position - band.front().waypoints.front().position;
    if (last_travel && travel.dot(*last_travel) > 0) {
      std::reverse(band.begin(), band.end());
      for (Pass& p : band) reverse(p);
    }
    last_travel = band.back().waypoints.back().position - band.front().waypoints.front().position;
    for (Pass& p : band) laid.passes.push_back(std::move(p));
  }
  std::string at, speeds;
  for (std::size_t j = 0; j < best->heights.size(); ++j)
    at += fmt::format("{}{:.0f}", j ? ", " : "", best->heights[j] - lo),
        speeds += fmt::format("{}{:.0f}", j ? ", " : "", best->speeds[j]);
  laid.row = {
      StageId::gun_speed, clock.ms(), sliced.size(), best->heights.size(),
      fmt::format("{} band(s) {} mm above the wall's foot (its {:.0f} mm), at {} mm/s: {:.1f} µm ± {:.1f} % on its height "
                  "with the rest of the part's passes, the {}'s {:.1f} µm",
                  best->heights.size(), at, hi - lo, speeds, best->mean_um, 100 * best->rms,
                  o.target_thickness_um > 0 ? "target" : "top", wanted_um)};
  return laid;
}

}  // namespace

void layTheWallsBands(const std::vector<PartPlan*>& walls, const std::vector<const PlanOptions*>& options, const PartPlan* top,
                      const PointCloud& part, const Eigen::Vector3d& up_in, std::optional<double> belt_height, PartLog& log) {
  if (walls.empty()) return;
  const Eigen::Vector3d up = up_in.normalized();
  const PlanOptions& o = *options.front();
  const double top_speed = top ? top->summary.gun_speed_mm_s : o.gun_speed_mm_s;
  const double wanted_um = o.target_thickness_um > 0 ? o.target_thickness_um
                           : top ? 1000 * o.spray.rasterMeanThickness(top->summary.interval_used_mm, top_speed)
                                 : 1000 * o.spray.rasterMeanThickness(o.slice.interval_mm, o.gun_speed_mm_s);
  // Each wall laid with the film of the top and of the other walls as they stand: first as
  // sliced, then as laid (a curved wall's regions paint well into each other).
  std::vector<Wall> prepared;
  for (std::size_t k = 0; k < walls.size(); ++k)
    prepared.push_back(prepareWall(walls[k]->passes, *walls[k]->cloud, top != nullptr, part, up, belt_height, *options[k]));
  std::vector<LaidWall> laid(walls.size());
  std::vector<double> ms(walls.size(), 0.0);
  for (int round = 0; round < 2; ++round)
    for (std::size_t k = 0; k < walls.size(); ++k) {
      std::vector<Pass> others = top ? top->passes : std::vector<Pass>{};
      for (std::size_t j = 0; j < walls.size(); ++j)
        if (j != k) others.insert(others.end(), walls[j]->passes.begin(), walls[j]->passes.end());
      laid[k] = layWall(prepared[k], others, top_speed, wanted_um, up, *options[k]);
      if (prepared[k].probe) walls[k]->passes = laid[k].passes;
      ms[k] += laid[k].row.ms;
    }
  for (std::size_t k = 0; k < walls.size(); ++k) {
    PartPlan& w = *walls[k];
    w.summary.passes = w.passes.size();
    if (laid[k].speed_mm_s > 0) w.summary.gun_speed_mm_s = laid[k].speed_mm_s;
    if (laid[k].row.note.empty()) continue;
    laid[k].row.note = fmt::format("wall {}: {}", w.summary.region, laid[k].row.note);
    laid[k].row.ms = ms[k];
    log.stages.push_back(std::move(laid[k].row));
  }
}

}  // namespace spraypath::detail
