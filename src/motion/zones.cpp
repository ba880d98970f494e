#include "spraypath/zones.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"

namespace spraypath {

namespace {

using json = nlohmann::json;

const char* kindName(Zone::Kind k) { return k == Zone::Kind::keep_out ? "keep-out" : "paint-only"; }

// Distance from q to the segment ab.
double segmentDistance(const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (q - (a + t * ab)).norm();
}

// Even-odd rule.
bool insideOutline(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d &a = poly[i], &b = poly[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x()) in = !in;
  }
  return in;
}

Zone zoneFromJson(const json& j, Zone::Kind kind, const std::string& where) {
  auto bad = [&](const std::string& m) { throw Error(ErrorKind::usage, fmt::format("{}: {}", where, m)); };
  auto numbers = [&](const json& v, std::size_t n, const char* key) {
    if (!v.is_array() || v.size() != n || !std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); }))
      bad(fmt::format("'{}' must be an array of {} numbers", key, n));
    return v.get<std::vector<double>>();
  };
  Zone z;
  z.kind = kind;
  auto box = [&](const std::vector<double>& b) {
    if (!(b[0] < b[3] && b[1] < b[4] && b[2] < b[5])) bad("a box is [xmin, ymin, zmin, xmax, ymax, zmax] with each min < max");
    z.outline = {{b[0], b[1]}, {b[3], b[1]}, {b[3], b[4]}, {b[0], b[4]}};
    z.z_min_mm = b[2], z.z_max_mm = b[5];
  };
  if (j.is_array()) {
    box(numbers(j, 6, "box"));
    return z;
  }
  if (!j.is_object()) bad("a zone is [xmin, ymin, zmin, xmax, ymax, zmax] or an object with a box or a polygon");
  for (const auto& [key, v] : j.items()) {
    if (key == "name") {
      if (!v.is_string()) bad("'name' must be a string");
      z.name = v.get<std::string>();
    } else if (key == "box") {
      box(numbers(v, 6, "box"));
    } else if (key == "polygon") {
      if (!v.is_array() || v.size() < 3) bad("'polygon' must be an array of at least 3 [x, y] vertices");
      z.outline.clear();
      for (const json& p : v) {
        const auto xy = numbers(p, 2, "polygon vertex");
        z.outline.emplace_back(xy[0], xy[1]);
      }
    } else if (key == "z_mm") {
      const auto r = numbers(v, 2, "z_mm");
      z.z_min_mm = r[0], z.z_max_mm = r[1];
    } else if (key == "frame") {
      if (v == "base")
        z.frame = Zone::Frame::base;
      else if (v == "part")
        z.frame = Zone::Frame::part;
      else
        bad("'frame' must be \"base\" or \"part\"");
    } else if (key == "obstacle") {
      if (!v.is_boolean()) bad("'obstacle' must be true or false");
      z.obstacle = v.get<bool>();
    } else {
      bad(fmt::format("unknown key '{}' (name, box, polygon, z_mm, frame, obstacle)", key));
    }
  }
  if (j.contains("box") && (j.contains("polygon") || j.contains("z_mm"))) bad("give a box, or a polygon with its z_mm, not both");
  if (z.outline.empty()) bad("a zone needs a box or a polygon");
  return z;
}

}  // namespace

double Zone::lateralDistance(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d q = p.head<2>();
  double edge = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0, j = outline.size() - 1; i < outline.size(); j = i++)
    edge = std::min(edge, segmentDistance(q, outline[j], outline[i]));
  return insideOutline(outline, q) ? -edge : edge;
}

void Zone::validate() const {
  const std::string who = name.empty() ? std::string(kindName(kind)) : fmt::format("{} '{}'", kindName(kind), name);
  auto bad = [&](const std::string& m) { throw Error(ErrorKind::usage, fmt::format("{}: {}", who, m)); };
  if (outline.size() < 3) bad("an outline needs at least 3 vertices");
  for (const auto& v : outline)
    if (!v.allFinite()) bad("its outline's vertices must be finite");
  if (!(z_min_mm < z_max_mm) || std::isnan(z_min_mm) || std::isnan(z_max_mm)) bad("its bottom must lie below its top");
  if (obstacle && (kind != Kind::keep_out || frame != Frame::base || !std::isfinite(z_max_mm)))
    bad("an obstacle is a keep-out in the base frame with a finite top (z_mm or a box)");
}

