// Gun poses (III.E): standoff, tool frame, margins, spray flags, axis smoothing, continuity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/path.hpp"

namespace sp = spraypath;

namespace {
sp::SurfaceCurve line(double x0, double x1, const Eigen::Vector3d& n = Eigen::Vector3d::UnitZ()) {
  sp::SurfaceCurve c;
  for (double x = x0; x <= x1 + 1e-9; x += 5) c.points.emplace_back(x, 0, 0), c.normals.push_back(n);
  return c;
}
double deg(double r) { return r * 180 / std::numbers::pi; }
}  // namespace

TEST(Path, StandoffToolFrameAndMargins) {
  sp::PoseOptions o;
  o.standoff_mm = 110;
  o.margin_mm = 50;
  const sp::Pass p = sp::gunPass({line(0, 100)}, sp::PassKind::surface, o);
  ASSERT_EQ(p.waypoints.size(), 21u + 2u);
  const auto& first = p.waypoints.front();
  EXPECT_FALSE(first.on_part);
  EXPECT_TRUE(first.spray);
  EXPECT_NEAR(first.surface_point.x(), -50, 1e-9);
  EXPECT_FALSE(p.waypoints.back().on_part);
  EXPECT_FALSE(p.waypoints.back().spray);  // the move after the pass is gun-off
  EXPECT_NEAR(p.waypoints.back().surface_point.x(), 150, 1e-9);
  for (const auto& w : p.waypoints) {
    EXPECT_NEAR((w.position - w.surface_point).norm(), 110, 1e-9);
    EXPECT_NEAR(w.position.z(), 110, 1e-9);  // on the outward side
    EXPECT_LT((w.sprayDirection() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-9);
    EXPECT_LT((w.orientation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX()).norm(), 1e-9);   // x = travel
    EXPECT_LT((w.orientation * Eigen::Vector3d::UnitY() - Eigen::Vector3d(0, -1, 0)).norm(), 1e-9);  // y = z × x
  }
}

TEST(Path, GunIsOffAcrossGapsAndMarginsStayOutOfTheGapMiddle) {
  sp::PoseOptions o;
  o.margin_mm = 125;
  const sp::Pass p = sp::gunPass({line(0, 100), line(200, 300)}, sp::PassKind::surface, o);
  // Gap of 100 mm: margins shrink to 40 mm on each side, the gun is off between them.
  std::size_t off = 0;
  for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i) {
    const auto& a = p.waypoints[i];
    const auto& b = p.waypoints[i + 1];
    if (!a.spray) {
      ++off;
      EXPECT_NEAR(a.surface_point.x(), 140, 1e-9);
      EXPECT_NEAR(b.surface_point.x(), 160, 1e-9);
    } else {
      EXPECT_FALSE(a.surface_point.x() > 140 + 1e-9 && b.surface_point.x() < 160 - 1e-9);
    }
  }
  EXPECT_EQ(off, 1u);
}

TEST(Path, AxisSmoothingIsGentlerThanTheLocalNormalsOnACrease) {
  // A roof crease: normals tilt ±20° about y on either side of x = 100.
  sp::SurfaceCurve c;
  const double a = 20 * std::numbers::pi / 180;
  for (double x = 0; x <= 200; x += 5) {
    c.points.emplace_back(x, 0, 0);
    c.normals.emplace_back(x < 100 ? -std::sin(a) : std::sin(a), 0, std::cos(a));
  }
  sp::PoseOptions sharp;
  sharp.normal_smoothing_mm = 0;
  sharp.margin_mm = 0;
  sp::PoseOptions smooth = sharp;
  smooth.normal_smoothing_mm = 15;
  auto worstTurn = [](const sp::Pass& p) {
    double w = 0;
    for (std::size_t i = 1; i < p.waypoints.size(); ++i)
      w = std::max(w, deg(p.waypoints[i - 1].orientation.angularDistance(p.waypoints[i].orientation)));
    return w;
  };
  const double t_sharp = worstTurn(sp::gunPass({c}, sp::PassKind::surface, sharp));
  const double t_smooth = worstTurn(sp::gunPass({c}, sp::PassKind::surface, smooth));
  EXPECT_NEAR(t_sharp, 40, 1e-6);
  EXPECT_LT(t_smooth, 10);
  // The waypoint normal stays the measured one.
  const auto p = sp::gunPass({c}, sp::PassKind::surface, smooth);
  EXPECT_NEAR(p.waypoints.front().normal.x(), -std::sin(a), 1e-12);
}

// A trough (a concave cylinder of radius R, its axis along y at height R) sprayed across: the
// normals point at the axis, so the gun, 110 mm along them, moves on a circle of radius R − 110
// while the axis turns 1 rad per R mm of surface: 57.3° per (R − 110) mm of gun travel.
sp::SurfaceCurve trough(double radius, double half_deg) {
  sp::SurfaceCurve c;
  for (double a = -half_deg; a <= half_deg + 1e-9; a += 1) {
    const double r = a * std::numbers::pi / 180;
    c.points.emplace_back(radius * std::sin(r), 0, radius - radius * std::cos(r));
    c.normals.emplace_back(-std::sin(r), 0, std::cos(r));
  }
  return c;
}

