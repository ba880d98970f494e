// One part planned: pose and visibility → raster ∥ edge geometry ∥ obstacle map → edge passes →
// pass placement by simulation → pass assembly → gun speed.
#include <fmt/format.h>

#include <algorithm>
#include <deque>
#include <exception>

#include "plan_steps.hpp"
#include "spraypath/error.hpp"
#include "spraypath/threads.hpp"

namespace spraypath::detail {

namespace {

// The edge passes at one offset and tilt (planned once per pair).
struct EdgeSet {
  double offset_mm = 0, tilt_deg = 0;
  std::vector<Pass> passes;
  std::vector<std::uint8_t> hole;  // per pass: 1 round a hole
};

// What placement by simulation works with: the surface and its samples, the obstacles, and
// each layout scored with its raster (in the order the search saw them scored).
struct Bench {
  CoatingOptions coating;
  CoatingGeometry geometry;
  std::optional<Clearing> own;  // the obstacles, where the part's were not built beside its raster
  const Clearing* clear = nullptr;
  bool repairs = true;  // layouts are scored as the clearance stage leaves them
  FilmSamples rows;
  std::vector<PlacementCandidate> candidates;
  std::vector<Raster> rasters;
};

class PartPlanner final : public PlacementEvaluator {
 public:
  PartPlanner(const PartInput& in, PartLog& log) : in_(in), o_(in.options), log_(log) {}

  PartPlan run() {
    poseTheVisiblePart();
    fitTheOptionsToTheSize();
    const std::size_t raster_rows = log_.stages.size(), raster_diagnostics = log_.diagnostics.size();
    findRasterEdgesAndObstacles();
    planTheConfiguredEdgePasses();
    placeThePasses();
    // The chosen raster's rows and diagnostics go where the raster ran: before the edge stages'.
    log_.stages.insert(log_.stages.begin() + static_cast<std::ptrdiff_t>(raster_rows), raster_.stages.begin(),
                       raster_.stages.end());
    log_.diagnostics.insert(log_.diagnostics.begin() + static_cast<std::ptrdiff_t>(raster_diagnostics),
                            raster_.diagnostics.begin(), raster_.diagnostics.end());
    out_.summary.interval_used_mm = raster_.interval_used_mm;
    out_.slice_points = raster_.slice_points;
    out_.passes = assemble(raster_, chosen_);
    setTheGunSpeed();
    return std::move(out_);
  }

  // ---- pass placement's evaluator: each layout's film on this part -------------------------
  PlacementScore scoreConfigured() override { return evaluate(chosen_, raster_); }

  std::optional<PlacementScore> score(const PlacementCandidate& cand) override {
    SliceOptions so = slice_;
    if (cand.planes > 0)
      so.plane_count = cand.planes, so.plane_spacing_mm = cand.spacing_mm, so.outer_plane_spacing_mm = cand.outer_spacing_mm;
    else if (cand.even)
      so = o_.slice;
    PoseOptions pose = o_.pose;
    if (cand.gap_margin_share >= 0) pose.gap_margin_share = cand.gap_margin_share;
    // The same planes as a layout tried already: its curves, the gun poses at this margin.
    const auto same = std::find_if(bench_->candidates.begin(), bench_->candidates.end(), [&](const PlacementCandidate& t) {
      return t.planes == cand.planes && t.spacing_mm == cand.spacing_mm && t.outer_spacing_mm == cand.outer_spacing_mm &&
             t.even == cand.even;
    });
    Raster ras;
    if (same != bench_->candidates.end()) {
      ras = bench_->rasters[static_cast<std::size_t>(same - bench_->candidates.begin())];
      gunPoses(ras, pose, marginFor(cand));
    } else {
      ras = rasterPasses(fr_, *tree_v_, in_.spacing_mm, o_, so, pose, marginFor(cand));
    }
    if (ras.passes.empty()) return std::nullopt;
    try {
      return evaluate(cand, std::move(ras));
    } catch (const Error&) {  // a layout whose film cannot be figured (nothing sprays on the facing surface) is no choice
      return std::nullopt;
    }
  }

  bool hasClosedEdgePass(const PlacementCandidate& cand) override {
    const std::vector<Pass>& ps = edgeSet(cand).passes;
    return std::any_of(ps.begin(), ps.end(), [](const Pass& p) { return p.closed; });
  }

