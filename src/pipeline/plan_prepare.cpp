// Preparing the cloud for planning: preprocessing, the index and the point spacing, isolated
// points, parts and debris, the planned points' view of the index, the interval search.
#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include "plan_steps.hpp"
#include "spraypath/clusters.hpp"
#include "spraypath/error.hpp"

namespace spraypath {

PointCloud surfaceToPlan(const ReadResult& in, const MeshSamplingOptions& mesh, std::vector<StageReport>* stages) {
  if (in.faces.empty() || mesh.spacing_mm == 0) return in.cloud;
  const Stopwatch t0;
  MeshSampling s = sampleMesh(in.cloud.points, in.faces, mesh);
  s.cloud.sensor_origin = in.cloud.sensor_origin;
  if (stages)
    stages->push_back({StageId::mesh_sampling, t0.ms(), in.faces.size(), s.cloud.size(),
                       fmt::format("faces sampled every {:.2f} mm ({:.0f} mm2{}){}", s.spacing_mm, s.area_mm2,
                                   s.spacing_mm > mesh.spacing_mm ? fmt::format(", coarser than {} mm for at most {} samples",
                                                                                mesh.spacing_mm, mesh.max_points)
                                                                  : "",
                                   s.degenerate_faces ? fmt::format(", {} faces without area", s.degenerate_faces) : "")});
  return std::move(s.cloud);
}

namespace detail {

const std::vector<float>* sensorOf(const PointCloud& cloud) {
  for (const ScalarField& f : cloud.scalars)
    if (f.name == "sensor" && f.values.size() == cloud.size() && !f.values.empty() &&
        std::any_of(f.values.begin(), f.values.end(), [&](float v) { return v != f.values.front(); }))
      return &f.values;
  return nullptr;
}

double cloudSpacing(const PointCloud& cloud, const KdTree& tree) {
  const std::vector<float>* sensor = sensorOf(cloud);
  return sensor ? medianSpacingWithin(tree, *sensor) : medianSpacing(tree);
}

void preprocessCloud(PlanContext& c) {
  c.preprocessed = c.options.preprocess.enabled();
  if (c.preprocessed) {
    c.pre = preprocess(c.input, c.options.preprocess);
    c.result.path.stages.insert(c.result.path.stages.end(), c.pre.stages.begin(), c.pre.stages.end());
    c.result.diagnostics.insert(c.result.diagnostics.end(), c.pre.diagnostics.begin(), c.pre.diagnostics.end());
  } else if (c.input.empty()) {
    throw Error(ErrorKind::bad_input, "the point cloud is empty: nothing to plan");
  }
  c.kept = c.preprocessed ? &c.pre.cloud : &c.input;
}

// The index is built once (the spacing, isolated points, normals and every search share it) unless
// the scan brought one; the spacing is the one measured while scanning where it applies.
void indexCloud(PlanContext& c) {
  PlanResult& r = c.result;
  StageTimer timer(r.path.stages, StageId::index);
  const bool given_tree = c.cache.tree && !c.preprocessed && &c.cache.tree->points() == &c.input.points;
  c.indexed = given_tree ? c.cache.tree : &c.own_index.emplace(c.kept->points);
  c.neighbours =
      c.cache.neighbours && !c.preprocessed && c.cache.neighbours->usableFor(c.input.points) ? c.cache.neighbours : nullptr;
  const std::optional<double> scanned_spacing = c.neighbours ? c.neighbours->medianSpacing() : std::nullopt;
  const std::vector<float>* sensor = sensorOf(*c.kept);
  r.point_spacing_mm = scanned_spacing ? *scanned_spacing : cloudSpacing(*c.kept, *c.indexed);
  if (!(r.point_spacing_mm > 0))
    throw Error(ErrorKind::bad_input, fmt::format("point spacing is zero: most of the {} points repeat another exactly (a mesh "
                                                  "stored as a triangle soup?): merge equal positions first",
                                                  c.kept->size()));
  timer.done(c.kept->size(), c.kept->size(),
             fmt::format("spacing {:.3f} mm{}{}{}", r.point_spacing_mm, given_tree ? " (index built while scanning)" : "",
                         scanned_spacing ? " (spacing measured while scanning)" : "",
                         sensor && !scanned_spacing ? " (the sparsest sensor's own)" : ""));
}

namespace {

// The distance from point i to the plane its neighbours of one other sensor span (at least 4 of
// them within `reach`), or nothing where no other sensor sees the surface there.
std::optional<double> offOtherSensor(const KdTree& tree, const std::vector<float>& sensor, std::uint32_t i, double reach) {
  constexpr std::size_t k = 24;
  std::uint32_t idx[k];
  float d2[k];
  const std::size_t got = tree.knn(tree.points()[i], k, idx, d2);
  const auto& pts = tree.points();
  std::optional<float> other;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> near;
  for (std::size_t j = 0; j < got; ++j) {
    if (sensor[idx[j]] == sensor[i] || d2[j] > reach * reach) continue;
    if (!other) other = sensor[idx[j]];
    if (sensor[idx[j]] != *other) continue;
    near.push_back(pts[idx[j]].cast<double>());
    mean += near.back();
  }
  if (near.size() < 4) return std::nullopt;
  mean /= static_cast<double>(near.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& q : near) cov += (q - mean) * (q - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  return std::abs(es.eigenvectors().col(0).dot(pts[i].cast<double>() - mean));
}

}  // namespace

// Where two sensors see the same surface, the distance from one's points to the surface the
// other's span: their disagreement (p95); over 1 mm a miscalibrated rig, said so.
void checkSensorAgreement(PlanContext& c) {
  const std::vector<float>* sensor = sensorOf(*c.kept);
  if (!sensor) return;
  PlanResult& r = c.result;
  StageTimer timer(r.path.stages, StageId::sensor_agreement);
  const std::size_t n = c.kept->size(), stride = std::max<std::size_t>(1, n / 5000);
  const double reach = 3 * r.point_spacing_mm;
  std::vector<double> off;
  for (std::size_t i = 0; i < n; i += stride)
    if (const auto d = offOtherSensor(*c.indexed, *sensor, static_cast<std::uint32_t>(i), reach)) off.push_back(*d);
  if (off.empty()) {
    timer.done((n + stride - 1) / stride, 0, "no surface seen by two sensors");
    return;
  }
  const auto at = off.begin() + static_cast<std::ptrdiff_t>(std::min(off.size() - 1, off.size() * 95 / 100));
  std::nth_element(off.begin(), at, off.end());
  const double p95 = *at;
  timer.done((n + stride - 1) / stride, off.size(),
             fmt::format("p95 {:.2f} mm off the surface another sensor sees, over {} points", p95, off.size()));
  if (p95 > 1.0)
    r.diagnostics.push_back({DiagnosticCode::sensors_disagree,
                             fmt::format("the rig's sensors see the same surface {:.2f} mm apart (p95 over {} points, more than "
                                         "1 mm): a sensor's extrinsic or the encoder is off; check the rig's calibration",
                                         p95, off.size()),
                             {{"p95_mm", p95}, {"points", static_cast<double>(off.size())}}});
}

// Isolated points (reflections and mixed pixels in the air round the part) would inflate the
// extent, the planes and the travel height: a point with fewer than min_neighbors others within
// radius_spacings point spacings is dropped. Clean scans lose nothing and keep their index. The
// spacing stays the one measured with them (they are a few in a thousand, its median moves little).
void dropIsolatedPoints(PlanContext& c) {
  const OutlierOptions& oo = c.options.outliers;
  if (!(oo.radius_spacings > 0)) return;
  PlanResult& r = c.result;
  StageTimer timer(r.path.stages, StageId::isolated_points);
  const double radius = oo.radius_spacings * r.point_spacing_mm;
  std::optional<std::vector<bool>> found = c.neighbours ? c.neighbours->inliers(radius, oo.min_neighbors) : std::nullopt;
  c.isolated_while_scanning = found.has_value();
  const std::vector<bool> keep =
      found ? std::move(*found) : radiusInliers(*c.kept, *c.indexed, {.radius_mm = radius, .min_neighbors = oo.min_neighbors});
  const auto left = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), true));
  if (left < 3)
    throw Error(ErrorKind::bad_input,
                fmt::format("every point of the cloud ({}) is isolated: no surface to plan", c.kept->size()));
  if (left < c.kept->size()) {
    c.kept_from = indicesWhere(keep);
    c.cleaned = select(*c.kept, *c.kept_from);
    c.kept = &c.cleaned;
    r.diagnostics.push_back({DiagnosticCode::isolated_points_dropped,
                             fmt::format("{} isolated point(s) dropped as outliers (fewer than {} neighbours within {:.1f} mm)",
                                         keep.size() - left, oo.min_neighbors, radius),
                             {{"points", static_cast<double>(keep.size() - left)},
                              {"min_neighbors", static_cast<double>(oo.min_neighbors)},
                              {"radius_mm", radius}}});
  }
  timer.done(keep.size(), left,
             fmt::format("fewer than {} neighbours within {:.2f} mm dropped{}", oo.min_neighbors, radius,
                         c.isolated_while_scanning ? " (neighbours found while scanning)" : ""));
}

