#include "spraypath/plan.hpp"

#include <fmt/format.h>

#include <chrono>

#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"

namespace spraypath {

void PlanOptions::validate() const {
  preprocess.validate();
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
}

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
}  // namespace

namespace {
PlanResult planWith(const PointCloud& input, const PlanOptions& o, const PlanCache& cache) {
  const SpacingResult* cached_search = cache.interval_search;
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
    r.path.warnings.insert(r.path.warnings.end(), pre.warnings.begin(), pre.warnings.end());
  } else if (input.empty()) {
    throw Error(ErrorKind::bad_input, "the point cloud is empty: nothing to plan");
  }
  const PointCloud& cloud = any_pre ? pre.cloud : input;
  r.planned_points = cloud.size();

  auto t0 = Clock::now();
  const FrameResult fr = alignCloud(cloud, o.frame);
  r.frame = fr.frame;
  stages.push_back({"pose adjustment", msSince(t0), cloud.size(), cloud.size(),
                    fmt::format("extent {:.1f} × {:.1f} × {:.1f} mm{}", fr.aligned_box.extent().x(),
                                fr.aligned_box.extent().y(), fr.aligned_box.extent().z(),
                                fr.frame.in_plane_ambiguous ? ", in-plane axes ambiguous: slicing axis from base x" : "")});
  if (fr.frame.in_plane_ambiguous)
    r.path.warnings.push_back("the part is nearly isotropic in plane; the slicing axis follows the base x axis");

  t0 = Clock::now();
  const bool given_tree = cache.tree && !any_pre && &cache.tree->points() == &input.points;
  std::optional<KdTree> own;
  const KdTree& tree = given_tree ? *cache.tree : own.emplace(cloud.points);  // built once: spacing and normals share it
  r.point_spacing_mm = medianSpacing(tree);
  stages.push_back({"k-d index", msSince(t0), cloud.size(), cloud.size(),
                    fmt::format("spacing {:.3f} mm{}", r.point_spacing_mm, given_tree ? " (index built while scanning)" : "")});

