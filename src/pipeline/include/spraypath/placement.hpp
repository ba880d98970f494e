#pragma once
/// \file placement.hpp
/// Pass placement by simulation: the number of raster passes and their spacing, whether the edge
/// and hole passes stay, the overspray margin, the edge passes' offset and tilt and where the gun
/// switches off over a hole, chosen on the part itself by the film each choice lays there
/// (film_optimisation.hpp's model on coarse samples) instead of by the flat-raster rule alone.
/// This stage lists the candidates, scores a path's film, ranks two scores and runs the search
/// (choosePlacement); the planner passes in a PlacementEvaluator that builds and scores each
/// candidate's path on the part (plan_part.cpp).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/coating.hpp"
#include "spraypath/film_optimisation.hpp"
#include "spraypath/motion.hpp"
#include "spraypath/path.hpp"
#include "spraypath/point_cloud.hpp"
#include "spraypath/spray_model.hpp"

namespace spraypath {

/// Options of the choice.
struct PlacementOptions {
  double sample_spacing_mm = 12;  ///< the screening film model's sample cube, mm, > 0 (the final model's is finer)
  int sweeps = 10;                ///< speed-solve sweeps per candidate when the speeds are optimised, [1, 1000]
  /// Two films whose whole-surface shares within ±10 % of the reference differ by less than this
  /// are equally uniform, [0, 1).
  double equal_share = 0.01;
  double equal_cv = 0.005;    ///< as uniform too when their whole-surface CVs differ by less than this, [0, 1)
  double equal_paint = 0.01;  ///< two plans whose sprayed paint differs by less than this share use equal paint, [0, 1)
  /// With paint in the choice, films with a whole-surface CV at most spec_cv, at least spec_share
  /// of the area within ±10 % and no sample under spec_min of the reference meet the spec: among
  /// those paint decides, and one that meets it beats one that does not.
  double spec_cv = 0.03;           ///< [0, 1)
  double spec_share = 0.98;        ///< [0, 1]
  double spec_min = 0.8;           ///< [0, 1]
  double spec_interior_cv = 0.03;  ///< and an interior CV at most this, [0, 1)
  /// A configured path of more waypoints than this is kept as it is (diagnostic placement_skipped):
  /// a dozen layouts of it would take seconds (a part in the wrong units, a 10 m wall), >= 1.
  std::size_t max_waypoints = 20000;
  /// Optimising the film: the edge passes of the best layout that keeps them are also tried at
  /// these tilts outward over the rim (EdgeOptions::tilt_deg), degrees, each in [0, 80].
  std::vector<double> edge_tilts_deg{15, 30};
  /// Optimising the film: the best layout of 3 planes or more is also tried with its end planes
  /// these fractions of its spacing from their neighbours (outer passes nearer the rim or
  /// farther from it), each in (0, 2].
  std::vector<double> outer_spacings{0.85, 1.15};
  /// Optimising the film: the best layout whose passes cross a hole is also tried with the gun
  /// switched off this share of the gap past its edges (PoseOptions::gap_margin_share), each in
  /// [0, 0.5).
  std::vector<double> gap_margin_shares{0, 0.2};
  void validate() const;  ///< throws Error(usage)
};

/// Which edge passes a candidate keeps.
enum class EdgeChoice {
  configured,  ///< those the options plan
  outer_only,  ///< the outer rim's, none round the holes
  none,        ///< no edge passes: the raster alone
};

/// "configured", "outer only", "none".
[[nodiscard]] const char* toString(EdgeChoice choice);

/// One way to place the passes (a default-made one: the options' own rule, edge passes as configured).
struct PlacementCandidate {
  std::size_t planes = 0;  ///< raster planes (SliceOptions::plane_count); 0: the options' own rule
  double spacing_mm = 0;   ///< with planes > 1: their spacing along the surface, mm
  bool even = false;       ///< planes = 0 with this: the even rule at the configured interval (no windows)
  EdgeChoice edges = EdgeChoice::configured;
  double margin_mm = -1;  ///< overspray margin of the raster, mm; < 0: the plan's own for its edge passes
  /// The outer edge pass's offset from the rim (EdgeOptions::offset_mm), mm; none: as configured.
  std::optional<double> edge_offset_mm{};
  /// The edge passes' tilt outward over the rim (EdgeOptions::tilt_deg), degrees; none: as configured.
  std::optional<double> edge_tilt_deg{};
  /// With planes >= 3 and > 0: the end planes this far from their neighbours, mm
  /// (SliceOptions::outer_plane_spacing_mm); 0: evenly spaced.
  double outer_spacing_mm = 0;
  /// Over a gap of width g inside a pass (a hole), the gun stays on at most this × g past its
  /// edges (PoseOptions::gap_margin_share); < 0: as configured.
  double gap_margin_share = -1;
  [[nodiscard]] std::string describe() const;  ///< e.g. "5 planes 133.1 mm apart, no edge passes, margin 62.5 mm"
};

/// What a candidate's film does at the model's samples.
struct PlacementScore {
  double within_10pct = 0;  ///< share of the facing area within ±10 % of the reference
  double cv = 0;            ///< area-weighted std / mean
  double interior_cv = 0;   ///< the same over the interior samples (0 when there are none)
  double min_share = 0;     ///< thinnest sample / reference
  double paint_ml = 0;      ///< paint sprayed: deposition rate × gun-on time
  double cycle_s = 0;       ///< the motion list's time at its speeds (straight moves, no acceleration)
  /// The clearance stage's repairs left every motion clear (false: this layout would be refused
  /// as unsafe). Set by the planner where it repairs each layout; scorePlacement leaves it true.
  bool safe = true;
};

/// Plane layouts to try on a part `length_mm` long along the slicing axis (along the surface)
/// whose configured rule gives `planes_now` planes: for n = planes_now and planes_now + 1, the
/// spacing in [L/n, L/(n−1)] (at most 2 A, A the footprint's across radius) where the endless
/// raster's CV (spacing.hpp's rasterCv) is least, the planes centred on the part; then for more
/// planes, down to spacings of 0.6 A, each such layout whose raster CV is within `tolerance` and
/// below that of every layout before it (the closer sweet spot of the CV curve). Deterministic;
/// O(grid · rasterCv).
[[nodiscard]] std::vector<PlacementCandidate> planeCandidates(double length_mm, std::size_t planes_now, const SprayModel& model,
                                                              double tolerance = 0.03);

/// The film `path` lays on the model's samples, at its own speeds, or with `speeds` given at the
/// speeds solved for them (`sweeps` of PlacementOptions; the solved speeds go into `path`).
/// `target_um` 0: the reference is the mean. Throws what filmModel and optimiseSpeeds throw.
[[nodiscard]] PlacementScore scorePlacement(const FilmModel& model, ToolPath& path, const SprayModel& spray,
                                            double default_speed_mm_s, double target_um, const SpeedOptions* speeds,
                                            const PlacementOptions& options, const MotionOptions& motion);

/// What a choice of placement is after.
enum class PlacementGoal {
  uniformity,             ///< the most even film, never a smaller share within ±10 % nor a higher CV (auto interval)
  uniformity_then_paint,  ///< the most even film; among equally even ones the least paint, then the shorter cycle
};

/// True when `a` is the better plan than `b`. A safe layout beats an unsafe one first, whatever
/// their films. Then, with uniformity_then_paint, a film that meets the
/// spec (spec_cv, spec_share, spec_min) beats one that does not, and of two that do the one with less paint
/// (by more than equal_paint), then the shorter cycle, wins. Otherwise: more even (its whole-surface CV lower by more than
/// equal_cv while its share within ±10 % is no lower; or that share higher by more than
/// equal_share with a CV no higher; "no lower/higher" within equal_share/equal_cv with
/// uniformity_then_paint, strictly with uniformity); or, with uniformity_then_paint and as even on both counts, less paint by
/// more than equal_paint, then (equal paint) a shorter cycle. Ties keep `b`.
[[nodiscard]] bool betterPlacement(const PlacementScore& a, const PlacementScore& b, const PlacementOptions& options,
                                   PlacementGoal goal);

/// What the search asks of the planner of one part: each layout's film as the clearance stage
/// will leave it, and a few facts about the layouts it scored (the k-th layout is the k-th that
/// score() or scoreConfigured() gave a score for, in order).
class PlacementEvaluator {
 public:
  virtual ~PlacementEvaluator() = default;
  /// The configured layout's score (the first scored). Throws Error where its film cannot be
  /// figured (nothing sprays on the facing surface): then no layout is chosen by simulation.
  virtual PlacementScore scoreConfigured() = 0;
  /// `candidate`'s score; nullopt where its layout makes no passes or its film cannot be figured.
  virtual std::optional<PlacementScore> score(const PlacementCandidate& candidate) = 0;
  /// Whether the edge passes `candidate` keeps include a closed one (a tilt changes only those).
  [[nodiscard]] virtual bool hasClosedEdgePass(const PlacementCandidate& candidate) = 0;
  /// Whether a pass of the k-th layout scored crosses a hole (runs in several segments).
  [[nodiscard]] virtual bool crossesHole(std::size_t k) const = 0;
  /// Whether the clearance stage makes the k-th layout scored safe (asked only where the layouts
  /// were scored as they are, unrepaired).
  [[nodiscard]] virtual bool staysSafe(std::size_t k) = 0;
};

/// The part and its configured plan, as far as the search needs them.
struct PlacementSetup {
  PlacementCandidate configured;  ///< the layout as configured (auto interval: the even rule), scored first
  bool auto_interval = false;     ///< try the rule of the admissible windows too
  bool optimise_film = false;     ///< optimising the film: the edge, spacing and hole variants, paint in the goal
  double raster_length_mm = 0;    ///< the configured raster's length along the slicing axis, on the surface
  std::size_t raster_planes = 0;  ///< and its planes
  bool edge_passes = false;       ///< the configured plan has edge passes
  bool hole_passes = false;       ///< some of them go round a hole
  double edge_offset_mm = 0;      ///< the configured outer edge pass's offset from the rim, mm
  double edge_tilt_deg = 0;       ///< the configured edge tilt, degrees
  double gap_margin_share = 0;    ///< the configured PoseOptions::gap_margin_share
  bool auto_margin = true;        ///< the overspray margin is the planner's own (PlanOptions::margin_mm < 0)
  /// Each layout was scored as the clearance stage will leave it; false: as they are, and the one
  /// kept is checked (staysSafe) and gives way to the next best where it is not safe.
  bool layouts_repaired = true;
  double spacing_tolerance = 0.03;  ///< raster CV bound of the plane layouts (SpacingOptions::tolerance)
};

/// The layouts the search tried, the first as configured, their films, the one kept.
struct PlacementChoice {
  std::vector<PlacementCandidate> candidates;
  std::vector<PlacementScore> scores;
  std::size_t chosen = 0;
};

/// Pass placement by simulation: scores the configured layout, then the plane layouts
/// (planeCandidates), and optimising the film the edge variants (the outer pass nearer the rim,
/// no hole passes, no edge passes at two margins, tilted edge passes), the outer planes nearer or
/// farther and the gun switched off sooner over a hole, each on the best layout so far; the best
/// by betterPlacement (safe first) is kept. Throws what scoreConfigured throws. Deterministic.
[[nodiscard]] PlacementChoice choosePlacement(PlacementEvaluator& evaluator, const PlacementSetup& setup, const SprayModel& spray,
                                              const PlacementOptions& options);

}  // namespace spraypath