  bool crossesHole(std::size_t k) const override {
    const Raster& ras = bench_->rasters[k];
    return std::any_of(ras.curves.begin(), ras.curves.end(), [](const auto& segs) { return segs.size() > 1; });
  }

  bool staysSafe(std::size_t k) override {
    ToolPath probe;
    probe.passes = assemble(bench_->rasters[k], bench_->candidates[k]);
    return secureToolPath(probe, bench_->clear->obstacles, o_.minClearance(), speedFor(bench_->rasters[k]), o_.motion,
                          o_.clearance)
        .safe;
  }

 private:
  // ---- the steps ---------------------------------------------------------------------------

  // The pose; what the gun cannot see from its side (an underside, a fold) is not planned, and the
  // pose is taken again on what is left. It stays an obstacle for the clearance stage.
  void poseTheVisiblePart() {
    Stopwatch pose_clock;
    fr_ = alignCloud(in_.cloud, o_.frame);
    double pose_ms = pose_clock.ms();
    cloud_v_ = &in_.cloud, tree_v_ = &in_.tree;
    if (o_.visibility.gap_spacings > 0) {
      StageTimer timer(log_.stages, StageId::visibility);
      const VisibilityResult vis = visibleFromAbove(fr_.aligned, in_.spacing_mm, o_.visibility);
      if (vis.hidden > 0) {
        if (vis.hidden + 3 > in_.cloud.size())
          throw Error(ErrorKind::bad_input, "no surface left after removing what lies under another surface");
        visible_from_ = indicesWhere(vis.visible);
        out_.visible = select(in_.cloud, visible_from_);
        cloud_v_ = &*out_.visible;
        tree_v_ = &visible_tree_.emplace(cloud_v_->points, in_.tree, visible_from_);  // a view: a few points hidden
        const Stopwatch again;
        fr_ = alignCloud(*cloud_v_, o_.frame);
        pose_ms += again.ms();
        log_.diagnostics.push_back(
            {DiagnosticCode::hidden_points,
             fmt::format("{} point(s) under another surface (an underside or a fold: {} columns of {:.1f} mm hold "
                         "more than one layer) are not planned; they stay obstacles",
                         vis.hidden, vis.layered_columns, vis.cell_mm),
             {{"points", static_cast<double>(vis.hidden)},
              {"layered_columns", static_cast<double>(vis.layered_columns)},
              {"cell_mm", vis.cell_mm}}});
      }
      timer.done(in_.cloud.size(), in_.cloud.size() - vis.hidden,
                 fmt::format("{} hidden under another surface (gap > {:.1f} mm in columns of {:.1f} mm)", vis.hidden, vis.gap_mm,
                             vis.cell_mm));
    }
    out_.summary.frame = fr_.frame;
    out_.summary.points = cloud_v_->size();
    out_.summary.centroid = fr_.frame.centroid;
    const Eigen::Vector3f extent = fr_.aligned_box.extent();
    log_.stages.push_back(
        {StageId::pose, pose_ms, cloud_v_->size(), cloud_v_->size(),
         fmt::format("extent {:.1f} × {:.1f} × {:.1f} mm{}", extent.x(), extent.y(), extent.z(),
                     fr_.frame.in_plane_ambiguous ? ", in-plane axes ambiguous: slicing axis from base x" : "")});
    if (fr_.frame.in_plane_ambiguous)
      log_.diagnostics.push_back({DiagnosticCode::in_plane_axes_ambiguous,
                                  "the part is nearly isotropic in plane; the slicing axis follows the base x axis",
                                  {}});
  }

