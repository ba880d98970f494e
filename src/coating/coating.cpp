#include "spraypath/coating.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <chrono>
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
using detail::sampleGun;
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

/// Points bucketed into cubic tiles (counting sort over a dense grid).
struct Tiles {
  std::vector<std::uint32_t> order;     // point indices grouped by tile
  std::vector<std::size_t> begin;       // tile t holds order[begin[t] .. begin[t+1])
  std::vector<Eigen::Vector3f> centre;  // per non-empty tile
  float half_diagonal = 0;
};

Tiles makeTiles(const std::vector<Eigen::Vector3f>& pts, double size_hint) {
  const Aabb box = boundingBox(pts);
  const Eigen::Vector3d ext = (box.max - box.min).cast<double>();
  // Tiles of the hinted size, larger when the box would need more than ~2 million of them.
  const double tile = std::max(size_hint, std::cbrt(ext.x() * ext.y() * std::max(ext.z(), size_hint) / 2e6));
  const auto cells = [&](double e) { return static_cast<std::size_t>(e / tile) + 1; };
  const std::size_t nx = cells(ext.x()), ny = cells(ext.y()), nz = cells(ext.z());
  auto key = [&](const Eigen::Vector3f& p) {
    const auto ix = std::min(nx - 1, static_cast<std::size_t>((p.x() - box.min.x()) / tile));
    const auto iy = std::min(ny - 1, static_cast<std::size_t>((p.y() - box.min.y()) / tile));
    const auto iz = std::min(nz - 1, static_cast<std::size_t>((p.z() - box.min.z()) / tile));
    return (iz * ny + iy) * nx + ix;
  };
  std::vector<std::uint32_t> count(nx * ny * nz + 1, 0);
  std::vector<std::size_t> keys(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) ++count[keys[i] = key(pts[i])];
  Tiles t;
  t.half_diagonal = static_cast<float>(tile * std::sqrt(3.0) / 2);
  std::vector<std::size_t> start(count.size(), 0);
  std::size_t at = 0;
  for (std::size_t c = 0; c + 1 < count.size(); ++c) {
    start[c] = at;
    if (count[c]) {
      t.begin.push_back(at);
      const std::size_t ix = c % nx, iy = (c / nx) % ny, iz = c / (nx * ny);
      t.centre.emplace_back(box.min.x() + static_cast<float>((static_cast<double>(ix) + 0.5) * tile),
                            box.min.y() + static_cast<float>((static_cast<double>(iy) + 0.5) * tile),
                            box.min.z() + static_cast<float>((static_cast<double>(iz) + 0.5) * tile));
    }
    at += count[c];
  }
  t.begin.push_back(at);
  t.order.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) t.order[start[keys[i]]++] = static_cast<std::uint32_t>(i);
  return t;
}