void ZoneOptions::validate() const {
  for (const Zone& z : zones) z.validate();
  if (!(mask_radius_mm > 0) || !std::isfinite(mask_radius_mm))
    throw Error(ErrorKind::usage, fmt::format("keep_out_mask_radius_mm must be > 0 mm, got {}", mask_radius_mm));
  if (std::isnan(margin_mm) || std::isinf(margin_mm))
    throw Error(ErrorKind::usage, "zone_margin_mm must be a number (< 0: automatic)");
}

std::vector<Zone> zonesFromJson(std::string_view text, Zone::Kind kind, std::string_view what) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::usage, fmt::format("{}: not valid JSON: {}", what, e.what()));
  }
  std::vector<Zone> out;
  if (j.is_null()) return out;
  // One zone (a box of numbers, or an object), or a list of them.
  const bool one = j.is_object() || (j.is_array() && !j.empty() && j.front().is_number());
  if (!one && !j.is_array()) throw Error(ErrorKind::usage, fmt::format("{}: expected a zone or a list of zones", what));
  const json list = one ? json::array({j}) : j;
  for (std::size_t k = 0; k < list.size(); ++k) {
    out.push_back(zoneFromJson(list[k], kind, one ? std::string(what) : fmt::format("{}[{}]", what, k)));
    out.back().validate();
  }
  return out;
}

std::string zonesToJson(const std::vector<Zone>& zones, Zone::Kind kind) {
  json out = json::array();
  for (const Zone& z : zones) {
    if (z.kind != kind) continue;
    json o;
    if (!z.name.empty()) o["name"] = z.name;
    json poly = json::array();
    for (const auto& v : z.outline) poly.push_back({v.x(), v.y()});
    o["polygon"] = poly;
    auto height = [](double v) { return std::isfinite(v) ? json(v) : json(v < 0 ? -1e9 : 1e9); };
    o["z_mm"] = {height(z.z_min_mm), height(z.z_max_mm)};
    o["frame"] = z.frame == Zone::Frame::base ? "base" : "part";
    if (z.obstacle) o["obstacle"] = true;
    out.push_back(o);
  }
  return out.empty() ? "null" : out.dump();
}

ZoneMap::ZoneMap(const ZoneOptions& options, double margin_mm) : o_(options), margin_(margin_mm) {
  if (!o_.mask.empty()) mask_.emplace(o_.mask);
}

std::optional<std::size_t> ZoneMap::find(const Eigen::Vector3d& p, const PartFrame* part, double margin) const {
  std::optional<std::size_t> first_paint_only;
  bool in_paint_only = false;
  for (std::size_t k = 0; k < o_.zones.size(); ++k) {
    const Zone& z = o_.zones[k];
    if (z.frame == Zone::Frame::part && !part) continue;
    const Eigen::Vector3d q = z.frame == Zone::Frame::part ? part->toAligned(p) : p;
    if (z.kind == Zone::Kind::keep_out) {
      if (z.spans(q) && z.lateralDistance(q) <= margin) return k;
    } else {
      if (!first_paint_only) first_paint_only = k;
      in_paint_only = in_paint_only || (z.spans(q) && z.lateralDistance(q) <= -margin);
    }
  }
  if (mask_) {
    std::uint32_t idx = 0;
    float d2 = 0;
    const double reach = o_.mask_radius_mm + margin;
    if (mask_->knn(p.cast<float>(), 1, &idx, &d2) == 1 && d2 <= reach * reach) return o_.zones.size();
  }
  if (first_paint_only && !in_paint_only) return first_paint_only;
  return std::nullopt;
}

std::optional<std::size_t> ZoneMap::blocking(const Eigen::Vector3d& p, const PartFrame* part) const {
  return find(p, part, margin_);
}

bool ZoneMap::keptOut(const Eigen::Vector3d& p, const PartFrame* part) const { return find(p, part, 0).has_value(); }

