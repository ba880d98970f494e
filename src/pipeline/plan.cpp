#include "spraypath/plan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "plan_steps.hpp"
#include "spraypath/error.hpp"
#include "spraypath/threads.hpp"

namespace spraypath {

void OutlierOptions::validate() const {
  if (!(radius_spacings >= 0) || !std::isfinite(radius_spacings))
    throw Error(ErrorKind::usage, fmt::format("outlier radius must be >= 0 point spacings, got {}", radius_spacings));
  if (min_neighbors < 1 || min_neighbors > 64)
    throw Error(ErrorKind::usage, fmt::format("outlier neighbours must be in [1, 64], got {}", min_neighbors));
  if (!(debris_share >= 0 && debris_share < 1))
    throw Error(ErrorKind::usage, fmt::format("debris share must be in [0, 1), got {}", debris_share));
}

std::string_view toString(FilmOptimisation mode) { return mode == FilmOptimisation::film ? "film" : "off"; }

namespace {
constexpr std::array<std::string_view, 5> kVerdictNames{"ok", "unsafe", "unreachable", "moves_unreachable",
                                                        "too_long_for_window"};
}  // namespace

std::string_view toString(Verdict verdict) { return kVerdictNames.at(static_cast<std::size_t>(verdict)); }

std::optional<Verdict> parseVerdict(std::string_view name) {
  for (std::size_t k = 0; k < kVerdictNames.size(); ++k)
    if (kVerdictNames[k] == name) return static_cast<Verdict>(k);
  return std::nullopt;
}

void PlanOptions::validate() const {
  feasibility.validate();
  cycle.validate();
  if (robot) robot->validate();
  if (cell) {
    cell->validate();
    if (robot) throw Error(ErrorKind::usage, "plan: a cell and a robot: the cell names its robots (give one of them)");
    if (tracking) throw Error(ErrorKind::usage, "plan: a cell with conveyor tracking is not supported yet (plan it static)");
  }
  if (tracking) {
    tracking->conveyor.validate();
    if (!robot) throw Error(ErrorKind::usage, "plan: tracking with the robot model needs the robot (PlanOptions::robot)");
    if (!(tracking->conveyor.speed_mm_s > 0))
      throw Error(ErrorKind::usage, "plan: following the part on the belt needs the belt speed (conveyor speed_mm_s > 0)");
    if (!std::isfinite(tracking->trigger.belt_mm))
      throw Error(ErrorKind::usage, "plan: the part's trigger (belt position) must be a finite number");
  }
  if (brushes) brushes->validate();
  for (const ScanGap& g : scan_gaps)
    if (!std::isfinite(g.from_mm) || !std::isfinite(g.to_mm) || !(g.from_mm < g.to_mm))
      throw Error(ErrorKind::usage,
                  fmt::format("a scan gap must run from a belt position to a later one, got {} to {} mm", g.from_mm, g.to_mm));
  preprocess.validate();
  mesh.validate();
  outliers.validate();
  visibility.validate();
  region.validate();
  frame.validate();
  slice.validate();
  spline.validate();
  normals.validate();
  PoseOptions p = pose;
  p.margin_mm = effectiveMargin();
  p.validate();
  if (!(gun_speed_mm_s > 0) || !std::isfinite(gun_speed_mm_s))
    throw Error(ErrorKind::usage, fmt::format("gun speed must be > 0 mm/s, got {}", gun_speed_mm_s));
  spray.validate();
  spacing.validate();
  coating.validate();
  if (!(target_thickness_um >= 0) || !std::isfinite(target_thickness_um))
    throw Error(ErrorKind::usage, fmt::format("target thickness must be >= 0 µm, got {}", target_thickness_um));
  if (!std::isfinite(margin_mm)) throw Error(ErrorKind::usage, "margin must be finite");
  edges.validate();
  if (min_clearance_mm && (!(*min_clearance_mm > 0) || !std::isfinite(*min_clearance_mm)))
    throw Error(ErrorKind::usage, fmt::format("minimum clearance must be > 0 mm, got {}", *min_clearance_mm));
  clearance.validate();
  zones.validate();
  motion.validate();
  speeds.validate();
  film_model.validate();
  placement.validate();
  if (!(min_coverage >= 0 && min_coverage <= 1))
    throw Error(ErrorKind::usage, fmt::format("minimum coverage must be in [0, 1], got {}", min_coverage));
  if (!(film_cv_tolerance > 0 && film_cv_tolerance <= 1))
    throw Error(ErrorKind::usage, fmt::format("film CV tolerance must be in (0, 1], got {}", film_cv_tolerance));
  if (threads < 0 || threads > 1024) throw Error(ErrorKind::usage, fmt::format("threads must be in [0, 1024], got {}", threads));
}

namespace detail {
namespace {

// A part of several that cannot be planned (a fragment too small or too thin to slice) is skipped
// with a diagnostic naming it, as debris is; it stays an obstacle.
void skipPart(PlanContext& c, std::size_t number, const PointCloud& pc, const Error& e) {
  const Aabb box = boundingBox(pc.points);
  const Eigen::Vector3f mid = (box.min + box.max) / 2;
  c.result.diagnostics.push_back(
      {DiagnosticCode::part_skipped,
       fmt::format("part {} of {} ({} points, centred at {:.0f}, {:.0f}, {:.0f} mm) is not planned: {}; it stays an obstacle for "
                   "the clearance check (--part {} plans it alone)",
                   number, c.parts.size(), pc.size(), mid.x(), mid.y(), mid.z(), e.what(), number),
       {{"points", static_cast<double>(pc.size())}, {"x_mm", mid.x()}, {"y_mm", mid.y()}, {"z_mm", mid.z()}},
       number});
}

// A unit's stage rows and diagnostics into the result, labelled where several parts are planned
// ("part N: ") or the part is split into regions ("wall K: ").
void takeLog(PlanContext& c, PartLog& log, std::size_t number, std::size_t region) {
  PlanResult& r = c.result;
  const std::string label = (c.separately ? fmt::format("part {}: ", number) : std::string()) +
                            (region > 0 ? fmt::format("wall {}: ", region) : std::string());
  for (auto& s : log.stages) s.note = label + s.note;
  r.path.stages.insert(r.path.stages.end(), log.stages.begin(), log.stages.end());
  for (auto& d : log.diagnostics) {
    d.message = label + d.message;
    d.part = number;
    r.diagnostics.push_back(std::move(d));
  }
  log = {};
}

// The cloud and index of the k-th chosen part: the plan's where one part is planned, else its own
// points and a view of the index on them (in `units`, which the part's plans refer to).
std::pair<const PointCloud*, const KdTree*> partCloudAndIndex(PlanContext& c, std::size_t k, PartUnits& units, PartLog& log) {
  if (!c.separately) return {c.cloud, c.tree};
  StageTimer timer(log.stages, StageId::planned_index);
  const std::vector<std::uint32_t>& part = c.parts[c.chosen[k]];
  const PointCloud& pc = c.part_clouds.emplace_back(select(*c.kept, part));
  std::vector<std::uint32_t> from = part;
  if (c.kept_from)
    for (auto& i : from) i = (*c.kept_from)[i];
  const KdTree& tree = units.trees.emplace_back(pc.points, *c.indexed, from);
  timer.done(c.kept->size(), pc.size(), fmt::format("the index viewed on the part's {} points", pc.size()));
  return {&pc, &tree};
}

// A wall region that cannot be planned (too narrow or sparse to slice) is left unpainted from its
// side, with a diagnostic.
void skipWall(PartLog& log, const PlanUnit& unit, const Error& e) {
  log.diagnostics.push_back(
      {DiagnosticCode::wall_skipped,
       fmt::format("the wall region of {:.0f} mm² ({} points, facing {:.2f}, {:.2f}, {:.2f}) is not planned from its side: {}",
                   unit.area_mm2, unit.cloud->size(), unit.direction.x(), unit.direction.y(), unit.direction.z(), e.what()),
       {{"area_mm2", unit.area_mm2},
        {"points", static_cast<double>(unit.cloud->size())},
        {"region", static_cast<double>(unit.region)}}});
}

// The bands of a part's walls (planned[walls[i].first], with their options), against its top.
void layWalls(PlanContext& c, const std::vector<std::pair<std::size_t, const PlanOptions*>>& walls,
              std::optional<std::size_t> top, const PointCloud& part, const Eigen::Vector3d& up, PartLog& log) {
  if (walls.empty()) return;
  std::vector<PartPlan*> plans;
  std::vector<const PlanOptions*> options;
  for (const auto& [k, o] : walls) plans.push_back(&c.planned[k]), options.push_back(o);
  layTheWallsBands(plans, options, top ? &c.planned[*top] : nullptr, part, up, beltHeight(c, up), log);
}

// Each chosen part planned on its own (its cloud and index), each of its units (the whole part,
// or its top and walls) in turn; rows and diagnostics labelled. A part of several that cannot be
// planned is skipped (skipPart), a wall that cannot be is left out (skipWall).
void planEachPart(PlanContext& c) {
  PlanResult& r = c.result;
  std::vector<std::size_t> planned_parts;  // the chosen parts that could be planned
  std::optional<Error> first_error;
  for (std::size_t k = 0; k < c.chosen.size(); ++k) {
    PartLog log;
    const std::size_t number = c.parts.empty() ? 1 : c.chosen[k] + 1;
    PartUnits& units = c.units.emplace_back();
    const auto [pc, tree] = partCloudAndIndex(c, k, units, log);
    const std::size_t planned_before = c.planned.size();
    try {
      splitIntoUnits(c, *pc, *tree, units, log);
      std::optional<std::size_t> top;                                 // the part's top, once planned
      std::vector<std::pair<std::size_t, const PlanOptions*>> walls;  // its walls planned, and their options
      for (const PlanUnit& unit : units.units) {
        const bool alone = !c.separately && !units.split;  // the plan's one unit: the whole planned cloud
        const PartInput in{.cloud = *unit.cloud,
                           .tree = *unit.tree,
                           .spacing_mm = unit.spacing_mm > 0 ? unit.spacing_mm : r.point_spacing_mm,
                           .options = *unit.options,
                           .interval_search = r.spacing,
                           .obstacle_cloud = c.obstacleCloud(),
                           .background = c.pre.background_plane,
                           .scanned = alone ? c.scan_verdicts : ScanVerdicts{},
                           .obstacle_map = alone ? ObstacleMapBuild::beside_the_raster : ObstacleMapBuild::at_clearance};
        try {
          PartPlan& p = c.planned.emplace_back(planPart(in, log));
          p.cloud = unit.cloud;
          if (unit.region > 0) walls.emplace_back(c.planned.size() - 1, unit.options);
          if (unit.region == 0) top = c.planned.size() - 1;
          p.summary.number = number, p.summary.region = unit.region;
          p.summary.direction = unit.direction, p.summary.area_mm2 = unit.area_mm2;
          p.summary.unreachable_area_mm2 = unit.unreachable_area_mm2;
          for (auto& pass : p.passes) pass.part = number, pass.region = unit.region;
        } catch (const Error& e) {
          if (unit.region == 0 || e.kind() != ErrorKind::bad_input) throw;
          skipWall(log, unit, e);
        }
        takeLog(c, log, number, unit.region);
      }
      layWalls(c, walls, top, *pc, units.up, log);
      takeLog(c, log, number, 0);
      planned_parts.push_back(c.chosen[k]);
    } catch (const Error& e) {
      c.planned.resize(planned_before);
      if (!c.separately && c.parts.size() <= 1) throw;
      if (!c.separately || e.kind() != ErrorKind::bad_input) {
        const Aabb box = boundingBox(pc->points);
        const Eigen::Vector3f mid = (box.min + box.max) / 2;
        throw Error(e.kind(), fmt::format("part {} of {} ({} points, centred at {:.0f}, {:.0f}, {:.0f} mm): {}; --part N plans "
                                          "one part only",
                                          number, c.parts.size(), pc->size(), mid.x(), mid.y(), mid.z(), e.what()));
      }
      skipPart(c, number, *pc, e);
      if (!first_error) first_error = e;
    }
  }
  if (c.planned.empty())
    throw Error(ErrorKind::bad_input, fmt::format("none of the {} parts of the cloud could be planned; the first: {}",
                                                  c.parts.size(), first_error->what()));
  c.chosen = std::move(planned_parts);
}

// Parts in execution order: the first given, then always the nearest start to the last end.
std::vector<std::size_t> travelOrder(const std::vector<PartPlan>& parts) {
  std::vector<std::size_t> order{0};
  std::vector<bool> done(parts.size(), false);
  done[0] = true;
  while (order.size() < parts.size()) {
    const Eigen::Vector3d end = parts[order.back()].passes.back().waypoints.back().position;
    std::size_t best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < parts.size(); ++k) {
      if (done[k]) continue;
      const double d = (parts[k].passes.front().waypoints.front().position - end).norm();
      if (d < best_d) best_d = d, best = k;
    }
    done[best] = true;
    order.push_back(best);
  }
  return order;
}

// The parts' passes one after another in travel order: the tool path, and the plan's figures of
// its first part.
void assembleParts(PlanContext& c) {
  PlanResult& r = c.result;
  c.order = travelOrder(c.planned);
  for (const std::size_t k : c.order) {
    PartPlan& p = c.planned[k];
    p.summary.passes = p.passes.size();
    for (auto& pass : p.passes) r.path.passes.push_back(std::move(pass));
    r.slice_points += p.slice_points, r.boundary_points += p.boundary_points;
    r.contours.insert(r.contours.end(), p.contours.begin(), p.contours.end());
    r.parts.push_back(p.summary);
  }
  r.frame = c.planned.front().summary.frame;
  r.interval_used_mm = c.planned.front().summary.interval_used_mm;
  r.gun_speed_mm_s = c.planned.front().summary.gun_speed_mm_s;
  makeQuaternionsContinuous(r.path);
}

// The cloud the path was planned on, kept in the result where it is not the input.
void keepPlannedCloud(PlanContext& c) {
  PlanResult& r = c.result;
  const bool any_hidden = c.seen != c.cloud;
  c.own_index.reset(), c.planned_index.reset();  // nothing refers to the clouds any more
  if (any_hidden)
    r.planned_cloud = c.several() ? std::move(c.visible_storage) : std::move(*c.planned.front().visible);
  else if (!c.whole)
    r.planned_cloud = std::move(c.planned_storage);
  else if (!c.cleaned.empty())
    r.planned_cloud = std::move(c.cleaned);
  else if (c.preprocessed)
    r.planned_cloud = std::move(c.pre.cloud);
  else if (c.options.simulate)
    r.planned_cloud = c.input;
}

PlanResult planWith(const PointCloud& input, const PlanOptions& o, const PlanCache& cache) {
  o.validate();
  const ScopedThreads threads(o.threads);  // every parallel stage below, on this thread
  PlanContext c{.input = input, .options = o, .cache = cache};
  // Prepare the cloud.
  preprocessCloud(c);
  indexCloud(c);
  checkSensorAgreement(c);
  dropIsolatedPoints(c);
  findParts(c);
  viewPlannedPoints(c);
  searchInterval(c);
  // Plan each part: pose, raster ∥ edges ∥ obstacle map, placement, pass assembly, speeds.
  planEachPart(c);
  assembleParts(c);
  // Finish: zones, clearance, robot, coverage, film, options used.
  keepOutOfTheZones(c);
  checkClearance(c);
  if (o.robot) runOnRobot(c);
  if (o.cell) runOnCell(c);
  checkCoverage(c);
  predictFilm(c);
  reportOptionsUsed(c);
  judge(c);
  keepPlannedCloud(c);
  return std::move(c.result);
}

}  // namespace
}  // namespace detail

