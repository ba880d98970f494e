// A part's planning units: the part as one, or split into spray regions (regions.hpp), the top
// planned as ever and each wall from its own side.
#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <numbers>

#include "plan_steps.hpp"

namespace spraypath::detail {

namespace {

// The part's up: the belt's normal (the background plane, turned to the side the part's normal
// faces), else +z for a scan in the base frame lying on the belt, else the part's PCA normal
// (towards its sensor, when it has one).
Eigen::Vector3d partUp(const PlanContext& c, const PointCloud& part) {
  const FrameResult pca = alignCloud(part);
  Eigen::Vector3d e3 = pca.frame.axes.col(2);
  if (c.pre.background_plane) {
    const Eigen::Vector3d n = c.pre.background_plane->normal.normalized();
    return n.dot(e3) < 0 ? Eigen::Vector3d(-n) : n;
  }
  float lowest = std::numeric_limits<float>::max();
  for (const auto& p : part.points) lowest = std::min(lowest, p.z());
  if (!pca.frame.facing_sensor && lowest >= -1.0f) return Eigen::Vector3d::UnitZ();
  return e3;
}

// A scan with side views: its "sensor" field names more than one sensor.
bool seenFromSeveralSides(const PointCloud& part) {
  const std::vector<float>* sensor = sensorOf(part);
  if (!sensor || sensor->empty()) return false;
  const float first = sensor->front();
  return std::any_of(sensor->begin(), sensor->end(), [&](float s) { return s != first; });
}

// Share of the part's surface over which a leftover (small walls, surface facing down) is worth a
// warning: below it, it is the rim's mixed pixels and noise of a part seen from above.
constexpr double kWorthSaying = 0.01;

void sayWhatIsLeft(const RegionResult& rr, const RegionOptions& ro, double total_area, Diagnostics& out) {
  if (rr.small_wall_area_mm2 > kWorthSaying * total_area)
    out.push_back({DiagnosticCode::walls_not_planned,
                   fmt::format("{:.0f} mm² of wall in {} region(s) under {:.0f} mm² each ({} points) is not planned from "
                               "its side: too small to place a band of passes on (region_min_area_mm2)",
                               rr.small_wall_area_mm2, rr.small_wall_regions, ro.min_area_mm2, rr.small_wall_points),
                   {{"area_mm2", rr.small_wall_area_mm2},
                    {"points", static_cast<double>(rr.small_wall_points)},
                    {"regions", static_cast<double>(rr.small_wall_regions)},
                    {"min_area_mm2", ro.min_area_mm2}}});
  if (rr.unreachable_area_mm2 > kWorthSaying * total_area)
    out.push_back({DiagnosticCode::surface_unreachable,
                   fmt::format("{:.0f} mm² of the surface ({} points) faces down (an underside, or the bottom of a closed "
                               "mesh): no gun above the belt sprays it, it is left out",
                               rr.unreachable_area_mm2, rr.unreachable_points),
                   {{"area_mm2", rr.unreachable_area_mm2}, {"points", static_cast<double>(rr.unreachable_points)}}});
}

}  // namespace

void splitIntoUnits(const PlanContext& c, const PointCloud& part, const KdTree& tree, PartUnits& u, PartLog& log) {
  const PlanOptions& o = c.options;
  if (o.regions == RegionMode::top || (o.regions == RegionMode::automatic && !seenFromSeveralSides(part))) {
    u.units.push_back({.cloud = &part, .tree = &tree, .options = &o});
    return;
  }
  StageTimer timer(log.stages, StageId::spray_regions);
  const Eigen::Vector3d up = partUp(c, part);
  const RegionResult rr = sprayRegions(part, tree, up, c.result.point_spacing_mm, o.region);
  double total = rr.small_wall_area_mm2 + rr.unreachable_area_mm2;
  std::size_t walls = 0;
  for (const SprayRegion& r : rr.regions) total += r.area_mm2, walls += r.kind == SprayRegion::Kind::wall ? 1 : 0;
  sayWhatIsLeft(rr, o.region, total, log.diagnostics);
  if (walls == 0) {
    u.units.push_back({.cloud = &part, .tree = &tree, .options = &o});
    timer.done(part.size(), 1, fmt::format("no wall of {:.0f} mm² or more: the part from one side", o.region.min_area_mm2));
    return;
  }
  u.split = true, u.up = up;
  // The top: every point of the part no wall region takes (small walls, the rim's mixed pixels).
  std::vector<std::uint8_t> in_wall(part.size(), 0);
  for (const SprayRegion& r : rr.regions)
    if (r.kind == SprayRegion::Kind::wall)
      for (auto i : r.points) in_wall[i] = 1;
  std::vector<std::uint32_t> top;
  for (std::uint32_t i = 0; i < part.size(); ++i)
    if (!in_wall[i]) top.push_back(i);
  std::size_t region = 0;
  for (const SprayRegion& r : rr.regions) {
    const bool is_top = r.kind == SprayRegion::Kind::top;
    if (is_top && top.size() < 3) continue;
    PointCloud& cloud = u.clouds.emplace_back(select(part, is_top ? top : r.points));
    PlanOptions& po = u.options.emplace_back(o);
    po.frame.facing = r.direction;
    const KdTree* t = nullptr;
    if (is_top) {
      t = &u.trees.emplace_back(cloud.points, tree, top);  // most of the part: its index viewed
      po.edges.mode = EdgeMode::off;  // the walls' bands paint its rim from the side (and count its film there)
    } else {
      t = &u.trees.emplace_back(cloud.points);
      po.frame.along = up.cross(r.direction);                         // passes along the wall, bands over its height
      po.edges.mode = EdgeMode::off;                                  // the top's edge passes paint its rim
      po.slice.span_ends = true;                                      // no other pass paints its foot: a band at each end
      if (o.margin_mm < 0) po.margin_mm = o.spray.alongRadius() / 2;  // half the fan past its ends
      po.auto_interval = false, po.optimise = FilmOptimisation::off;  // no placement search; speeds below
      po.target_thickness_um = 0;
      ++region;
    }
    u.units.push_back({.cloud = &cloud,
                       .tree = t,
                       .options = &po,
                       .spacing_mm = is_top ? 0.0 : cloudSpacing(cloud, *t),  // a wall seen at a slant is sparser
                       .region = is_top ? 0 : region,
                       .direction = r.direction,
                       .area_mm2 = r.area_mm2,
                       .unreachable_area_mm2 = is_top ? rr.unreachable_area_mm2 : 0.0});
  }
  timer.done(part.size(), u.units.size(),
             fmt::format("the top ({:.0f} mm²) and {} wall region(s) of {:.0f} mm² or more, each from its side",
                         rr.regions.front().kind == SprayRegion::Kind::top ? rr.regions.front().area_mm2 : 0.0, walls,
                         o.region.min_area_mm2));
}

std::optional<double> beltHeight(const PlanContext& c, const Eigen::Vector3d& up) {
  const Belt belt = findBelt(c.obstacleCloud(), c.pre.background_plane, up, false);
  if (!belt.plane || belt.plane->normal.dot(up.normalized()) < 0.99) return std::nullopt;
  return belt.plane->offset;
}

}  // namespace spraypath::detail