std::string ZoneMap::name(std::size_t k) const {
  if (k >= o_.zones.size()) return fmt::format("the keep-out mask ({})", o_.mask_file.empty() ? "its points" : o_.mask_file);
  const Zone& z = o_.zones[k];
  return z.name.empty() ? fmt::format("{} {}", kindName(z.kind), k + 1) : fmt::format("{} '{}'", kindName(z.kind), z.name);
}

std::vector<std::uint8_t> keptOutMask(const std::vector<Eigen::Vector3f>& points, const ZoneMap& map,
                                      const std::vector<const PartFrame*>& frames) {
  std::vector<std::uint8_t> out(points.size(), 0);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(points.size()); ++i) {
    const auto k = static_cast<std::size_t>(i);
    out[k] = map.keptOut(points[k].cast<double>(), frames.empty() ? nullptr : frames[k]) ? 1 : 0;
  }
  return out;
}

ZoneResult keepOutOfZones(ToolPath& path, const ZoneMap& map, const std::vector<const PartFrame*>& part_frames) {
  ZoneResult r;
  struct Tally {
    std::size_t waypoints = 0, passes = 0;
    double length_mm = 0;
  };
  std::map<std::size_t, Tally> by_zone;
  std::vector<Pass> kept;
  for (Pass& pass : path.passes) {
    auto& w = pass.waypoints;
    const PartFrame* frame = pass.part >= 1 && pass.part <= part_frames.size() ? part_frames[pass.part - 1] : nullptr;
    std::vector<std::optional<std::size_t>> blocked(w.size());
    for (std::size_t i = 0; i < w.size(); ++i) blocked[i] = map.blocking(w[i].surface_point, frame);
    std::map<std::size_t, bool> touched;
    for (std::size_t i = 0; i + 1 < w.size(); ++i) {
      const auto& by = blocked[i] ? blocked[i] : blocked[i + 1];
      if (!w[i].spray || !by) continue;
      w[i].spray = false;
      ++r.waypoints_off;
      Tally& t = by_zone[*by];
      ++t.waypoints;
      t.length_mm += (w[i + 1].surface_point - w[i].surface_point).norm();
      touched[*by] = true;
    }
    for (const auto& [zone, _] : touched) ++by_zone[zone].passes;
    const bool sprays = std::any_of(w.begin(), w.end() - (w.empty() ? 0 : 1), [](const Waypoint& x) { return x.spray; });
    if (sprays || w.size() < 2)
      kept.push_back(std::move(pass));
    else
      ++r.passes_dropped;
  }
  path.passes = std::move(kept);
  for (const auto& [zone, t] : by_zone)
    r.diagnostics.push_back(
        {DiagnosticCode::zone_gun_off,
         fmt::format("{}: the gun is off over {:.0f} mm of {} pass(es), within {:.1f} mm of it{}", map.name(zone), t.length_mm,
                     t.passes, map.margin(),
                     r.passes_dropped > 0 ? fmt::format("; {} pass(es) left with nothing to spray taken out", r.passes_dropped)
                                          : std::string()),
         {{"zone", static_cast<double>(zone + 1)},
          {"length_mm", t.length_mm},
          {"passes", static_cast<double>(t.passes)},
          {"margin_mm", map.margin()},
          {"passes_dropped", static_cast<double>(r.passes_dropped)}}});
  return r;
}

std::vector<Eigen::Vector3f> zoneObstaclePoints(const ZoneOptions& options, double cell_mm) {
  std::vector<Eigen::Vector3f> out;
  const double step = std::max(cell_mm, 0.5);
  for (const Zone& z : options.zones) {
    if (!z.obstacle) continue;
    Eigen::Vector2d lo = z.outline.front(), hi = lo;
    for (const auto& v : z.outline) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    for (double x = lo.x(); x <= hi.x() + 1e-9; x += step)
      for (double y = lo.y(); y <= hi.y() + 1e-9; y += step)
        if (z.lateralDistance({x, y, z.z_max_mm}) <= 1e-9)
          out.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z.z_max_mm));
    for (const auto& v : z.outline)  // its corners, however coarse the cells
      out.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(z.z_max_mm));
  }
  return out;
}

}  // namespace spraypath
