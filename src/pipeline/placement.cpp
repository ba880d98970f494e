#include "spraypath/placement.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "spraypath/error.hpp"
#include "spraypath/spacing.hpp"

namespace spraypath {

void PlacementOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(sample_spacing_mm > 0) || !std::isfinite(sample_spacing_mm))
    bad(fmt::format("placement sample spacing must be > 0 mm, got {}", sample_spacing_mm));
  if (sweeps < 1 || sweeps > 1000) bad(fmt::format("placement sweeps must be in [1, 1000], got {}", sweeps));
  if (!(equal_share >= 0 && equal_share < 1)) bad(fmt::format("equal share must be in [0, 1), got {}", equal_share));
  if (!(equal_cv >= 0 && equal_cv < 1)) bad(fmt::format("equal CV must be in [0, 1), got {}", equal_cv));
  if (!(spec_cv >= 0 && spec_cv < 1)) bad(fmt::format("spec CV must be in [0, 1), got {}", spec_cv));
  if (!(spec_min >= 0 && spec_min <= 1)) bad(fmt::format("spec minimum must be in [0, 1], got {}", spec_min));
  if (!(spec_interior_cv >= 0 && spec_interior_cv < 1))
    bad(fmt::format("spec interior CV must be in [0, 1), got {}", spec_interior_cv));
  if (!(spec_share >= 0 && spec_share <= 1)) bad(fmt::format("spec share must be in [0, 1], got {}", spec_share));
  if (max_waypoints < 1) bad("placement max_waypoints must be >= 1");
  if (!(equal_paint >= 0 && equal_paint < 1)) bad(fmt::format("equal paint must be in [0, 1), got {}", equal_paint));
  for (const double f : outer_spacings)
    if (!(f > 0 && f <= 2)) bad(fmt::format("placement outer spacings must be in (0, 2] of the spacing, got {}", f));
  for (const double g : gap_margin_shares)
    if (!(g >= 0 && g < 0.5)) bad(fmt::format("placement gap margin shares must be in [0, 0.5), got {}", g));
  for (const double t : edge_tilts_deg)
    if (!(t >= 0 && t <= 80)) bad(fmt::format("placement edge tilts must be in [0, 80] degrees, got {}", t));
}

const char* toString(EdgeChoice choice) {
  switch (choice) {
    case EdgeChoice::outer_only:
      return "outer only";
    case EdgeChoice::none:
      return "none";
    case EdgeChoice::configured:
      break;
  }
  return "configured";
}

std::string PlacementCandidate::describe() const {
  std::string s = planes == 0   ? (even ? "even planes at the configured interval" : "planes by the configured rule")
                  : planes == 1 ? "1 plane"
                                : fmt::format("{} planes {:.1f} mm apart", planes, spacing_mm);
  if (edges == EdgeChoice::outer_only) s += ", no hole passes";
  if (edges == EdgeChoice::none) s += ", no edge passes";
  if (margin_mm >= 0) s += fmt::format(", margin {:.1f} mm", margin_mm);
  if (edge_offset_mm) s += fmt::format(", edge pass {:.1f} mm off the rim", *edge_offset_mm);
  if (outer_spacing_mm > 0) s += fmt::format(", the outer ones {:.1f} mm from their neighbours", outer_spacing_mm);
  if (edge_tilt_deg) s += fmt::format(", edge pass tilted {:.0f}°", *edge_tilt_deg);
  if (gap_margin_share >= 0) s += fmt::format(", gun off {:.0f} % of a hole past its edges", 100 * gap_margin_share);
  return s;
}

std::vector<PlacementCandidate> planeCandidates(double length_mm, std::size_t planes_now, const SprayModel& model,
                                                double tolerance) {
  std::vector<PlacementCandidate> out;
  if (!(length_mm > 0) || planes_now == 0) return out;
  const double a = model.acrossRadius();
  double least_cv = std::numeric_limits<double>::infinity();
  // n = planes_now and + 1, then more planes down to spacings of 0.6 A, kept where the raster's
  // CV is within the tolerance and below every layout's so far (a sweet spot at closer spacing).
  for (std::size_t n = std::max<std::size_t>(2, planes_now);; ++n) {
    const double lo = length_mm / static_cast<double>(n);
    if (n > planes_now + 1 && length_mm / static_cast<double>(n - 1) < 0.6 * a) break;
    const double hi = std::min(2 * a, length_mm / static_cast<double>(n - 1));
    if (!(hi >= lo)) continue;
    // The raster's CV over the range, every 0.5 mm (and both ends): the least wins, the narrower
    // spacing on a tie (the outer passes nearer the rims).
    double best = lo, best_cv = rasterCv(model, lo);
    const auto steps = static_cast<std::size_t>(std::ceil((hi - lo) / 0.5));
    for (std::size_t k = 1; k <= steps; ++k) {
      const double s = std::min(hi, lo + 0.5 * static_cast<double>(k));
      const double cv = rasterCv(model, s);
      if (cv < best_cv - 1e-12) best = s, best_cv = cv;
    }
    const bool extra = n > planes_now + 1;
    if (extra && !(best_cv <= tolerance && best_cv < least_cv - 1e-12)) continue;
    least_cv = std::min(least_cv, best_cv);
    out.push_back({n, best, false, EdgeChoice::configured, -1, std::nullopt, std::nullopt, 0, -1});
  }
  return out;
}

