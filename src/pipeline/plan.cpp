#include "spraypath/plan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <exception>
#include <limits>

#include "spraypath/error.hpp"
#include "spraypath/clusters.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/placement.hpp"
#include "spraypath/visibility.hpp"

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

void PlanOptions::validate() const {
  feasibility.validate();
  cycle.validate();
  if (robot) robot->validate();
  if (brushes) brushes->validate();
  preprocess.validate();
  mesh.validate();
  outliers.validate();
  visibility.validate();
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
  motion.validate();
  speeds.validate();
  film_model.validate();
  placement.validate();
  if (!(min_coverage >= 0 && min_coverage <= 1))
    throw Error(ErrorKind::usage, fmt::format("minimum coverage must be in [0, 1], got {}", min_coverage));
  if (!(film_cv_tolerance > 0 && film_cv_tolerance <= 1))
    throw Error(ErrorKind::usage, fmt::format("film CV tolerance must be in (0, 1], got {}", film_cv_tolerance));
}

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
}  // namespace

namespace {
// Isolated points: fewer than min_neighbors others within radius_spacings point spacings.
std::vector<bool> isolatedInliers(const PointCloud& cloud, const KdTree& tree, double spacing_mm, const OutlierOptions& o) {
  RadiusOptions ro;
  ro.radius_mm = o.radius_spacings * spacing_mm;
  ro.min_neighbors = o.min_neighbors;
  return radiusInliers(cloud, tree, ro);
}

// What the gun must clear, for a part posed as `frame`: the cloud and the belt (the background
// plane, else z = 0 when the cloud lies on it, as in the base frame of a scan from the line), and
// how the belt was found.
struct Clearing {
  Obstacles obstacles;
  const char* belt_note;
  double build_ms = 0;  // building the obstacle map took
};
Clearing clearing(const PointCloud& cloud, const std::optional<Plane>& background, const PartFrame& frame, double spacing,
                  const PlanOptions& o) {
  std::optional<Plane> belt = background;
  const Eigen::Vector3d e3 = frame.axes.col(2);
  const char* belt_note = "the background plane";
  if (belt && belt->normal.dot(e3) < 0) belt = Plane{-belt->normal, -belt->offset};  // its normal towards the gun side
  if (!belt && frame.facing_sensor) {
    belt_note = "unknown (a scan in its sensor's frame)";
  } else if (!belt) {
    float lowest = std::numeric_limits<float>::max();
    for (const auto& p : cloud.points) lowest = std::min(lowest, p.z());
    if (lowest >= -1.0f)
      belt = Plane{}, belt_note = "z = 0";
    else
      belt_note = "unknown (the cloud reaches below z = 0)";
  }
  const Eigen::Vector3d up = belt ? belt->normal : e3;
  const auto t0 = Clock::now();
  Obstacles obstacles(cloud.points, up, belt, o.clearance.cellFor(spacing));
  return {std::move(obstacles), belt_note, msSince(t0)};
}

}  // namespace

JointMoveCheck jointMoveClearance(const Obstacles& obstacles, double min_clearance_mm) {
  return [&obstacles, min_clearance_mm](const std::vector<Eigen::Isometry3d>& gun) {
    std::vector<Motion> line;
    for (const auto& t : gun) line.push_back({Motion::Kind::linear, Motion::Role::travel, t, 1, false, 0, 0});
    const ClearanceResult c = checkMotions(obstacles, line, min_clearance_mm);
    return c.safe ? std::string()
                  : fmt::format("the gun would come {:.1f} mm from the part (at least {:.1f})", c.closest.clearance_mm,
                                c.required_mm);
  };
}