  // A part smaller than the footprint (both in-plane extents under 2 R): the raster alone, with
  // the full overspray margin, paints it; a ring of edge passes round it would lay most of the paint.
  void fitTheOptionsToTheSize() {
    const Eigen::Vector3f extent = fr_.aligned_box.extent();
    if (o_.edges.mode != EdgeMode::off && o_.edges.mode != EdgeMode::only &&
        std::max(extent.x(), extent.y()) < 2 * o_.spray.acrossRadius()) {
      o_.edges.mode = EdgeMode::off;
      log_.diagnostics.push_back(
          {DiagnosticCode::part_smaller_than_spray,
           fmt::format("the part ({:.0f} × {:.0f} mm) is smaller than the spray footprint (2 R = {:.0f} "
                       "mm): a minimal path, the raster with the full margin and no edge passes",
                       extent.x(), extent.y(), 2 * o_.spray.acrossRadius()),
           {{"length_mm", extent.x()}, {"width_mm", extent.y()}, {"footprint_mm", 2 * o_.spray.acrossRadius()}}});
    }
    slice_ = o_.slice;
    if (in_.interval_search)
      slice_.interval_mm = in_.interval_search->interval_mm, slice_.admissible_intervals_mm = in_.interval_search->windows;
    // Edge passes at the configured offset first; pass placement may add others.
    edge_sets_.push_back({o_.edges.offset_mm.value_or(o_.spray.acrossRadius() / 2), o_.edges.tilt_deg, {}, {}});
    chosen_.even = o_.auto_interval;  // with auto: the fixed default first (the even rule at the configured interval)
  }

  // The raster, the edge geometry and the obstacle map (asked for by a single part, built for its
  // frame) do not depend on one another: they are found side by side, two at a time, one core each
  // (the loops inside them then run on one thread: nested regions are inactive). Never more threads
  // than the plan has (PlanOptions::threads).
  void findRasterEdgesAndObstacles() {
    const bool raster_on = o_.edges.mode != EdgeMode::only, edges_on = o_.edges.mode != EdgeMode::off;
    const bool obstacles_on = in_.obstacle_map == ObstacleMapBuild::beside_the_raster;
    const int side_by_side = std::min(2, availableThreads());
    std::exception_ptr raster_error, edge_error, obstacle_error;
    auto guarded = [](std::exception_ptr& error, const auto& work) {
      try {
        work();
      } catch (...) {
        error = std::current_exception();
      }
    };
#pragma omp parallel sections num_threads(side_by_side) if (int{raster_on} + int{edges_on} + int{obstacles_on} >= 2)
    {
#pragma omp section
      guarded(raster_error, [&] {
        if (raster_on) raster_ = rasterPasses(fr_, *tree_v_, in_.spacing_mm, o_, o_.slice, o_.pose, o_.effectiveMargin());
      });
#pragma omp section
      guarded(edge_error, [&] {
        if (edges_on) findEdgeGeometry();
      });
#pragma omp section
      guarded(obstacle_error, [&] {
        if (obstacles_on) out_.clearing.emplace(clearing(in_.obstacle_cloud, in_.background, fr_.frame, in_.spacing_mm, o_));
      });
    }
    if (raster_error) std::rethrow_exception(raster_error);
    if (raster_on && raster_.slices == 0 && !edges_on)
      throw Error(ErrorKind::bad_input,
                  fmt::format("no slice met the surface ({} points, spacing {:.3f} mm): is this a surface scan? a point "
                              "cloud without faces or with too few points cannot be sliced",
                              cloud_v_->size(), in_.spacing_mm));
    if (edge_error) std::rethrow_exception(edge_error);
    if (obstacle_error) std::rethrow_exception(obstacle_error);
    // Side by side: their times overlap (the raster's rows and the edge geometry's).
    const bool beside = side_by_side > 1 && int{raster_on} + int{edges_on} + int{obstacles_on} >= 2;
    for (StageReport& s : raster_.stages) s.beside = beside;
    if (edge_geometry_)
      for (StageReport& s : edge_geometry_->stages) s.beside = beside;
    out_.side_by_side = beside;
  }

  void planTheConfiguredEdgePasses() {
    edge_start_ = raster_.passes.empty() ? Eigen::Vector3d(fr_.frame.centroid + fr_.frame.axes.col(2) * o_.pose.standoff_mm)
                                         : raster_.passes.back().waypoints.back().position;
    if (o_.edges.mode != EdgeMode::off) {
      EdgeResult er = edgesAt(edge_sets_.front().offset_mm, edge_sets_.front().tilt_deg);
      log_.stages.insert(log_.stages.end(), er.stages.begin(), er.stages.end());
      log_.diagnostics.insert(log_.diagnostics.end(), er.diagnostics.begin(), er.diagnostics.end());
      out_.boundary_points = er.boundary_points;
      out_.contours = std::move(er.contours);
      edge_sets_.front().passes = std::move(er.passes);
      edge_sets_.front().hole = std::move(er.hole);
    }
    if (raster_.passes.empty() && edge_sets_.front().passes.empty())
      throw Error(ErrorKind::bad_input,
                  fmt::format("nothing to plan: no slice met the surface and no edge contour was found ({} points, "
                              "spacing {:.3f} mm)",
                              cloud_v_->size(), in_.spacing_mm));
  }