/// Per-point surface area: points binned in cells of the part's plane; each point of a cell stands
/// for cell area / count, where a cell with fewer than half the points of its fullest neighbour is
/// taken as partly empty (a rim cell) and counts that half instead; divided by the cosine between
/// the normal and the plane's normal (slopes steeper than 78° count as 78°).
std::vector<float> pointAreas(const FrameResult& fr, const std::vector<Eigen::Vector3f>& normals, double spacing) {
  const auto& a = fr.aligned;
  const Aabb& box = fr.aligned_box;
  const double ex = box.max.x() - box.min.x(), ey = box.max.y() - box.min.y();
  const double c = std::max({4 * spacing, std::sqrt(ex * ey / 4e6), 1e-6});
  const auto nx = static_cast<std::size_t>(ex / c) + 1, ny = static_cast<std::size_t>(ey / c) + 1;
  std::vector<std::uint32_t> count(nx * ny, 0);
  std::vector<std::size_t> cell(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto ix = std::min(nx - 1, static_cast<std::size_t>((a[i].x() - box.min.x()) / c));
    const auto iy = std::min(ny - 1, static_cast<std::size_t>((a[i].y() - box.min.y()) / c));
    ++count[cell[i] = iy * nx + ix];
  }
  std::vector<float> ref(count.size(), 0);
  for (std::size_t iy = 0; iy < ny; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix) {
      std::uint32_t most = 0;
      for (std::size_t jy = iy ? iy - 1 : 0; jy <= std::min(ny - 1, iy + 1); ++jy)
        for (std::size_t jx = ix ? ix - 1 : 0; jx <= std::min(nx - 1, ix + 1); ++jx) most = std::max(most, count[jy * nx + jx]);
      ref[iy * nx + ix] = std::max(static_cast<float>(count[iy * nx + ix]), 0.5f * static_cast<float>(most));
    }
  const Eigen::Vector3f up = fr.frame.axes.col(2).cast<float>();
  std::vector<float> area(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    area[i] = static_cast<float>(c * c) / ref[cell[i]] / std::max(std::abs(normals[i].dot(up)), 0.2f);
  return area;
}

/// A normal cell whose neighbours lie farther than this × the spacing (RMS) from their plane mixes
/// faces; noise of a tenth of the spacing on a flat or gently curved surface stays well under it.
constexpr double kMixedCellRms = 0.3;
/// A point of such a cell, or of a rim cell, farther than this × the spacing (and 3 × their RMS)
/// from the plane its own neighbours span is a mixed pixel, not surface.
constexpr double kOffOwnPlane = 0.5;
constexpr double kFixed = 1e12;  // fixed-point units per mm of film (occlusion mode sums exactly)

/// Whether the point's 7 nearest neighbours and it lie on a line within 30° of the spray axis: a
/// streak of mixed pixels along the sensor's line of sight below a rim, not surface (a profile
/// across a surface runs across that axis).
bool onStreak(const KdTree& tree, const Eigen::Vector3f& p, const Eigen::Vector3d& up) {
  std::array<std::uint32_t, 8> idx;
  std::array<float, 8> d2;
  const std::size_t got = tree.knn(p, idx.size(), idx.data(), d2.data());
  if (got < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t j = 0; j < got; ++j) mean += tree.points()[idx[j]].cast<double>();
  mean /= static_cast<double>(got);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t j = 0; j < got; ++j) {
    const Eigen::Vector3d d = tree.points()[idx[j]].cast<double>() - mean;
    cov.noalias() += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  const Eigen::Vector3d ev = es.eigenvalues();
  return ev(1) < 0.01 * ev(2) && std::abs(es.eigenvectors().col(2).dot(up)) > std::cos(std::numbers::pi / 6);
}

// Σ (gun position − centroid) over the path's waypoints: where the gun is, seen from the part.
Eigen::Vector3d gunSide(const ToolPath& path, const Eigen::Vector3d& centroid) {
  Eigen::Vector3d side = Eigen::Vector3d::Zero();
  for (const auto& p : path.passes)
    for (const auto& w : p.waypoints) side += w.position - centroid;
  return side;
}

}  // namespace

bool CoatingGeometry::sameGunSide(const ToolPath& path) const { return gunSide(path, centroid).dot(up) >= 0; }

