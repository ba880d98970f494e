// The raster of one part (paper III.B, III.E): slices → ordering → curves → normals from the
// original cloud → gun poses.
#include <fmt/format.h>

#include "plan_steps.hpp"

namespace spraypath::detail {

void gunPoses(Raster& r, const PoseOptions& given, double margin_mm) {
  std::vector<StageReport> row;
  StageTimer timer(row, StageId::surface_gun_path);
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
  timer.done(in, waypoints,
             fmt::format("standoff {} mm, axis smoothing σ {} mm, margin {} mm", pose.standoff_mm, pose.normal_smoothing_mm,
                         pose.margin_mm));
  std::erase_if(r.stages, [](const StageReport& s) { return s.id == StageId::surface_gun_path; });
  r.stages.push_back(row.front());
}

namespace {

// The slice points of each pass, ordered (III.B), with their rows and diagnostics.
OrderResult slicesOf(Raster& r, const FrameResult& fr, double spacing, const PlanOptions& o, const SliceOptions& slice) {
  StageTimer slicing(r.stages, StageId::slice);
  const SliceResult sr = sliceCloud(fr.aligned, spacing, slice);
  r.interval_used_mm = sr.interval_used_mm, r.length_mm = sr.surface_length_mm, r.planes = sr.planes;
  slicing.done(sr.band_points, sr.pairs,
               fmt::format("{} planes, interval {:.3f} mm (a = {:.6g} mm), band ±{:.2f} mm", sr.planes, sr.interval_used_mm,
                           slice.interval_mm, sr.band_half_mm));

  StageTimer sorting(r.stages, StageId::sorting);
  OrderResult ord = orderSlices(sr, spacing, slice);
  r.slice_points = ord.points;
  std::size_t segments = 0;
  for (const auto& s : ord.slices) segments += s.segments.size();
  sorting.done(sr.pairs, ord.points, fmt::format("{} passes, {} segments", ord.slices.size(), segments));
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
  return ord;
}

// A smooth curve per segment of every pass, in the base frame.
std::vector<std::vector<ResampledCurve>> curvesOf(Raster& r, const OrderResult& ord, const FrameResult& fr,
                                                  const PlanOptions& o) {
  StageTimer fitting(r.stages, StageId::surface_fitting);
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
  fitting.done(ord.points, resampled,
               fmt::format("cubic B-spline, knots {} mm, step {} mm", o.spline.knot_spacing_mm, o.spline.step_mm));
  return curves;
}

// The curves' samples projected back on the surface, with the normals of the original cloud (III.E).
void surfaceUnder(Raster& r, const std::vector<std::vector<ResampledCurve>>& curves, const FrameResult& fr, const KdTree& tree,
                  double spacing, const PlanOptions& o) {
  StageTimer normals(r.stages, StageId::slice_normals);
  std::vector<Eigen::Vector3d> queries;
  for (const auto& pass : curves)
    for (const auto& c : pass) queries.insert(queries.end(), c.points.begin(), c.points.end());
  const std::vector<SurfaceEstimate> est = estimateSurface(tree, queries, fr.frame.axes.col(2), spacing, o.normals);
  normals.done(queries.size(), est.size(),
               fmt::format("PCA of k = {} within {:.1f} mm", o.normals.k, o.normals.radius_factor * spacing));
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
}

}  // namespace

Raster rasterPasses(const FrameResult& fr, const KdTree& tree, double spacing, const PlanOptions& o, const SliceOptions& slice,
                    const PoseOptions& pose, double margin_mm) {
  Raster r;
  const OrderResult ord = slicesOf(r, fr, spacing, o, slice);
  surfaceUnder(r, curvesOf(r, ord, fr, o), fr, tree, spacing, o);
  gunPoses(r, pose, margin_mm);
  return r;
}

}  // namespace spraypath::detail