  // Pass placement by simulation (auto interval, optimise film): every candidate's film on this
  // part from the film model on coarse samples; the best stays (placement.hpp).
  void placeThePasses() {
    if (!(o_.auto_interval || o_.optimise == FilmOptimisation::film) || raster_.passes.empty()) return;
    ToolPath configured;
    configured.passes = assemble(raster_, chosen_);
    if (configured.waypointCount() > o_.placement.max_waypoints) {
      skipPlacement(fmt::format("pass placement skipped: the configured path has {} waypoints (more than {}; is the part in "
                                "the units it was scanned in?): planned as configured (auto: the default layout)",
                                configured.waypointCount(), o_.placement.max_waypoints),
                    configured.waypointCount());
      return;
    }
    StageTimer timer(log_.stages, StageId::pass_placement);
    Bench& b = bench_.emplace();
    b.coating = coatingOptionsFor(o_, speedFor(raster_));
    b.geometry = coatingGeometry(*cloud_v_, *tree_v_, in_.spacing_mm, configured, o_.spray, b.coating);
    // Each layout is scored as the clearance stage will leave it (waypoints moved back, tilted or
    // cut, edge passes left out), against the whole cloud and the belt; where the configured layout
    // needs no repair, the others are taken as they are (the final check runs on the one kept).
    b.clear = out_.clearing ? &*out_.clearing
                            : &b.own.emplace(clearing(in_.obstacle_cloud, in_.background, fr_.frame, in_.spacing_mm, o_));
    {
      ToolPath probe = configured;
      const ClearanceResult cr =
          secureToolPath(probe, b.clear->obstacles, o_.minClearance(), speedFor(raster_), o_.motion, o_.clearance);
      b.repairs = cr.moved_waypoints + cr.tilted_waypoints + cr.cut_waypoints + cr.dropped_passes > 0;
    }
    FilmModelOptions fmo;
    fmo.sample_spacing_mm = o_.placement.sample_spacing_mm;
    fmo.rim_samples = o_.film_model.rim_samples;
    b.rows = filmSamples(*cloud_v_, b.geometry, fmo);
    PlacementChoice choice;
    try {
      choice = choosePlacement(*this, placementSetup(), o_.spray, o_.placement);
    } catch (const Error& e) {  // no film to figure (nothing sprays on the facing surface): planned as configured
      bench_.reset();
      skipPlacement(fmt::format("pass placement skipped: {}; planned as configured (auto: the default layout)", e.what()),
                    configured.waypointCount());
      return;
    }
    chosen_ = choice.candidates[choice.chosen];
    raster_ = std::move(b.rasters[choice.chosen]);
    const PlacementScore& won = choice.scores[choice.chosen];
    const PlacementScore& first = choice.scores.front();
    timer.done(choice.candidates.size(), 1,
               fmt::format("{} layouts on {} samples{}: {} (±10 % {:.1f} %, CV {:.1f} %, {:.2f} ml); as configured "
                           "±10 % {:.1f} %, CV {:.1f} %, {:.2f} ml",
                           choice.candidates.size(), b.rows.samples.size(),
                           o_.optimise == FilmOptimisation::film ? " with their speeds solved" : "", chosen_.describe(),
                           100 * won.within_10pct, 100 * won.cv, won.paint_ml, 100 * first.within_10pct, 100 * first.cv,
                           first.paint_ml));
    out_.summary.placement = std::move(choice);
    out_.geometry = std::move(b.geometry);
  }

