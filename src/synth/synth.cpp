#include "spraypath/synth.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <random>

#include "spraypath/error.hpp"

namespace spraypath {
namespace {

using Vec2 = Eigen::Vector2d;
using Contour = std::vector<Vec2>;

Contour rectangle(double u0, double v0, double u1, double v1) { return {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}}; }

Contour circle(Vec2 c, double r, int segments = 360) {
  Contour out;
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * std::numbers::pi * i / segments;
    out.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
  }
  return out;
}

Eigen::Vector3d normalFromGradient(double dzdu, double dzdv) { return Eigen::Vector3d(-dzdu, -dzdv, 1).normalized(); }

// Builds a PartModel from an inside test, a height and its gradient.
PartModel parametric(std::string name, double L, double W, std::function<bool(double, double)> inside,
                     std::function<double(double, double)> height, std::function<Vec2(double, double)> gradient,
                     std::vector<Contour> rims) {
  PartModel p;
  p.name = std::move(name);
  p.length_mm = L;
  p.width_mm = W;
  p.min_uv = {-L / 2, -W / 2};
  p.max_uv = {L / 2, W / 2};
  p.height = height;
  p.surface = [inside = std::move(inside), height = std::move(height), gradient = std::move(gradient)](
                  double u, double v) -> std::optional<SurfaceHit> {
    if (!inside(u, v)) return std::nullopt;
    const Vec2 g = gradient(u, v);
    return SurfaceHit{height(u, v), normalFromGradient(g.x(), g.y())};
  };
  p.rims = std::move(rims);
  return p;
}

bool inRect(double u, double v, double hu, double hv) { return std::abs(u) <= hu && std::abs(v) <= hv; }

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform xy grid of triangles for vertical ray casting against a mesh.
struct RayGrid {
  std::vector<Eigen::Vector3d> v;
  std::vector<std::array<std::uint32_t, 3>> f;
  Vec2 lo, hi;
  double cell = 1;
  int nx = 1, ny = 1;
  std::vector<std::vector<std::uint32_t>> cells;

  std::optional<SurfaceHit> cast(double x, double y) const {
    const int cx = static_cast<int>(std::floor((x - lo.x()) / cell));
    const int cy = static_cast<int>(std::floor((y - lo.y()) / cell));
    if (cx < 0 || cy < 0 || cx >= nx || cy >= ny) return std::nullopt;
    std::optional<SurfaceHit> best;
    for (std::uint32_t t : cells[static_cast<std::size_t>(cy) * nx + cx]) {
      const auto& a = v[f[t][0]];
      const auto& b = v[f[t][1]];
      const auto& c = v[f[t][2]];
      const double d = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
      if (std::abs(d) < 1e-12) continue;  // vertical triangle: parallel to the ray
      const double l1 = ((x - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (y - a.y())) / d;
      const double l2 = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / d;
      const double eps = 1e-9;
      if (l1 < -eps || l2 < -eps || l1 + l2 > 1 + eps) continue;
      const double z = a.z() + l1 * (b.z() - a.z()) + l2 * (c.z() - a.z());
      if (!best || z > best->z) {
        Eigen::Vector3d n = (b - a).cross(c - a).normalized();
        if (n.z() < 0) n = -n;
        best = SurfaceHit{z, n};
      }
    }
    return best;
  }
};

}  // namespace

std::vector<std::string> partNames() { return {"door", "holes", "curved", "raised", "saddle", "lshape", "dome"}; }

