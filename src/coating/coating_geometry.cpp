// The coating geometry (coating.hpp): normals facing the gun, the area each point stands for, the
// rim and the interior, the walls; the surface every film simulation and film model of a plan
// lies on.
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <unordered_map>

#include "film_internal.hpp"
#include "spraypath/boundary.hpp"
#include "spraypath/clusters.hpp"
#include "spraypath/coating.hpp"
#include "spraypath/edges.hpp"
#include "spraypath/error.hpp"
#include "spraypath/frame.hpp"
#include "spraypath/normals.hpp"
#include "spraypath/regions.hpp"

namespace spraypath {

namespace detail {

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

}  // namespace detail

namespace {

using detail::makeTiles;
using detail::Tiles;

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

/// Per-point surface area in space (a surface seen from every side, all_round): points binned in
/// cubes of four spacings, a plane of normal n crossing a cube of side a holds a² / (|nx| + |ny| +
/// |nz|) of it, shared by the cube's points (a cube with fewer than half the points of its fullest
/// neighbour is taken as partly empty, a rim, and shares by that half instead).
std::vector<float> spaceAreas(const PointCloud& cloud, const std::vector<Eigen::Vector3f>& normals, double spacing) {
  const Tiles cubes = makeTiles(cloud.points, 4 * spacing);
  const double a = 2 * cubes.half_diagonal / std::sqrt(3.0);  // the cubes' side (larger for a huge box)
  const Eigen::Vector3f low = boundingBox(cloud.points).min;
  const std::size_t nc = cubes.centre.size();
  std::unordered_map<std::uint64_t, std::uint32_t> at;  // a cube's grid position → its index
  auto key = [&](const Eigen::Vector3f& c, int dx, int dy, int dz) {
    const auto q = [&](int axis, int d) {
      return static_cast<std::uint64_t>(std::lround((c[axis] - low[axis]) / a - 0.5) + d + 1) & 0x1fffff;
    };
    return (q(2, dz) << 42) | (q(1, dy) << 21) | q(0, dx);
  };
  for (std::size_t c = 0; c < nc; ++c) at.emplace(key(cubes.centre[c], 0, 0, 0), static_cast<std::uint32_t>(c));
  std::vector<float> area(cloud.size(), 0);
  for (std::size_t c = 0; c < nc; ++c) {
    const std::size_t count = cubes.begin[c + 1] - cubes.begin[c];
    std::size_t most = count;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = at.find(key(cubes.centre[c], dx, dy, dz));
          if (it != at.end()) most = std::max(most, cubes.begin[it->second + 1] - cubes.begin[it->second]);
        }
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (std::size_t k = cubes.begin[c]; k < cubes.begin[c + 1]; ++k) {
      const Eigen::Vector3f& n = normals[cubes.order[k]];
      sum += n.dot(sum) < 0 ? Eigen::Vector3f(-n) : n;
    }
    const float l1 = sum.norm() > 0 ? std::max(1.0f, sum.normalized().cwiseAbs().sum()) : 1.0f;
    const float share = static_cast<float>(a * a) / l1 / std::max(static_cast<float>(count), 0.5f * static_cast<float>(most));
    for (std::size_t k = cubes.begin[c]; k < cubes.begin[c + 1]; ++k) area[cubes.order[k]] = share;
  }
  return area;
}

/// A normal cell whose neighbours lie farther than this × the spacing (RMS) from their plane mixes
/// faces; noise of a tenth of the spacing on a flat or gently curved surface stays well under it.
constexpr double kMixedCellRms = 0.3;
/// A point of such a cell, or of a rim cell, farther than this × the spacing (and 3 × their RMS)
/// from the plane its own neighbours span is a mixed pixel, not surface.
constexpr double kOffOwnPlane = 0.5;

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

// Each pass's mean spray axis (the gun's z over its spraying waypoints), unit.
std::vector<Eigen::Vector3f> sprayAxes(const ToolPath& path) {
  std::vector<Eigen::Vector3f> axes;
  for (const auto& p : path.passes) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& w : p.waypoints)
      if (w.spray) sum += w.orientation * Eigen::Vector3d::UnitZ();
    if (sum.norm() > 0) axes.push_back(sum.normalized().cast<float>());
  }
  return axes;
}

}  // namespace

bool CoatingGeometry::sameGunSide(const ToolPath& path) const { return gunSide(path, centroid).dot(up) >= 0; }

