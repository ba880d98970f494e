#include "spraypath/preprocess.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <numbers>
#include <cmath>
#include <numeric>
#include <random>

#include "spraypath/error.hpp"

namespace spraypath {
namespace {

[[noreturn]] void usage(const std::string& m) { throw Error(ErrorKind::usage, m); }

// Least-squares plane through points (PCA), normal oriented up.
std::optional<Plane> fitPlane(const std::vector<Eigen::Vector3f>& pts, const std::vector<std::uint32_t>& idx) {
  if (idx.size() < 3) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (auto i : idx) mean += pts[i].cast<double>();
  mean /= static_cast<double>(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (auto i : idx) {
    const Eigen::Vector3d d = pts[i].cast<double>() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Plane p;
  p.normal = es.eigenvectors().col(0);
  if (p.normal.z() < 0) p.normal = -p.normal;
  p.offset = p.normal.dot(mean);
  return p;
}

}  // namespace

void BackgroundOptions::validate() const {
  if (!(tolerance_mm > 0)) usage(fmt::format("background tolerance must be > 0 mm, got {}", tolerance_mm));
  if (!(ransac_threshold_mm > 0)) usage(fmt::format("RANSAC threshold must be > 0 mm, got {}", ransac_threshold_mm));
  if (ransac_iterations < 1 || ransac_iterations > 100000)
    usage(fmt::format("RANSAC iterations must be in [1, 100000], got {}", ransac_iterations));
  if (!(max_below_fraction > 0 && max_below_fraction <= 1)) usage("max_below_fraction must be in (0, 1]");
  if (!(min_support > 0 && min_support <= 1)) usage("min_support must be in (0, 1]");
  if (mode == BackgroundMode::height && !std::isfinite(height_mm)) usage("background height must be finite");
}

BackgroundResult removeBackground(const PointCloud& cloud, const BackgroundOptions& o) {
  o.validate();
  BackgroundResult r;
  const auto& pts = cloud.points;
  const std::size_t n = pts.size();
  auto keepAbove = [&](const Plane& plane) {
    r.kept.clear();
    r.inliers = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (plane.signedDistance(pts[i]) > o.tolerance_mm)
        r.kept.push_back(static_cast<std::uint32_t>(i));
      else
        ++r.inliers;
    }
    r.plane = plane;
  };
  if (o.mode == BackgroundMode::none) {
    r.kept.resize(n);
    std::iota(r.kept.begin(), r.kept.end(), 0u);
    return r;
  }
  if (o.mode == BackgroundMode::height) {
    keepAbove(Plane{Eigen::Vector3d::UnitZ(), o.height_mm});
    r.note = fmt::format("plane z = {} mm", o.height_mm);
    return r;
  }
  // RANSAC on a fixed-size random subsample; candidates with many points below are not the belt.
  std::mt19937_64 rng(o.seed);
  std::vector<std::uint32_t> sample;
  const std::size_t m = std::min<std::size_t>(n, 20000);
  if (n > 0) {
    std::uniform_int_distribution<std::size_t> pick(0, n - 1);
    sample.resize(m);
    if (m == n)
      std::iota(sample.begin(), sample.end(), 0u);
    else
      for (auto& s : sample) s = static_cast<std::uint32_t>(pick(rng));
  }
  std::optional<Plane> best;
  std::size_t best_support = 0;
  if (m >= 3) {
    std::uniform_int_distribution<std::size_t> pick(0, m - 1);
    for (int it = 0; it < o.ransac_iterations; ++it) {
      const Eigen::Vector3d a = pts[sample[pick(rng)]].cast<double>(), b = pts[sample[pick(rng)]].cast<double>(),
                            c = pts[sample[pick(rng)]].cast<double>();
      Eigen::Vector3d nrm = (b - a).cross(c - a);
      const double len = nrm.norm();
      if (len < 1e-9) continue;
      nrm /= len;
      if (nrm.z() < 0) nrm = -nrm;
      if (nrm.z() < 0.5) continue;  // the belt faces the sensor: within 60° of +z
      const Plane cand{nrm, nrm.dot(a)};
      std::size_t support = 0, below = 0;
      for (auto i : sample) {
        const double d = cand.signedDistance(pts[i]);
        if (std::abs(d) <= o.ransac_threshold_mm)
          ++support;
        else if (d < -std::max(3 * o.ransac_threshold_mm, o.tolerance_mm))
          ++below;
      }
      if (static_cast<double>(below) > o.max_below_fraction * static_cast<double>(m)) continue;
      if (support > best_support) best_support = support, best = cand;
    }
  }
  if (!best || static_cast<double>(best_support) < o.min_support * static_cast<double>(m)) {
    r.kept.resize(n);
    std::iota(r.kept.begin(), r.kept.end(), 0u);
    r.note = "no background plane found under the points; nothing removed";
    return r;
  }
  // Refine on every inlier of the full cloud, twice.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint32_t> in;
    for (std::size_t i = 0; i < n; ++i)
      if (std::abs(best->signedDistance(pts[i])) <= o.ransac_threshold_mm) in.push_back(static_cast<std::uint32_t>(i));
    if (auto refined = fitPlane(pts, in)) best = refined;
  }
  keepAbove(*best);
  // A plane with (almost) nothing above it is the part's own top face, not a belt under a part.
  if (static_cast<double>(r.kept.size()) < std::max(50.0, 0.005 * static_cast<double>(n))) {
    r.kept.resize(n);
    std::iota(r.kept.begin(), r.kept.end(), 0u);
    r.plane.reset();
    r.inliers = 0;
    r.note = "the dominant plane has nothing above it (it is the part, not a belt); nothing removed";
    return r;
  }
  const double tilt = std::acos(std::clamp(best->normal.z(), -1.0, 1.0)) * 180 / std::numbers::pi;
  r.note = fmt::format("plane n = ({:.4f}, {:.4f}, {:.4f}), d = {:.2f} mm, tilt {:.2f}°", best->normal.x(), best->normal.y(),
                       best->normal.z(), best->offset, tilt);
  return r;
}

std::vector<std::uint32_t> cropBox(const PointCloud& cloud, const Aabb& box) {
  std::vector<std::uint32_t> kept;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (box.contains(cloud.points[i])) kept.push_back(static_cast<std::uint32_t>(i));
  return kept;
}

VoxelResult voxelDownsample(const PointCloud& cloud, double voxel_mm) {
  if (!(voxel_mm > 0) || !std::isfinite(voxel_mm)) usage(fmt::format("voxel size must be > 0 mm, got {}", voxel_mm));
  VoxelResult r;
  r.cloud.sensor_origin = cloud.sensor_origin;
  const std::size_t n = cloud.size();
  if (n == 0) return r;
  const Aabb box = boundingBox(cloud.points);
  const Eigen::Array3d dims = ((box.max - box.min).cast<double>().array() / voxel_mm).floor() + 1;
  if (dims.prod() > 9.0e18)
    usage(fmt::format("voxel size {} mm is too small for a cloud spanning {:.0f} × {:.0f} × {:.0f} mm", voxel_mm,
                      box.extent().x(), box.extent().y(), box.extent().z()));
  const auto ny = static_cast<std::uint64_t>(dims.y()), nz = static_cast<std::uint64_t>(dims.z());
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(n);
  const double inv = 1.0 / voxel_mm;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = (cloud.points[i] - box.min).cast<double>() * inv;
    const auto ix = static_cast<std::uint64_t>(d.x()), iy = static_cast<std::uint64_t>(d.y()),
               iz = static_cast<std::uint64_t>(d.z());
    keys[i] = {(ix * ny + iy) * nz + iz, static_cast<std::uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  const bool normals = cloud.hasNormals(), labels = cloud.hasLabels();
  for (const auto& f : cloud.scalars) r.cloud.scalars.push_back({f.name, {}});
  for (std::size_t a = 0; a < n;) {
    std::size_t b = a;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), nsum = Eigen::Vector3d::Zero();
    while (b < n && keys[b].first == keys[a].first) {
      sum += cloud.points[keys[b].second].cast<double>();
      if (normals) nsum += cloud.normals[keys[b].second].cast<double>();
      ++b;
    }
    const double cnt = static_cast<double>(b - a);
    r.cloud.points.emplace_back((sum / cnt).cast<float>());
    if (normals) {
      const double len = nsum.norm();
      r.cloud.normals.emplace_back(len > 0 ? (nsum / len).cast<float>() : cloud.normals[keys[a].second]);
    }
    const std::uint32_t first = keys[a].second;  // lowest index: keys sort by (voxel, index)
    if (labels) r.cloud.labels.push_back(cloud.labels[first]);
    for (std::size_t s = 0; s < cloud.scalars.size(); ++s) {
      double acc = 0;
      for (std::size_t k = a; k < b; ++k) acc += cloud.scalars[s].values[keys[k].second];
      r.cloud.scalars[s].values.push_back(static_cast<float>(acc / cnt));
    }
    r.source.push_back(first);
    a = b;
  }
  return r;
}

void SorOptions::validate() const {
  if (k < 1 || k > 256) usage(fmt::format("SOR k must be in [1, 256], got {}", k));
  if (!(std_ratio > 0) || !std::isfinite(std_ratio)) usage(fmt::format("SOR std ratio must be > 0, got {}", std_ratio));
}

std::vector<bool> statisticalInliers(const PointCloud& cloud, const KdTree& tree, const SorOptions& o) {
  o.validate();
  const std::size_t n = cloud.size();
  std::vector<double> mean_dist(n, 0.0);
  const std::size_t k = static_cast<std::size_t>(o.k) + 1;
#pragma omp parallel
  {
    std::vector<std::uint32_t> idx(k);
    std::vector<float> d2(k);
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t got = tree.knn(cloud.points[i], k, idx.data(), d2.data());
      double s = 0;
      for (std::size_t j = 1; j < got; ++j) s += std::sqrt(static_cast<double>(d2[j]));
      mean_dist[i] = got > 1 ? s / static_cast<double>(got - 1) : 0.0;
    }
  }
  double mu = 0, var = 0;
  for (double d : mean_dist) mu += d;
  mu /= std::max<std::size_t>(n, 1);
  for (double d : mean_dist) var += (d - mu) * (d - mu);
  const double sigma = n > 1 ? std::sqrt(var / static_cast<double>(n - 1)) : 0.0;
  const double limit = mu + o.std_ratio * sigma;
  std::vector<bool> keep(n);
  for (std::size_t i = 0; i < n; ++i) keep[i] = mean_dist[i] <= limit;
  return keep;
}

