#include "spraypath/film_optimisation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

#include "film_internal.hpp"
#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"

namespace spraypath {

void FilmModelOptions::validate() const {
  if (!(sample_spacing_mm > 0) || !std::isfinite(sample_spacing_mm))
    throw Error(ErrorKind::usage, fmt::format("film sample spacing must be > 0 mm, got {}", sample_spacing_mm));
}

void SpeedOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(min_speed_mm_s > 0) || !std::isfinite(min_speed_mm_s))
    bad(fmt::format("minimum gun speed must be > 0 mm/s, got {}", min_speed_mm_s));
  if (!(max_speed_mm_s >= min_speed_mm_s) || !std::isfinite(max_speed_mm_s))
    bad(fmt::format("maximum gun speed must be >= the minimum ({} mm/s), got {}", min_speed_mm_s, max_speed_mm_s));
  if (!(max_accel_mm_s2 > 0) || !std::isfinite(max_accel_mm_s2))
    bad(fmt::format("maximum gun acceleration must be > 0 mm/s², got {}", max_accel_mm_s2));
  if (!(target_um >= 0) || !std::isfinite(target_um)) bad(fmt::format("target film must be >= 0 µm, got {}", target_um));
  if (max_sweeps < 1 || max_sweeps > 100000) bad(fmt::format("solver sweeps must be in [1, 100000], got {}", max_sweeps));
  if (!(floor >= 0 && floor <= 1)) bad(fmt::format("film floor must be in [0, 1] of the target, got {}", floor));
  if (!(floor_weight >= 0) || !std::isfinite(floor_weight))
    bad(fmt::format("film floor weight must be >= 0, got {}", floor_weight));
}

Eigen::VectorXd FilmModel::dwell() const {
  Eigen::VectorXd t(static_cast<Eigen::Index>(segments.size()));
  for (std::size_t j = 0; j < segments.size(); ++j)
    t[static_cast<Eigen::Index>(j)] = segments[j].length_mm / segments[j].speed_mm_s;
  return t;
}

namespace {
void checkGeometry(const PointCloud& cloud, const CoatingGeometry& film) {
  const std::size_t n = cloud.size();
  if (film.normals.size() != n || film.area_mm2.size() != n || film.on_surface.size() != n || film.wall.size() != n ||
      film.interior.size() != n)
    throw Error(ErrorKind::usage, "filmModel needs the coating geometry of this path on this cloud (coatingGeometry)");
}
}  // namespace

FilmSamples filmSamples(const PointCloud& cloud, const CoatingGeometry& film, const FilmModelOptions& fo) {
  fo.validate();
  checkGeometry(cloud, film);
  const std::size_t n = cloud.size();
  FilmSamples m;
  // Rows: one facing surface point per cube, the cube's facing area summed onto it; the point
  // nearest the cube's area-weighted centroid stands for it (the first in cloud order on a tie).
  std::map<std::array<std::int64_t, 3>, std::size_t> cube;
  const double c = fo.sample_spacing_mm;
  constexpr auto none = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> cube_of(n, none);
  std::vector<Eigen::Vector3d> centroid;
  auto cubeKey = [c](const Eigen::Vector3f& q) {
    return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(q.x() / c)),
                                       static_cast<std::int64_t>(std::floor(q.y() / c)),
                                       static_cast<std::int64_t>(std::floor(q.z() / c))};
  };
  for (std::uint32_t i = 0; i < n; ++i) {
    if (!film.on_surface[i] || film.wall[i] || (!film.kept_out.empty() && film.kept_out[i])) continue;
    const Eigen::Vector3f& q = cloud.points[i];
    const auto [it, fresh] = cube.try_emplace(cubeKey(q), m.samples.size());
    if (fresh) m.samples.push_back(i), m.area_mm2.push_back(0), centroid.emplace_back(Eigen::Vector3d::Zero());
    cube_of[i] = static_cast<std::uint32_t>(it->second);
    m.area_mm2[it->second] += film.area_mm2[i];
    centroid[it->second] += static_cast<double>(film.area_mm2[i]) * q.cast<double>();
  }
  std::vector<double> nearest(m.samples.size(), std::numeric_limits<double>::infinity());
  for (std::size_t r = 0; r < centroid.size(); ++r)
    if (m.area_mm2[r] > 0) centroid[r] /= m.area_mm2[r];
  for (std::uint32_t i = 0; i < n; ++i) {
    if (cube_of[i] == none) continue;
    const double d = (cloud.points[i].cast<double>() - centroid[cube_of[i]]).squaredNorm();
    if (d < nearest[cube_of[i]]) nearest[cube_of[i]] = d, m.samples[cube_of[i]] = i;
  }
  for (const std::uint32_t i : m.samples) m.interior.push_back(film.interior[i]);
  if (fo.rim_samples) {
    if (film.rim_neighbours.size() != film.rim.size())
      throw Error(ErrorKind::usage, "filmSamples: one neighbour count per rim point (coatingGeometry)");
    // Per cube, the rim point with the least surface round it (the first in rim order on a tie).
    std::map<std::array<std::int64_t, 3>, std::size_t> rim_cube;  // → index into film.rim
    for (std::size_t k = 0; k < film.rim.size(); ++k) {
      const std::uint32_t i = film.rim[k];
      if (i >= n || cube_of[i] == none) continue;  // a stray or wall point
      const auto [it, fresh] = rim_cube.try_emplace(cubeKey(cloud.points[i]), k);
      if (!fresh && film.rim_neighbours[k] < film.rim_neighbours[it->second]) it->second = k;
    }
    for (const auto& [key, k] : rim_cube) {
      const std::uint32_t i = film.rim[k];
      if (m.samples[cube_of[i]] == i) continue;  // its cube's own sample already
      m.samples.push_back(i), m.area_mm2.push_back(0), m.interior.push_back(film.interior[i]);
    }
  }

  return m;
}