  std::vector<Pass> surface_passes;
  if (o.edges.mode != EdgeMode::only) {
    SliceOptions slice = o.slice;
    if (o.auto_interval) {
      t0 = Clock::now();
      r.spacing = cached_search ? *cached_search : optimiseInterval(o.spray, o.spacing);
      slice.interval_mm = r.spacing->interval_mm;
      slice.admissible_intervals_mm = r.spacing->windows;
      stages.push_back({"spray parameter optimisation", msSince(t0), r.spacing->curve.size(), r.spacing->windows.size(),
                        fmt::format("interval <= {:.3f} mm (raster CV {:.2f} % <= {:.1f} %), {} admissible range(s){}",
                                    r.spacing->interval_mm, 100 * r.spacing->cv, 100 * o.spacing.tolerance,
                                    r.spacing->windows.size(), cached_search ? ", searched once for the line" : "")});
    }
    t0 = Clock::now();
    const SliceResult sr = sliceCloud(fr.aligned, r.point_spacing_mm, slice);
    r.interval_used_mm = sr.interval_used_mm;
    stages.push_back({"point cloud slice", msSince(t0), sr.band_points, sr.pairs,
                      fmt::format("{} planes, interval {:.3f} mm (a = {} mm), band ±{:.2f} mm", sr.planes,
                                  sr.interval_used_mm, slice.interval_mm, sr.band_half_mm)});

    t0 = Clock::now();
    const OrderResult ord = orderSlices(sr, r.point_spacing_mm, slice);
    r.slice_points = ord.points;
    std::size_t segments = 0;
    for (const auto& s : ord.slices) segments += s.segments.size();
    stages.push_back({"sorting of data", msSince(t0), sr.pairs, ord.points,
                      fmt::format("{} passes, {} segments", ord.slices.size(), segments)});
    if (ord.empty_planes)
      r.path.warnings.push_back(fmt::format("{} slicing plane(s) met no surface", ord.empty_planes));
    if (ord.dropped_segments)
      r.path.warnings.push_back(fmt::format("{} slice fragment(s) shorter than {} points dropped", ord.dropped_segments,
                                            o.slice.min_segment_points));
    if (ord.slices.empty() && o.edges.mode == EdgeMode::off)
      throw Error(ErrorKind::bad_input,
                  fmt::format("no slice met the surface ({} points, spacing {:.3f} mm): is this a surface scan? a point "
                              "cloud without faces or with too few points cannot be sliced",
                              cloud.size(), r.point_spacing_mm));
    if (ord.slices.empty()) r.path.warnings.push_back("no slicing plane met the surface: no surface passes");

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
          r.path.warnings.push_back(fmt::format("a segment of pass {} is too short to fit and was skipped", i + 1));
          continue;
        }
        resampled += c.points.size();
        curves[i].push_back(std::move(c));
      }
    stages.push_back({"surface curve fitting", msSince(t0), ord.points, resampled,
                      fmt::format("cubic B-spline, knots {} mm, step {} mm", o.spline.knot_spacing_mm, o.spline.step_mm)});

    // Normals from the original cloud (III.E), projecting the smoothed samples back on the surface.
    t0 = Clock::now();
    std::vector<Eigen::Vector3d> queries;
    queries.reserve(resampled);
    for (const auto& pass : curves)
      for (const auto& c : pass) queries.insert(queries.end(), c.points.begin(), c.points.end());
    const std::vector<SurfaceEstimate> est = estimateSurface(tree, queries, fr.frame.axes.col(2), r.point_spacing_mm, o.normals);
    stages.push_back({"slice point normal", msSince(t0), queries.size(), est.size(), fmt::format("PCA of k = {} within {:.1f} mm", o.normals.k, o.normals.radius_factor * r.point_spacing_mm)});

    t0 = Clock::now();
    PoseOptions pose = o.pose;
    pose.margin_mm = o.effectiveMargin();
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
      Pass p = gunPass(segs, PassKind::surface, pose);
      if (!p.waypoints.empty()) r.path.passes.push_back(std::move(p));
    }
    stages.push_back({"spray gun surface path", msSince(t0), resampled, r.path.waypointCount(),
                      fmt::format("standoff {} mm, axis smoothing σ {} mm, margin {} mm", pose.standoff_mm,
                                  pose.normal_smoothing_mm, pose.margin_mm)});
    surface_passes = std::move(r.path.passes);
    r.path.passes.clear();
  }
  std::vector<Pass> edge_passes;
  if (o.edges.mode != EdgeMode::off) {
    const Eigen::Vector3d start = surface_passes.empty() ? fr.frame.centroid + fr.frame.axes.col(2) * o.pose.standoff_mm
                                                         : surface_passes.back().waypoints.back().position;
    EdgeOptions eo = o.edges;
    if (!eo.offset_mm) eo.offset_mm = o.spray.acrossRadius() / 2;
    EdgeResult er = planEdges(cloud, tree, fr.frame, r.point_spacing_mm, start, o.spline, o.normals, o.pose, eo);
    stages.insert(stages.end(), er.stages.begin(), er.stages.end());
    r.path.warnings.insert(r.path.warnings.end(), er.warnings.begin(), er.warnings.end());
    r.boundary_points = er.boundary_points;
    r.contours = std::move(er.contours);
    edge_passes = std::move(er.passes);
  }
  auto append = [&](std::vector<Pass>& v) {
    for (auto& p : v) r.path.passes.push_back(std::move(p));
  };
  if (o.edges.mode == EdgeMode::before) append(edge_passes), append(surface_passes);
  else append(surface_passes), append(edge_passes);
  makeQuaternionsContinuous(r.path);
  if (r.path.passes.empty())
    throw Error(ErrorKind::bad_input,
                fmt::format("nothing to plan: no slice met the surface and no edge contour was found ({} points, "
                            "spacing {:.3f} mm)", cloud.size(), r.point_spacing_mm));

  // Gun speed: as given, or for the target film on the raster actually planned.
  r.gun_speed_mm_s = o.gun_speed_mm_s;
  if (o.target_thickness_um > 0) {
    if (r.interval_used_mm > 0) {
      r.gun_speed_mm_s = gunSpeedForThickness(o.spray, r.interval_used_mm, o.target_thickness_um);
      stages.push_back({"gun speed", 0.0, 0, 0,
                        fmt::format("{:.1f} mm/s for {} µm at {} ml/min and interval {:.3f} mm", r.gun_speed_mm_s,
                                    o.target_thickness_um, o.spray.deposition_rate_ml_min, r.interval_used_mm)});
      if (r.gun_speed_mm_s < 10 || r.gun_speed_mm_s > 2000)
        r.path.warnings.push_back(fmt::format("the gun speed for {} µm is {:.1f} mm/s, outside 10-2000 mm/s: change the "
                                              "deposition rate or the target thickness", o.target_thickness_um,
                                              r.gun_speed_mm_s));
    } else {
      r.path.warnings.push_back(fmt::format("a target thickness needs surface passes to set the gun speed; it stays {} mm/s",
                                            o.gun_speed_mm_s));
    }
  }
  for (auto& p : r.path.passes)
    for (auto& w : p.waypoints) w.speed_mm_s = r.gun_speed_mm_s;

  if (o.simulate) {
    CoatingOptions c = o.coating;
    c.gun_speed_mm_s = r.gun_speed_mm_s;
    c.standoff_mm = o.pose.standoff_mm;
    if (c.target_thickness_um == 0) c.target_thickness_um = o.target_thickness_um;
    r.coating = simulateCoating(cloud, tree, r.point_spacing_mm, r.path, o.spray, c);
    stages.insert(stages.end(), r.coating->stages.begin(), r.coating->stages.end());
    r.path.warnings.insert(r.path.warnings.end(), r.coating->warnings.begin(), r.coating->warnings.end());
  }
  if (any_pre) r.planned_cloud = std::move(pre.cloud);  // nothing refers to it any more
  else if (o.simulate) r.planned_cloud = input;
  return r;
}

}  // namespace

PlanResult plan(const PointCloud& cloud, const PlanOptions& options) { return planWith(cloud, options, {}); }

PlanResult plan(const PointCloud& cloud, const PlanOptions& options, const PlanCache& cache) {
  return planWith(cloud, options, cache);
}

}  // namespace spraypath
