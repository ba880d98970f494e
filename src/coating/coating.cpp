#include "spraypath/coating.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>

#include "spraypath/boundary.hpp"
#include "spraypath/clusters.hpp"
#include "spraypath/edges.hpp"
#include "spraypath/error.hpp"
#include "spraypath/frame.hpp"
#include "spraypath/normals.hpp"
#include "film_internal.hpp"

namespace spraypath {

void CoatingOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(gun_speed_mm_s > 0) || !std::isfinite(gun_speed_mm_s))
    bad(fmt::format("gun speed must be > 0 mm/s, got {}", gun_speed_mm_s));
  if (!(standoff_mm > 0) || !std::isfinite(standoff_mm)) bad(fmt::format("standoff must be > 0 mm, got {}", standoff_mm));
  for (double f : flow_scale)
    if (!(f > 0) || !std::isfinite(f))
      bad(fmt::format("flow scales (brushes' fluid over the surface brush's) must be > 0, got {}", f));
  if (!(step_mm >= 0) || !std::isfinite(step_mm)) bad(fmt::format("simulation step must be >= 0 mm, got {}", step_mm));
  if (!std::isfinite(depth_mm)) bad("simulation depth must be finite");
  if (!std::isfinite(interior_distance_mm)) bad("interior distance must be finite");
  if (!(target_thickness_um >= 0) || !std::isfinite(target_thickness_um))
    bad(fmt::format("target thickness must be >= 0 µm, got {}", target_thickness_um));
  if (normal_k < 3 || normal_k > 256) bad(fmt::format("simulation normal k must be in [3, 256], got {}", normal_k));
  if (!(wall_angle_deg > 0 && wall_angle_deg <= 90))
    bad(fmt::format("wall angle must be in (0, 90] degrees, got {}", wall_angle_deg));
  if (!up.allFinite()) bad("the part's up must be a finite vector (zero: from the cloud)");
}

CoatingFigures coatingFigures(const std::vector<float>& t, const std::vector<float>& area, const std::vector<std::uint8_t>& mask,
                              double target_um) {
  if (area.size() != t.size() || (!mask.empty() && mask.size() != t.size()))
    throw Error(ErrorKind::usage, "coating figures need one area (and mask entry) per thickness value");
  CoatingFigures f;
  double sw = 0, swt = 0;
  f.min_um = std::numeric_limits<double>::infinity();
  f.max_um = -f.min_um;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    ++f.points;
    sw += area[i], swt += static_cast<double>(area[i]) * t[i];
    f.min_um = std::min<double>(f.min_um, t[i]);
    f.max_um = std::max<double>(f.max_um, t[i]);
  }
  if (f.points == 0) {
    f.min_um = f.max_um = 0;
    return f;
  }
  f.area_mm2 = sw;
  f.mean_um = sw > 0 ? swt / sw : 0;
  f.reference_um = target_um > 0 ? target_um : f.mean_um;
  double var = 0, within = 0, below = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    const double d = t[i] - f.mean_um;
    var += area[i] * d * d;
    if (std::abs(t[i] - f.reference_um) <= 0.1 * f.reference_um) within += area[i];
    if (t[i] < 0.5 * f.reference_um) below += area[i];
  }
  if (sw > 0) {
    f.std_um = std::sqrt(var / sw);
    f.within_10pct = within / sw;
    f.below_50pct = below / sw;
  }
  f.cv = f.mean_um > 0 ? f.std_um / f.mean_um : 0;
  return f;
}

namespace {

using detail::depositRate;
using detail::Footprint;
using detail::GunSample;
using detail::makeTiles;
using detail::sampleGun;
using detail::Tiles;

constexpr double kFixed = 1e12;  // fixed-point units per mm of film (occlusion mode sums exactly)

}  // namespace

