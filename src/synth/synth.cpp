#include "spraypath/synth.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <random>

#include "spraypath/error.hpp"
#include "synth_internal.hpp"

namespace spraypath {
namespace {

using detail::Vec2;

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

std::vector<std::string> partNames() {
  return {"door", "holes", "curved", "raised", "saddle", "lshape", "dome", "box", "tray", "drawer_front", "cylinder_up"};
}

namespace {

// Closed solids for the parts with walls, faces counter-clockwise seen from outside.
struct SolidBuilder {
  Mesh m;
  std::uint32_t vertex(double x, double y, double z) {
    m.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    return static_cast<std::uint32_t>(m.vertices.size() - 1);
  }
  void quad(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    m.faces.push_back({a, b, c});
    m.faces.push_back({a, c, d});
  }
  // The 4 corners of a rectangle at height z, counter-clockwise seen from above.
  std::array<std::uint32_t, 4> rect(double hu, double hv, double z) {
    return {vertex(-hu, -hv, z), vertex(hu, -hv, z), vertex(hu, hv, z), vertex(-hu, hv, z)};
  }
  // The band between two rectangles of corners counter-clockwise seen from above (`outward`: its
  // faces look away from the centre, else towards it), `lower` below `upper` or inside it.
  void band(const std::array<std::uint32_t, 4>& lower, const std::array<std::uint32_t, 4>& upper, bool outward) {
    for (int k = 0; k < 4; ++k) {
      const int n = (k + 1) % 4;
      if (outward)
        quad(lower[k], lower[n], upper[n], upper[k]);
      else
        quad(lower[n], lower[k], upper[k], upper[n]);
    }
  }
  void cap(const std::array<std::uint32_t, 4>& r, bool up) {
    if (up)
      quad(r[0], r[1], r[2], r[3]);
    else
      quad(r[3], r[2], r[1], r[0]);
  }
};

Mesh boxSolid(double hu, double hv, double h) {
  SolidBuilder b;
  const auto bottom = b.rect(hu, hv, 0), top = b.rect(hu, hv, h);
  b.band(bottom, top, true);
  b.cap(top, true), b.cap(bottom, false);
  return b.m;
}

// Outer rectangle 2hu × 2hv, walls `wall` thick and `h` high round a floor `floor` thick.
Mesh traySolid(double hu, double hv, double h, double wall, double floor) {
  SolidBuilder b;
  const auto ob = b.rect(hu, hv, 0), ot = b.rect(hu, hv, h);
  const auto it = b.rect(hu - wall, hv - wall, h), ib = b.rect(hu - wall, hv - wall, floor);
  b.band(ob, ot, true);          // outer walls
  for (int k = 0; k < 4; ++k) {  // the rim: a ring at the top, facing up
    const int n = (k + 1) % 4;
    b.quad(ot[k], ot[n], it[n], it[k]);
  }
  b.band(ib, it, false);  // inner walls, facing the cavity
  b.cap(ib, true);        // the cavity's floor
  b.cap(ob, false);
  return b.m;
}

// A panel `thick` thick on top of returns `thick` thick reaching the belt: hollow underneath.
Mesh drawerSolid(double hu, double hv, double h, double thick) {
  SolidBuilder b;
  const auto ob = b.rect(hu, hv, 0), ot = b.rect(hu, hv, h);
  const auto ib = b.rect(hu - thick, hv - thick, 0), ic = b.rect(hu - thick, hv - thick, h - thick);
  b.band(ob, ot, true);          // outer faces of the returns
  b.cap(ot, true);               // the panel's face
  for (int k = 0; k < 4; ++k) {  // the returns' ends on the belt, facing down
    const int n = (k + 1) % 4;
    b.quad(ob[n], ob[k], ib[k], ib[n]);
  }
  b.band(ib, ic, false);  // inner faces of the returns
  b.cap(ic, false);       // the panel's underside, facing down into the hollow
  return b.m;
}

Mesh cylinderSolid(double r, double h, int segments) {
  SolidBuilder b;
  std::vector<std::uint32_t> lo, hi;
  for (int k = 0; k < segments; ++k) {
    const double a = 2 * std::numbers::pi * k / segments;
    lo.push_back(b.vertex(r * std::cos(a), r * std::sin(a), 0));
    hi.push_back(b.vertex(r * std::cos(a), r * std::sin(a), h));
  }
  const std::uint32_t top = b.vertex(0, 0, h), bottom = b.vertex(0, 0, 0);
  for (int k = 0; k < segments; ++k) {
    const int n = (k + 1) % segments;
    b.quad(lo[k], lo[n], hi[n], hi[k]);
    b.m.faces.push_back({top, hi[k], hi[n]});
    b.m.faces.push_back({bottom, lo[n], lo[k]});
  }
  return b.m;
}

// A part with walls: its solid, the top view cast on it, the rims of its top.
PartModel wallPart(std::string name, const Mesh& solid, double top_mm, std::vector<Contour> rims) {
  PartModel p = meshPart(solid, std::move(name));
  p.height = [top_mm](double, double) { return top_mm; };
  p.rims = std::move(rims);
  return p;
}

}  // namespace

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
  if (name == "box") return wallPart("box", boxSolid(200, 150, 120), 120, {rectangle(-200, -150, 200, 150)});
  if (name == "tray")
    return wallPart("tray", traySolid(300, 200, 60, 15, 10), 60,
                    {rectangle(-300, -200, 300, 200), rectangle(-285, -185, 285, 185)});
  if (name == "drawer_front")
    return wallPart("drawer_front", drawerSolid(250, 150, 40, 20), 40, {rectangle(-250, -150, 250, 150)});
  if (name == "cylinder_up") return wallPart("cylinder_up", cylinderSolid(125, 200, 180), 200, {circle(Vec2(0, 0), 125)});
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
  Mesh solid;  // recentred as the top view is
  for (const auto& v : grid->v) solid.vertices.push_back(v.cast<float>());
  solid.faces = mesh.faces;
  p.solid = std::make_shared<const Mesh>(std::move(solid));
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

}  // namespace spraypath