TEST(Path, TheSprayAxisTurnsNoFasterThanTheBoundInAConcaveBend) {
  sp::PoseOptions o;
  o.normal_smoothing_mm = 0;  // the trough's own normals
  o.margin_mm = 0;
  auto unbounded = o;
  unbounded.max_axis_turn_deg_per_mm = 0;
  // R = 150: 57.3° per 40 mm, 1.43°/mm; 1°/mm is reached within the 15° the smoothing may turn.
  const sp::Pass free = sp::gunPass({trough(150, 40)}, sp::PassKind::surface, unbounded);
  EXPECT_NEAR(sp::fastestAxisTurn(free), 180 / std::numbers::pi / 40, 0.01);
  const sp::Pass bounded = sp::gunPass({trough(150, 40)}, sp::PassKind::surface, o);
  EXPECT_LE(sp::fastestAxisTurn(bounded), 1.0 + 1e-9);
  // Leaning, not zigzagging: the spray still turns one way all along (about y, from −x to +x).
  for (std::size_t i = 1; i < bounded.waypoints.size(); ++i)
    EXPECT_GT(bounded.waypoints[i].sprayDirection().x(), bounded.waypoints[i - 1].sprayDirection().x() - 1e-12) << i;
  for (std::size_t i = 0; i < bounded.waypoints.size(); ++i) {
    const sp::Waypoint& w = bounded.waypoints[i];
    EXPECT_LE(deg(std::acos(std::clamp(-w.sprayDirection().dot(w.normal), -1.0, 1.0))), 15 + 1e-6) << i;
    EXPECT_NEAR((w.position - w.surface_point).norm(), 110, 1e-9);                      // still at the standoff
    EXPECT_NEAR((w.surface_point - free.waypoints[i].surface_point).norm(), 0, 1e-12);  // aimed at the same spots
  }
  // R = 111 over 160°: the gun stays within 1 mm of the trough's axis while its own axis turns
  // 160° (57°/mm). Within 5° of each normal it still turns 150° while the gun, at most
  // 110 sin 5° = 9.6 mm off that point, travels about 2 × 9.6 × 2.8 mm: not enough for 1°/mm.
  // Slower than it was, every axis at most 5° from its normal.
  const double before = sp::fastestAxisTurn(sp::gunPass({trough(111, 80)}, sp::PassKind::surface, unbounded));
  std::vector<Eigen::Vector3d> axis = trough(111, 80).normals;
  const sp::AxisTurn t = sp::limitAxisTurn(trough(111, 80).points, axis, 110, 1, 5);
  EXPECT_NEAR(t.before_deg_per_mm, before, 1e-9);
  EXPECT_GT(t.after_deg_per_mm, 1) << t.before_deg_per_mm << " " << t.max_change_deg << " " << t.changed;
  EXPECT_LT(t.after_deg_per_mm, 0.5 * t.before_deg_per_mm);
  EXPECT_LE(t.max_change_deg, 5 + 1e-9);
  for (std::size_t i = 1; i < axis.size(); ++i) EXPECT_LT(axis[i].x(), axis[i - 1].x() + 1e-12) << i;  // one way
  // A gentle bend (R = 400: 0.2°/mm) is left as it is.
  std::vector<Eigen::Vector3d> gentle = trough(400, 10).normals;
  const sp::AxisTurn g = sp::limitAxisTurn(trough(400, 10).points, gentle, 110, 1, 15);
  EXPECT_EQ(g.changed, 0u);
  EXPECT_EQ(gentle, trough(400, 10).normals);
}

TEST(Path, QuaternionSignsAreContinuous) {
  sp::ToolPath tp;
  tp.passes.push_back(sp::gunPass({line(0, 50)}, sp::PassKind::surface, {}));
  tp.passes.push_back(sp::gunPass({line(0, 50)}, sp::PassKind::surface, {}));
  tp.passes[1].waypoints[0].orientation.coeffs() *= -1;
  sp::makeQuaternionsContinuous(tp);
  const Eigen::Quaterniond* prev = nullptr;
  for (const auto& p : tp.passes)
    for (const auto& w : p.waypoints) {
      if (prev) {
        EXPECT_GT(prev->coeffs().dot(w.orientation.coeffs()), 0);
      }
      prev = &w.orientation;
    }
}

TEST(Path, BadOptions) {
  sp::PoseOptions o;
  o.standoff_mm = 0;
  EXPECT_THROW((void)sp::gunPass({line(0, 10)}, sp::PassKind::surface, o), sp::Error);
}