PlacementScore scorePlacement(const FilmModel& m, ToolPath& path, const SprayModel& spray, double default_speed, double target_um,
                              const SpeedOptions* speeds, const PlacementOptions& po, const MotionOptions& motion) {
  po.validate();
  if (speeds) {
    SpeedOptions so = *speeds;
    so.max_sweeps = po.sweeps;
    so.target_um = target_um;
    applySpeeds(path, m, optimiseSpeeds(m, path, default_speed, so));
  }
  Eigen::VectorXd dwell(static_cast<Eigen::Index>(m.segments.size()));
  for (std::size_t j = 0; j < m.segments.size(); ++j) {
    const double v = path.passes[m.segments[j].pass].waypoints[m.segments[j].waypoint].speed_mm_s;
    dwell[static_cast<Eigen::Index>(j)] = m.segments[j].length_mm / (v > 0 ? v : default_speed);
  }
  const Eigen::VectorXd film = m.film(dwell);
  const std::vector<float> thickness(film.data(), film.data() + film.size()), area(m.area_mm2.begin(), m.area_mm2.end());
  const CoatingFigures f = coatingFigures(thickness, area, {}, target_um);
  PlacementScore s;
  s.within_10pct = f.within_10pct, s.cv = f.cv;
  s.interior_cv = coatingFigures(thickness, area, m.interior, target_um).cv;
  s.min_share = f.reference_um > 0 ? f.min_um / f.reference_um : 0;
  s.paint_ml = spray.flowMm3PerS() * dwell.sum() / 1000;
  const std::vector<Motion> moves = motionList(path, default_speed, motion);
  for (std::size_t k = 1; k < moves.size(); ++k)
    if (moves[k].speed_mm_s > 0)
      s.cycle_s += (moves[k].pose.translation() - moves[k - 1].pose.translation()).norm() / moves[k].speed_mm_s;
  return s;
}

bool betterPlacement(const PlacementScore& a, const PlacementScore& b, const PlacementOptions& o, PlacementGoal goal) {
  // Uniformity: the whole-surface deviation (CV) lower with the share within ±10 % about as high,
  // or the share higher with the CV about as low (for uniformity alone: no lower, no higher).
  if (a.safe != b.safe) return a.safe;  // a layout the clearance stage cannot make safe is no choice
  const bool alone = goal == PlacementGoal::uniformity;
  // With paint in the choice, a film that meets the spec beats one that does not, and two that
  // both meet it are as even as the line needs: the one with less paint wins.
  auto inSpec = [&](const PlacementScore& f) {
    return f.cv <= o.spec_cv && f.interior_cv <= o.spec_interior_cv && f.within_10pct >= o.spec_share &&
           f.min_share >= o.spec_min;
  };
  if (!alone && inSpec(b) != inSpec(a)) return inSpec(a);
  if (!alone && inSpec(a) && inSpec(b)) {
    if (std::abs(a.paint_ml - b.paint_ml) > o.equal_paint * std::max(a.paint_ml, b.paint_ml)) return a.paint_ml < b.paint_ml;
    return a.cycle_s < b.cycle_s;
  }
  const double share_slack = alone ? 0 : o.equal_share, cv_slack = alone ? 0 : o.equal_cv;
  if (a.cv < b.cv - o.equal_cv && a.within_10pct >= b.within_10pct - share_slack) return true;
  if (a.within_10pct > b.within_10pct + o.equal_share && a.cv <= b.cv + cv_slack) return true;
  const bool as_uniform = std::abs(a.cv - b.cv) <= o.equal_cv && std::abs(a.within_10pct - b.within_10pct) <= o.equal_share;
  if (!as_uniform || goal == PlacementGoal::uniformity) return false;
  if (std::abs(a.paint_ml - b.paint_ml) > o.equal_paint * std::max(a.paint_ml, b.paint_ml)) return a.paint_ml < b.paint_ml;
  return a.cycle_s < b.cycle_s;
}

}  // namespace spraypath