namespace {

// Connected pieces (points within 2.5 spacings): those under debris_share of the largest are
// debris, the others parts, largest first (indices in cloud order); their row and diagnostic.
void separatePieces(PlanContext& c) {
  const OutlierOptions& oo = c.options.outliers;
  PlanResult& r = c.result;
  StageTimer timer(r.path.stages, StageId::parts_and_debris);
  const double distance = kPieceSpacings * r.point_spacing_mm;
  std::optional<ClusterResult> found =
      c.isolated_while_scanning ? c.neighbours->pieces(oo.radius_spacings * r.point_spacing_mm, distance) : std::nullopt;
  const bool pieces_while_scanning = found.has_value();
  ClusterResult cl = found ? std::move(*found) : euclideanClusters(c.kept->points, distance, 1);
  const std::size_t before_gaps = cl.clusters.size();
  if (!c.options.scan_gaps.empty()) cl = joinAcrossGaps(c.kept->points, cl, c.options.scan_gaps, distance);
  const std::size_t least = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(oo.debris_share * static_cast<double>(cl.clusters.front().size()))));
  std::size_t dropped = 0, dropped_points = 0;
  std::vector<std::uint32_t> together;
  for (auto& piece : cl.clusters) {
    if (piece.size() < least) {
      ++dropped, dropped_points += piece.size();
      continue;
    }
    // each cluster's indices increase already (clusters.hpp)
    if (oo.separate_parts)
      c.parts.push_back(std::move(piece));
    else
      together.insert(together.end(), piece.begin(), piece.end());
  }
  if (!oo.separate_parts) {
    std::sort(together.begin(), together.end());
    c.parts.push_back(std::move(together));
  }
  r.pieces = oo.separate_parts ? c.parts.size() : 1;
  if (dropped)
    r.diagnostics.push_back({DiagnosticCode::debris_unplanned,
                             fmt::format("{} small piece(s) of {} point(s) in all (under {:.0f} % of the largest) left "
                                         "unplanned as debris; they stay obstacles for the clearance check",
                                         dropped, dropped_points, 100 * oo.debris_share),
                             {{"pieces", static_cast<double>(dropped)},
                              {"points", static_cast<double>(dropped_points)},
                              {"debris_share", oo.debris_share}}});
  const std::size_t bridged = before_gaps - cl.clusters.size();
  timer.done(c.kept->size(), c.kept->size() - dropped_points,
             fmt::format("{} part(s), {} debris piece(s) dropped (< {} points){}{}", r.pieces, dropped, least,
                         pieces_while_scanning ? " (pairs found while scanning)" : "",
                         bridged ? fmt::format(", {} joined across a scan gap", bridged) : ""));
}