PartModel makePart(std::string_view name) {
  const auto flat = [](double z) { return [z](double, double) { return z; }; };
  const auto level = [](double, double) { return Vec2(0, 0); };
  if (name == "door")
    return parametric("door", 600, 500, [](double u, double v) { return inRect(u, v, 300, 250); }, flat(20), level,
                      {rectangle(-300, -250, 300, 250)});
  if (name == "holes") {
    const Vec2 c(-150, 0);
    const double r = 75;
    auto inside = [c, r](double u, double v) {
      if (!inRect(u, v, 300, 250)) return false;
      if ((Vec2(u, v) - c).squaredNorm() < r * r) return false;
      if (u > 80 && u < 220 && std::abs(v) < 60) return false;
      return true;
    };
    return parametric("holes", 600, 500, inside, flat(20), level,
                      {rectangle(-300, -250, 300, 250), circle(c, r), rectangle(80, -60, 220, 60)});
  }
  if (name == "curved") {
    const double R = 800, z_edge = std::sqrt(R * R - 300.0 * 300.0);
    auto h = [R, z_edge](double u, double) { return 20 + std::sqrt(R * R - u * u) - z_edge; };
    auto g = [R](double u, double) { return Vec2(-u / std::sqrt(R * R - u * u), 0); };
    return parametric("curved", 600, 500, [](double u, double v) { return inRect(u, v, 300, 250); }, h, g,
                      {rectangle(-300, -250, 300, 250)});
  }
  if (name == "raised") {
    // Frame 80 mm wide at 20 mm; 40 mm bevel rising 12 mm; centre field at 32 mm.
    auto h = [](double u, double v) {
      const double d = std::min(300 - std::abs(u), 250 - std::abs(v));
      return 20 + 12 * std::clamp((d - 80) / 40, 0.0, 1.0);
    };
    auto g = [](double u, double v) {
      const double du = 300 - std::abs(u), dv = 250 - std::abs(v);
      const double d = std::min(du, dv);
      if (d <= 80 || d >= 120) return Vec2(0, 0);
      return du < dv ? Vec2(-0.3 * (u > 0 ? 1 : -1), 0) : Vec2(0, -0.3 * (v > 0 ? 1 : -1));
    };
    return parametric("raised", 600, 500, [](double u, double v) { return inRect(u, v, 300, 250); }, h, g,
                      {rectangle(-300, -250, 300, 250)});
  }
  if (name == "saddle") {
    auto h = [](double u, double v) { return 60 + u * u / 2000 - v * v / 1600; };
    auto g = [](double u, double v) { return Vec2(u / 1000, -v / 800); };
    return parametric("saddle", 500, 450, [](double u, double v) { return inRect(u, v, 250, 225); }, h, g,
                      {rectangle(-250, -225, 250, 225)});
  }
  if (name == "lshape") {
    auto inside = [](double u, double v) { return inRect(u, v, 300, 250) && !(u > 0 && v > 0); };
    return parametric("lshape", 600, 500, inside, flat(20), level,
                      {{{-300, -250}, {300, -250}, {300, 0}, {0, 0}, {0, 250}, {-300, 250}}});
  }
  if (name == "dome") {
    // A spherical cap Ø 470 mm rising 140 mm from its rim, on a 10 mm base.
    const double r_rim = 235, rise = 140, R = (r_rim * r_rim + rise * rise) / (2 * rise);
    auto h = [R, rise](double u, double v) { return 10 + std::sqrt(std::max(0.0, R * R - u * u - v * v)) - (R - rise); };
    auto g = [R](double u, double v) {
      const double w = std::sqrt(std::max(1e-9, R * R - u * u - v * v));
      return Vec2(-u / w, -v / w);
    };
    return parametric("dome", 2 * r_rim, 2 * r_rim, [r_rim](double u, double v) { return u * u + v * v <= r_rim * r_rim; }, h, g,
                      {circle(Vec2(0, 0), r_rim)});
  }
  std::string known;
  for (const auto& n : partNames()) known += (known.empty() ? "" : ", ") + n;
  throw Error(ErrorKind::usage, fmt::format("unknown part '{}': expected one of {} or a mesh file", name, known));
}