  // Gun speed: as given, or for the target film on the raster's interval.
  void setTheGunSpeed() {
    const double speed = speedFor(raster_);
    if (o_.target_thickness_um > 0 && raster_.interval_used_mm > 0) {
      log_.stages.push_back({StageId::gun_speed, 0.0, 0, 0,
                             fmt::format("{:.1f} mm/s for {} µm at {} ml/min and interval {:.3f} mm", speed,
                                         o_.target_thickness_um, o_.spray.deposition_rate_ml_min, raster_.interval_used_mm)});
      if (speed < 10 || speed > 2000)
        log_.diagnostics.push_back({DiagnosticCode::gun_speed_out_of_range,
                                    fmt::format("the gun speed for {} µm is {:.1f} mm/s, outside 10-2000 mm/s: change the "
                                                "deposition rate or the target thickness",
                                                o_.target_thickness_um, speed),
                                    {{"gun_speed_mm_s", speed}, {"target_thickness_um", o_.target_thickness_um}}});
    } else if (o_.target_thickness_um > 0) {
      log_.diagnostics.push_back(
          {DiagnosticCode::target_thickness_ignored,
           fmt::format("a target thickness needs surface passes to set the gun speed; it stays {} mm/s", o_.gun_speed_mm_s),
           {{"gun_speed_mm_s", o_.gun_speed_mm_s}, {"target_thickness_um", o_.target_thickness_um}}});
    }
    out_.summary.gun_speed_mm_s = speed;
    out_.summary.edges = chosen_.edges == EdgeChoice::none && o_.edges.mode != EdgeMode::off ? EdgeMode::off : o_.edges.mode;
    out_.summary.margin_used_mm = marginFor(chosen_);
  }

  // ---- helpers -----------------------------------------------------------------------------

  void skipPlacement(std::string message, std::size_t waypoints) {
    log_.diagnostics.push_back(
        {DiagnosticCode::placement_skipped,
         std::move(message),
         {{"waypoints", static_cast<double>(waypoints)}, {"max_waypoints", static_cast<double>(o_.placement.max_waypoints)}}});
  }

  [[nodiscard]] PlacementSetup placementSetup() const {
    const EdgeSet& configured = edge_sets_.front();
    return {.configured = chosen_,
            .auto_interval = o_.auto_interval,
            .optimise_film = o_.optimise == FilmOptimisation::film,
            .raster_length_mm = raster_.length_mm,
            .raster_planes = raster_.planes,
            .edge_passes = !configured.passes.empty(),
            .hole_passes = std::any_of(configured.hole.begin(), configured.hole.end(), [](std::uint8_t h) { return h != 0; }),
            .edge_offset_mm = configured.offset_mm,
            .edge_tilt_deg = configured.tilt_deg,
            .gap_margin_share = o_.pose.gap_margin_share,
            .auto_margin = o_.margin_mm < 0,
            .layouts_repaired = bench_->repairs,
            .spacing_tolerance = o_.spacing.tolerance};
  }

  // A layout's film at the screening samples, as the clearance stage will leave it where the
  // layouts are repaired; the layout and its raster are kept for the search.
  PlacementScore evaluate(const PlacementCandidate& cand, Raster ras) {
    Bench& b = *bench_;
    const bool film = o_.optimise == FilmOptimisation::film;
    ToolPath path;
    path.passes = assemble(ras, cand);
    bool safe = true;
    if (b.repairs)
      safe = secureToolPath(path, b.clear->obstacles, o_.minClearance(), speedFor(ras), o_.motion, o_.clearance).safe;
    const FilmModel m = filmModel(*cloud_v_, b.geometry, b.rows, path, o_.spray, b.coating);
    PlacementScore s = scorePlacement(m, path, o_.spray, speedFor(ras), b.coating.target_thickness_um,
                                      film ? &o_.speeds : nullptr, o_.placement, o_.motion);
    s.safe = safe;
    b.candidates.push_back(cand);
    b.rasters.push_back(std::move(ras));
    return s;
  }

  [[nodiscard]] EdgeOptions edgeOptions(double offset_mm, double tilt_deg) const {
    EdgeOptions eo = o_.edges;
    eo.offset_mm = offset_mm, eo.tilt_deg = tilt_deg;
    eo.boundary.scan_gaps = o_.scan_gaps;  // the part's cloud is in the scan's frame: y along the belt
    return eo;
  }

