// Finishing a plan: the clearance stage over every motion, the coverage check, the film
// (simulated, optimised), the options used (the robot: plan_robot.cpp).
#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <unordered_map>

#include "plan_steps.hpp"
#include "spraypath/error.hpp"

namespace spraypath {

JointMoveCheck jointMoveClearance(const Obstacles& obstacles, double min_clearance_mm) {
  return [&obstacles, min_clearance_mm](const std::vector<Eigen::Isometry3d>& gun) {
    std::vector<Motion> line;
    line.reserve(gun.size());
    for (const auto& t : gun)
      line.push_back({.kind = Motion::Kind::linear,
                      .role = Motion::Role::travel,
                      .pose = t,
                      .speed_mm_s = 1,
                      .gun = false,
                      .pass = 0,
                      .waypoint = 0});
    const ClearanceResult c = checkMotions(obstacles, line, min_clearance_mm);
    return c.safe ? std::string()
                  : fmt::format("the gun would come {:.1f} mm from the part (at least {:.1f})", c.closest.clearance_mm,
                                c.required_mm);
  };
}

namespace detail {

Belt findBelt(const PointCloud& cloud, const std::optional<Plane>& background, const Eigen::Vector3d& e3, bool facing_sensor) {
  Belt b{.plane = background, .note = "the background plane"};
  if (b.plane && b.plane->normal.dot(e3) < 0)
    b.plane = Plane{-b.plane->normal, -b.plane->offset};  // its normal towards the gun side
  if (b.plane) return b;
  if (facing_sensor) return {.plane = std::nullopt, .note = "unknown (a scan in its sensor's frame)"};
  float lowest = std::numeric_limits<float>::max();
  for (const auto& p : cloud.points) lowest = std::min(lowest, p.z());
  if (lowest >= -1.0f) return {.plane = Plane{}, .note = "z = 0"};
  return {.plane = std::nullopt, .note = "unknown (the cloud reaches below z = 0)"};
}

Clearing clearing(const PointCloud& cloud, const std::optional<Plane>& background, const PartFrame& frame, double spacing,
                  const PlanOptions& o) {
  const Eigen::Vector3d e3 = frame.axes.col(2);
  const Belt belt = findBelt(cloud, background, e3, frame.facing_sensor);
  const Eigen::Vector3d up = belt.plane ? belt.plane->normal : e3;
  const Stopwatch clock;
  const double cell = o.clearance.cellFor(spacing);
  std::vector<Eigen::Vector3f> fixtures = zoneObstaclePoints(o.zones, cell);  // keep-outs the robot must not enter
  if (!fixtures.empty()) fixtures.insert(fixtures.end(), cloud.points.begin(), cloud.points.end());
  Obstacles obstacles(fixtures.empty() ? cloud.points : fixtures, up, belt.plane, cell);
  return {std::move(obstacles), belt.note, clock.ms()};
}

namespace {

// The gun is off this close to a keep-out: as given, or where the film beside a pass falls to
// 10 % of its peak, (1 − y²/A²)^e = 0.1.
double zoneMarginFor(const PlanOptions& o) {
  if (o.zones.margin_mm >= 0) return o.zones.margin_mm;
  const double e = o.spray.crossExponent(), a = o.spray.maxRadius();
  return e > 0 ? a * std::sqrt(1 - std::pow(0.1, 1 / e)) : a;
}

}  // namespace

void keepOutOfTheZones(PlanContext& c) {
  const PlanOptions& o = c.options;
  if (!o.zones.any()) return;
  PlanResult& r = c.result;
  StageTimer timer(r.path.stages, StageId::zones);
  c.zones.emplace(o.zones, zoneMarginFor(o));
  for (const PartSummary& s : r.parts) {
    if (c.part_frames.size() < s.number) c.part_frames.resize(s.number);
    if (s.region == 0) c.part_frames[s.number - 1] = s.frame;
  }
  std::vector<const PartFrame*> frames;
  for (std::size_t n = 1; n <= c.part_frames.size(); ++n) frames.push_back(c.partFrame(n));
  std::size_t waypoints = 0;
  for (const auto& p : r.path.passes) waypoints += p.waypoints.size();
  ZoneResult z = keepOutOfZones(r.path, *c.zones, frames);
  for (PartSummary& s : r.parts)
    s.passes = static_cast<std::size_t>(std::count_if(r.path.passes.begin(), r.path.passes.end(),
                                                      [&](const Pass& p) { return p.part == s.number && p.region == s.region; }));
  r.diagnostics.insert(r.diagnostics.end(), z.diagnostics.begin(), z.diagnostics.end());
  timer.done(waypoints, z.waypoints_off,
             fmt::format("{} zone(s){}, gun off within {:.1f} mm: {} segments off, {} pass(es) taken out", o.zones.zones.size(),
                         o.zones.mask.empty() ? "" : " and a mask", c.zones->margin(), z.waypoints_off, z.passes_dropped));
  if (r.path.passes.empty())
    throw Error(ErrorKind::bad_input,
                "the keep-out and paint-only zones leave nothing to paint: every pass runs within the zone margin "
                "(zone_margin_mm) of a keep-out or outside the paint-only zones; check their frame and coordinates");
}

CoatingOptions coatingOptionsFor(const PlanOptions& o, double speed) {
  CoatingOptions c = o.coating;
  c.gun_speed_mm_s = speed;
  c.standoff_mm = o.pose.standoff_mm;
  if (c.target_thickness_um == 0) c.target_thickness_um = o.target_thickness_um;
  if (o.brushes) c.flow_scale = {1, o.brushes->flowScale(BrushUse::edge), o.brushes->flowScale(BrushUse::hole_edge)};
  return c;
}

// The obstacles are the planned cloud (less isolated points; debris and unplanned parts
// included) and the belt; the first part's map, where it was built beside its raster.
void checkClearance(PlanContext& c) {
  PlanResult& r = c.result;
  const PlanOptions& o = c.options;
  PartPlan& first = c.planned.front();
  const bool beside = first.clearing.has_value();
  c.clearing =
      beside ? std::move(first.clearing) : clearing(c.obstacleCloud(), c.pre.background_plane, r.frame, r.point_spacing_mm, o);
  const Clearing& clear = *c.clearing;
  StageReport& map_row = r.path.stages.emplace_back(
      StageReport{StageId::obstacle_map, clear.build_ms, c.obstacleCloud().size(), clear.obstacles.cells(),
                  fmt::format("height map of {:.1f} mm cells{}", clear.obstacles.cell(),
                              beside ? ", built beside the raster and the edge geometry" : "")});
  map_row.beside = beside && first.side_by_side;
  secureThePath(c);
  sayFastAxisTurns(c.result, c.options.pose.max_axis_turn_deg_per_mm);
}

void sayFastAxisTurns(PlanResult& r, double bound) {
  if (bound <= 0) return;
  std::vector<std::size_t> fast;
  double fastest = 0;
  for (std::size_t p = 0; p < r.path.passes.size(); ++p) {
    const double turn = fastestAxisTurn(r.path.passes[p]);
    if (turn > 1.05 * bound) fast.push_back(p), fastest = std::max(fastest, turn);
  }
  if (fast.empty()) return;
  r.diagnostics.push_back(
      {DiagnosticCode::axis_turn_fast,
       fmt::format("the spray axis turns up to {:.2f}°/mm of gun travel along {} pass(es) (first: pass {}), faster than "
                   "max_axis_turn_deg_per_mm = {}: smoothing it more would tilt the gun past max_axis_smoothing_deg; the "
                   "wrist follows it slower there",
                   fastest, fast.size(), fast.front() + 1, bound),
       {{"passes", static_cast<double>(fast.size())}, {"fastest_deg_per_mm", fastest}, {"bound_deg_per_mm", bound}}});
}

void secureThePath(PlanContext& c) {
  PlanResult& r = c.result;
  const PlanOptions& o = c.options;
  const Clearing& clear = *c.clearing;
  StageTimer timer(r.path.stages, StageId::clearance);
  r.clearance = secureToolPath(r.path, clear.obstacles, o.minClearance(), r.gun_speed_mm_s, o.motion, o.clearance);
  const ClearanceResult& cr = r.clearance;
  r.path.safe = cr.safe;
  r.diagnostics.insert(r.diagnostics.end(), cr.diagnostics.begin(), cr.diagnostics.end());
  timer.done(cr.motions, cr.violations(),
             fmt::format("min {:.1f} mm of {:.1f} required ({} move, pass {}), {} waypoints moved back, {} tilted, {} cut, "
                         "{} edge passes left out, travel at {:.1f} mm, belt {}, {} queries{}",
                         cr.closest.clearance_mm, cr.required_mm, toString(cr.closest.role), cr.closest.pass + 1,
                         cr.moved_waypoints, cr.tilted_waypoints, cr.cut_waypoints, cr.dropped_passes, cr.travel_height_mm,
                         clear.belt_note, cr.queries, cr.safe ? "" : ": UNSAFE"));
  if (!cr.safe)
    r.diagnostics.push_back(
        {DiagnosticCode::unsafe_path,
         fmt::format("unsafe path: {} of {} motions come closer than {:.1f} mm to the part{}", cr.violations(), cr.motions,
                     cr.required_mm, cr.problems.empty() ? "" : " — first: " + cr.problems.front()),
         {{"violations", static_cast<double>(cr.violations())},
          {"motions", static_cast<double>(cr.motions)},
          {"required_clearance_mm", cr.required_mm},
          {"closest_mm", cr.closest.clearance_mm}}});
}

namespace {

// The share of (a stride sample of at most 20000 of) the part's points within `reach` (strictly) of
// the surface point of a waypoint that starts or ends a spraying segment, of those the zones leave
// the gun on over. O(samples log waypoints).
double coverageOf(const PointCloud& cloud, const std::vector<const Pass*>& passes, double reach, const ZoneMap* zones,
                  const PartFrame* frame) {
  std::vector<Eigen::Vector3f> sprayed;
  for (const Pass* p : passes)
    for (std::size_t i = 0; i < p->waypoints.size(); ++i)
      if (p->waypoints[i].spray || (i > 0 && p->waypoints[i - 1].spray))
        sprayed.push_back(p->waypoints[i].surface_point.cast<float>());
  if (cloud.empty()) return 0;
  if (sprayed.empty()) sprayed.emplace_back(Eigen::Vector3f::Constant(1e18f));  // reaches nothing
  const KdTree tree(sprayed);
  const std::size_t stride = std::max<std::size_t>(1, cloud.size() / 20000);
  const auto all = static_cast<std::ptrdiff_t>((cloud.size() + stride - 1) / stride);
  std::size_t in = 0, counted = 0;
  // Any sprayed point within reach will do: the search stops at the first (about one leaf).
#pragma omp parallel for schedule(static) reduction(+ : in, counted)
  for (std::ptrdiff_t t = 0; t < all; ++t) {
    const Eigen::Vector3f& p = cloud.points[static_cast<std::size_t>(t) * stride];
    if (zones && zones->blocking(p.cast<double>(), frame)) continue;  // where the zones leave the gun off
    ++counted;
    in += tree.countWithin(p, static_cast<float>(reach), 1);
  }
  return counted > 0 ? static_cast<double>(in) / static_cast<double>(counted) : 1.0;
}

// The k-th planned unit's cloud as planned (what its gun can see).
const PointCloud& partCloud(const PlanContext& c, std::size_t k) {
  return c.planned[k].visible ? *c.planned[k].visible : *c.planned[k].cloud;
}

// A wall whose passes reach too little of it is still written (its band is better than none), said so.
void sayWallPartlyCovered(const PartSummary& s, double min_coverage, Diagnostics& out) {
  out.push_back({DiagnosticCode::wall_partly_covered,
                 fmt::format("part {}: wall {}: its passes reach {:.1f} % of its {:.0f} mm² ({:.1f} % wanted): a sparse or "
                             "ragged wall; the rest is left to the top's overspray",
                             s.number, s.region, 100 * s.coverage, s.area_mm2, 100 * min_coverage),
                 {{"coverage", s.coverage}, {"area_mm2", s.area_mm2}, {"region", static_cast<double>(s.region)}},
                 s.number});
}

}  // namespace

// Each part's share within reach of its spraying passes; a path that leaves most of a part
// unpainted is no path: it is refused instead of written. Also the cloud the film lies on.
void checkCoverage(PlanContext& c) {
  PlanResult& r = c.result;
  const PlanOptions& o = c.options;
  const bool any_hidden =
      std::any_of(c.planned.begin(), c.planned.end(), [](const PartPlan& p) { return p.visible.has_value(); });
  if (any_hidden && c.several())
    for (std::size_t k = 0; k < c.planned.size(); ++k)
      c.visible_storage.points.insert(c.visible_storage.points.end(), partCloud(c, k).points.begin(),
                                      partCloud(c, k).points.end());
  c.seen = !any_hidden ? c.cloud : c.several() ? &c.visible_storage : &*c.planned.front().visible;
  r.planned_points = c.seen->size();

  StageTimer timer(r.path.stages, StageId::coverage);
  const double reach = 0.7 * o.spray.acrossRadius();
  const PartSummary* worst = nullptr;
  for (std::size_t i = 0; i < r.parts.size(); ++i) {
    PartSummary& s = r.parts[i];
    std::vector<const Pass*> own_passes;
    for (const auto& p : r.path.passes)
      if (p.part == s.number && p.region == s.region) own_passes.push_back(&p);
    s.coverage = coverageOf(partCloud(c, c.order[i]), own_passes, reach, c.zones ? &*c.zones : nullptr, c.partFrame(s.number));
    if (s.region > 0 && s.coverage < o.min_coverage) {
      if (!s.unreachable_by_robot) sayWallPartlyCovered(s, o.min_coverage, r.diagnostics);  // else region_unreachable said it
    } else if (!worst || s.coverage < worst->coverage) {
      worst = &s;
    }
  }
  if (!worst) worst = &r.parts.front();  // walls only (a top too small to plan)
  r.coverage = worst->coverage;
  timer.done(c.seen->size(), r.path.waypointCount(),
             fmt::format("{:.1f} % of the {} within {:.1f} mm of a spraying pass", 100 * r.coverage,
                         r.parts.size() > 1 ? fmt::format("least covered part ({})", worst->number) : "part", reach));
  if (o.min_coverage > 0 && o.edges.mode != EdgeMode::only && r.path.safe.value_or(true) && r.coverage < o.min_coverage)
    throw Error(ErrorKind::bad_input,
                fmt::format("the path reaches only {:.1f} % of {} ({} passes; {:.1f} % wanted, within {:.1f} mm of a spraying "
                            "pass): the scan may be too sparse to slice (point spacing {:.1f} mm), or in other units "
                            "(--input-units); --min-coverage 0 writes the path anyway",
                            100 * r.coverage,
                            r.parts.size() > 1 ? fmt::format("part {} of {}", worst->number, r.pieces) : std::string("the part"),
                            worst->passes, 100 * o.min_coverage, reach, r.point_spacing_mm));
}

namespace {

// Gun speeds from the film of this path on this part (the film at the planned speeds from the
// model), applied to the path; what the solve did.
PlanResult::Optimisation optimiseTheSpeeds(PlanContext& c, const CoatingGeometry& g, const CoatingOptions& co) {
  PlanResult& r = c.result;
  const PlanOptions& o = c.options;
  StageTimer timer(r.path.stages, StageId::film_optimisation);
  const FilmModel model = filmModel(*c.seen, g, r.path, o.spray, co, o.film_model);
  SpeedOptions so = o.speeds;
  if (so.target_um == 0) so.target_um = co.target_thickness_um;
  const Eigen::VectorXd planned_film = model.film(model.dwell());
  const std::vector<float> film(planned_film.data(), planned_film.data() + planned_film.size()),
      area(model.area_mm2.begin(), model.area_mm2.end());
  PlanResult::Optimisation opt{.speeds = optimiseSpeeds(model, r.path, r.gun_speed_mm_s, so),
                               .surface_before = coatingFigures(film, area, {}, co.target_thickness_um),
                               .interior_before = coatingFigures(film, area, model.interior, co.target_thickness_um),
                               .samples = model.samples.size(),
                               .segments = model.segments.size(),
                               .nonzeros = static_cast<std::size_t>(model.rate.nonZeros())};
  applySpeeds(r.path, model, opt.speeds);
  const SpeedResult& sr = opt.speeds;
  timer.done(model.samples.size(), model.segments.size(),
             fmt::format("gun speed of {} segments on {} samples ({} non-zeros): RMS off {:.2f} µm {:.2f} -> "
                         "{:.2f} µm, {:.0f}-{:.0f} mm/s, {} sweeps",
                         model.segments.size(), model.samples.size(), opt.nonzeros, sr.target_um, sr.rms_before_um,
                         sr.rms_after_um, sr.min_speed_used_mm_s, sr.max_speed_used_mm_s, sr.sweeps));
  return opt;
}

}  // namespace

// Each planned unit's share of the film (several units: regions, parts), against the target or the
// whole surface's mean: its own points found in the film's cloud by their coordinates (every
// unit's points are the film cloud's, as planned).
namespace {

// Each planned unit's points found in the film's cloud by their coordinates (every unit's points
// are the film cloud's, as planned): calls `each(unit, film cloud index)`.
template <typename Each>
void forEachUnitPoint(const PlanContext& c, Each&& each) {
  struct Key {
    std::size_t operator()(const Eigen::Vector3f& p) const {
      std::size_t h = 0;
      for (int k = 0; k < 3; ++k) h = h * 1000003u ^ std::hash<float>{}(p[k]);
      return h;
    }
  };
  std::unordered_map<Eigen::Vector3f, std::uint32_t, Key> at;
  at.reserve(c.seen->size());
  for (std::uint32_t i = 0; i < c.seen->size(); ++i) at.emplace(c.seen->points[i], i);
  for (std::size_t i = 0; i < c.order.size(); ++i)
    for (const auto& p : partCloud(c, c.order[i]).points)
      if (const auto it = at.find(p); it != at.end()) each(i, it->second);
}

// With zones: the film cloud's points not to be painted, each against its part's frame.
std::vector<std::uint8_t> keptOutPoints(const PlanContext& c) {
  const PointCloud& cloud = *c.seen;
  std::vector<const PartFrame*> frame(cloud.size(), nullptr);
  const bool by_part = std::any_of(c.options.zones.zones.begin(), c.options.zones.zones.end(),
                                   [](const Zone& z) { return z.frame == Zone::Frame::part; });
  if (by_part)
    forEachUnitPoint(c, [&](std::size_t unit, std::uint32_t i) { frame[i] = c.partFrame(c.result.parts[unit].number); });
  return keptOutMask(cloud.points, *c.zones, frame);
}

}  // namespace

void figureEachUnit(PlanContext& c) {
  PlanResult& r = c.result;
  if (!r.coating || c.planned.size() < 2) return;
  const CoatingResult& film = *r.coating;
  std::vector<std::vector<std::uint8_t>> mine(c.order.size());
  forEachUnitPoint(c, [&](std::size_t unit, std::uint32_t i) {
    if (mine[unit].empty()) mine[unit].assign(c.seen->size(), 0);
    mine[unit][i] = film.on_surface[i] && (film.kept_out.empty() || !film.kept_out[i]);
  });
  for (std::size_t i = 0; i < c.order.size(); ++i) {
    if (mine[i].empty()) mine[i].assign(c.seen->size(), 0);
    r.parts[i].film = coatingFigures(film.thickness_um, film.area_mm2, mine[i],
                                     c.options.target_thickness_um > 0 ? c.options.target_thickness_um : film.surface.mean_um);
  }
}

void predictFilm(PlanContext& c) {
  const PlanOptions& o = c.options;
  if (!o.simulate && o.optimise != FilmOptimisation::film) return;
  PlanResult& r = c.result;
  CoatingOptions co = coatingOptionsFor(o, r.gun_speed_mm_s);
  const auto split = std::find_if(c.units.begin(), c.units.end(), [](const PartUnits& u) { return u.split; });
  if (split != c.units.end()) co.all_round = true, co.up = split->up;  // walls painted from their sides
  // The surface the film lies on, shared by the film model and the simulation: the one pass
  // placement figured on a single part (the same cloud) when the path's gun is on the same side.
  std::optional<CoatingGeometry> g;
  if (!c.several() && c.planned.front().geometry && c.planned.front().geometry->sameGunSide(r.path)) {
    g = std::move(c.planned.front().geometry);
  } else {
    std::optional<KdTree> seen_index;  // the planning index where it covers exactly the film's cloud
    const KdTree& si = c.seen == c.cloud && c.tree ? *c.tree : seen_index.emplace(c.seen->points);
    g = coatingGeometry(*c.seen, si, r.point_spacing_mm, r.path, o.spray, co);
  }
  if (c.zones) g->kept_out = keptOutPoints(c);
  if (o.optimise == FilmOptimisation::film) r.optimisation = optimiseTheSpeeds(c, *g, co);
  r.coating = simulateCoating(*c.seen, std::move(*g), r.path, o.spray, co);

  figureEachUnit(c);
  r.path.stages.insert(r.path.stages.end(), r.coating->stages.begin(), r.coating->stages.end());
  r.diagnostics.insert(r.diagnostics.end(), r.coating->diagnostics.begin(), r.coating->diagnostics.end());
  const CoatingFigures& in = r.coating->interior_figures;
  if (in.points > 0 && !(in.cv <= o.film_cv_tolerance))  // no interior: the coating stage says so (film_no_interior)
    r.diagnostics.push_back(
        {DiagnosticCode::film_uneven,
         fmt::format("film: the predicted interior CV is {:.1f} %, above the {:.1f} % tolerance (mean {:.1f} µm, "
                     "min {:.1f} µm): the path does not coat this part evenly",
                     100 * in.cv, 100 * o.film_cv_tolerance, in.mean_um, in.min_um),
         {{"interior_cv", in.cv}, {"cv_tolerance", o.film_cv_tolerance}, {"mean_um", in.mean_um}, {"min_um", in.min_um}}});
}

void reportOptionsUsed(PlanContext& c) {
  const std::vector<ResolvedOption> resolved = resolvedOptions(c.result, c.options);
  if (resolved.empty()) return;
  std::string note;
  for (const auto& v : resolved) note += fmt::format("{}{} {} -> {}", note.empty() ? "" : "; ", v.key, v.given, v.used);
  c.result.path.stages.push_back({StageId::options_used, 0.0, 0, 0, note});
}

void judge(PlanContext& c) {
  PlanResult& r = c.result;
  if (r.cell && r.cell->verdict != Verdict::ok) {  // a side's own verdict (plan_cell.cpp), or no split
    r.verdict = r.cell->verdict;
    r.verdict_message = r.cell->verdict_message;
  } else if (r.path.safe && !*r.path.safe) {
    const ClearanceResult& cr = r.clearance;
    r.verdict = Verdict::unsafe;
    r.verdict_message = fmt::format(
        "unsafe path: {} of {} motions come closer than {:.1f} mm to the part (closest {:.1f} mm, "
        "{} move of pass {})",
        cr.violations(), cr.motions, cr.required_mm, cr.closest.clearance_mm, toString(cr.closest.role), cr.closest.pass + 1);
  } else if (r.robot && !r.robot->feasible) {
    std::string passes;
    for (const PassJoints& pj : r.robot->passes)
      if (!pj.feasible) passes += fmt::format("{}{}", passes.empty() ? "" : ", ", pj.pass + 1);
    r.verdict = Verdict::unreachable;
    r.verdict_message = fmt::format(
        "{} cannot run the path: {} of {} waypoints, on passes {}, are out of its reach, joint "
        "limits or one configuration (the JSON's robot block lists them){}",
        c.options.robot->name, r.robot->infeasible_waypoints, r.robot->waypoints, passes,
        r.belt ? fmt::format(" on the moving belt: {}", r.belt->problem) : "");
  } else if (r.robot && !r.robot_moves_problem.empty()) {
    r.verdict = Verdict::moves_unreachable;
    r.verdict_message = fmt::format("{} reaches every waypoint but cannot run the program's moves: {}", c.options.robot->name,
                                    r.robot_moves_problem);
  } else if (r.links && !r.links->safe) {
    const LinkClearanceResult& l = *r.links;
    r.verdict = Verdict::unsafe;
    r.verdict_message = fmt::format(
        "unsafe program: {}'s links come closer than {:.1f} mm to the part or the belt on {} "
        "motions (closest: {})",
        c.options.robot->name, l.required_mm, l.unsafe_motions.size(), l.problems.front());
  }
}

}  // namespace detail
}  // namespace spraypath
