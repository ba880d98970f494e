// Contour ordering on bands of points with known curves.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <algorithm>
#include <random>

#include "spraypath/contour.hpp"

namespace sp = spraypath;

namespace {
// A noisy band 2-3 points wide along a circle arc of radius R from 0 to `span` radians.
std::vector<Eigen::Vector3f> band(double R, double span, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 0.2);
  std::vector<Eigen::Vector3f> p;
  for (double a = 0; a < span; a += 1.0 / R)
    for (int w = 0; w < 3; ++w) {
      const double r = R - w + g(rng);
      p.emplace_back(r * std::cos(a), r * std::sin(a), 0);
    }
  std::shuffle(p.begin(), p.end(), rng);  // unordered, as clustering delivers them
  return p;
}
}  // namespace

TEST(Contour, ClosedLoopFromAWideNoisyBand) {
  const auto c = sp::orderContour(band(100, 2 * std::numbers::pi, 1), 1.0);
  EXPECT_TRUE(c.closed);
  EXPECT_NEAR(c.length_mm, 2 * std::numbers::pi * 99, 0.1 * 2 * std::numbers::pi * 99);
  for (std::size_t i = 1; i < c.points.size(); ++i) EXPECT_LT((c.points[i] - c.points[i - 1]).norm(), 8.0) << "no jumps";
}

TEST(Contour, OpenArcStaysOpenAndOrdered) {
  const auto c = sp::orderContour(band(100, std::numbers::pi, 2), 1.0);
  EXPECT_FALSE(c.closed);
  // Angles along the path are monotonic: no zig-zag.
  const double a0 = std::atan2(c.points.front().y(), c.points.front().x());
  int sign = 0, flips = 0;
  double prev = a0;
  for (const auto& p : c.points) {
    const double a = std::atan2(p.y(), p.x());
    const int s = a > prev + 1e-9 ? 1 : a < prev - 1e-9 ? -1 : 0;
    if (s && sign && s != sign) ++flips;
    if (s) sign = s;
    prev = a;
  }
  EXPECT_LE(flips, 2);
  EXPECT_NEAR(c.length_mm, std::numbers::pi * 99, 0.1 * std::numbers::pi * 99);
}

TEST(Contour, PapersGrowthVisitsEveryPoint) {
  const auto pts = band(50, 2 * std::numbers::pi, 3);
  const auto c = sp::orderByGrowth(pts);
  EXPECT_EQ(c.points.size(), pts.size());
}
