// Cubic B-spline fitting and arc-length resampling.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "spraypath/error.hpp"
#include "spraypath/spline.hpp"

namespace sp = spraypath;

TEST(Spline, NoisyLineResampledUniformlyOnTheLine) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0, 0.1);
  std::vector<Eigen::Vector3d> pts;
  for (double x = 0; x <= 500; x += 0.7) pts.emplace_back(x, g(rng), 20 + g(rng));
  const auto c = sp::fitAndResample(pts, {.knot_spacing_mm = 25, .step_mm = 5});
  ASSERT_EQ(c.points.size(), 101u);
  double mean_abs = 0;
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    EXPECT_NEAR(c.points[i].y(), 0, 0.2);  // 2 σ, the ends included
    EXPECT_NEAR(c.points[i].z(), 20, 0.2);
    mean_abs += std::abs(c.points[i].y()) / static_cast<double>(c.points.size());
    if (i) {
      EXPECT_NEAR((c.points[i] - c.points[i - 1]).norm(), c.length_mm / 100, 1e-3);
    }
  }
  EXPECT_NEAR(c.points.front().x(), 0, 0.2);
  EXPECT_NEAR(c.points.back().x(), 500, 0.2);
  EXPECT_NEAR(c.tangents[50].x(), 1, 1e-3);
  EXPECT_LT(mean_abs, 0.05);  // smoothing averages the noise out
}

TEST(Spline, ArcStaysOnTheCircle) {
  std::vector<Eigen::Vector3d> pts;
  const double R = 300;
  double last = 0;
  for (double a = 0; a <= std::numbers::pi / 2; a += 0.002) pts.emplace_back(R * std::cos(a), 0, R * std::sin(a)), last = a;
  const auto c = sp::fitAndResample(pts);
  for (const auto& p : c.points) EXPECT_NEAR(p.norm(), R, 0.01);
  EXPECT_NEAR(c.length_mm, R * last, 0.05);
}

TEST(Spline, DuplicatesNearDuplicatesAndTinyInputsAreSafe) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 50; ++i) {
    pts.emplace_back(i, 0, 0);
    pts.emplace_back(i, 0, 0);         // exact duplicate
    pts.emplace_back(i + 1e-9, 0, 0);  // near-duplicate
  }
  const auto c = sp::fitAndResample(pts);
  ASSERT_FALSE(c.points.empty());
  for (const auto& p : c.points) ASSERT_TRUE(p.allFinite());
  // Three distinct points: the polyline itself.
  const auto few = sp::fitAndResample({{0, 0, 0}, {10, 0, 0}, {10, 0, 0}, {20, 0, 0}});
  EXPECT_EQ(few.control_points, 0u);
  EXPECT_NEAR(few.length_mm, 20, 1e-9);
  // All points equal, or a single point: empty, never NaN.
  EXPECT_TRUE(sp::fitAndResample({{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}).points.empty());
  EXPECT_TRUE(sp::fitAndResample({{1, 1, 1}}).points.empty());
  EXPECT_THROW((void)sp::fitAndResample(pts, {.knot_spacing_mm = 0}), sp::Error);
}

TEST(Spline, ClosedLoopOnACircleWithoutASeam) {
  std::vector<Eigen::Vector3d> pts;
  const double R = 100;
  for (int i = 0; i < 400; ++i) {
    const double a = 2 * std::numbers::pi * i / 400;
    pts.emplace_back(R * std::cos(a), R * std::sin(a), 5);
  }
  const auto c = sp::fitAndResampleClosed(pts);
  EXPECT_NEAR(c.length_mm, 2 * std::numbers::pi * R, 0.5);
  const double step = c.length_mm / static_cast<double>(c.points.size());
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    EXPECT_NEAR(std::hypot(c.points[i].x(), c.points[i].y()), R, 0.05);
    EXPECT_NEAR((c.points[(i + 1) % c.points.size()] - c.points[i]).norm(), step, 0.01);  // the seam too
  }
  EXPECT_TRUE(sp::fitAndResampleClosed({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}).points.empty());
}