FilmModel filmModel(const PointCloud& cloud, const CoatingGeometry& film, const ToolPath& path, const SprayModel& model,
                    const CoatingOptions& o, const FilmModelOptions& fo) {
  return filmModel(cloud, film, filmSamples(cloud, film, fo), path, model, o);
}

FilmModel filmModel(const PointCloud& cloud, const CoatingGeometry& film, const FilmSamples& sampled, const ToolPath& path,
                    const SprayModel& model, const CoatingOptions& o) {
  model.validate();
  o.validate();
  checkGeometry(cloud, film);
  if (sampled.samples.size() != sampled.area_mm2.size() || sampled.samples.size() != sampled.interior.size())
    throw Error(ErrorKind::usage, "filmModel: one area and interior flag per sample");
  FilmModel m;
  // Columns: the spraying segments, numbered as sampleGun numbers them.
  for (std::size_t p = 0; p < path.passes.size(); ++p) {
    const auto& ws = path.passes[p].waypoints;
    for (std::size_t i = 0; i + 1 < ws.size(); ++i) {
      if (!ws[i].spray) continue;
      const double len = (ws[i + 1].position - ws[i].position).norm();
      if (!(len > 1e-9)) continue;
      m.segments.push_back({p, i, len, ws[i].speed_mm_s > 0 ? ws[i].speed_mm_s : o.gun_speed_mm_s});
    }
  }
  if (m.segments.empty()) throw Error(ErrorKind::bad_input, "the tool path never switches the gun on: no film to optimise");
  m.samples = sampled.samples, m.area_mm2 = sampled.area_mm2, m.interior = sampled.interior;
  if (m.samples.empty()) throw Error(ErrorKind::bad_input, "no facing surface to optimise the film on");
  // The same gun samples, footprint and reach as simulateCoating.
  const double h = o.standoff_mm, depth = o.depth_mm < 0 ? h / 2 : o.depth_mm;
  const double step = o.step_mm > 0 ? o.step_mm : std::min(model.acrossRadius(), model.alongRadius()) / 25;
  const double rmax = model.maxRadius();
  double spray_time = 0;
  const std::vector<detail::GunSample> gun = detail::sampleGun(path, step, o.gun_speed_mm_s, spray_time, o.flow_scale);
  std::vector<Eigen::Vector3f> aims(gun.size());
  const auto hf = static_cast<float>(h), dmax = static_cast<float>(h + depth);
  for (std::size_t s = 0; s < gun.size(); ++s) aims[s] = gun[s].g + hf * gun[s].z;
  const KdTree aim_tree(aims);
  const auto rho = static_cast<float>(std::max(h, std::hypot(rmax * (1 + depth / h), depth)));
  const detail::Footprint foot(model);
  const std::size_t rows = m.samples.size();
  std::vector<std::vector<std::pair<std::uint32_t, double>>> entries(rows);
#pragma omp parallel
  {
    std::vector<std::pair<std::uint32_t, float>> found;
    std::vector<std::uint32_t> idx;
#pragma omp for schedule(dynamic, 64)
    for (std::size_t r = 0; r < rows; ++r) {
      const std::uint32_t i = m.samples[r];
      aim_tree.radius(cloud.points[i], rho, found, false);
      idx.clear();
      for (const auto& f : found) idx.push_back(f.first);
      std::sort(idx.begin(), idx.end());  // one fixed summation order
      auto& row = entries[r];
      for (const std::uint32_t s : idx) {
        const detail::GunSample& g = gun[s];
        const double rate = detail::depositRate(foot, g, cloud.points[i], film.normals[i], hf, dmax);
        if (rate <= 0) continue;
        const FilmModel::Segment& seg = m.segments[g.segment];
        const double per_dwell = 1000 * rate * g.dt / (seg.length_mm / seg.speed_mm_s);  // µm per s on the segment
        if (!row.empty() && row.back().first == g.segment)
          row.back().second += per_dwell;
        else
          row.emplace_back(g.segment, per_dwell);
      }
    }
  }
  std::size_t nnz = 0;
  for (const auto& row : entries) nnz += row.size();
  m.rate.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(m.segments.size()));
  m.rate.reserve(static_cast<Eigen::Index>(nnz));
  for (std::size_t r = 0; r < rows; ++r) {
    m.rate.startVec(static_cast<Eigen::Index>(r));
    for (const auto& [j, v] : entries[r]) m.rate.insertBack(static_cast<Eigen::Index>(r), j) = v;
  }
  m.rate.finalize();
  return m;
}