void RadiusOptions::validate() const {
  if (!(radius_mm >= 0) || !std::isfinite(radius_mm)) usage(fmt::format("radius must be >= 0 mm, got {}", radius_mm));
  if (min_neighbors < 1) usage(fmt::format("radius min neighbours must be >= 1, got {}", min_neighbors));
}

std::vector<bool> radiusInliers(const PointCloud& cloud, const KdTree& tree, const RadiusOptions& o) {
  o.validate();
  const std::size_t n = cloud.size();
  std::vector<bool> keep(n, true);
  if (o.radius_mm <= 0) return keep;
  // At least min_neighbors others within the radius: a search that stops at the
  // (min_neighbors + 1)-th point inside (the point itself is one), about a leaf in dense parts.
  std::vector<char> flag(n, 1);
  const auto k = static_cast<std::size_t>(o.min_neighbors) + 1;
  const auto r = static_cast<float>(o.radius_mm);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) flag[i] = tree.countWithin(cloud.points[i], r, k) == k;
  for (std::size_t i = 0; i < n; ++i) keep[i] = flag[i] != 0;
  return keep;
}

void PreprocessOptions::validate() const {
  background.validate();
  if (voxel_mm < 0 || !std::isfinite(voxel_mm)) usage(fmt::format("voxel size must be >= 0 mm, got {}", voxel_mm));
  if (crop && crop->empty()) usage("the crop box is empty: every min must be <= its max");
  sor_options.validate();
  radius.validate();
}