PlanResult plan(const PointCloud& cloud, const PlanOptions& options) { return detail::planWith(cloud, options, {}); }

PlanResult plan(const PointCloud& cloud, const PlanOptions& options, const PlanCache& cache) {
  return detail::planWith(cloud, options, cache);
}

std::vector<ResolvedOption> resolvedOptions(const PlanResult& r, const PlanOptions& o) {
  std::vector<ResolvedOption> out;
  if (r.parts.empty()) return out;
  const PartSummary& first = r.parts.front();
  auto differs = [&](auto get) {
    return std::any_of(r.parts.begin(), r.parts.end(), [&](const PartSummary& s) { return get(s) != get(first); });
  };
  auto perPart = [&](bool d) {
    return d ? fmt::format(" (part {}; each part's in the parts block)", first.number) : std::string();
  };
  auto num = [](double v) { return fmt::format("{:.6g}", v); };
  // Pass placement by simulation kept another layout than the configured one.
  const PlacementCandidate* placed =
      first.placement && first.placement->chosen > 0 ? &first.placement->candidates[first.placement->chosen] : nullptr;
  const std::string by_film = placed ? "pass placement: the most even film of the layouts simulated on the part (" +
                                           placed->describe() + "; the parts block lists them)"
                                     : std::string();
  if (first.edges != o.edges.mode)
    out.push_back({"edges", std::string(toString(o.edges.mode)), std::string(toString(first.edges)),
                   (placed && placed->edges == EdgeChoice::none
                        ? by_film
                        : std::string("the part is smaller than the spray footprint: the raster with the full margin alone")) +
                       perPart(differs([](const PartSummary& s) { return s.edges; }))});
  if (placed && placed->edges == EdgeChoice::outer_only)
    out.push_back({"edges", std::string(toString(o.edges.mode)), "outer rim only", by_film});
  if (first.interval_used_mm > 0 && (o.auto_interval || std::abs(first.interval_used_mm - o.slice.interval_mm) > 1e-9)) {
    const bool d = differs([](const PartSummary& s) { return s.interval_used_mm; });
    out.push_back(
        {"path_interval_mm", o.auto_interval ? "auto" : num(o.slice.interval_mm), num(first.interval_used_mm),
         placed && (placed->planes > 0 || placed->even)
             ? by_film + perPart(d)
             : (o.auto_interval && r.spacing
                    ? fmt::format("the fewest passes whose raster CV stays within {:.1f} % (at most {:.6g} mm, CV {:.2f} %), ",
                                  100 * o.spacing.tolerance, r.spacing->interval_mm, 100 * r.spacing->cv)
                    : std::string()) +
                   "the part's extent divided into equal intervals no larger" + perPart(d)});
  }
  if (o.margin_mm < 0 && first.edges != EdgeMode::only)
    out.push_back({"margin_mm", "auto", num(first.margin_used_mm),
                   (placed && placed->margin_mm >= 0 ? by_film
                    : first.edges == EdgeMode::off
                        ? std::string("the footprint's radius along the pass: the raster alone paints the rim")
                        : std::string("a quarter of the footprint's radius along the pass: edge passes paint the rim band")) +
                       perPart(differs([](const PartSummary& s) { return s.margin_used_mm; }))});
  if (placed && placed->edge_offset_mm && first.edges != EdgeMode::off)
    out.push_back(
        {"edge_offset_mm", o.edges.offset_mm ? num(*o.edges.offset_mm) : "auto", num(*placed->edge_offset_mm), by_film});
  else if (!o.edges.offset_mm && first.edges != EdgeMode::off)
    out.push_back({"edge_offset_mm", "auto", num(o.spray.acrossRadius() / 2), "half the footprint's radius across the pass"});
  if (placed && placed->edge_tilt_deg && placed->edges != EdgeChoice::none && first.edges != EdgeMode::off)
    out.push_back({"edge_tilt_deg", num(o.edges.tilt_deg), num(*placed->edge_tilt_deg), by_film});
  if (!o.min_clearance_mm) out.push_back({"min_clearance_mm", "auto", num(o.minClearance()), "half the standoff"});
  if (o.target_thickness_um > 0 && first.gun_speed_mm_s != o.gun_speed_mm_s)
    out.push_back({"gun_speed_mm_s", num(o.gun_speed_mm_s), num(first.gun_speed_mm_s),
                   fmt::format("for {:.6g} µm of dry film at {:.6g} ml/min on the interval used", o.target_thickness_um,
                               o.spray.deposition_rate_ml_min) +
                       perPart(differs([](const PartSummary& s) { return s.gun_speed_mm_s; }))});
  if (r.optimisation) {
    const SpeedResult& sr = r.optimisation->speeds;
    out.push_back({"gun_speed_mm_s", num(first.gun_speed_mm_s),
                   fmt::format("{:.1f}-{:.1f}", sr.min_speed_used_mm_s, sr.max_speed_used_mm_s),
                   fmt::format("optimise film: a speed per spraying segment (speed_mm_s of its waypoint) for {:.2f} µm over "
                               "the whole facing surface",
                               sr.target_um)});
  }
  return out;
}