namespace {

// What the thickness pass works with: the cloud and its normals in tiles, the gun's samples and
// footprint, the standoff h (hf, h2 = h²), the deepest a point may lie (dmax), the reach of a
// sample round its aim point (rho), the footprint's radius and the point spacing.
struct Deposit {
  const PointCloud& cloud;
  const std::vector<Eigen::Vector3f>& normals;
  const Tiles& tiles;
  const std::vector<GunSample>& samples;
  const Footprint& foot;
  float hf, h2, dmax;
  double h, rho, rmax, spacing;
};

// The film at every point, every sample seen (no occlusion); how many point-sample pairs painted.
std::size_t depositUnoccluded(const Deposit& d, std::vector<float>& thickness) {
  const PointCloud& cloud = d.cloud;
  const auto& normals = d.normals;
  const Tiles& tiles = d.tiles;
  const auto& samples = d.samples;
  const Footprint& foot = d.foot;
  const float hf = d.hf, dmax = d.dmax;
  const double h = d.h, rho = d.rho, rmax = d.rmax;
  const std::size_t ntiles = tiles.centre.size();
  std::size_t pairs = 0;
  std::vector<Eigen::Vector3f> aims(samples.size());
  for (std::size_t s = 0; s < samples.size(); ++s) aims[s] = samples[s].g + hf * samples[s].z;
  const KdTree aim_tree(aims);
  const float rt = tiles.half_diagonal, query = static_cast<float>(rho) + rt, reach = static_cast<float>(rmax / h);
#pragma omp parallel reduction(+ : pairs)
  {
    std::vector<std::pair<std::uint32_t, float>> found;
    std::vector<std::uint32_t> idx;
    std::vector<GunSample> cand;
#pragma omp for schedule(dynamic, 4)
    for (std::size_t t = 0; t < ntiles; ++t) {
      aim_tree.radius(tiles.centre[t], query, found, false);
      idx.clear();
      for (const auto& f : found) {
        // Keep the samples whose spray cone can reach the tile's bounding sphere.
        const GunSample& g = samples[f.first];
        const Eigen::Vector3f l = tiles.centre[t] - g.g;
        const float d = l.dot(g.z), lateral = (l - d * g.z).norm();
        if (d > -rt && d < dmax + rt && lateral <= reach * (std::max(d, 0.f) + rt) + rt) idx.push_back(f.first);
      }
      std::sort(idx.begin(), idx.end());  // one fixed summation order
      cand.clear();
      for (auto s : idx) cand.push_back(samples[s]);
      for (std::size_t k = tiles.begin[t]; k < tiles.begin[t + 1]; ++k) {
        const std::uint32_t i = tiles.order[k];
        const Eigen::Vector3f p = cloud.points[i], nrm = normals[i];
        double acc = 0;
        for (const GunSample& g : cand) {
          const double rate = depositRate(foot, g, p, nrm, hf, dmax);
          if (rate <= 0) continue;
          acc += rate * g.dt;
          ++pairs;
        }
        thickness[i] = static_cast<float>(acc * 1000);
      }
    }
  }
  return pairs;
}

// The film at every point, the points another part of the surface hides from a sample left out;
// how many pairs painted, and how many were hidden.
std::size_t depositOccluded(const Deposit& d, std::vector<float>& thickness, std::size_t& occluded) {
  const PointCloud& cloud = d.cloud;
  const auto& normals = d.normals;
  const Tiles& tiles = d.tiles;
  const auto& samples = d.samples;
  const Footprint& foot = d.foot;
  const float hf = d.hf, h2 = d.h2, dmax = d.dmax;
  const double rho = d.rho, rmax = d.rmax, spacing = d.spacing;
  const std::size_t n = cloud.size();
  std::size_t pairs = 0, hidden = 0;
  // Occlusion: per sample, a depth map over the standoff plane (cells of 2 spacings) keeps the
  // nearest point along each ray; a point farther than the nearest by more than the surface's own
  // depth spread within a cell is hidden. Sums in fixed point, so any thread order gives the same bits.
  const KdTree tile_tree(tiles.centre);
  const auto query = static_cast<float>(rho) + tiles.half_diagonal;
  const double cell = std::max(2 * spacing, rmax / 1000);
  const auto side = static_cast<std::size_t>(std::ceil(2 * rmax / cell)) + 1;
  std::vector<std::int64_t> fixed(n, 0);
#pragma omp parallel reduction(+ : pairs, hidden)
  {
    std::vector<std::pair<std::uint32_t, float>> found;
    std::vector<float> nearest(side * side, std::numeric_limits<float>::infinity());
    struct Hit {
      std::uint32_t i, cell;
      float d, facing, l2;
      double q;
    };
    std::vector<Hit> hits;
#pragma omp for schedule(dynamic, 4)
    for (std::size_t s = 0; s < samples.size(); ++s) {
      const GunSample& g = samples[s];
      tile_tree.radius(g.g + hf * g.z, query, found, false);
      hits.clear();
      for (const auto& f : found)
        for (std::size_t k = tiles.begin[f.first]; k < tiles.begin[f.first + 1]; ++k) {
          const std::uint32_t i = tiles.order[k];
          const Eigen::Vector3f l = cloud.points[i] - g.g;
          const float d = l.dot(g.z);
          if (d <= 1e-6f || d > dmax) continue;
          const float inv = hf / d, x = l.dot(g.x) * inv, y = l.dot(g.y) * inv;
          const double q = foot(x, y);
          if (q <= 0) continue;
          const auto cx = std::min(side - 1, static_cast<std::size_t>((x + rmax) / cell));
          const auto cy = std::min(side - 1, static_cast<std::size_t>((y + rmax) / cell));
          const auto c = static_cast<std::uint32_t>(cy * side + cx);
          nearest[c] = std::min(nearest[c], d);
          hits.push_back({i, c, d, -l.dot(normals[i]), l.squaredNorm(), q});
        }
      for (const Hit& hit : hits) {
        if (hit.facing <= 0) continue;
        const float cos_g = hit.facing / std::sqrt(hit.l2);
        const float tan_g = std::min(4.f, std::sqrt(std::max(0.f, 1 - cos_g * cos_g)) / cos_g);
        const float tol = static_cast<float>(spacing) * (3 + 2 * hit.d / hf * tan_g);
        if (hit.d > nearest[hit.cell] + tol) {
          ++hidden;
          continue;
        }
        const double dep = hit.q * h2 * hit.facing / (static_cast<double>(hit.d) * hit.d * hit.d) * g.dt;
        std::atomic_ref<std::int64_t>(fixed[hit.i]).fetch_add(std::llround(dep * kFixed), std::memory_order_relaxed);
        ++pairs;
      }
      for (const Hit& hit : hits) nearest[hit.cell] = std::numeric_limits<float>::infinity();
    }
  }
  for (std::size_t i = 0; i < n; ++i) thickness[i] = static_cast<float>(static_cast<double>(fixed[i]) / kFixed * 1000);
  occluded = hidden;
  return pairs;
}

// The film's figures over the facing surface, its interior and the walls, and what they show.
void figuresOf(CoatingResult& r, const std::vector<std::uint8_t>& facing, const std::vector<std::uint8_t>& interior_on,
               const std::vector<std::uint8_t>& wall_on, const CoatingOptions& o) {
  const Stopwatch t0;
  const std::size_t n = r.thickness_um.size();
  r.surface = coatingFigures(r.thickness_um, r.area_mm2, facing, o.target_thickness_um);
  r.interior_figures = coatingFigures(r.thickness_um, r.area_mm2, interior_on, o.target_thickness_um);
  r.walls = coatingFigures(r.thickness_um, r.area_mm2, wall_on, r.surface.reference_um);
  double bare = 0;
  for (std::size_t i = 0; i < n; ++i) {
    r.deposited_volume_mm3 += static_cast<double>(r.thickness_um[i]) * 1e-3 * r.area_mm2[i];
    if (r.thickness_um[i] <= 0 && facing[i]) bare += r.area_mm2[i];
  }
  if (r.surface.area_mm2 > 0 && bare / r.surface.area_mm2 > 0.01)
    r.diagnostics.push_back({DiagnosticCode::bare_surface,
                             fmt::format("{:.1f} % of the surface gets no paint", 100 * bare / r.surface.area_mm2),
                             {{"share", bare / r.surface.area_mm2}, {"area_mm2", bare}}});
  const double all_area = r.surface.area_mm2 + r.walls.area_mm2;
  if (all_area > 0 && r.walls.area_mm2 > 0.01 * all_area)
    r.diagnostics.push_back(
        {DiagnosticCode::walls,
         fmt::format("{:.1f} % of the part's surface ({:.0f} mm², {} points) is steeper than {:g}° to the spray side: walls a "
                     "path from one side cannot coat (mean film {:.1f} µm there, {:.0f} % under half the reference); left out "
                     "of the figures, plan them from another side",
                     100 * r.walls.area_mm2 / all_area, r.walls.area_mm2, r.walls.points, o.wall_angle_deg, r.walls.mean_um,
                     100 * r.walls.below_50pct),
         {{"share", r.walls.area_mm2 / all_area},
          {"area_mm2", r.walls.area_mm2},
          {"points", static_cast<double>(r.walls.points)},
          {"wall_angle_deg", o.wall_angle_deg},
          {"mean_um", r.walls.mean_um},
          {"below_half_share", r.walls.below_50pct}}});
  if (r.interior_figures.points == 0)
    r.diagnostics.push_back(
        {DiagnosticCode::film_no_interior,
         fmt::format("no point is farther than {:.1f} mm from the rim: the interior figures are empty", r.interior_distance_mm),
         {{"interior_distance_mm", r.interior_distance_mm}}});
  r.stages.push_back({StageId::coating_figures, t0.ms(), n, r.interior_figures.points,
                      fmt::format("mean {:.2f} µm, CV {:.1f} %, interior CV {:.1f} %{}", r.surface.mean_um, 100 * r.surface.cv,
                                  100 * r.interior_figures.cv,
                                  r.walls.points ? fmt::format(", {} wall point(s) apart", r.walls.points) : std::string())});
}

}  // namespace