PartModel meshPart(const Mesh& mesh, std::string name) {
  if (mesh.faces.empty() || mesh.vertices.empty())
    throw Error(ErrorKind::bad_input, fmt::format("{}: the mesh has no faces to scan", name));
  auto grid = std::make_shared<RayGrid>();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& p : mesh.vertices) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  const Eigen::Vector3d shift(-(lo.x() + hi.x()) / 2, -(lo.y() + hi.y()) / 2, -lo.z());
  for (const auto& p : mesh.vertices) grid->v.push_back(p.cast<double>() + shift);
  grid->f = mesh.faces;
  grid->lo = (lo + shift).head<2>();
  grid->hi = (hi + shift).head<2>();
  const Vec2 ext = (grid->hi - grid->lo).cwiseMax(1e-6);
  grid->cell = std::max(std::sqrt(ext.x() * ext.y() / static_cast<double>(mesh.faces.size())) * 2.0, 1e-3);
  grid->nx = std::max(1, static_cast<int>(std::ceil(ext.x() / grid->cell)) + 1);
  grid->ny = std::max(1, static_cast<int>(std::ceil(ext.y() / grid->cell)) + 1);
  grid->cells.resize(static_cast<std::size_t>(grid->nx) * grid->ny);
  for (std::uint32_t t = 0; t < grid->f.size(); ++t) {
    Vec2 a = grid->v[grid->f[t][0]].head<2>(), b = a;
    for (int k = 1; k < 3; ++k) {
      a = a.cwiseMin(grid->v[grid->f[t][k]].head<2>());
      b = b.cwiseMax(grid->v[grid->f[t][k]].head<2>());
    }
    const int x0 = static_cast<int>((a.x() - grid->lo.x()) / grid->cell),
              x1 = static_cast<int>((b.x() - grid->lo.x()) / grid->cell);
    const int y0 = static_cast<int>((a.y() - grid->lo.y()) / grid->cell),
              y1 = static_cast<int>((b.y() - grid->lo.y()) / grid->cell);
    for (int y = std::max(0, y0); y <= std::min(grid->ny - 1, y1); ++y)
      for (int x = std::max(0, x0); x <= std::min(grid->nx - 1, x1); ++x)
        grid->cells[static_cast<std::size_t>(y) * grid->nx + x].push_back(t);
  }
  PartModel p;
  p.name = std::move(name);
  p.length_mm = ext.x();
  p.width_mm = ext.y();
  p.thickness_mm = hi.z() - lo.z();
  p.min_uv = grid->lo;
  p.max_uv = grid->hi;
  p.surface = [grid](double u, double v) { return grid->cast(u, v); };
  return p;
}