namespace {

// The robot feasibility stage; where every pass runs, its orientations (turned about the spray
// axis) go into the path, so the program takes the joint values checked here.
void runsOnTheRobot(PlanResult& r, const PlanOptions& o, const Obstacles& obstacles) {
  FeasibilityOptions fo = o.feasibility;
  const bool round = std::abs(o.spray.acrossRadius() - o.spray.alongRadius()) <= 1e-9 * o.spray.acrossRadius();
  if (!round) fo.max_spin_deg = 0;  // an elliptical footprint turned would lay another film
  FeasibilityResult f = checkFeasibility(r.path, *o.robot, fo);
  if (f.feasible)
    for (const PassJoints& pj : f.passes)
      for (std::size_t k = 0; k < pj.orientations.size(); ++k)
        r.path.passes[pj.pass].waypoints[k].orientation = pj.orientations[k];
  if (f.feasible) makeQuaternionsContinuous(r.path);
  r.path.stages.insert(r.path.stages.end(), f.stages.begin(), f.stages.end());
  r.diagnostics.insert(r.diagnostics.end(), f.diagnostics.begin(), f.diagnostics.end());
  if (f.feasible) {  // the moves between the passes, and the time of it all
    const auto t0 = Clock::now();
    const std::vector<Motion> motions = motionList(r.path, r.gun_speed_mm_s, o.motion);
    // A gun-off move run as a joint move: its gun path checked against the scan, as every move is.
    ProgramJoints joints = programJoints(motions, f, *o.robot, jointMoveClearance(obstacles, o.minClearance()));
    if (!joints.complete) {
      r.robot_moves_problem = joints.problem;
      r.diagnostics.push_back(
          {DiagnosticCode::robot_infeasible,
           fmt::format("the program's moves leave {}'s reach or joint limits: {}", o.robot->name, joints.problem),
           {}});
    } else {
      CycleTimeResult c = cycleTime(motions, joints, *o.robot, o.cycle);
      c.stages.front().ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      r.path.stages.insert(r.path.stages.end(), c.stages.begin(), c.stages.end());
      r.diagnostics.insert(r.diagnostics.end(), c.diagnostics.begin(), c.diagnostics.end());
      r.cycle = std::move(c);
      r.program_joints = std::move(joints);
    }
  }
  r.robot = std::move(f);
}

// The clearance stage: obstacles = the planned cloud and the belt.
// `built`: the obstacles already built for r.frame (a single part builds them beside its raster).
// The obstacle map's own stage row comes first.
void secure(PlanResult& r, const PointCloud& cloud, const std::optional<Plane>& background, const PlanOptions& o,
            std::optional<Clearing> built) {
  const bool beside = built.has_value();
  const Clearing clear = built ? std::move(*built) : clearing(cloud, background, r.frame, r.point_spacing_mm, o);
  r.path.stages.push_back({StageId::obstacle_map, clear.build_ms, cloud.size(), clear.obstacles.cells(),
                           fmt::format("height map of {:.1f} mm cells{}", clear.obstacles.cell(),
                                       beside ? ", built beside the raster and the edge geometry" : "")});
  const auto t0 = Clock::now();
  const char* belt_note = clear.belt_note;
  r.clearance = secureToolPath(r.path, clear.obstacles, o.minClearance(), r.gun_speed_mm_s, o.motion, o.clearance);
  const double clearance_ms = msSince(t0);
  const ClearanceResult& c = r.clearance;
  r.path.safe = c.safe;
  r.diagnostics.insert(r.diagnostics.end(), c.diagnostics.begin(), c.diagnostics.end());
  r.path.stages.push_back(
      {StageId::clearance, clearance_ms, c.motions, c.violations(),
       fmt::format("min {:.1f} mm of {:.1f} required ({} move, pass {}), {} waypoints moved back, {} tilted, {} cut, "
                   "{} edge passes left out, travel at {:.1f} mm, belt {}, {} queries{}",
                   c.closest.clearance_mm, c.required_mm, toString(c.closest.role), c.closest.pass + 1, c.moved_waypoints,
                   c.tilted_waypoints, c.cut_waypoints, c.dropped_passes, c.travel_height_mm, belt_note, c.queries,
                   c.safe ? "" : ": UNSAFE")});
  if (!c.safe)
    r.diagnostics.push_back({DiagnosticCode::unsafe_path,
                             fmt::format("unsafe path: {} of {} motions come closer than {:.1f} mm to the part{}", c.violations(),
                                         c.motions, c.required_mm, c.problems.empty() ? "" : " — first: " + c.problems.front()),
                             {{"violations", static_cast<double>(c.violations())},
                              {"motions", static_cast<double>(c.motions)},
                              {"required_clearance_mm", c.required_mm},
                              {"closest_mm", c.closest.clearance_mm}}});
  if (o.robot) runsOnTheRobot(r, o, clear.obstacles);
}

// The share of (a stride sample of at most 20000 of) the part's points within `reach` (strictly) of
// the surface point of a waypoint that starts or ends a spraying segment. O(samples log waypoints).
double coverageOf(const PointCloud& cloud, const std::vector<const Pass*>& passes, double reach) {
  std::vector<Eigen::Vector3f> sprayed;
  for (const Pass* p : passes)
    for (std::size_t i = 0; i < p->waypoints.size(); ++i)
      if (p->waypoints[i].spray || (i > 0 && p->waypoints[i - 1].spray))
        sprayed.push_back(p->waypoints[i].surface_point.cast<float>());
  if (sprayed.empty() || cloud.empty()) return 0;
  const KdTree tree(sprayed);
  const std::size_t stride = std::max<std::size_t>(1, cloud.size() / 20000);
  const auto all = static_cast<std::ptrdiff_t>((cloud.size() + stride - 1) / stride);
  std::size_t in = 0;
  // Any sprayed point within reach will do: the search stops at the first (about one leaf).
#pragma omp parallel for schedule(static) reduction(+ : in)
  for (std::ptrdiff_t t = 0; t < all; ++t)
    in += tree.countWithin(cloud.points[static_cast<std::size_t>(t) * stride], static_cast<float>(reach), 1);
  return static_cast<double>(in) / static_cast<double>(all);
}

// The simulation's options for a plan at `speed`: the plan's standoff and target thickness.
CoatingOptions coatingOptionsFor(const PlanOptions& o, double speed) {
  CoatingOptions c = o.coating;
  c.gun_speed_mm_s = speed;
  c.standoff_mm = o.pose.standoff_mm;
  if (c.target_thickness_um == 0) c.target_thickness_um = o.target_thickness_um;
  if (o.brushes) c.flow_scale = {1, o.brushes->flowScale(BrushUse::edge), o.brushes->flowScale(BrushUse::hole_edge)};
  return c;
}

// The raster of one part for one plane layout: slices → ordering → curves → normals → gun poses,
// with its own stage rows and diagnostics (only the chosen raster's reach the log).
struct Raster {
  std::vector<std::vector<SurfaceCurve>> curves;  // per pass, its segments on the surface
  std::vector<Pass> passes;
  double interval_used_mm = 0, length_mm = 0;
  std::size_t planes = 0, slices = 0, slice_points = 0;
  std::vector<StageReport> stages;
  Diagnostics diagnostics;
};
// The raster's gun poses at `margin_mm` past the rims (its stage row replaced).
void gunPoses(Raster& r, const PoseOptions& given, double margin_mm) {
  const auto t0 = Clock::now();
  PoseOptions pose = given;
  pose.margin_mm = margin_mm;
  r.passes.clear();
  std::size_t in = 0, waypoints = 0;
  for (const auto& segs : r.curves) {
    for (const auto& c : segs) in += c.points.size();
    Pass p = gunPass(segs, PassKind::surface, pose);
    waypoints += p.waypoints.size();
    if (!p.waypoints.empty()) r.passes.push_back(std::move(p));
  }
  std::erase_if(r.stages, [](const StageReport& s) { return s.id == StageId::surface_gun_path; });
  r.stages.push_back({StageId::surface_gun_path, msSince(t0), in, waypoints,
                      fmt::format("standoff {} mm, axis smoothing σ {} mm, margin {} mm", pose.standoff_mm,
                                  pose.normal_smoothing_mm, pose.margin_mm)});
}

Raster rasterPasses(const FrameResult& fr, const KdTree& tree_v, double spacing, const PlanOptions& o, const SliceOptions& slice,
                    const PoseOptions& pose, double margin_mm) {
  Raster r;
  auto t0 = Clock::now();
  const SliceResult sr = sliceCloud(fr.aligned, spacing, slice);
  r.interval_used_mm = sr.interval_used_mm, r.length_mm = sr.surface_length_mm, r.planes = sr.planes;
  r.stages.push_back({StageId::slice, msSince(t0), sr.band_points, sr.pairs,
                      fmt::format("{} planes, interval {:.3f} mm (a = {:.6g} mm), band ±{:.2f} mm", sr.planes,
                                  sr.interval_used_mm, slice.interval_mm, sr.band_half_mm)});

  t0 = Clock::now();
  const OrderResult ord = orderSlices(sr, spacing, slice);
  r.slice_points = ord.points;
  std::size_t segments = 0;
  for (const auto& s : ord.slices) segments += s.segments.size();
  r.stages.push_back(
      {StageId::sorting, msSince(t0), sr.pairs, ord.points, fmt::format("{} passes, {} segments", ord.slices.size(), segments)});
  if (ord.empty_planes)
    r.diagnostics.push_back({DiagnosticCode::empty_slicing_planes,
                             fmt::format("{} slicing plane(s) met no surface", ord.empty_planes),
                             {{"planes", static_cast<double>(ord.empty_planes)}}});
  if (ord.dropped_segments)
    r.diagnostics.push_back(
        {DiagnosticCode::slice_fragments_dropped,
         fmt::format("{} slice fragment(s) shorter than {} points dropped", ord.dropped_segments, o.slice.min_segment_points),
         {{"fragments", static_cast<double>(ord.dropped_segments)},
          {"min_points", static_cast<double>(o.slice.min_segment_points)}}});
  r.slices = ord.slices.size();
  if (ord.slices.empty())
    r.diagnostics.push_back({DiagnosticCode::no_surface_passes, "no slicing plane met the surface: no surface passes", {}});

  // Curve fitting per segment, in the base frame.
  t0 = Clock::now();
  std::vector<std::vector<ResampledCurve>> curves(ord.slices.size());
  std::size_t resampled = 0;
  for (std::size_t i = 0; i < ord.slices.size(); ++i)
    for (const auto& seg : ord.slices[i].segments) {
      std::vector<Eigen::Vector3d> base(seg.size());
      for (std::size_t k = 0; k < seg.size(); ++k) base[k] = fr.frame.toBase(seg[k]);
      ResampledCurve c = fitAndResample(base, o.spline);
      if (c.points.size() < 2) {
        r.diagnostics.push_back({DiagnosticCode::segment_too_short,
                                 fmt::format("a segment of pass {} is too short to fit and was skipped", i + 1),
                                 {{"pass", static_cast<double>(i + 1)}}});
        continue;
      }
      resampled += c.points.size();
      curves[i].push_back(std::move(c));
    }
  r.stages.push_back({StageId::surface_fitting, msSince(t0), ord.points, resampled,
                      fmt::format("cubic B-spline, knots {} mm, step {} mm", o.spline.knot_spacing_mm, o.spline.step_mm)});

  // Normals from the original cloud (III.E), projecting the smoothed samples back on the surface.
  t0 = Clock::now();
  std::vector<Eigen::Vector3d> queries;
  queries.reserve(resampled);
  for (const auto& pass : curves)
    for (const auto& c : pass) queries.insert(queries.end(), c.points.begin(), c.points.end());
  const std::vector<SurfaceEstimate> est = estimateSurface(tree_v, queries, fr.frame.axes.col(2), spacing, o.normals);
  r.stages.push_back({StageId::slice_normals, msSince(t0), queries.size(), est.size(),
                      fmt::format("PCA of k = {} within {:.1f} mm", o.normals.k, o.normals.radius_factor * spacing)});

  std::size_t at = 0;
  for (const auto& pass : curves) {
    std::vector<SurfaceCurve> segs;
    for (const auto& c : pass) {
      SurfaceCurve sc;
      for (std::size_t k = 0; k < c.points.size(); ++k, ++at) {
        sc.points.push_back(est[at].point);
        sc.normals.push_back(est[at].normal);
      }
      segs.push_back(std::move(sc));
    }
    r.curves.push_back(std::move(segs));
  }
  gunPoses(r, pose, margin_mm);
  return r;
}

// What one part's planning made.
struct PartPlan {
  std::vector<Pass> passes;
  std::optional<PointCloud> visible;  // the part less what the gun cannot see, when that was anything
  PartSummary summary;
  std::size_t slice_points = 0, boundary_points = 0;
  std::vector<EdgeContour> contours;
  std::optional<CoatingGeometry> geometry;  // of the visible part, when placement by simulation figured it
  std::optional<Clearing> clearing;         // the obstacles for its frame, when asked for (a single part)
};

// Pose → slices → ordering → curves → normals → gun poses → edge passes → gun speed, for one part
// (its own cloud and index). Stage rows and diagnostics go to `log`.
struct PartLog {
  std::vector<StageReport> stages;
  Diagnostics diagnostics;
};
// Boundary verdicts found while the scan was made, and where the planned cloud's points lie in it.
struct ScanVerdicts {
  const ScanBoundary* boundary = nullptr;
  const std::vector<Eigen::Vector3f>* scan = nullptr;
  std::optional<std::vector<std::uint32_t>> from;  // planned point t is scan point from[t]; none: the very points
};
PartPlan planPart(const PointCloud& cloud, const KdTree& tree, double spacing, const PlanOptions& given,
                  const std::optional<SpacingResult>& search, const PointCloud& obstacle_cloud,
                  const std::optional<Plane>& background, const ScanVerdicts& scanned, bool build_obstacles, PartLog& log) {
  auto& stages = log.stages;
  PartPlan out;
  PlanOptions o = given;  // a part smaller than the spray gets its own (below)
  auto t0 = Clock::now();
  FrameResult fr = alignCloud(cloud, o.frame);
  double pose_ms = msSince(t0);
  // What the gun cannot see from its side (an underside, a fold) is not planned; the pose is
  // taken again on what is left. It stays an obstacle for the clearance stage.
  std::optional<KdTree> visible_tree;
  std::vector<std::uint32_t> visible_from;  // with points hidden: the visible cloud's points in `cloud`
  const PointCloud* part = &cloud;
  const KdTree* index = &tree;
  if (o.visibility.gap_spacings > 0) {
    const auto tv = Clock::now();
    const VisibilityResult vis = visibleFromAbove(fr.aligned, spacing, o.visibility);
    if (vis.hidden > 0) {
      if (vis.hidden + 3 > cloud.size())
        throw Error(ErrorKind::bad_input, "no surface left after removing what lies under another surface");
      visible_from = indicesWhere(vis.visible);
      out.visible = select(cloud, visible_from);
      part = &*out.visible;
      index = &visible_tree.emplace(part->points);
      t0 = Clock::now();
      fr = alignCloud(*part, o.frame);
      pose_ms += msSince(t0);
      log.diagnostics.push_back(
          {DiagnosticCode::hidden_points,
           fmt::format("{} point(s) under another surface (an underside or a fold: {} columns of {:.1f} mm hold "
                       "more than one layer) are not planned; they stay obstacles",
                       vis.hidden, vis.layered_columns, vis.cell_mm),
           {{"points", static_cast<double>(vis.hidden)},
            {"layered_columns", static_cast<double>(vis.layered_columns)},
            {"cell_mm", vis.cell_mm}}});
    }
    stages.push_back({StageId::visibility, msSince(tv), cloud.size(), cloud.size() - vis.hidden,
                      fmt::format("{} hidden under another surface (gap > {:.1f} mm in columns of {:.1f} mm)", vis.hidden,
                                  vis.gap_mm, vis.cell_mm)});
  }
  const PointCloud& cloud_v = *part;
  const KdTree& tree_v = *index;
  out.summary.frame = fr.frame;
  out.summary.points = cloud_v.size();
  out.summary.centroid = fr.frame.centroid;
  stages.push_back({StageId::pose, pose_ms, cloud_v.size(), cloud_v.size(),
                    fmt::format("extent {:.1f} × {:.1f} × {:.1f} mm{}", fr.aligned_box.extent().x(), fr.aligned_box.extent().y(),
                                fr.aligned_box.extent().z(),
                                fr.frame.in_plane_ambiguous ? ", in-plane axes ambiguous: slicing axis from base x" : "")});
  if (fr.frame.in_plane_ambiguous)
    log.diagnostics.push_back(
        {DiagnosticCode::in_plane_axes_ambiguous, "the part is nearly isotropic in plane; the slicing axis follows the base x axis", {}});
  // A part smaller than the footprint (both in-plane extents under 2 R): the raster alone, with
  // the full overspray margin, paints it; a ring of edge passes round it would lay most of the paint.
  const Eigen::Vector3f extent = fr.aligned_box.extent();
  if (o.edges.mode != EdgeMode::off && o.edges.mode != EdgeMode::only &&
      std::max(extent.x(), extent.y()) < 2 * o.spray.acrossRadius()) {
    o.edges.mode = EdgeMode::off;
    log.diagnostics.push_back(
        {DiagnosticCode::part_smaller_than_spray,
         fmt::format("the part ({:.0f} × {:.0f} mm) is smaller than the spray footprint (2 R = {:.0f} "
                     "mm): a minimal path, the raster with the full margin and no edge passes",
                     extent.x(), extent.y(), 2 * o.spray.acrossRadius()),
         {{"length_mm", extent.x()}, {"width_mm", extent.y()}, {"footprint_mm", 2 * o.spray.acrossRadius()}}});
  }

  SliceOptions slice = o.slice;
  if (search) slice.interval_mm = search->interval_mm, slice.admissible_intervals_mm = search->windows;
  Raster raster;
  const std::size_t raster_rows = stages.size(), raster_diagnostics = log.diagnostics.size();  // the chosen raster's go here
  struct EdgeSet {
    double offset_mm = 0, tilt_deg = 0;
    std::vector<Pass> passes;
    std::vector<std::uint8_t> hole;  // per pass: 1 round a hole
  };
  // Edge passes at the configured offset first; pass placement may add others (the outer pass
  // nearer the rim or farther out).
  std::deque<EdgeSet> edge_sets(1);  // a deque: references to a set stay valid as others are added
  edge_sets.front().offset_mm = o.edges.offset_mm.value_or(o.spray.acrossRadius() / 2);
  edge_sets.front().tilt_deg = o.edges.tilt_deg;
  auto edgeOptions = [&](double offset_mm, double tilt_deg) {
    EdgeOptions eo = o.edges;
    eo.offset_mm = offset_mm, eo.tilt_deg = tilt_deg;
    return eo;
  };
  std::optional<EdgeGeometry> edge_geometry;  // the contours and the surface under them, found once
  auto findEdgeGeometry = [&] {
    const EdgeOptions eo = edgeOptions(edge_sets.front().offset_mm, edge_sets.front().tilt_deg);
    std::optional<std::vector<BoundaryVerdict>> known;  // the verdicts found while scanning, where they hold
    if (scanned.boundary) {
      std::optional<std::vector<std::uint32_t>> from = scanned.from;
      if (out.visible) {  // compose: visible point → planned point → scan point
        for (auto& i : visible_from) i = from ? (*from)[i] : i;
        from = std::move(visible_from);
      }
      known = scanned.boundary->known(*scanned.scan, spacing, eo.boundary, from ? &*from : nullptr);
    }
    edge_geometry = edgeGeometry(cloud_v, tree_v, fr.frame, spacing, o.spline, o.normals, eo, known ? &*known : nullptr);
  };
  // The configured layout; with auto the fixed default (the even rule at the configured
  // interval), which placement by simulation replaces only by a layout whose film is no less even.
  // The raster, the edge geometry and the obstacle map (asked for by a single part, built for its
  // frame) do not depend on one another: they are found side by side, two at a time, one core each
  // (the loops inside them then run on one thread: nested regions are inactive). Never more threads
  // than the caller allows (`--threads 1`, OMP_NUM_THREADS=1).
  const int side_by_side = std::min(2, omp_get_max_threads());
  const bool raster_on = o.edges.mode != EdgeMode::only, edges_on = o.edges.mode != EdgeMode::off;
  std::exception_ptr raster_error, edge_error, obstacle_error;
#pragma omp parallel sections num_threads(side_by_side) if (int{raster_on} + int{edges_on} + int{build_obstacles} >= 2)
  {
#pragma omp section
    {
      try {
        if (raster_on) raster = rasterPasses(fr, tree_v, spacing, o, o.slice, o.pose, o.effectiveMargin());
      } catch (...) {
        raster_error = std::current_exception();
      }
    }
#pragma omp section
    {
      try {
        if (edges_on) findEdgeGeometry();
      } catch (...) {
        edge_error = std::current_exception();
      }
    }
#pragma omp section
    {
      try {
        if (build_obstacles) out.clearing.emplace(clearing(obstacle_cloud, background, fr.frame, spacing, o));
      } catch (...) {
        obstacle_error = std::current_exception();
      }
    }
  }
  if (raster_error) std::rethrow_exception(raster_error);
  if (raster_on && raster.slices == 0 && !edges_on)
    throw Error(ErrorKind::bad_input,
                fmt::format("no slice met the surface ({} points, spacing {:.3f} mm): is this a surface scan? a point "
                            "cloud without faces or with too few points cannot be sliced",
                            cloud_v.size(), spacing));
  if (edge_error) std::rethrow_exception(edge_error);
  if (obstacle_error) std::rethrow_exception(obstacle_error);
  std::vector<Pass>& surface_passes = raster.passes;
  const Eigen::Vector3d edge_start = surface_passes.empty() ? fr.frame.centroid + fr.frame.axes.col(2) * o.pose.standoff_mm
                                                            : surface_passes.back().waypoints.back().position;
  auto edgesAt = [&](double offset_mm, double tilt_deg) {
    if (!edge_geometry) findEdgeGeometry();
    return edgePasses(*edge_geometry, edge_start, o.pose, edgeOptions(offset_mm, tilt_deg));
  };
  if (edges_on) {
    EdgeResult er = edgesAt(edge_sets.front().offset_mm, edge_sets.front().tilt_deg);
    stages.insert(stages.end(), er.stages.begin(), er.stages.end());
    log.diagnostics.insert(log.diagnostics.end(), er.diagnostics.begin(), er.diagnostics.end());
    out.boundary_points = er.boundary_points;
    out.contours = std::move(er.contours);
    edge_sets.front().passes = std::move(er.passes);
    edge_sets.front().hole = std::move(er.hole);
  }
  const std::vector<Pass>& edge_passes = edge_sets.front().passes;
  const std::vector<std::uint8_t>& edge_hole = edge_sets.front().hole;
  if (raster.passes.empty() && edge_passes.empty())
    throw Error(ErrorKind::bad_input,
                fmt::format("nothing to plan: no slice met the surface and no edge contour was found ({} points, "
                            "spacing {:.3f} mm)",
                            cloud_v.size(), spacing));

  // Gun speed: as given, or for the target film on the raster's interval.
  auto speedFor = [&](const Raster& ras) {
    return o.target_thickness_um > 0 && ras.interval_used_mm > 0
               ? gunSpeedForThickness(o.spray, ras.interval_used_mm, o.target_thickness_um)
               : o.gun_speed_mm_s;
  };
  // The edge passes at a candidate's offset and tilt (planned once per pair).
  auto edgeSet = [&](const PlacementCandidate& cand) -> const EdgeSet& {
    const double offset = cand.edge_offset_mm.value_or(edge_sets.front().offset_mm);
    const double tilt = cand.edge_tilt_deg.value_or(edge_sets.front().tilt_deg);
    for (const EdgeSet& e : edge_sets)
      if (e.offset_mm == offset && e.tilt_deg == tilt) return e;
    EdgeResult er = edgesAt(offset, tilt);
    edge_sets.push_back({offset, tilt, std::move(er.passes), std::move(er.hole)});
    return edge_sets.back();
  };
  // A raster's passes and the edge passes a choice keeps, in the configured order, at its speed.
  auto assemble = [&](const Raster& ras, const PlacementCandidate& cand) {
    const EdgeSet& set = edgeSet(cand);
    std::vector<Pass> edges_kept, all;
    for (std::size_t i = 0; i < set.passes.size(); ++i)
      if (cand.edges == EdgeChoice::configured || (cand.edges == EdgeChoice::outer_only && !set.hole[i]))
        edges_kept.push_back(set.passes[i]);
    if (o.edges.mode == EdgeMode::before) all = edges_kept;
    all.insert(all.end(), ras.passes.begin(), ras.passes.end());
    if (o.edges.mode != EdgeMode::before) all.insert(all.end(), edges_kept.begin(), edges_kept.end());
    const double v = speedFor(ras);
    for (auto& p : all)
      for (auto& w : p.waypoints) w.speed_mm_s = v;
    return all;
  };

  // The raster's overspray margin for a choice: its own, or the plan's for the edge passes it keeps.
  auto marginFor = [&](const PlacementCandidate& cand) {
    if (cand.margin_mm >= 0) return cand.margin_mm;
    if (cand.edges != EdgeChoice::none) return o.effectiveMargin();
    return o.margin_mm >= 0 ? o.margin_mm : o.spray.alongRadius();
  };

  // Pass placement by simulation (auto interval, optimise film): every candidate's film on this
  // part from the film model on coarse samples; the best stays (placement.hpp).
  PlacementCandidate chosen{0, 0, o.auto_interval, EdgeChoice::configured, -1, std::nullopt, std::nullopt, 0, -1};
  bool place = (o.auto_interval || o.optimise == FilmOptimisation::film) && !raster.passes.empty();
  ToolPath base;  // the configured layout
  if (place) {
    base.passes = assemble(raster, chosen);
    if (base.waypointCount() > o.placement.max_waypoints) {
      place = false;
      log.diagnostics.push_back({DiagnosticCode::placement_skipped,
                                 fmt::format("pass placement skipped: the configured path has {} waypoints (more than {}; is the "
                                             "part in the units it was scanned in?): planned as configured (auto: the default "
                                             "layout)",
                                             base.waypointCount(), o.placement.max_waypoints),
                                 {{"waypoints", static_cast<double>(base.waypointCount())},
                                  {"max_waypoints", static_cast<double>(o.placement.max_waypoints)}}});
    }
  }
  if (place) {
    const auto tp = Clock::now();
    const bool film = o.optimise == FilmOptimisation::film;
    const CoatingOptions c = coatingOptionsFor(o, speedFor(raster));
    CoatingGeometry g = coatingGeometry(cloud_v, tree_v, spacing, base, o.spray, c);
    // Each layout is scored as the clearance stage will leave it (waypoints moved back, tilted or
    // cut, edge passes left out), against the whole cloud and the belt; where the configured layout
    // needs no repair, the others are taken as they are (the final check runs on the one kept).
    std::optional<Clearing> own;
    const Clearing& clear =
        out.clearing ? *out.clearing : own.emplace(clearing(obstacle_cloud, background, fr.frame, spacing, o));
    bool repairs = true;
    {
      ToolPath probe = base;
      const ClearanceResult cr =
          secureToolPath(probe, clear.obstacles, o.minClearance(), speedFor(raster), o.motion, o.clearance);
      repairs = cr.moved_waypoints + cr.tilted_waypoints + cr.cut_waypoints + cr.dropped_passes > 0;
    }
    FilmModelOptions fmo;
    fmo.sample_spacing_mm = o.placement.sample_spacing_mm;
    fmo.rim_samples = o.film_model.rim_samples;
    const FilmSamples rows = filmSamples(cloud_v, g, fmo);
    PartSummary::Placement rep;
    std::vector<Raster> rasters;
    const PlacementGoal goal = film ? PlacementGoal::uniformity_then_paint : PlacementGoal::uniformity;
    // The best of the layouts scored so far that `keep` keeps (the first on a tie), as the choice
    // makes it one by one.
    auto bestWhere = [&](const auto& keep) {
      std::optional<std::size_t> best;
      for (std::size_t k = 0; k < rep.scores.size(); ++k)
        if (keep(k) && (!best || betterPlacement(rep.scores[k], rep.scores[*best], o.placement, goal))) best = k;
      return best;
    };
    auto evaluate = [&](const PlacementCandidate& cand, Raster ras) {
      ToolPath path;
      path.passes = assemble(ras, cand);
      bool safe = true;
      if (repairs) safe = secureToolPath(path, clear.obstacles, o.minClearance(), speedFor(ras), o.motion, o.clearance).safe;
      const FilmModel m = filmModel(cloud_v, g, rows, path, o.spray, c);
      rep.scores.push_back(scorePlacement(m, path, o.spray, speedFor(ras), c.target_thickness_um, film ? &o.speeds : nullptr,
                                          o.placement, o.motion));
      rep.scores.back().safe = safe;
      rep.candidates.push_back(cand);
      rasters.push_back(std::move(ras));
      if (rep.scores.size() > 1 && betterPlacement(rep.scores.back(), rep.scores[rep.chosen], o.placement, goal))
        rep.chosen = rep.scores.size() - 1;
    };
    auto tryCandidate = [&](const PlacementCandidate& cand) {
      SliceOptions so = slice;
      if (cand.planes > 0)
        so.plane_count = cand.planes, so.plane_spacing_mm = cand.spacing_mm, so.outer_plane_spacing_mm = cand.outer_spacing_mm;
      else if (cand.even)
        so = o.slice;
      // The same planes as a layout tried already: its curves, the gun poses at this margin.
      Raster ras;
      const auto same = std::find_if(rep.candidates.begin(), rep.candidates.end(), [&](const PlacementCandidate& t) {
        return t.planes == cand.planes && t.spacing_mm == cand.spacing_mm && t.outer_spacing_mm == cand.outer_spacing_mm &&
               t.even == cand.even;
      });
      PoseOptions pose = o.pose;
      if (cand.gap_margin_share >= 0) pose.gap_margin_share = cand.gap_margin_share;
      if (same != rep.candidates.end()) {
        ras = rasters[static_cast<std::size_t>(same - rep.candidates.begin())];
        gunPoses(ras, pose, marginFor(cand));
      } else {
        ras = rasterPasses(fr, tree_v, spacing, o, so, pose, marginFor(cand));
      }
      if (ras.passes.empty()) return;
      try {
        evaluate(cand, std::move(ras));
      } catch (const Error&) {  // a layout whose film cannot be figured (nothing sprays on the facing surface) is no choice
      }
    };
    try {
      evaluate(chosen, raster);
    } catch (const Error& e) {  // no film to figure (nothing sprays on the facing surface): planned as configured
      log.diagnostics.push_back(
          {DiagnosticCode::placement_skipped,
           fmt::format("pass placement skipped: {}; planned as configured (auto: the default layout)", e.what()),
           {{"waypoints", static_cast<double>(base.waypointCount())},
            {"max_waypoints", static_cast<double>(o.placement.max_waypoints)}}});
      place = false;
    }
    if (place) {
      // Plane layouts, with the edge passes as configured; with auto the first was the fixed
      // default, the rule of the admissible windows comes next.
      if (o.auto_interval) tryCandidate({0, 0, false, EdgeChoice::configured, -1, std::nullopt, std::nullopt, 0, -1});
      for (const PlacementCandidate& cand :
           planeCandidates(rasters.front().length_mm, rasters.front().planes, o.spray, o.spacing.tolerance))
        tryCandidate(cand);
      // Then, optimising the film: on the most even layout, the outer edge pass on the rim and a
      // quarter of the spray radius off it; on that and on the two layouts that spray the least
      // paint, without the hole passes, and without edge passes (margins R/2 and R).
      if (film && !edge_passes.empty()) {
        std::vector<std::size_t> by_paint(rep.candidates.size());
        for (std::size_t k = 0; k < by_paint.size(); ++k) by_paint[k] = k;
        std::stable_sort(by_paint.begin(), by_paint.end(),
                         [&](std::size_t x, std::size_t y) { return rep.scores[x].paint_ml < rep.scores[y].paint_ml; });
        std::vector<std::size_t> bases{rep.chosen};
        for (std::size_t k = 0; k < by_paint.size() && bases.size() < 3; ++k)
          if (std::find(bases.begin(), bases.end(), by_paint[k]) == bases.end()) bases.push_back(by_paint[k]);
        const bool holes = std::any_of(edge_hole.begin(), edge_hole.end(), [](std::uint8_t h) { return h != 0; });
        for (const std::size_t k : bases) {
          PlacementCandidate variant = rep.candidates[k];
          for (const double offset : {0.0, o.spray.acrossRadius() / 4})
            if (k == bases.front() && offset != edge_sets.front().offset_mm) {
              PlacementCandidate nearer = variant;
              nearer.edge_offset_mm = offset;
              tryCandidate(nearer);
            }
          if (holes) {
            variant.edges = EdgeChoice::outer_only;
            tryCandidate(variant);
          }
          variant.edges = EdgeChoice::none;
          if (o.margin_mm < 0) {
            variant.margin_mm = o.spray.alongRadius() / 2;
            tryCandidate(variant);
            variant.margin_mm = -1;
          }
          tryCandidate(variant);
        }
        // Last, the edge passes of the best layout that keeps them, tilted outward over the rim
        // (the gun poses alone change: the contours are shared).
        const std::optional<std::size_t> with_edges =
            bestWhere([&](std::size_t k) { return rep.candidates[k].edges != EdgeChoice::none; });
        // (Open passes are planned without tilt: where every one is open, a tilt changes nothing.)
        const auto anyClosed = [](const std::vector<Pass>& ps) {
          return std::any_of(ps.begin(), ps.end(), [](const Pass& p) { return p.closed; });
        };
        if (with_edges && anyClosed(edgeSet(rep.candidates[*with_edges]).passes))
          for (const double tilt : o.placement.edge_tilts_deg)
            if (tilt != edge_sets.front().tilt_deg) {
              PlacementCandidate tilted = rep.candidates[*with_edges];
              tilted.edge_tilt_deg = tilt;
              tryCandidate(tilted);
            }
      }
      // Optimising the film, the best layout so far with its outer passes nearer to or farther
      // from their neighbours.
      if (film && rep.candidates[rep.chosen].planes >= 3 && rep.candidates[rep.chosen].outer_spacing_mm == 0) {
        const PlacementCandidate best = rep.candidates[rep.chosen];
        for (const double f : o.placement.outer_spacings) {
          PlacementCandidate uneven = best;
          uneven.outer_spacing_mm = f * best.spacing_mm;
          tryCandidate(uneven);
        }
      }
      // And where its passes cross a hole, the gun switched off nearer the hole's edges.
      const auto crossesHole = [](const Raster& ras) {
        return std::any_of(ras.curves.begin(), ras.curves.end(), [](const auto& segs) { return segs.size() > 1; });
      };
      if (film && rep.candidates[rep.chosen].gap_margin_share < 0 && crossesHole(rasters[rep.chosen])) {
        const PlacementCandidate best = rep.candidates[rep.chosen];
        for (const double g : o.placement.gap_margin_shares)
          if (g != o.pose.gap_margin_share) {
            PlacementCandidate off_sooner = best;
            off_sooner.gap_margin_share = g;
            tryCandidate(off_sooner);
          }
      }
      // Where the layouts were taken as they are (the configured one needed no repair), the one
      // kept is checked as the clearance stage will: one it cannot make safe gives way to the best
      // of the others, checked in turn (the configured one is known safe).
      while (!repairs && rep.chosen > 0) {
        ToolPath probe;
        probe.passes = assemble(rasters[rep.chosen], rep.candidates[rep.chosen]);
        if (secureToolPath(probe, clear.obstacles, o.minClearance(), speedFor(rasters[rep.chosen]), o.motion, o.clearance).safe)
          break;
        rep.scores[rep.chosen].safe = false;
        rep.chosen = *bestWhere([](std::size_t) { return true; });
      }
      chosen = rep.candidates[rep.chosen];
      raster = std::move(rasters[rep.chosen]);
      const PlacementScore& won = rep.scores[rep.chosen];
      const PlacementScore& first = rep.scores.front();
      stages.push_back({StageId::pass_placement, msSince(tp), rep.candidates.size(), 1,
                        fmt::format("{} layouts on {} samples{}: {} (±10 % {:.1f} %, CV {:.1f} %, {:.2f} ml); as configured "
                                    "±10 % {:.1f} %, CV {:.1f} %, {:.2f} ml",
                                    rep.candidates.size(), rows.samples.size(), film ? " with their speeds solved" : "",
                                    chosen.describe(), 100 * won.within_10pct, 100 * won.cv, won.paint_ml,
                                    100 * first.within_10pct, 100 * first.cv, first.paint_ml)});
      out.summary.placement = std::move(rep);
      out.geometry = std::move(g);
    }
  }
  stages.insert(stages.begin() + static_cast<std::ptrdiff_t>(raster_rows), raster.stages.begin(), raster.stages.end());
  log.diagnostics.insert(log.diagnostics.begin() + static_cast<std::ptrdiff_t>(raster_diagnostics), raster.diagnostics.begin(),
                         raster.diagnostics.end());
  out.summary.interval_used_mm = raster.interval_used_mm;
  out.slice_points = raster.slice_points;
  out.passes = assemble(raster, chosen);

  const double speed = speedFor(raster);
  if (o.target_thickness_um > 0) {
    if (raster.interval_used_mm > 0) {
      stages.push_back({StageId::gun_speed, 0.0, 0, 0,
                        fmt::format("{:.1f} mm/s for {} µm at {} ml/min and interval {:.3f} mm", speed, o.target_thickness_um,
                                    o.spray.deposition_rate_ml_min, raster.interval_used_mm)});
      if (speed < 10 || speed > 2000)
        log.diagnostics.push_back({DiagnosticCode::gun_speed_out_of_range,
                                   fmt::format("the gun speed for {} µm is {:.1f} mm/s, outside 10-2000 mm/s: change the "
                                               "deposition rate or the target thickness",
                                               o.target_thickness_um, speed),
                                   {{"gun_speed_mm_s", speed}, {"target_thickness_um", o.target_thickness_um}}});
    } else {
      log.diagnostics.push_back(
          {DiagnosticCode::target_thickness_ignored,
           fmt::format("a target thickness needs surface passes to set the gun speed; it stays {} mm/s", o.gun_speed_mm_s),
           {{"gun_speed_mm_s", o.gun_speed_mm_s}, {"target_thickness_um", o.target_thickness_um}}});
    }
  }
  out.summary.gun_speed_mm_s = speed;
  out.summary.edges = chosen.edges == EdgeChoice::none && o.edges.mode != EdgeMode::off ? EdgeMode::off : o.edges.mode;
  out.summary.margin_used_mm = marginFor(chosen);
  return out;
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

PlanResult planWith(const PointCloud& input, const PlanOptions& o, const PlanCache& cache) {
  o.validate();
  PlanResult r;
  r.input_points = input.size();
  auto& stages = r.path.stages;
  // Preprocessing (only the stages that are switched on).
  const bool any_pre = o.preprocess.enabled();
  PreprocessResult pre;
  if (any_pre) {
    pre = preprocess(input, o.preprocess);
    stages.insert(stages.end(), pre.stages.begin(), pre.stages.end());
    r.diagnostics.insert(r.diagnostics.end(), pre.diagnostics.begin(), pre.diagnostics.end());
  } else if (input.empty()) {
    throw Error(ErrorKind::bad_input, "the point cloud is empty: nothing to plan");
  }
  const PointCloud* kept = any_pre ? &pre.cloud : &input;

  auto t0 = Clock::now();
  const bool given_tree = cache.tree && !any_pre && &cache.tree->points() == &input.points;
  std::optional<KdTree> own;
  const KdTree* index = given_tree ? cache.tree : &own.emplace(kept->points);  // built once: spacing and normals share it
  const KdTree& indexed = *index;  // over these points; what is dropped below keeps it, as a view
  // Neighbourhoods found while scanning: the same answers, where they apply.
  const ScanNeighbours* scanned =
      cache.neighbours && !any_pre && cache.neighbours->usableFor(input.points) ? cache.neighbours : nullptr;
  const std::optional<double> scanned_spacing = scanned ? scanned->medianSpacing() : std::nullopt;
  r.point_spacing_mm = scanned_spacing ? *scanned_spacing : medianSpacing(*index);
  if (!(r.point_spacing_mm > 0))
    throw Error(ErrorKind::bad_input, fmt::format("point spacing is zero: most of the {} points repeat another exactly (a mesh "
                                                  "stored as a triangle soup?): merge equal positions first",
                                                  kept->size()));
  stages.push_back({StageId::index, msSince(t0), kept->size(), kept->size(),
                    fmt::format("spacing {:.3f} mm{}{}", r.point_spacing_mm, given_tree ? " (index built while scanning)" : "",
                                scanned_spacing ? " (spacing measured while scanning)" : "")});

  // Isolated points (reflections and mixed pixels in the air round the part) would inflate the
  // extent, the planes and the travel height: a point with fewer than min_neighbors others within
  // radius_spacings point spacings is dropped. Clean scans lose nothing and keep their index. The
  // spacing stays the one measured with them (they are a few in a thousand, its median moves little).
  PointCloud cleaned;
  std::optional<std::vector<std::uint32_t>> kept_from;  // with isolated points dropped: the kept points in the input
  bool isolated_while_scanning = false;
  if (o.outliers.radius_spacings > 0) {
    t0 = Clock::now();
    const double radius = o.outliers.radius_spacings * r.point_spacing_mm;
    std::optional<std::vector<bool>> found = scanned ? scanned->inliers(radius, o.outliers.min_neighbors) : std::nullopt;
    isolated_while_scanning = found.has_value();
    const std::vector<bool> keep = found ? std::move(*found) : isolatedInliers(*kept, *index, r.point_spacing_mm, o.outliers);
    const auto left = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), true));
    if (left < 3)
      throw Error(ErrorKind::bad_input,
                  fmt::format("every point of the cloud ({}) is isolated: no surface to plan", kept->size()));
    if (left < kept->size()) {
      kept_from = indicesWhere(keep);
      cleaned = select(*kept, *kept_from);
      kept = &cleaned;
      index = nullptr;  // indexes the points before; the planned cloud gets its own once debris is out too
      r.diagnostics.push_back({DiagnosticCode::isolated_points_dropped,
                               fmt::format("{} isolated point(s) dropped as outliers (fewer than {} neighbours within {:.1f} mm)",
                                           keep.size() - left, o.outliers.min_neighbors, radius),
                               {{"points", static_cast<double>(keep.size() - left)},
                                {"min_neighbors", static_cast<double>(o.outliers.min_neighbors)},
                                {"radius_mm", radius}}});
    }
    stages.push_back({StageId::isolated_points, msSince(t0), keep.size(), left,
                      fmt::format("fewer than {} neighbours within {:.2f} mm dropped{}", o.outliers.min_neighbors, radius,
                                  isolated_while_scanning ? " (neighbours found while scanning)" : "")});
  }
  // What the gun must clear: everything but the isolated points, debris and unplanned parts included.
  const PointCloud& obstacle_cloud = *kept;

  // Parts and debris: connected pieces (points within 2.5 spacings); pieces under debris_share of
  // the largest are debris, the others parts, largest first (indices in cloud order).
  std::vector<std::vector<std::uint32_t>> parts;
  if (o.outliers.debris_share > 0 || o.outliers.separate_parts) {
    t0 = Clock::now();
    const double distance = kPieceSpacings * r.point_spacing_mm;
    std::optional<ClusterResult> found =
        isolated_while_scanning ? scanned->pieces(o.outliers.radius_spacings * r.point_spacing_mm, distance) : std::nullopt;
    const bool pieces_while_scanning = found.has_value();
    ClusterResult cl = found ? std::move(*found) : euclideanClusters(kept->points, distance, 1);
    const std::size_t least = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::ceil(o.outliers.debris_share * static_cast<double>(cl.clusters.front().size()))));
    std::size_t dropped = 0, dropped_points = 0;
    std::vector<std::uint32_t> together;
    for (auto& c : cl.clusters) {
      if (c.size() < least) {
        ++dropped, dropped_points += c.size();
        continue;
      }
      // each cluster's indices increase already (clusters.hpp)
      if (o.outliers.separate_parts)
        parts.push_back(std::move(c));
      else
        together.insert(together.end(), c.begin(), c.end());
    }
    if (!o.outliers.separate_parts) {
      std::sort(together.begin(), together.end());
      parts.push_back(std::move(together));
    }
    r.pieces = o.outliers.separate_parts ? parts.size() : 1;
    if (dropped)
      r.diagnostics.push_back({DiagnosticCode::debris_unplanned,
                               fmt::format("{} small piece(s) of {} point(s) in all (under {:.0f} % of the largest) left "
                                           "unplanned as debris; they stay obstacles for the clearance check",
                                           dropped, dropped_points, 100 * o.outliers.debris_share),
                               {{"pieces", static_cast<double>(dropped)},
                                {"points", static_cast<double>(dropped_points)},
                                {"debris_share", o.outliers.debris_share}}});
    stages.push_back({StageId::parts_and_debris, msSince(t0), kept->size(), kept->size() - dropped_points,
                      fmt::format("{} part(s), {} debris piece(s) dropped (< {} points){}", r.pieces, dropped, least,
                                  pieces_while_scanning ? " (pairs found while scanning)" : "")});
  } else {
    r.pieces = 1;
  }
  std::vector<std::size_t> chosen;  // indices into parts, largest first
  if (parts.empty()) {
    chosen.push_back(0);  // the whole cloud
  } else if (o.part == 0) {
    for (std::size_t k = 0; k < parts.size(); ++k) chosen.push_back(k);
  } else {
    if (o.part > parts.size())
      throw Error(ErrorKind::usage, fmt::format("part {} asked for, but the cloud has {} part(s)", o.part, parts.size()));
    chosen.push_back(o.part - 1);
  }
  const bool whole = parts.empty() || (parts.size() == 1 && parts.front().size() == kept->size());
  if (!whole && chosen.size() < parts.size())
    r.diagnostics.push_back({DiagnosticCode::one_part_planned,
                             fmt::format("part {} of {} planned (--part); the other {} stay obstacles for the clearance check",
                                         o.part, parts.size(), parts.size() - 1),
                             {{"parts", static_cast<double>(parts.size())}},
                             o.part});

  // The planned cloud (the chosen parts); its index only where one part is planned from it
  // (several parts plan on their own clouds and indices, below).
  const bool several = chosen.size() > 1;
  PointCloud planned_storage;
  std::optional<KdTree> planned_index;
  std::vector<std::uint32_t> all;  // the planned points in *kept, when not the whole
  // Points of *kept in the indexed cloud, and a view of its index on some of them.
  auto indexedAs = [&](const std::vector<std::uint32_t>& in_kept) {
    if (!kept_from) return in_kept;
    std::vector<std::uint32_t> from(in_kept.size());
    for (std::size_t t = 0; t < from.size(); ++t) from[t] = (*kept_from)[in_kept[t]];
    return from;
  };
  // Where points were dropped: planned point t is point (*planned_from)[t] of the indexed cloud
  // (which is the input wherever there is no preprocessing), and its index is viewed on them.
  std::optional<std::vector<std::uint32_t>> planned_from;
  const auto t_index = Clock::now();
  if (!whole) {
    for (auto k : chosen) all.insert(all.end(), parts[k].begin(), parts[k].end());
    std::sort(all.begin(), all.end());
    planned_storage = select(*kept, all);
    if (!several) planned_from = indexedAs(all);
  } else if (kept_from) {
    planned_from = *kept_from;
  }
  const PointCloud& cloud = whole ? *kept : planned_storage;
  if (planned_from) {
    index = &planned_index.emplace(cloud.points, indexed, *planned_from);
    stages.push_back({StageId::planned_index, msSince(t_index), input.size(), cloud.size(),
                      fmt::format("the index viewed on the {} points planned", cloud.size())});
  }
  // Boundary verdicts found while scanning, for a single planned part: its points in the scan.
  ScanVerdicts scan_verdicts;
  if (cache.boundary && !any_pre && !several && cache.boundary->usableFor(input.points)) {
    scan_verdicts.boundary = cache.boundary, scan_verdicts.scan = &input.points;
    scan_verdicts.from = std::move(planned_from);
  }
  const KdTree* tree = several ? nullptr : index;  // several parts plan on their own views, below

  if (o.auto_interval && o.edges.mode != EdgeMode::only) {
    t0 = Clock::now();
    r.spacing = cache.interval_search ? *cache.interval_search : optimiseInterval(o.spray, o.spacing);
    stages.push_back({StageId::interval_search, msSince(t0), r.spacing->curve.size(), r.spacing->windows.size(),
                      fmt::format("interval <= {:.3f} mm (raster CV {:.2f} % <= {:.1f} %), {} admissible range(s){}",
                                  r.spacing->interval_mm, 100 * r.spacing->cv, 100 * o.spacing.tolerance,
                                  r.spacing->windows.size(), cache.interval_search ? ", searched once for the line" : "")});
  }

  std::vector<PartPlan> planned;        // in the order of `chosen`
  std::vector<PointCloud> part_clouds;  // only with several chosen parts
  part_clouds.reserve(chosen.size());
  for (std::size_t c = 0; c < chosen.size(); ++c) {
    std::optional<KdTree> part_tree;
    PartLog log;
    if (several) {
      const auto t_part = Clock::now();
      part_clouds.push_back(select(*kept, parts[chosen[c]]));
      part_tree.emplace(part_clouds.back().points, indexed, indexedAs(parts[chosen[c]]));
      log.stages.push_back({StageId::planned_index, msSince(t_part), kept->size(), part_clouds.back().size(),
                            fmt::format("the index viewed on the part's {} points", part_clouds.back().size())});
    }
    const PointCloud& pc = several ? part_clouds.back() : cloud;
    const std::size_t number = parts.empty() ? 1 : chosen[c] + 1;
    try {
      planned.push_back(planPart(pc, several ? *part_tree : *tree, r.point_spacing_mm, o, r.spacing, obstacle_cloud,
                                 pre.background_plane, several ? ScanVerdicts{} : scan_verdicts, !several, log));
    } catch (const Error& e) {
      if (!several && parts.size() <= 1) throw;
      const Aabb box = boundingBox(pc.points);
      const Eigen::Vector3f mid = (box.min + box.max) / 2;
      throw Error(e.kind(), fmt::format("part {} of {} ({} points, centred at {:.0f}, {:.0f}, {:.0f} mm): {}; --part N plans "
                                        "one part only",
                                        number, parts.size(), pc.size(), mid.x(), mid.y(), mid.z(), e.what()));
    }
    planned.back().summary.number = number;
    for (auto& p : planned.back().passes) p.part = number;
    const std::string label = several ? fmt::format("part {}: ", number) : "";
    for (auto& s : log.stages) s.note = label + s.note;
    stages.insert(stages.end(), log.stages.begin(), log.stages.end());
    for (auto& d : log.diagnostics) {
      d.message = label + d.message;
      d.part = number;
      r.diagnostics.push_back(std::move(d));
    }
  }
  const std::vector<std::size_t> order = travelOrder(planned);  // r.parts[i] is planned[order[i]]
  for (const std::size_t k : order) {
    PartPlan& p = planned[k];
    p.summary.passes = p.passes.size();
    for (auto& pass : p.passes) r.path.passes.push_back(std::move(pass));
    r.slice_points += p.slice_points, r.boundary_points += p.boundary_points;
    r.contours.insert(r.contours.end(), p.contours.begin(), p.contours.end());
    r.parts.push_back(p.summary);
  }
  r.frame = planned.front().summary.frame;
  r.interval_used_mm = planned.front().summary.interval_used_mm;
  r.gun_speed_mm_s = planned.front().summary.gun_speed_mm_s;
  makeQuaternionsContinuous(r.path);

  secure(r, obstacle_cloud, pre.background_plane, o, std::move(planned.front().clearing));  // and the robot, when given

  // Each chosen part's cloud as planned (what its gun can see), and all of them together.
  auto partCloud = [&](std::size_t c) -> const PointCloud& {
    if (planned[c].visible) return *planned[c].visible;
    return several ? part_clouds[c] : cloud;
  };
  const bool any_hidden = std::any_of(planned.begin(), planned.end(), [](const PartPlan& p) { return p.visible.has_value(); });
  PointCloud visible_storage;  // the visible points of several parts together
  if (any_hidden && several)
    for (std::size_t c = 0; c < chosen.size(); ++c)
      visible_storage.points.insert(visible_storage.points.end(), partCloud(c).points.begin(), partCloud(c).points.end());
  const PointCloud& seen = !any_hidden ? cloud : several ? visible_storage : *planned.front().visible;  // the film lies on this
  r.planned_points = seen.size();

  // A path that leaves most of a part unpainted is no path: say so instead of writing it.
  t0 = Clock::now();
  const double reach = 0.7 * o.spray.acrossRadius();
  const PartSummary* worst = nullptr;
  for (std::size_t i = 0; i < r.parts.size(); ++i) {
    PartSummary& s = r.parts[i];
    std::vector<const Pass*> own_passes;
    for (const auto& p : r.path.passes)
      if (p.part == s.number) own_passes.push_back(&p);
    s.coverage = coverageOf(partCloud(order[i]), own_passes, reach);
    if (!worst || s.coverage < worst->coverage) worst = &s;
  }
  r.coverage = worst->coverage;
  stages.push_back({StageId::coverage, msSince(t0), seen.size(), r.path.waypointCount(),
                    fmt::format("{:.1f} % of the {} within {:.1f} mm of a spraying pass", 100 * r.coverage,
                                r.parts.size() > 1 ? fmt::format("least covered part ({})", worst->number) : "part", reach)});
  if (o.min_coverage > 0 && o.edges.mode != EdgeMode::only && r.path.safe.value_or(true) && r.coverage < o.min_coverage)
    throw Error(ErrorKind::bad_input,
                fmt::format("the path reaches only {:.1f} % of {} ({} passes; {:.1f} % wanted, within {:.1f} mm of a spraying "
                            "pass): the scan may be too sparse to slice (point spacing {:.1f} mm), or in other units "
                            "(--input-units); --min-coverage 0 writes the path anyway",
                            100 * r.coverage,
                            r.parts.size() > 1 ? fmt::format("part {} of {}", worst->number, r.pieces) : std::string("the part"),
                            worst->passes, 100 * o.min_coverage, reach, r.point_spacing_mm));

  if (o.simulate || o.optimise == FilmOptimisation::film) {
    const CoatingOptions c = coatingOptionsFor(o, r.gun_speed_mm_s);
    // The surface the film lies on, shared by the film model and the simulation: the one pass
    // placement figured on a single part (the same cloud) when the path's gun is on the same side.
    std::optional<CoatingGeometry> g;
    if (!several && planned.front().geometry && planned.front().geometry->sameGunSide(r.path))
      g = std::move(planned.front().geometry);
    else {
      std::optional<KdTree> seen_index;  // the planning index where it covers exactly the film's cloud
      const KdTree& si = &seen == &cloud && tree ? *tree : seen_index.emplace(seen.points);
      g = coatingGeometry(seen, si, r.point_spacing_mm, r.path, o.spray, c);
    }
    if (o.optimise == FilmOptimisation::film) {
      // Gun speeds from the film of this path on this part (the film at the planned speeds from the
      // model), then the film they lay, simulated in full.
      t0 = Clock::now();
      const FilmModel model = filmModel(seen, *g, r.path, o.spray, c, o.film_model);
      SpeedOptions so = o.speeds;
      if (so.target_um == 0) so.target_um = c.target_thickness_um;
      const Eigen::VectorXd planned_film = model.film(model.dwell());
      const std::vector<float> film(planned_film.data(), planned_film.data() + planned_film.size()),
          area(model.area_mm2.begin(), model.area_mm2.end());
      PlanResult::Optimisation opt{optimiseSpeeds(model, r.path, r.gun_speed_mm_s, so),
                                   coatingFigures(film, area, {}, c.target_thickness_um),
                                   coatingFigures(film, area, model.interior, c.target_thickness_um),
                                   model.samples.size(),
                                   model.segments.size(),
                                   static_cast<std::size_t>(model.rate.nonZeros())};
      applySpeeds(r.path, model, opt.speeds);
      const SpeedResult& sr = opt.speeds;
      stages.push_back({StageId::film_optimisation, msSince(t0), model.samples.size(), model.segments.size(),
                        fmt::format("gun speed of {} segments on {} samples ({} non-zeros): RMS off {:.2f} µm {:.2f} -> "
                                    "{:.2f} µm, {:.0f}-{:.0f} mm/s, {} sweeps",
                                    model.segments.size(), model.samples.size(), opt.nonzeros, sr.target_um, sr.rms_before_um,
                                    sr.rms_after_um, sr.min_speed_used_mm_s, sr.max_speed_used_mm_s, sr.sweeps)});
      r.optimisation = std::move(opt);
    }
    r.coating = simulateCoating(seen, std::move(*g), r.path, o.spray, c);
    stages.insert(stages.end(), r.coating->stages.begin(), r.coating->stages.end());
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
  const std::vector<ResolvedOption> resolved = resolvedOptions(r, o);
  if (!resolved.empty()) {
    std::string note;
    for (const auto& v : resolved) note += fmt::format("{}{} {} -> {}", note.empty() ? "" : "; ", v.key, v.given, v.used);
    stages.push_back({StageId::options_used, 0.0, 0, 0, note});
  }
  own.reset(), planned_index.reset();  // nothing refers to the clouds any more
  if (any_hidden)
    r.planned_cloud = several ? std::move(visible_storage) : std::move(*planned.front().visible);
  else if (!whole)
    r.planned_cloud = std::move(planned_storage);
  else if (!cleaned.empty())
    r.planned_cloud = std::move(cleaned);
  else if (any_pre)
    r.planned_cloud = std::move(pre.cloud);
  else if (o.simulate)
    r.planned_cloud = input;
  return r;
}

}  // namespace

PlanResult plan(const PointCloud& cloud, const PlanOptions& options) { return planWith(cloud, options, {}); }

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
  return select(cloud, indicesWhere(isolatedInliers(cloud, tree, spacing, o.outliers)));
}

PlanResult plan(const PointCloud& cloud, const PlanOptions& options, const PlanCache& cache) {
  return planWith(cloud, options, cache);
}

}  // namespace spraypath