PreprocessResult preprocess(const PointCloud& input, const PreprocessOptions& o) {
  o.validate();
  if (input.empty()) throw Error(ErrorKind::bad_input, "the point cloud is empty: nothing to preprocess");
  PreprocessResult r;
  PointCloud cloud = input;
  r.source.resize(input.size());
  std::iota(r.source.begin(), r.source.end(), 0u);
  auto apply = [&](const std::vector<std::uint32_t>& kept) {
    cloud = select(cloud, kept);
    std::vector<std::uint32_t> src(kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) src[i] = r.source[kept[i]];
    r.source = std::move(src);
  };
  auto check = [&](const char* stage, const char* hint) {
    if (cloud.empty()) throw Error(ErrorKind::bad_input, fmt::format("no points left after the {} stage: {}", stage, hint));
  };
  if (o.background.mode != BackgroundMode::none) {
    const Stopwatch t0;
    const std::size_t in = cloud.size();
    BackgroundResult bg = removeBackground(cloud, o.background);
    if (!bg.plane) r.diagnostics.push_back({DiagnosticCode::background_not_found, bg.note, {}});
    r.background_plane = bg.plane;
    apply(bg.kept);
    r.stages.push_back({StageId::background, t0.ms(), in, cloud.size(), bg.note});
    check("background", "every point lies on or below the background plane; check --background");
  }
  if (o.crop) {
    const Stopwatch t0;
    const std::size_t in = cloud.size();
    apply(cropBox(cloud, *o.crop));
    r.stages.push_back({StageId::crop, t0.ms(), in, cloud.size(), ""});
    check("crop", "the crop box holds none of the points; check its limits and units");
  }
  if (o.voxel_mm > 0) {
    const Stopwatch t0;
    const std::size_t in = cloud.size();
    VoxelResult v = voxelDownsample(cloud, o.voxel_mm);
    for (auto& s : v.source) s = r.source[s];
    cloud = std::move(v.cloud);
    r.source = std::move(v.source);
    r.stages.push_back({StageId::voxel, t0.ms(), in, cloud.size(), fmt::format("{} mm", o.voxel_mm)});
  }
  if (o.sor || o.radius.radius_mm > 0) {
    Stopwatch t0;
    const KdTree tree(cloud.points);
    r.stages.push_back({StageId::preprocess_index, t0.ms(), cloud.size(), cloud.size(), "built once, shared"});
    std::vector<bool> keep(cloud.size(), true);
    if (o.sor) {
      t0 = Stopwatch();
      keep = statisticalInliers(cloud, tree, o.sor_options);
      const auto out = static_cast<std::size_t>(std::count(keep.begin(), keep.end(), true));
      r.stages.push_back(
          {StageId::sor, t0.ms(), cloud.size(), out, fmt::format("k = {}, α = {}", o.sor_options.k, o.sor_options.std_ratio)});
    }
    if (o.radius.radius_mm > 0) {
      t0 = Stopwatch();
      const std::vector<bool> rk = radiusInliers(cloud, tree, o.radius);
      for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = keep[i] && rk[i];
      const auto out = static_cast<std::size_t>(std::count(rk.begin(), rk.end(), true));
      r.stages.push_back({StageId::radius, t0.ms(), cloud.size(), out,
                          fmt::format("r = {} mm, min {}", o.radius.radius_mm, o.radius.min_neighbors)});
    }
    apply(indicesWhere(keep));
    check("outlier removal", "every point was judged an outlier; loosen --sor-std or --radius");
  }
  r.cloud = std::move(cloud);
  return r;
}

}  // namespace spraypath