Mesh tessellate(const PartModel& part, double step_mm) {
  if (!(step_mm > 0)) throw Error(ErrorKind::usage, "tessellation step must be > 0 mm");
  const Vec2 lo = part.min_uv, hi = part.max_uv;
  const int nu = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / step_mm)));
  const int nv = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / step_mm)));
  const double su = (hi.x() - lo.x()) / nu, sv = (hi.y() - lo.y()) / nv;
  auto node = [&](int i, int j) { return Vec2(lo.x() + i * su, lo.y() + j * sv); };
  std::vector<std::optional<SurfaceHit>> hit(static_cast<std::size_t>(nu + 1) * (nv + 1));
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const Vec2 p = node(i, j);
      hit[static_cast<std::size_t>(j) * (nu + 1) + i] = part.surface(p.x(), p.y());
    }
  Mesh m;
  std::map<std::pair<std::int64_t, std::int64_t>, std::uint32_t> ids;  // keyed by doubled grid coordinates
  auto vertex = [&](std::int64_t key_u, std::int64_t key_v, const Vec2& uv, double z) {
    auto [it, inserted] = ids.try_emplace({key_u, key_v}, static_cast<std::uint32_t>(m.vertices.size()));
    if (inserted) m.vertices.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()), static_cast<float>(z));
    return it->second;
  };
  auto corner = [&](int i, int j) -> std::optional<std::uint32_t> {
    const auto& h = hit[static_cast<std::size_t>(j) * (nu + 1) + i];
    if (!h) return std::nullopt;
    return vertex(2 * i, 2 * j, node(i, j), h->z);
  };
  // Rim crossing on the grid edge (i, j)→(i + di, j + dj) by bisection; the vertex sits on the inside end.
  auto crossing = [&](int i, int j, int di, int dj) -> std::uint32_t {
    Vec2 in = node(i, j), out = node(i + di, j + dj);
    if (!hit[static_cast<std::size_t>(j) * (nu + 1) + i]) std::swap(in, out);
    SurfaceHit h = *part.surface(in.x(), in.y());
    for (int it = 0; it < 40; ++it) {
      const Vec2 mid = (in + out) / 2;
      if (auto hm = part.surface(mid.x(), mid.y()))
        in = mid, h = *hm;
      else
        out = mid;
    }
    return vertex(2 * i + di, 2 * j + dj, in, h.z);
  };
  const int ci[4] = {0, 1, 1, 0}, cj[4] = {0, 0, 1, 1};
  std::vector<std::uint32_t> poly;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      poly.clear();
      for (int k = 0; k < 4; ++k) {
        const int a_i = i + ci[k], a_j = j + cj[k], b_i = i + ci[(k + 1) % 4], b_j = j + cj[(k + 1) % 4];
        const bool a_in = hit[static_cast<std::size_t>(a_j) * (nu + 1) + a_i].has_value();
        const bool b_in = hit[static_cast<std::size_t>(b_j) * (nu + 1) + b_i].has_value();
        if (a_in) poly.push_back(*corner(a_i, a_j));
        if (a_in != b_in) {
          const int lo_i = std::min(a_i, b_i), lo_j = std::min(a_j, b_j);
          poly.push_back(crossing(lo_i, lo_j, a_i != b_i ? 1 : 0, a_j != b_j ? 1 : 0));
        }
      }
      for (std::size_t k = 2; k < poly.size(); ++k) m.faces.push_back({poly[0], poly[k - 1], poly[k]});
    }
  // Bottom copy and walls along the boundary edges of the top surface.
  const auto top_vertices = static_cast<std::uint32_t>(m.vertices.size());
  const std::size_t top_faces = m.faces.size();
  for (std::uint32_t v = 0; v < top_vertices; ++v)
    m.vertices.push_back(m.vertices[v] - Eigen::Vector3f(0, 0, static_cast<float>(part.thickness_mm)));
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edge_use;
  for (std::size_t f = 0; f < top_faces; ++f)
    for (int k = 0; k < 3; ++k) {
      const auto a = m.faces[f][k], b = m.faces[f][(k + 1) % 3];
      ++edge_use[{std::min(a, b), std::max(a, b)}];
    }
  for (std::size_t f = 0; f < top_faces; ++f) {
    const auto t = m.faces[f];
    m.faces.push_back({t[0] + top_vertices, t[2] + top_vertices, t[1] + top_vertices});
    for (int k = 0; k < 3; ++k) {
      const auto a = t[k], b = t[(k + 1) % 3];
      if (edge_use[{std::min(a, b), std::max(a, b)}] != 1) continue;
      m.faces.push_back({a, a + top_vertices, b + top_vertices});
      m.faces.push_back({a, b + top_vertices, b});
    }
  }
  return m;
}

void ScannerOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!std::isfinite(yaw_deg)) bad("yaw must be a finite number of degrees");
  if (offset && !offset->allFinite()) bad("offset must be finite");
  if (!(sensor_height_mm > 0)) bad(fmt::format("sensor height must be > 0 mm, got {}", sensor_height_mm));
  if (!(x_pitch_mm > 0) || x_pitch_mm > 1000) bad(fmt::format("x pitch must be in (0, 1000] mm, got {}", x_pitch_mm));
  if (!(frame_pitch_mm > 0) || frame_pitch_mm > 1000)
    bad(fmt::format("travel per frame must be in (0, 1000] mm, got {}", frame_pitch_mm));
  if (!(noise_mm >= 0) || noise_mm > 100) bad(fmt::format("noise must be in [0, 100] mm, got {}", noise_mm));
  if (!(dropouts >= 0 && dropouts < 1)) bad(fmt::format("dropout fraction must be in [0, 1), got {}", dropouts));
  if (!(outliers >= 0 && outliers < 1)) bad(fmt::format("outlier fraction must be in [0, 1), got {}", outliers));
  if (!(air_outliers >= 0 && air_outliers < 1)) bad(fmt::format("air outlier fraction must be in [0, 1), got {}", air_outliers));
  if (!(margin_mm >= 0) || margin_mm > 1e5) bad(fmt::format("margin must be in [0, 1e5] mm, got {}", margin_mm));
}