CoatingResult simulateCoating(const PointCloud& cloud, CoatingGeometry geometry, const ToolPath& path, const SprayModel& model,
                              const CoatingOptions& o) {
  model.validate();
  o.validate();
  const std::size_t n = cloud.size();
  if (geometry.normals.size() != n || geometry.area_mm2.size() != n || geometry.on_surface.size() != n ||
      geometry.interior.size() != n || geometry.wall.size() != n || !(geometry.spacing_mm > 0))
    throw Error(ErrorKind::usage, "simulateCoating needs the coating geometry of this cloud (coatingGeometry)");
  const double spacing = geometry.spacing_mm;
  const double h = o.standoff_mm;
  const double depth = o.depth_mm < 0 ? h / 2 : o.depth_mm;
  const double step = o.step_mm > 0 ? o.step_mm : std::min(model.acrossRadius(), model.alongRadius()) / 25;
  const double rmax = model.maxRadius();
  const std::vector<Eigen::Vector3f> normals = std::move(geometry.normals);
  CoatingResult r;
  r.area_mm2 = std::move(geometry.area_mm2);
  r.interior = std::move(geometry.interior);
  r.on_surface = std::move(geometry.on_surface);
  r.wall = std::move(geometry.wall);
  r.kept_out = std::move(geometry.kept_out);
  if (!r.kept_out.empty() && r.kept_out.size() != n)
    throw Error(ErrorKind::usage, "simulateCoating: one kept-out flag per cloud point, or none");
  r.interior_distance_mm = geometry.interior_distance_mm;
  r.off_surface_points = geometry.off_surface_points;
  r.rim_points = geometry.rim_points;
  r.stages = std::move(geometry.stages);
  r.diagnostics = std::move(geometry.diagnostics);
  std::vector<std::uint8_t> facing(n), interior_on(n), wall_on(n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool counted = r.on_surface[i] && (r.kept_out.empty() || !r.kept_out[i]);
    if (r.on_surface[i] && !counted) r.kept_out_area_mm2 += r.area_mm2[i];
    facing[i] = counted && !r.wall[i];
    interior_on[i] = facing[i] && r.interior[i];
    wall_on[i] = counted && r.wall[i];
  }
  const Tiles tiles = makeTiles(cloud.points, std::max(20.0, 8 * spacing));

  // Thickness.
  const Stopwatch t0;
  double flow_time = 0;  // the gun-on time weighed by each pass's brush flow: what left the gun
  const std::vector<GunSample> samples = sampleGun(path, step, o.gun_speed_mm_s, r.spray_time_s, o.flow_scale, &flow_time);
  if (samples.empty()) throw Error(ErrorKind::bad_input, "the tool path never switches the gun on: there is no film to simulate");
  r.gun_samples = samples.size();
  r.sprayed_volume_mm3 = model.flowMm3PerS() * flow_time;
  const Footprint foot(model);
  const float hf = static_cast<float>(h);
  // Every point that can get paint from a sample lies within rho of its aim point (gun + h·z):
  // laterally within rmax·d/h at axial distance d ∈ (0, h + depth].
  const double rho = std::max(h, std::hypot(rmax * (1 + depth / h), depth));
  const Deposit d{cloud, normals, tiles, samples, foot, hf, hf * hf, static_cast<float>(h + depth), h, rho, rmax, spacing};
  r.thickness_um.assign(n, 0.f);
  r.pairs = o.occlusion ? depositOccluded(d, r.thickness_um, r.occluded_pairs) : depositUnoccluded(d, r.thickness_um);
  r.stages.push_back({StageId::film_thickness, t0.ms(), n, samples.size(),
                      fmt::format("{} model, {} gun samples every {:.2f} mm, {} pairs{}", toString(model.kind), samples.size(),
                                  step, r.pairs, o.occlusion ? fmt::format(", {} occluded", r.occluded_pairs) : std::string())});
  figuresOf(r, facing, interior_on, wall_on, o);
  if (r.kept_out_area_mm2 > 0) {
    const auto points = static_cast<double>(std::count(r.kept_out.begin(), r.kept_out.end(), std::uint8_t{1}));
    r.diagnostics.push_back({DiagnosticCode::zone_left_out,
                             fmt::format("film: {:.0f} mm² of the surface ({:.0f} points) lies in keep-out zones or outside "
                                         "the paint-only ones: left out of the film figures",
                                         r.kept_out_area_mm2, points),
                             {{"area_mm2", r.kept_out_area_mm2}, {"points", points}}});
  }
  return r;
}
CoatingResult simulateCoating(const PointCloud& cloud, const KdTree& tree, double spacing, const ToolPath& path,
                              const SprayModel& model, const CoatingOptions& o, std::vector<std::uint8_t> kept_out) {
  CoatingGeometry g = coatingGeometry(cloud, tree, spacing, path, model, o);
  g.kept_out = std::move(kept_out);
  return simulateCoating(cloud, std::move(g), path, model, o);
}