namespace {

// A segment's neighbour along its pass: another column, or a gun-off segment at a fixed speed.
struct Neighbour {
  std::ptrdiff_t column = -1;  // -1: none, or fixed
  double fixed_speed = 0;      // > 0: a gun-off segment at this speed
  double distance_mm = 0;      // (L₁ + L₂) / 2
};

}  // namespace

SpeedResult optimiseSpeeds(const FilmModel& m, const ToolPath& path, double default_speed, const SpeedOptions& o) {
  o.validate();
  const auto cols = static_cast<Eigen::Index>(m.segments.size());
  if (cols == 0 || m.rate.cols() != cols || m.rate.rows() != static_cast<Eigen::Index>(m.samples.size()))
    throw Error(ErrorKind::usage, "optimiseSpeeds needs a film model with segments and samples");
  // Neighbours along each pass (segments of zero length take no time and are skipped).
  std::map<std::pair<std::size_t, std::size_t>, std::ptrdiff_t> column_of;
  for (Eigen::Index j = 0; j < cols; ++j) column_of[{m.segments[j].pass, m.segments[j].waypoint}] = j;
  std::vector<Neighbour> prev(m.segments.size()), next(m.segments.size());
  auto neighbour = [&](const FilmModel::Segment& s, bool forward) {
    Neighbour nb;
    const auto& ws = path.passes.at(s.pass).waypoints;
    for (std::ptrdiff_t k = static_cast<std::ptrdiff_t>(s.waypoint) + (forward ? 1 : -1);
         k >= 0 && static_cast<std::size_t>(k) + 1 < ws.size(); k += forward ? 1 : -1) {
      const auto u = static_cast<std::size_t>(k);
      const double len = (ws[u + 1].position - ws[u].position).norm();
      if (!(len > 1e-9)) continue;
      nb.distance_mm = (len + s.length_mm) / 2;
      if (const auto it = column_of.find({s.pass, u}); it != column_of.end())
        nb.column = it->second;
      else
        nb.fixed_speed = ws[u].speed_mm_s > 0 ? ws[u].speed_mm_s : default_speed;
      break;
    }
    return nb;
  };
  for (Eigen::Index j = 0; j < cols; ++j) prev[j] = neighbour(m.segments[j], false), next[j] = neighbour(m.segments[j], true);

  const Eigen::SparseMatrix<double> a = m.rate;  // column access
  const Eigen::Map<const Eigen::VectorXd> w(m.area_mm2.data(), static_cast<Eigen::Index>(m.area_mm2.size()));
  Eigen::VectorXd speed(cols);
  for (Eigen::Index j = 0; j < cols; ++j) speed[j] = std::clamp(m.segments[j].speed_mm_s, o.min_speed_mm_s, o.max_speed_mm_s);
  const Eigen::VectorXd planned = m.film(m.dwell());
  SpeedResult r;
  r.target_um = o.target_um > 0 ? o.target_um : planned.dot(w) / w.sum();
  auto rms = [&](const Eigen::VectorXd& res) { return std::sqrt(res.cwiseProduct(res).dot(w) / w.sum()); };
  r.rms_before_um = rms(planned.array() - r.target_um);
  Eigen::VectorXd dwell(cols);
  for (Eigen::Index j = 0; j < cols; ++j) dwell[j] = m.segments[j].length_mm / speed[j];
  Eigen::VectorXd res = m.film(dwell).array() - r.target_um;
  Eigen::VectorXd curvature(cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    double hjj = 0;
    for (Eigen::SparseMatrix<double>::InnerIterator it(a, j); it; ++it) hjj += w[it.row()] * it.value() * it.value();
    curvature[j] = hjj;
  }
  // The floor's term: λ·Σ min(0, film − floor·target)² with λ = floor_weight × the mean area of
  // the samples that have one; res + shortfall is film − floor·target.
  std::size_t with_area = 0;
  for (Eigen::Index i = 0; i < w.size(); ++i) with_area += w[i] > 0;
  const double lambda = with_area > 0 ? o.floor_weight * w.sum() / static_cast<double>(with_area) : 0;
  const double shortfall = (1 - o.floor) * r.target_um;
  auto objective = [&] {
    double v = res.cwiseProduct(res).dot(w);
    if (lambda > 0)
      for (Eigen::Index i = 0; i < res.size(); ++i)
        if (const double d = res[i] + shortfall; d < 0) v += lambda * d * d;
    return v;
  };
  double f = objective();
  const double a2 = 2 * o.max_accel_mm_s2;
  // The speed window a neighbour at speed u over distance s leaves: v² within u² ± 2·a·s.
  auto window = [&](const Neighbour& nb, double& lo, double& hi) {
    const double u = nb.column >= 0 ? speed[nb.column] : nb.fixed_speed;
    if (!(u > 0)) return;
    lo = std::max(lo, std::sqrt(std::max(0.0, u * u - a2 * nb.distance_mm)));
    hi = std::min(hi, std::sqrt(u * u + a2 * nb.distance_mm));
  };
  for (r.sweeps = 1; r.sweeps <= o.max_sweeps; ++r.sweeps) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      if (!(curvature[j] > 0)) continue;  // paints no sample: keeps its speed
      double g = 0, h = curvature[j];
      for (Eigen::SparseMatrix<double>::InnerIterator it(a, j); it; ++it) {
        g += w[it.row()] * it.value() * res[it.row()];
        if (const double d = res[it.row()] + shortfall; lambda > 0 && d < 0)
          g += lambda * it.value() * d, h += lambda * it.value() * it.value();
      }
      double lo = o.min_speed_mm_s, hi = o.max_speed_mm_s;
      window(prev[j], lo, hi);
      window(next[j], lo, hi);
      if (!(lo <= hi) || speed[j] < lo - 1e-9 || speed[j] > hi + 1e-9) continue;  // no feasible move from here
      const double len = m.segments[j].length_mm;
      const double t = std::clamp(dwell[j] - g / h, len / hi, len / lo);
      const double delta = t - dwell[j];
      if (delta == 0) continue;
      dwell[j] = t, speed[j] = len / t;
      for (Eigen::SparseMatrix<double>::InnerIterator it(a, j); it; ++it) res[it.row()] += delta * it.value();
    }
    const double f_new = objective();
    const bool settled = f - f_new <= 1e-4 * f;
    f = f_new;
    if (settled) break;
  }
  r.sweeps = std::min(r.sweeps, o.max_sweeps);
  r.rms_after_um = rms(res);
  r.speed_mm_s.assign(speed.data(), speed.data() + cols);
  r.min_speed_used_mm_s = speed.minCoeff(), r.max_speed_used_mm_s = speed.maxCoeff();
  return r;
}

void applySpeeds(ToolPath& path, const FilmModel& m, const SpeedResult& s) {
  if (s.speed_mm_s.size() != m.segments.size()) throw Error(ErrorKind::usage, "applySpeeds: one speed per model segment");
  for (std::size_t j = 0; j < m.segments.size(); ++j)
    path.passes.at(m.segments[j].pass).waypoints.at(m.segments[j].waypoint).speed_mm_s = s.speed_mm_s[j];
}

}  // namespace spraypath
