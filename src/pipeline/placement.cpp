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
    out.push_back({.planes = n, .spacing_mm = best});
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

namespace {

// The search's state: the layouts scored so far and the best of them.
class Search {
 public:
  Search(PlacementEvaluator& ev, const PlacementSetup& s, const SprayModel& spray, const PlacementOptions& o)
      : ev_(ev),
        s_(s),
        spray_(spray),
        o_(o),
        goal_(s.optimise_film ? PlacementGoal::uniformity_then_paint : PlacementGoal::uniformity) {}

  PlacementChoice run() {
    add(s_.configured, ev_.scoreConfigured());
    planeLayouts();
    if (s_.optimise_film && s_.edge_passes) {
      edgeVariants();
      tiltedEdges();
    }
    if (s_.optimise_film) {
      outerPlanes();
      gunOffSoonerOverHoles();
    }
    if (!s_.layouts_repaired) keepASafeOne();
    return std::move(c_);
  }

 private:
  // A layout scored: kept when it beats the best so far (the first on a tie).
  void add(const PlacementCandidate& candidate, const PlacementScore& score) {
    c_.scores.push_back(score);
    c_.candidates.push_back(candidate);
    if (c_.scores.size() > 1 && betterPlacement(c_.scores.back(), c_.scores[c_.chosen], o_, goal_))
      c_.chosen = c_.scores.size() - 1;
  }
  void tryOne(const PlacementCandidate& candidate) {
    if (const std::optional<PlacementScore> score = ev_.score(candidate)) add(candidate, *score);
  }
  // The best of the layouts scored so far that `keep` keeps (the first on a tie).
  template <class Keep>
  std::optional<std::size_t> bestWhere(const Keep& keep) const {
    std::optional<std::size_t> best;
    for (std::size_t k = 0; k < c_.scores.size(); ++k)
      if (keep(k) && (!best || betterPlacement(c_.scores[k], c_.scores[*best], o_, goal_))) best = k;
    return best;
  }

  // Plane layouts, with the edge passes as configured; with auto the first was the fixed default,
  // the rule of the admissible windows comes next.
  void planeLayouts() {
    if (s_.auto_interval) tryOne(PlacementCandidate{});
    for (const PlacementCandidate& candidate :
         planeCandidates(s_.raster_length_mm, s_.raster_planes, spray_, s_.spacing_tolerance))
      tryOne(candidate);
  }

  // On the most even layout, the outer edge pass on the rim and a quarter of the spray radius off
  // it; on that and on the two layouts that spray the least paint, without the hole passes, and
  // without edge passes (margins R/2 and R).
  void edgeVariants() {
    std::vector<std::size_t> by_paint(c_.candidates.size());
    for (std::size_t k = 0; k < by_paint.size(); ++k) by_paint[k] = k;
    std::stable_sort(by_paint.begin(), by_paint.end(),
                     [&](std::size_t x, std::size_t y) { return c_.scores[x].paint_ml < c_.scores[y].paint_ml; });
    std::vector<std::size_t> bases{c_.chosen};
    for (std::size_t k = 0; k < by_paint.size() && bases.size() < 3; ++k)
      if (std::find(bases.begin(), bases.end(), by_paint[k]) == bases.end()) bases.push_back(by_paint[k]);
    for (const std::size_t k : bases) {
      PlacementCandidate variant = c_.candidates[k];
      for (const double offset : {0.0, spray_.acrossRadius() / 4})
        if (k == bases.front() && offset != s_.edge_offset_mm) {
          PlacementCandidate nearer = variant;
          nearer.edge_offset_mm = offset;
          tryOne(nearer);
        }
      if (s_.hole_passes) {
        variant.edges = EdgeChoice::outer_only;
        tryOne(variant);
      }
      variant.edges = EdgeChoice::none;
      if (s_.auto_margin) {
        variant.margin_mm = spray_.alongRadius() / 2;
        tryOne(variant);
        variant.margin_mm = -1;
      }
      tryOne(variant);
    }
  }

  // The edge passes of the best layout that keeps them, tilted outward over the rim (open passes
  // are planned without tilt: where every one is open, a tilt changes nothing).
  void tiltedEdges() {
    const std::optional<std::size_t> with_edges =
        bestWhere([&](std::size_t k) { return c_.candidates[k].edges != EdgeChoice::none; });
    if (!with_edges || !ev_.hasClosedEdgePass(c_.candidates[*with_edges])) return;
    for (const double tilt : o_.edge_tilts_deg)
      if (tilt != s_.edge_tilt_deg) {
        PlacementCandidate tilted = c_.candidates[*with_edges];
        tilted.edge_tilt_deg = tilt;
        tryOne(tilted);
      }
  }

  // The best layout so far with its outer passes nearer to or farther from their neighbours.
  void outerPlanes() {
    const PlacementCandidate best = c_.candidates[c_.chosen];
    if (best.planes < 3 || best.outer_spacing_mm != 0) return;
    for (const double f : o_.outer_spacings) {
      PlacementCandidate uneven = best;
      uneven.outer_spacing_mm = f * best.spacing_mm;
      tryOne(uneven);
    }
  }

  // Where the best layout's passes cross a hole, the gun switched off nearer the hole's edges.
  void gunOffSoonerOverHoles() {
    const PlacementCandidate best = c_.candidates[c_.chosen];
    if (best.gap_margin_share >= 0 || !ev_.crossesHole(c_.chosen)) return;
    for (const double g : o_.gap_margin_shares)
      if (g != s_.gap_margin_share) {
        PlacementCandidate off_sooner = best;
        off_sooner.gap_margin_share = g;
        tryOne(off_sooner);
      }
  }

  // Where the layouts were scored as they are (the configured one needed no repair), the one kept
  // is checked as the clearance stage will: one it cannot make safe gives way to the best of the
  // others, checked in turn (the configured one is known safe).
  void keepASafeOne() {
    while (c_.chosen > 0 && !ev_.staysSafe(c_.chosen)) {
      c_.scores[c_.chosen].safe = false;
      c_.chosen = *bestWhere([](std::size_t) { return true; });
    }
  }

  PlacementEvaluator& ev_;
  const PlacementSetup& s_;
  const SprayModel& spray_;
  const PlacementOptions& o_;
  PlacementGoal goal_;
  PlacementChoice c_;
};

}  // namespace

PlacementChoice choosePlacement(PlacementEvaluator& evaluator, const PlacementSetup& setup, const SprayModel& spray,
                                const PlacementOptions& options) {
  return Search(evaluator, setup, spray, options).run();
}

}  // namespace spraypath