// Points of *kept in the indexed cloud.
std::vector<std::uint32_t> indexedAs(const PlanContext& c, const std::vector<std::uint32_t>& in_kept) {
  if (!c.kept_from) return in_kept;
  std::vector<std::uint32_t> from(in_kept.size());
  for (std::size_t t = 0; t < from.size(); ++t) from[t] = (*c.kept_from)[in_kept[t]];
  return from;
}

}  // namespace

void findParts(PlanContext& c) {
  const PlanOptions& o = c.options;
  if (o.outliers.debris_share > 0 || o.outliers.separate_parts)
    separatePieces(c);
  else
    c.result.pieces = 1;
  if (c.parts.empty()) {
    c.chosen.push_back(0);  // the whole cloud
  } else if (o.part == 0) {
    for (std::size_t k = 0; k < c.parts.size(); ++k) c.chosen.push_back(k);
  } else {
    if (o.part > c.parts.size())
      throw Error(ErrorKind::usage, fmt::format("part {} asked for, but the cloud has {} part(s)", o.part, c.parts.size()));
    c.chosen.push_back(o.part - 1);
  }
  c.separately = c.chosen.size() > 1;
  c.whole = c.parts.empty() || (c.parts.size() == 1 && c.parts.front().size() == c.kept->size());
  if (!c.whole && c.chosen.size() < c.parts.size())
    c.result.diagnostics.push_back(
        {DiagnosticCode::one_part_planned,
         fmt::format("part {} of {} planned (--part); the other {} stay obstacles for the clearance check", o.part,
                     c.parts.size(), c.parts.size() - 1),
         {{"parts", static_cast<double>(c.parts.size())}},
         o.part});
}

