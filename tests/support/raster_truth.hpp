#pragma once
// Known geometry for the coating and spacing tests: flat grids of points and straight gun passes
// built by hand (not by the planner), so the film they give has a closed form.
#include <Eigen/Geometry>
#include <cmath>

#include "spraypath/path.hpp"
#include "spraypath/point_cloud.hpp"

namespace raster_truth {

/// Points on the plane z = 0 over [x0, x1] × [y0, y1] every `step` mm, normals up.
inline spraypath::PointCloud planeGrid(double x0, double x1, double y0, double y1, double step, bool with_normals = true) {
  spraypath::PointCloud c;
  for (double y = y0; y <= y1 + 1e-9; y += step)
    for (double x = x0; x <= x1 + 1e-9; x += step) {
      c.points.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.f);
      if (with_normals) c.normals.emplace_back(0.f, 0.f, 1.f);
    }
  return c;
}

/// A straight pass at height `standoff` above z = 0 along +x from x0 to x1 at y, gun pointing down
/// (tool z = −Z, x = travel, y = z × x), waypoints every 5 mm, gun on throughout.
inline spraypath::Pass straightPass(double x0, double x1, double y, double standoff, double speed = 0) {
  spraypath::Pass p;
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d::UnitX();
  r.col(2) = -Eigen::Vector3d::UnitZ();
  r.col(1) = r.col(2).cross(r.col(0));
  const Eigen::Quaterniond q(r);
  const int n = static_cast<int>(std::round(std::abs(x1 - x0) / 5));
  for (int i = 0; i <= n; ++i) {
    spraypath::Waypoint w;
    const double x = x0 + (x1 - x0) * i / n;
    w.surface_point = Eigen::Vector3d(x, y, 0);
    w.position = Eigen::Vector3d(x, y, standoff);
    w.normal = Eigen::Vector3d::UnitZ();
    w.orientation = q;
    w.speed_mm_s = speed;
    w.spray = i < n;
    p.waypoints.push_back(w);
  }
  return p;
}

}  // namespace raster_truth