CoatingGeometry coatingGeometry(const PointCloud& cloud, const KdTree& tree, double spacing, const ToolPath& path,
                                const SprayModel& model, const CoatingOptions& o) {
  model.validate();
  o.validate();
  if (cloud.empty()) throw Error(ErrorKind::bad_input, "the point cloud is empty: nothing to coat");
  if (tree.size() != cloud.size() || !(spacing > 0))
    throw Error(ErrorKind::usage, "simulateCoating needs the cloud's own k-d tree and its spacing > 0");
  CoatingGeometry r;
  r.spacing_mm = spacing;
  const std::size_t n = cloud.size();
  r.interior_distance_mm = o.interior_distance_mm < 0 ? model.maxRadius() / 2 : o.interior_distance_mm;

  // Normals (the cloud's, or PCA) and the part frame.
  auto t0 = Clock::now();
  const FrameResult fr = alignCloud(cloud);
  // Normals face the gun: the part axis turned towards the side the path's gun positions are on
  // (the PCA frame's sign follows the cloud's shape, which a coarse or lopsided cloud can flip).
  const Eigen::Vector3d up = gunSide(path, fr.frame.centroid).dot(fr.frame.axes.col(2)) < 0
                                 ? Eigen::Vector3d(-fr.frame.axes.col(2))
                                 : fr.frame.axes.col(2);
  r.centroid = fr.frame.centroid, r.up = up;
  // The rim as the edge stage finds it with its default options: it bounds the interior, and its
  // normal cells get a normal per point (below).
  const auto t_rim = Clock::now();
  const EdgeOptions rim_options;
  const BoundaryResult b = detectBoundary(cloud, tree, up, spacing, rim_options.boundary);
  const double rim_ms = msSince(t_rim);
  std::vector<Eigen::Vector3f> normals;
  std::string normal_note = "from the cloud";
  r.on_surface.assign(n, 1);
  if (cloud.hasNormals()) {
    normals.reserve(n);
    for (const auto& v : cloud.normals) {
      const float len = v.norm();
      normals.push_back(len > 0 ? Eigen::Vector3f(v / len) : up.cast<float>());
    }
  } else {
    // One PCA normal per cell of 3 spacings, at the centroid of its points, shared by them: the
    // paint's incidence factor varies slowly, and this is ~9× cheaper than a normal per point.
    const Tiles cells = makeTiles(cloud.points, 3 * spacing);
    std::vector<Eigen::Vector3d> queries(cells.centre.size(), Eigen::Vector3d::Zero());
    for (std::size_t c = 0; c < queries.size(); ++c) {
      for (std::size_t k = cells.begin[c]; k < cells.begin[c + 1]; ++k) queries[c] += cloud.points[cells.order[k]].cast<double>();
      queries[c] /= static_cast<double>(cells.begin[c + 1] - cells.begin[c]);
    }
    NormalOptions no;
    no.k = o.normal_k;
    const std::vector<SurfaceEstimate> est = estimateSurface(tree, queries, up, spacing, no);
    normals.resize(n);
    // A cell on the rim, whose neighbours span no clean plane, or with a point well off that plane
    // may mix faces (a rim with mixed pixels hanging below it, a fold): one shared normal would
    // tilt the film of every point in it, so each of its points gets its own.
    std::vector<std::uint8_t> on_rim(n, 0);
    for (auto i : b.indices) on_rim[i] = 1;
    std::vector<std::uint32_t> mixed;
    for (std::size_t c = 0; c < queries.size(); ++c) {
      // A stray point that survived preprocessing: far off the plane its neighbours span, or alone
      // (a surface cell holds ~9 points) with neighbours that span no plane at all.
      const std::size_t count = cells.begin[c + 1] - cells.begin[c];
      const bool lonely = count <= 2 && est[c].rms_mm > 0.5 * spacing;
      bool mix = !lonely && est[c].rms_mm > kMixedCellRms * spacing;
      for (std::size_t k = cells.begin[c]; k < cells.begin[c + 1]; ++k) {
        const std::uint32_t i = cells.order[k];
        normals[i] = est[c].normal.cast<float>();
        const double off = std::abs(est[c].normal.dot(cloud.points[i].cast<double>() - est[c].point));
        if (lonely || off > 4 * spacing) r.on_surface[i] = 0;
        mix = mix || (!lonely && (on_rim[i] || off > 3 * est[c].rms_mm + kOffOwnPlane * spacing));
      }
      if (mix)
        for (std::size_t k = cells.begin[c]; k < cells.begin[c + 1]; ++k) mixed.push_back(cells.order[k]);
    }
    std::vector<Eigen::Vector3d> own(mixed.size());
    for (std::size_t j = 0; j < mixed.size(); ++j) own[j] = cloud.points[mixed[j]].cast<double>();
    no.consensus = 1;
    const std::vector<SurfaceEstimate> each = estimateSurface(tree, own, up, spacing, no);
    for (std::size_t j = 0; j < mixed.size(); ++j) {
      normals[mixed[j]] = each[j].normal.cast<float>();
      // A mixed pixel: off the face its own neighbours span (the robust fit leaves it out), by more
      // than their noise and half a spacing.
      if ((own[j] - each[j].point).norm() > std::max(3 * each[j].rms_mm, kOffOwnPlane * spacing) ||
          onStreak(tree, cloud.points[mixed[j]], up))
        r.on_surface[mixed[j]] = 0;
    }
    normal_note = fmt::format("PCA of k = {} per {:.1f} mm cell ({} cells; per point for the {} points of rim or mixed cells)",
                              o.normal_k, 3 * spacing, queries.size(), mixed.size());
  }
  r.off_surface_points = static_cast<std::size_t>(std::count(r.on_surface.begin(), r.on_surface.end(), 0));
  if (r.off_surface_points)
    r.diagnostics.push_back({DiagnosticCode::off_surface_points,
                             fmt::format("{} point(s) lie off the surface their neighbours span (outliers the preprocessing "
                                         "kept): left out of the figures",
                                         r.off_surface_points),
                             {{"points", static_cast<double>(r.off_surface_points)}}});
  r.area_mm2 = pointAreas(fr, normals, spacing);
  r.stages.push_back({StageId::coating_normals, msSince(t0) - rim_ms, n, n, normal_note});

  // The rim, and which points are interior: the boundary and its clusters as the edge stage finds
  // them with its default options.
  t0 = Clock::now();
  std::vector<Eigen::Vector3f> edge_pts;
  for (auto i : b.indices) edge_pts.push_back(cloud.points[i]);
  std::vector<Eigen::Vector3f> rim;
  if (!edge_pts.empty())
    for (const auto& c :
         euclideanClusters(edge_pts, rim_options.cluster_factor * spacing, rim_options.min_cluster_points).clusters)
      for (auto i : c) rim.push_back(edge_pts[i]), r.rim.push_back(b.indices[i]);
  r.rim_points = rim.size();
  // How much surface lies round each rim point: a convex corner has about half what a straight rim
  // has, and the film there is thinnest (film_optimisation's rim samples).
  r.rim_neighbours.resize(r.rim.size());
#pragma omp parallel
  {
    std::vector<std::pair<std::uint32_t, float>> hits;
#pragma omp for schedule(dynamic, 64)
    for (std::size_t k = 0; k < r.rim.size(); ++k) {
      tree.radius(cloud.points[r.rim[k]], static_cast<float>(kRimReach * spacing), hits, false);
      r.rim_neighbours[k] = static_cast<std::uint32_t>(hits.size());
    }
  }
  r.interior.assign(n, 1);
  const Tiles tiles = makeTiles(cloud.points, std::max(20.0, 8 * spacing));
  const std::size_t ntiles = tiles.centre.size();
  if (rim.empty()) {
    r.diagnostics.push_back(
        {DiagnosticCode::film_no_rim, "no rim found on the coated surface: every point counts as interior", {}});
  } else {
    const KdTree rim_tree(rim);
    const float dist = static_cast<float>(r.interior_distance_mm), hd = tiles.half_diagonal;
#pragma omp parallel for schedule(dynamic, 16)
    for (std::size_t t = 0; t < ntiles; ++t) {
      std::uint32_t idx;
      float d2;
      rim_tree.knn(tiles.centre[t], 1, &idx, &d2);
      const float dc = std::sqrt(d2);
      if (dc - hd > dist) continue;  // the whole tile is interior
      for (std::size_t k = tiles.begin[t]; k < tiles.begin[t + 1]; ++k) {
        const std::uint32_t i = tiles.order[k];
        if (dc + hd <= dist) {
          r.interior[i] = 0;
          continue;
        }
        rim_tree.knn(cloud.points[i], 1, &idx, &d2);
        r.interior[i] = std::sqrt(d2) > dist ? 1 : 0;
      }
    }
  }
  r.stages.push_back({StageId::coating_rim, rim_ms + msSince(t0), b.tested, rim.size(),
                      fmt::format("interior beyond {:.1f} mm of the rim", r.interior_distance_mm)});

  // Walls: surface seen edge-on from the spray side. 90° exactly keeps every point (a normal
  // computed at right angles to the axis has |cos| ~1e-8, not 0).
  const float min_facing =
      o.wall_angle_deg >= 90 ? -1.f : static_cast<float>(std::cos(o.wall_angle_deg * std::numbers::pi / 180));
  const Eigen::Vector3f upf = up.cast<float>();
  r.wall.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) r.wall[i] = std::abs(normals[i].dot(upf)) < min_facing ? 1 : 0;
  r.normals = std::move(normals);
  return r;
}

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
  r.interior_distance_mm = geometry.interior_distance_mm;
  r.off_surface_points = geometry.off_surface_points;
  r.rim_points = geometry.rim_points;
  r.stages = std::move(geometry.stages);
  r.diagnostics = std::move(geometry.diagnostics);
  std::vector<std::uint8_t> facing(n), interior_on(n), wall_on(n);
  for (std::size_t i = 0; i < n; ++i) {
    facing[i] = r.on_surface[i] && !r.wall[i];
    interior_on[i] = facing[i] && r.interior[i];
    wall_on[i] = r.on_surface[i] && r.wall[i];
  }
  const Tiles tiles = makeTiles(cloud.points, std::max(20.0, 8 * spacing));
  const std::size_t ntiles = tiles.centre.size();

  // Thickness.
  auto t0 = Clock::now();
  double flow_time = 0;  // the gun-on time weighed by each pass's brush flow: what left the gun
  const std::vector<GunSample> samples = sampleGun(path, step, o.gun_speed_mm_s, r.spray_time_s, o.flow_scale, &flow_time);
  if (samples.empty()) throw Error(ErrorKind::bad_input, "the tool path never switches the gun on: there is no film to simulate");
  r.gun_samples = samples.size();
  r.sprayed_volume_mm3 = model.flowMm3PerS() * flow_time;
  const Footprint foot(model);
  const float hf = static_cast<float>(h), h2 = hf * hf, dmax = static_cast<float>(h + depth);
  // Every point that can get paint from a sample lies within rho of its aim point (gun + h·z):
  // laterally within rmax·d/h at axial distance d ∈ (0, h + depth].
  const double rho = std::max(h, std::hypot(rmax * (1 + depth / h), depth));
  r.thickness_um.assign(n, 0.f);
  std::size_t pairs = 0, occluded = 0;
  if (!o.occlusion) {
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
          r.thickness_um[i] = static_cast<float>(acc * 1000);
        }
      }
    }
  } else {
    // Occlusion: per sample, a depth map over the standoff plane (cells of 2 spacings) keeps the
    // nearest point along each ray; a point farther than the nearest by more than the surface's own
    // depth spread within a cell is hidden. Sums in fixed point, so any thread order gives the same bits.
    const KdTree tile_tree(tiles.centre);
    const auto query = static_cast<float>(rho) + tiles.half_diagonal;
    const double cell = std::max(2 * spacing, rmax / 1000);
    const auto side = static_cast<std::size_t>(std::ceil(2 * rmax / cell)) + 1;
    std::vector<std::int64_t> fixed(n, 0);
#pragma omp parallel reduction(+ : pairs, occluded)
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
            ++occluded;
            continue;
          }
          const double dep = hit.q * h2 * hit.facing / (static_cast<double>(hit.d) * hit.d * hit.d) * g.dt;
          std::atomic_ref<std::int64_t>(fixed[hit.i]).fetch_add(std::llround(dep * kFixed), std::memory_order_relaxed);
          ++pairs;
        }
        for (const Hit& hit : hits) nearest[hit.cell] = std::numeric_limits<float>::infinity();
      }
    }
    for (std::size_t i = 0; i < n; ++i) r.thickness_um[i] = static_cast<float>(static_cast<double>(fixed[i]) / kFixed * 1000);
  }
  r.pairs = pairs;
  r.occluded_pairs = occluded;
  r.stages.push_back({StageId::film_thickness, msSince(t0), n, samples.size(),
                      fmt::format("{} model, {} gun samples every {:.2f} mm, {} pairs{}", toString(model.kind), samples.size(),
                                  step, pairs, o.occlusion ? fmt::format(", {} occluded", occluded) : std::string())});

  t0 = Clock::now();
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
  r.stages.push_back({StageId::coating_figures, msSince(t0), n, r.interior_figures.points,
                      fmt::format("mean {:.2f} µm, CV {:.1f} %, interior CV {:.1f} %{}", r.surface.mean_um, 100 * r.surface.cv,
                                  100 * r.interior_figures.cv,
                                  r.walls.points ? fmt::format(", {} wall point(s) apart", r.walls.points) : std::string())});
  return r;
}

CoatingResult simulateCoating(const PointCloud& cloud, const KdTree& tree, double spacing, const ToolPath& path,
                              const SprayModel& model, const CoatingOptions& o) {
  return simulateCoating(cloud, coatingGeometry(cloud, tree, spacing, path, model, o), path, model, o);
}

CoatingResult simulateCoating(const PointCloud& cloud, const ToolPath& path, const SprayModel& model,
                              const CoatingOptions& options) {
  if (cloud.empty()) throw Error(ErrorKind::bad_input, "the point cloud is empty: nothing to coat");
  const KdTree tree(cloud.points);
  const double spacing = medianSpacing(tree);
  if (!(spacing > 0))
    throw Error(ErrorKind::bad_input, "the point cloud has no distinct neighbours (spacing 0): nothing to coat");
  return simulateCoating(cloud, tree, spacing, path, model, options);
}

}  // namespace spraypath