CoatingResult simulateCoating(const PointCloud& cloud, const ToolPath& path, const SprayModel& model,
                              const CoatingOptions& options, std::vector<std::uint8_t> kept_out) {
  if (cloud.empty()) throw Error(ErrorKind::bad_input, "the point cloud is empty: nothing to coat");
  const KdTree tree(cloud.points);
  const double spacing = medianSpacing(tree);
  if (!(spacing > 0))
    throw Error(ErrorKind::bad_input, "the point cloud has no distinct neighbours (spacing 0): nothing to coat");
  return simulateCoating(cloud, tree, spacing, path, model, options, std::move(kept_out));
}

std::vector<double> filmAt(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                           const ToolPath& path, const SprayModel& model, const CoatingOptions& o) {
  o.validate();
  if (normals.size() != points.size()) throw Error(ErrorKind::usage, "filmAt: one normal per point");
  const double h = o.standoff_mm, depth = o.depth_mm < 0 ? h / 2 : o.depth_mm;
  const double step = o.step_mm > 0 ? o.step_mm : std::min(model.acrossRadius(), model.alongRadius()) / 25;
  double spray_time = 0;
  const std::vector<GunSample> samples = sampleGun(path, step, o.gun_speed_mm_s, spray_time, o.flow_scale);
  const Footprint foot(model);
  const auto hf = static_cast<float>(h), dmax = static_cast<float>(h + depth);
  std::vector<double> film(points.size(), 0.0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f p = points[i].cast<float>(), n = normals[i].cast<float>();
    for (const GunSample& g : samples) film[i] += 1000 * depositRate(foot, g, p, n, hf, dmax) * g.dt;
  }
  return film;
}

}  // namespace spraypath