  // The contours and the surface under them, found once (with the boundary verdicts found while
  // scanning, where they hold).
  void findEdgeGeometry() {
    const EdgeOptions eo = edgeOptions(edge_sets_.front().offset_mm, edge_sets_.front().tilt_deg);
    std::optional<std::vector<BoundaryVerdict>> known;
    if (in_.scanned.boundary) {
      std::optional<std::vector<std::uint32_t>> from = in_.scanned.from;
      if (out_.visible) {  // compose: visible point → planned point → scan point
        std::vector<std::uint32_t> composed = visible_from_;
        for (auto& i : composed) i = from ? (*from)[i] : i;
        from = std::move(composed);
      }
      known = in_.scanned.boundary->known(*in_.scanned.scan, in_.spacing_mm, eo.boundary, from ? &*from : nullptr);
    }
    edge_geometry_ =
        edgeGeometry(*cloud_v_, *tree_v_, fr_.frame, in_.spacing_mm, o_.spline, o_.normals, eo, known ? &*known : nullptr);
  }

  EdgeResult edgesAt(double offset_mm, double tilt_deg) {
    if (!edge_geometry_) findEdgeGeometry();
    return edgePasses(*edge_geometry_, edge_start_, o_.pose, edgeOptions(offset_mm, tilt_deg));
  }

  // The edge passes at a candidate's offset and tilt (planned once per pair).
  const EdgeSet& edgeSet(const PlacementCandidate& cand) {
    const double offset = cand.edge_offset_mm.value_or(edge_sets_.front().offset_mm);
    const double tilt = cand.edge_tilt_deg.value_or(edge_sets_.front().tilt_deg);
    for (const EdgeSet& e : edge_sets_)
      if (e.offset_mm == offset && e.tilt_deg == tilt) return e;
    EdgeResult er = edgesAt(offset, tilt);
    edge_sets_.push_back({offset, tilt, std::move(er.passes), std::move(er.hole)});
    return edge_sets_.back();
  }

  // A raster's passes and the edge passes a choice keeps, in the configured order, at its speed.
  std::vector<Pass> assemble(const Raster& ras, const PlacementCandidate& cand) {
    const EdgeSet& set = edgeSet(cand);
    std::vector<Pass> edges_kept, all;
    for (std::size_t i = 0; i < set.passes.size(); ++i)
      if (cand.edges == EdgeChoice::configured || (cand.edges == EdgeChoice::outer_only && !set.hole[i]))
        edges_kept.push_back(set.passes[i]);
    if (o_.edges.mode == EdgeMode::before) all = edges_kept;
    all.insert(all.end(), ras.passes.begin(), ras.passes.end());
    if (o_.edges.mode != EdgeMode::before) all.insert(all.end(), edges_kept.begin(), edges_kept.end());
    const double v = speedFor(ras);
    for (auto& p : all)
      for (auto& w : p.waypoints) w.speed_mm_s = v;
    return all;
  }

  [[nodiscard]] double speedFor(const Raster& ras) const {
    return o_.target_thickness_um > 0 && ras.interval_used_mm > 0
               ? gunSpeedForThickness(o_.spray, ras.interval_used_mm, o_.target_thickness_um)
               : o_.gun_speed_mm_s;
  }

  // The raster's overspray margin for a choice: its own, or the plan's for the edge passes it keeps.
  [[nodiscard]] double marginFor(const PlacementCandidate& cand) const {
    if (cand.margin_mm >= 0) return cand.margin_mm;
    if (cand.edges != EdgeChoice::none) return o_.effectiveMargin();
    return o_.margin_mm >= 0 ? o_.margin_mm : o_.spray.alongRadius();
  }

  const PartInput& in_;
  PlanOptions o_;  // the plan's, fitted to this part (edges off for a part smaller than the spray)
  PartLog& log_;
  PartPlan out_;
  FrameResult fr_;
  const PointCloud* cloud_v_ = nullptr;  // the part as planned: what the gun can see
  const KdTree* tree_v_ = nullptr;
  std::optional<KdTree> visible_tree_;
  std::vector<std::uint32_t> visible_from_;  // with points hidden: the visible points in the part's cloud
  SliceOptions slice_;                       // the configured planes, the interval search's windows
  Raster raster_;                            // the configured raster, then the chosen one
  std::optional<EdgeGeometry> edge_geometry_;
  std::deque<EdgeSet> edge_sets_;  // a deque: references to a set stay valid as others are added
  Eigen::Vector3d edge_start_{Eigen::Vector3d::Zero()};
  PlacementCandidate chosen_;  // the layout kept (the configured one unless placement chose another)
  std::optional<Bench> bench_;
};

}  // namespace

PartPlan planPart(const PartInput& part, PartLog& log) { return PartPlanner(part, log).run(); }

}  // namespace spraypath::detail
