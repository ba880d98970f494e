// Gun poses (III.E): standoff, tool frame, margins, spray flags, axis smoothing, continuity.
#include <gtest/gtest.h>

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