FilmCloud filmCloud(const PointCloud& scan, const PlanOptions& options) {
  PlanOptions o = options;
  o.simulate = false, o.optimise = FilmOptimisation::off, o.min_coverage = 0;
  o.auto_interval = false;  // the cloud does not depend on the passes: no placement by simulation
  PlanResult r = plan(scan, o);
  FilmCloud out{std::move(r.planned_cloud), r.point_spacing_mm};
  if (out.cloud.empty()) out.cloud = scan;  // plan() leaves it empty when it is the input
  return out;
}

PointCloud clearanceObstacles(const PointCloud& scan, const PlanOptions& o) {
  o.validate();
  PointCloud cloud = o.preprocess.enabled() ? preprocess(scan, o.preprocess).cloud : scan;
  if (o.outliers.radius_spacings <= 0 || cloud.size() < 3) return cloud;
  const KdTree tree(cloud.points);
  const double spacing = medianSpacing(tree);
  if (!(spacing > 0)) return cloud;
  const RadiusOptions isolated{.radius_mm = o.outliers.radius_spacings * spacing, .min_neighbors = o.outliers.min_neighbors};
  return select(cloud, indicesWhere(radiusInliers(cloud, tree, isolated)));  // as plan() drops isolated points
}

}  // namespace spraypath