std::optional<SurfaceHit> surfaceAt(const PartModel& part, const Eigen::Isometry3d& part_to_base, double x, double y) {
  const Eigen::Vector3d local = part_to_base.inverse() * Eigen::Vector3d(x, y, 0);
  auto h = part.surface(local.x(), local.y());
  if (h) h->normal = part_to_base.linear() * h->normal;
  return h;
}

SynthScan synthesize(const PartModel& part, const ScannerOptions& o) {
  o.validate();
  if (!part.surface) throw Error(ErrorKind::usage, "the part has no surface function");
  SynthScan s;
  const double yaw = o.yaw_deg * std::numbers::pi / 180;
  const Eigen::Rotation2Dd R(yaw);
  // Bounding box of the rotated part outline.
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const Vec2& c :
       {part.min_uv, Vec2(part.max_uv.x(), part.min_uv.y()), part.max_uv, Vec2(part.min_uv.x(), part.max_uv.y())}) {
    lo = lo.cwiseMin(R * c);
    hi = hi.cwiseMax(R * c);
  }
  // Default placement: half a pitch off the sample grid, so that no rim lies exactly on a row of
  // samples (rounding would then keep some of that row and drop the rest, an artefact no real scan has).
  const Vec2 offset = o.offset.value_or(Vec2(o.x_pitch_mm / 2, o.margin_mm + o.frame_pitch_mm / 2 - lo.y()));
  s.part_to_base = Eigen::Translation3d(offset.x(), offset.y(), 0) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  lo += offset;
  hi += offset;
  s.scan.sensor_height_mm = o.sensor_height_mm;
  s.scan.pitch_mm_per_frame = o.frame_pitch_mm;
  s.scan.speed_mm_s = 100;
  s.scan.rate_hz = 100 / o.frame_pitch_mm;

  const double h = o.sensor_height_mm;
  const double xp = o.x_pitch_mm, fp = o.frame_pitch_mm;
  const auto i0 = static_cast<std::int64_t>(std::floor((lo.x() - o.margin_mm) / xp));
  const auto i1 = static_cast<std::int64_t>(std::ceil((hi.x() + o.margin_mm) / xp));
  const auto c0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor((lo.y() - o.margin_mm) / fp)));
  const auto c1 = static_cast<std::int64_t>(std::ceil((hi.y() + o.margin_mm) / fp));
  if (c1 < c0 || (i1 - i0 + 1) * (c1 - c0 + 1) > 400'000'000)
    throw Error(ErrorKind::usage, "the scan would be empty or larger than 4e8 samples: check pitch, offset and margin");
  const Eigen::Isometry3d base_to_part = s.part_to_base.inverse();

  struct Row {
    std::vector<ProfileSample> samples;
    std::vector<Eigen::Vector3f> points;
    std::vector<std::uint8_t> labels;
    std::size_t dropped = 0;
  };
  const auto frames = static_cast<std::size_t>(c1 - c0 + 1);
  std::vector<Row> rows(frames);
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t c = c0; c <= c1; ++c) {
    Row& row = rows[static_cast<std::size_t>(c - c0)];
    std::mt19937_64 rng(splitmix(o.seed ^ splitmix(static_cast<std::uint64_t>(c))));
    std::normal_distribution<double> noise(0.0, 1.0);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const double y = static_cast<double>(c) * fp;
    for (std::int64_t i = i0; i <= i1; ++i) {
      const double x = static_cast<double>(i) * xp;
      const Eigen::Vector3d local = base_to_part * Eigen::Vector3d(x, y, 0);
      const auto hit = part.surface(local.x(), local.y());
      double height;
      PointLabel label;
      if (hit)
        height = hit->z, label = PointLabel::part;
      else if (o.background)
        height = 0, label = PointLabel::belt;
      else
        continue;  // no return from the calibrated-out belt
      // Draw every random number for every sample so the stream does not depend on the options.
      const double r_drop = uni(rng), r_out = uni(rng), r_mag = uni(rng), r_sign = uni(rng), r_noise = noise(rng);
      if (r_drop < o.dropouts) {
        row.samples.push_back({c, x, std::numeric_limits<double>::quiet_NaN()});
        ++row.dropped;
        continue;
      }
      if (r_out < o.outliers) {
        height += (r_sign < 0.5 ? -1 : 1) * (3 + 147 * r_mag);
        label = PointLabel::outlier;
      }
      const double range = h - height + o.noise_mm * r_noise;
      if (!(range > 0)) {
        row.samples.push_back({c, x, std::numeric_limits<double>::quiet_NaN()});
        ++row.dropped;
        continue;
      }
      row.samples.push_back({c, x, range});
      row.points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(h - range));
      row.labels.push_back(static_cast<std::uint8_t>(label));
    }
  }
  std::size_t n = 0, m = 0;
  for (const auto& r : rows) n += r.points.size(), m += r.samples.size();
  s.cloud.points.reserve(n);
  s.cloud.labels.reserve(n);
  s.profiles.reserve(m);
  for (auto& r : rows) {
    s.cloud.points.insert(s.cloud.points.end(), r.points.begin(), r.points.end());
    s.cloud.labels.insert(s.cloud.labels.end(), r.labels.begin(), r.labels.end());
    s.profiles.insert(s.profiles.end(), r.samples.begin(), r.samples.end());
    s.dropped += r.dropped;
  }
  for (auto l : s.cloud.labels) {
    if (l == static_cast<std::uint8_t>(PointLabel::part))
      ++s.part_points;
    else if (l == static_cast<std::uint8_t>(PointLabel::belt))
      ++s.belt_points;
    else
      ++s.outlier_points;
  }
  if (o.air_outliers > 0 && s.part_points > 0) {
    Aabb box;
    std::vector<Eigen::Vector3f> part_pts;
    for (std::size_t i = 0; i < s.cloud.size(); ++i)
      if (s.cloud.labels[i] == static_cast<std::uint8_t>(PointLabel::part)) {
        const auto& p = s.cloud.points[i];
        box.min = box.min.cwiseMin(p), box.max = box.max.cwiseMax(p);
        part_pts.push_back(p);
      }
    const Eigen::Vector3f centre = (box.min + box.max) / 2;
    std::mt19937_64 rng(splitmix(o.seed ^ 0x6f75746c69657273ULL));
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const auto total = static_cast<std::size_t>(std::llround(o.air_outliers * static_cast<double>(s.part_points)));
    auto add = [&](float x, float y, float z) {
      s.cloud.points.emplace_back(x, y, std::max(0.0f, z));
      s.cloud.labels.push_back(static_cast<std::uint8_t>(PointLabel::outlier));
      ++s.outlier_points;
    };
    const float g = 50;
    const std::size_t air = total * 6 / 10, streaks = total * 3 / 10;
    for (std::size_t k = 0; k < air; ++k)
      add(static_cast<float>(box.min.x() - g + uni(rng) * (box.max.x() - box.min.x() + 2 * g)),
          static_cast<float>(box.min.y() - g + uni(rng) * (box.max.y() - box.min.y() + 2 * g)),
          static_cast<float>(box.min.z() - g + uni(rng) * (box.max.z() - box.min.z() + 2 * g)));
    // Streaks: mixed pixels along the line of sight at a rim point (the part point farthest out
    // on a ray from the centre in a random direction, so rims get them all along, not only at
    // corners): between the rim's height and the belt, drifting at most one sample pitch outward.
    for (std::size_t made = 0; made < streaks;) {
      const double a = 2 * std::numbers::pi * uni(rng);
      const Eigen::Vector3f d(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0);
      const Eigen::Vector3f* rim = &part_pts.front();
      float out = -1;
      for (const auto& p : part_pts) {
        const Eigen::Vector3f q = p - centre;
        const float along = q.x() * d.x() + q.y() * d.y();
        if (along > out && std::abs(q.x() * d.y() - q.y() * d.x()) < 2.0f) out = along, rim = &p;
      }
      const int len = 3 + static_cast<int>(uni(rng) * 6);
      for (int t = 1; t <= len && made < streaks; ++t, ++made) {
        const float f = static_cast<float>(t) / static_cast<float>(len + 1);
        const float step = static_cast<float>(std::min(o.x_pitch_mm, o.frame_pitch_mm)) * f;
        add(rim->x() + step * d.x(), rim->y() + step * d.y(), rim->z() * (1 - f));
      }
    }
    // Specular blobs on the belt 20-50 mm beside the part's box.
    for (std::size_t made = air + streaks; made < total;) {
      const double a = 2 * std::numbers::pi * uni(rng), out = 20 + 30 * uni(rng);
      const float cx =
          static_cast<float>(std::clamp<double>(centre.x() + std::cos(a) * 1e4, box.min.x() - out, box.max.x() + out));
      const float cy =
          static_cast<float>(std::clamp<double>(centre.y() + std::sin(a) * 1e4, box.min.y() - out, box.max.y() + out));
      const int n = 5 + static_cast<int>(uni(rng) * 26);
      for (int t = 0; t < n && made < total; ++t, ++made)
        add(cx + static_cast<float>(6 * uni(rng) - 3), cy + static_cast<float>(6 * uni(rng) - 3),
            static_cast<float>(2 * uni(rng)));
    }
  }
  // Rims on the top surface, densified to <= 2 mm between points.
  if (part.height) {
    for (const auto& rim : part.rims) {
      std::vector<Eigen::Vector3d> out;
      for (std::size_t k = 0; k < rim.size(); ++k) {
        const Vec2 &a = rim[k], &b = rim[(k + 1) % rim.size()];
        const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 2.0)));
        for (int t = 0; t < steps; ++t) {
          const Vec2 p = a + (b - a) * (static_cast<double>(t) / steps);
          out.push_back(s.part_to_base * Eigen::Vector3d(p.x(), p.y(), part.height(p.x(), p.y())));
        }
      }
      s.rims.push_back(std::move(out));
    }
  }
  return s;
}

void LineStreamOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (parts < 1) bad("a line stream needs at least one part");
  if (!(belt_width_mm > 0) || !(pitch_mm > 0) || !(sensor_height_mm > 0))
    bad("belt width, pitch and sensor height must be > 0 mm");
  if (!(gap_min_mm > 0) || !(gap_max_mm >= gap_min_mm))
    bad(fmt::format("gaps must satisfy 0 < min ({}) <= max ({}) mm", gap_min_mm, gap_max_mm));
  if (!(side_by_side >= 0 && side_by_side <= 1)) bad("side_by_side must be a share in [0, 1]");
  if (!(noise_mm >= 0)) bad("noise must be >= 0 mm");
  for (const auto& n : names) (void)makePart(n);  // throws for an unknown name
}

LineGenerator::LineGenerator(const LineStreamOptions& options) : o_(options), rng_(options.seed) {
  const LineStreamOptions& o = o_;
  o.validate();
  // The default mixture is the furniture panels (the dome came later; streams stay as recorded).
  const std::vector<std::string> names =
      o.names.empty() ? std::vector<std::string>{"door", "holes", "curved", "raised", "saddle", "lshape"} : o.names;
  for (const auto& n : names) models_.push_back(makePart(n));
  std::mt19937_64& rng = rng_;
  std::uniform_real_distribution<double> unit(0, 1);
  const double half = o.belt_width_mm / 2, edge = 30, side_gap = 60;
  double y_cursor = 50;  // belt before the first part
  for (std::size_t k = 0; k < o.parts; ++k) {
    const PartModel& m = models_[k % models_.size()];
    PlacedPart p;
    p.name = m.name;
    p.yaw_deg = 180 * unit(rng);
    const Eigen::Rotation2Dd r(p.yaw_deg * std::numbers::pi / 180);
    Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Vec2& c : {m.min_uv, Vec2(m.max_uv.x(), m.min_uv.y()), m.max_uv, Vec2(m.min_uv.x(), m.max_uv.y())})
      lo = lo.cwiseMin(r * c), hi = hi.cwiseMax(r * c);
    const Vec2 size = hi - lo;
    if (size.x() > o.belt_width_mm - 2 * edge)
      throw Error(ErrorKind::usage,
                  fmt::format("a {} at {:.0f}° needs {:.0f} mm of belt width", m.name, p.yaw_deg, size.x() + 2 * edge));
    Vec2 at;  // where the rotated box's low corner goes
    const bool want_beside = k > 0 && unit(rng) < o.side_by_side;
    const PlacedPart* prev = k > 0 ? &parts_.back() : nullptr;
    const bool right = prev && prev->max.x() + side_gap + size.x() < half - edge;
    const bool left = prev && prev->min.x() - side_gap - size.x() > -half + edge;
    const bool beside_prev = k > 1 && parts_[k - 2].min.y() == prev->min.y();  // no third part abreast
    if (want_beside && !beside_prev && (right || left)) {
      at = Vec2(right ? prev->max.x() + side_gap : prev->min.x() - side_gap - size.x(), prev->min.y() - 0.5 * o.pitch_mm);
    } else {
      const double gap = o.gap_min_mm + (o.gap_max_mm - o.gap_min_mm) * unit(rng);
      double y0 = y_cursor;
      for (const auto& q : parts_) y0 = std::max(y0, q.max.y() + gap);
      at = Vec2(-half + edge + (o.belt_width_mm - 2 * edge - size.x()) * unit(rng), y0);
    }
    // Half a pitch off the sample grid, as synthesize() places a single part.
    const Vec2 centre = at - lo + Vec2(0.5, 0.5) * o.pitch_mm;
    p.part_to_base = Eigen::Isometry3d::Identity();
    p.part_to_base.linear() = Eigen::AngleAxisd(p.yaw_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.part_to_base.translation() = Eigen::Vector3d(centre.x(), centre.y(), 0);
    p.min = centre + lo, p.max = centre + hi;
    parts_.push_back(p);
  }
  double y_end = 0;
  for (const auto& q : parts_) y_end = std::max(y_end, q.max.y());
  scan_.sensor_height_mm = o.sensor_height_mm;
  scan_.pitch_mm_per_frame = o.pitch_mm;
  frames_ = static_cast<std::int64_t>(std::ceil((y_end + 100) / o.pitch_mm));
}