namespace {

// One PCA normal per cell of 3 spacings, at the centroid of its points, shared by them (the
// paint's incidence factor varies slowly, and this is ~9× cheaper than a normal per point); a cell
// on the rim, or mixing faces, gets a normal per point. Points off the surface their neighbours
// span are marked in r.on_surface. What the stage row says of it.
std::string cellNormals(const PointCloud& cloud, const KdTree& tree, const Eigen::Vector3d& up, double spacing,
                        const BoundaryResult& b, const CoatingOptions& o, std::vector<Eigen::Vector3f>& normals,
                        CoatingGeometry& r) {
  const std::size_t n = cloud.size();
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
  return fmt::format("PCA of k = {} per {:.1f} mm cell ({} cells; per point for the {} points of rim or mixed cells)", o.normal_k,
                     3 * spacing, queries.size(), mixed.size());
}

// The rim (the boundary and its clusters as the edge stage finds them with its default options),
// how much surface lies round each rim point, and which points are interior.
void rimAndInterior(const PointCloud& cloud, const KdTree& tree, double spacing, const BoundaryResult& b, CoatingGeometry& r) {
  const std::size_t n = cloud.size();
  const EdgeOptions rim_options;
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
}

}  // namespace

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
  Stopwatch t0;
  const FrameResult fr = alignCloud(cloud);
  // Normals face the gun: the part axis turned towards the side the path's gun positions are on
  // (the PCA frame's sign follows the cloud's shape, which a coarse or lopsided cloud can flip).
  Eigen::Vector3d up = gunSide(path, fr.frame.centroid).dot(fr.frame.axes.col(2)) < 0 ? Eigen::Vector3d(-fr.frame.axes.col(2))
                                                                                      : fr.frame.axes.col(2);
  r.centroid = fr.frame.centroid, r.up = up;
  if (o.up.norm() > 0) r.up = up = o.up.normalized();
  // The rim as the edge stage finds it with its default options: it bounds the interior, and its
  // normal cells get a normal per point (below).
  const Stopwatch t_rim;
  const EdgeOptions rim_options;
  const BoundaryResult b = detectBoundary(cloud, tree, up, spacing, rim_options.boundary);
  const double rim_ms = t_rim.ms();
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
    normal_note = cellNormals(cloud, tree, up, spacing, b, o, normals, r);
    if (o.all_round) {
      faceFreeSide(cloud, up, spacing, o.wall_angle_deg, normals);
      normal_note += ", walls facing their free side";
    }
  }
  r.off_surface_points = static_cast<std::size_t>(std::count(r.on_surface.begin(), r.on_surface.end(), 0));
  if (r.off_surface_points)
    r.diagnostics.push_back({DiagnosticCode::off_surface_points,
                             fmt::format("{} point(s) lie off the surface their neighbours span (outliers the preprocessing "
                                         "kept): left out of the figures",
                                         r.off_surface_points),
                             {{"points", static_cast<double>(r.off_surface_points)}}});
  r.area_mm2 = o.all_round ? spaceAreas(cloud, normals, spacing) : pointAreas(fr, normals, spacing);
  r.stages.push_back({StageId::coating_normals, t0.ms() - rim_ms, n, n, normal_note});

  // The rim, and which points are interior: the boundary and its clusters as the edge stage finds
  // them with its default options.
  t0 = Stopwatch();
  rimAndInterior(cloud, tree, spacing, b, r);
  r.stages.push_back({StageId::coating_rim, rim_ms + t0.ms(), b.tested, r.rim_points,
                      fmt::format("interior beyond {:.1f} mm of the rim", r.interior_distance_mm)});

  // Walls: surface seen edge-on from the spray side. 90° exactly keeps every point (a normal
  // computed at right angles to the axis has |cos| ~1e-8, not 0).
  const float min_facing =
      o.wall_angle_deg >= 90 ? -1.f : static_cast<float>(std::cos(o.wall_angle_deg * std::numbers::pi / 180));
  const Eigen::Vector3f upf = up.cast<float>();
  r.wall.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) r.wall[i] = std::abs(normals[i].dot(upf)) < min_facing ? 1 : 0;
  if (o.all_round) {  // a wall some pass sprays at is surface like any other
    const std::vector<Eigen::Vector3f> axes = sprayAxes(path);
    for (std::size_t i = 0; i < n; ++i)
      if (r.wall[i] && std::any_of(axes.begin(), axes.end(), [&](const Eigen::Vector3f& a) { return a.dot(normals[i]) < -0.5f; }))
        r.wall[i] = 0;
  }
  r.normals = std::move(normals);
  return r;
}

}  // namespace spraypath
