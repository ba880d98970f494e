// The film a tool path lays on its scan (simulate.hpp).
#include "spraypath/simulate.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "plan_steps.hpp"
#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/zones.hpp"

namespace spraypath {

namespace {

// The plan's keep-out and paint-only zones over the film's cloud: a point in a part-frame zone is
// taken in the frame of the part whose centroid is nearest.
std::vector<std::uint8_t> keptOutByTheZones(const PointCloud& cloud, const ToolPathDocument& doc, const PlanOptions& o) {
  std::vector<const PartFrame*> frames;
  for (const auto& f : doc.part_frames)
    if (f) frames.push_back(&*f);
  std::vector<const PartFrame*> per_point;
  if (!frames.empty())
    for (const auto& p : cloud.points) {
      const auto nearest = std::min_element(frames.begin(), frames.end(), [&](const auto* a, const auto* b) {
        return (a->centroid - p.cast<double>()).squaredNorm() < (b->centroid - p.cast<double>()).squaredNorm();
      });
      per_point.push_back(*nearest);
    }
  const double margin = 0;  // the surface is left out inside the zones themselves
  return keptOutMask(cloud.points, ZoneMap(o.zones, margin), per_point);
}

}  // namespace

void SimulateOptions::validate() const {
  if (gun_speed_mm_s && !(*gun_speed_mm_s > 0 && std::isfinite(*gun_speed_mm_s)))
    throw Error(ErrorKind::usage, fmt::format("the gun speed must be > 0 mm/s, got {}", *gun_speed_mm_s));
}

CoatingOptions planCoatingOptions(const PlanOptions& options) {
  return detail::coatingOptionsFor(options, options.gun_speed_mm_s);
}

SimulatedFilm simulateToolPath(const ReadResult& scan, const ToolPathDocument& doc, const PlanOptions& o,
                               const CoatingOptions& coating, const SimulateOptions& s) {
  s.validate();
  CoatingOptions c = coating;
  ToolPath path = doc.path;
  if (s.gun_speed_mm_s) {  // the given speed everywhere
    c.gun_speed_mm_s = *s.gun_speed_mm_s;
    for (auto& p : path.passes)
      for (auto& w : p.waypoints) w.speed_mm_s = 0;
  }
  c.validate();
  SimulatedFilm f;
  f.cloud = surfaceToPlan(scan, o.mesh, &f.stages);  // a mesh sampled as the plan sampled it
  double spacing = 0;
  if (s.as_planned) {
    const Stopwatch t0;
    const std::size_t before = f.cloud.size();
    FilmCloud fc = filmCloud(f.cloud, o);
    f.cloud = std::move(fc.cloud), spacing = fc.spacing_mm;
    f.stages.push_back({StageId::film_cloud, t0.ms(), before, f.cloud.size(),
                        fmt::format("the scan as the tool path's plan saw it (spacing {:.3f} mm)", spacing)});
  }
  std::vector<std::uint8_t> kept_out;  // the plan's zones left out of the figures, as the plan left them out
  if (o.zones.any()) kept_out = keptOutByTheZones(f.cloud, doc, o);
  if (spacing > 0) {
    const KdTree tree(f.cloud.points);
    f.coating = simulateCoating(f.cloud, tree, spacing, path, o.spray, c, std::move(kept_out));
  } else {
    f.coating = simulateCoating(f.cloud, path, o.spray, c, std::move(kept_out));
  }
  f.stages.insert(f.stages.end(), f.coating.stages.begin(), f.coating.stages.end());
  return f;
}

}  // namespace spraypath