// The planned cloud (the chosen parts); its index only where one part is planned from it (several
// parts plan on their own clouds and index views, planEachPart). Where points were dropped, planned
// point t is point (*from)[t] of the indexed cloud (the input wherever there is no preprocessing),
// and the index is viewed on them instead of built again.
void viewPlannedPoints(PlanContext& c) {
  StageTimer timer(c.result.path.stages, StageId::planned_index);
  std::optional<std::vector<std::uint32_t>> from;
  if (!c.whole) {
    std::vector<std::uint32_t> all;
    for (auto k : c.chosen) all.insert(all.end(), c.parts[k].begin(), c.parts[k].end());
    std::sort(all.begin(), all.end());
    c.planned_storage = select(*c.kept, all);
    if (!c.several()) from = indexedAs(c, all);
  } else if (c.kept_from) {
    from = *c.kept_from;
  }
  c.cloud = c.whole ? c.kept : &c.planned_storage;
  const KdTree* index = c.kept_from ? nullptr : c.indexed;  // the index of the points before, where none were dropped
  if (from) {
    index = &c.planned_index.emplace(c.cloud->points, *c.indexed, *from);
    timer.done(c.input.size(), c.cloud->size(), fmt::format("the index viewed on the {} points planned", c.cloud->size()));
  }
  // Boundary verdicts found while scanning, for a single planned part: its points in the scan.
  if (c.cache.boundary && !c.preprocessed && !c.several() && c.cache.boundary->usableFor(c.input.points)) {
    c.scan_verdicts.boundary = c.cache.boundary, c.scan_verdicts.scan = &c.input.points;
    c.scan_verdicts.from = std::move(from);
  }
  c.tree = c.several() ? nullptr : index;
}

void searchInterval(PlanContext& c) {
  const PlanOptions& o = c.options;
  if (!o.auto_interval || o.edges.mode == EdgeMode::only) return;
  PlanResult& r = c.result;
  StageTimer timer(r.path.stages, StageId::interval_search);
  r.spacing = c.cache.interval_search ? *c.cache.interval_search : optimiseInterval(o.spray, o.spacing);
  timer.done(r.spacing->curve.size(), r.spacing->windows.size(),
             fmt::format("interval <= {:.3f} mm (raster CV {:.2f} % <= {:.1f} %), {} admissible range(s){}",
                         r.spacing->interval_mm, 100 * r.spacing->cv, 100 * o.spacing.tolerance, r.spacing->windows.size(),
                         c.cache.interval_search ? ", searched once for the line" : ""));
}

}  // namespace detail
}  // namespace spraypath