bool LineGenerator::next(std::int64_t& counter, std::vector<Eigen::Vector2d>& samples) {
  const double half = o_.belt_width_mm / 2;
  const auto across = static_cast<int>(std::floor(o_.belt_width_mm / o_.pitch_mm));
  std::vector<std::size_t> here;
  for (; at_ < frames_; ++at_) {
    const std::int64_t c = at_;
    bool dropped = false;
    for (const auto& [from, to] : o_.dropped_frames) dropped |= c >= from && c < to;
    const double y = static_cast<double>(c) * o_.pitch_mm;
    here.clear();
    for (std::size_t k = 0; k < parts_.size(); ++k)
      if (y >= parts_[k].min.y() && y <= parts_[k].max.y()) here.push_back(k);
    samples.clear();
    for (int i = 0; i <= across; ++i) {
      const double x = -half + i * o_.pitch_mm;
      double h = 0;
      for (auto k : here) {
        const auto& q = parts_[k];
        if (x < q.min.x() || x > q.max.x()) continue;
        const auto hit = surfaceAt(models_[k % models_.size()], q.part_to_base, x, y);
        if (hit) h = std::max(h, hit->z);
      }
      const double n = o_.noise_mm > 0 ? o_.noise_mm * noise_(rng_) : 0;  // drawn for dropped frames too: same noise either way
      if (!dropped) samples.emplace_back(x, o_.sensor_height_mm - h + n);
    }
    if (dropped) continue;
    counter = c;
    ++at_;
    return true;
  }
  return false;
}

LineStream synthesizeLine(const LineStreamOptions& o) {
  LineGenerator g(o);
  LineStream out;
  out.parts = g.parts();
  out.scan = g.scan();
  out.frames = g.frames();
  std::int64_t c = 0;
  std::vector<Eigen::Vector2d> samples;
  while (g.next(c, samples))
    for (const auto& s : samples) out.profiles.push_back({c, s.x(), s.y()});
  return out;
}

}  // namespace spraypath
