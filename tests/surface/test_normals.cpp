// Normals from the original cloud (III.E) against planes and spheres.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "spraypath/error.hpp"
#include "spraypath/normals.hpp"

namespace sp = spraypath;

TEST(Normals, NoisyTiltedPlane) {
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0, 0.1);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<Eigen::Vector3f> pts;
  for (double a = -100; a <= 100; a += 1)
    for (double b = -100; b <= 100; b += 1) pts.push_back((a * u + b * v + g(rng) * n).cast<float>());
  const sp::KdTree tree(pts);
  EXPECT_NEAR(sp::medianSpacing(tree), 1.0, 0.02);
  const std::vector<Eigen::Vector3d> q{3 * n + Eigen::Vector3d(1, 2, 0), Eigen::Vector3d::Zero()};
  const auto e = sp::estimateSurface(tree, q, Eigen::Vector3d::UnitZ(), 1.0);
  for (const auto& s : e) {
    EXPECT_LT(std::acos(std::min(1.0, s.normal.dot(n))) * 180 / std::numbers::pi, 0.5);
    EXPECT_NEAR(s.point.dot(n), 0, 0.05);  // projected onto the plane
    EXPECT_NEAR(s.rms_mm, 0.1, 0.03);
  }
  // Orientation follows the outward hint.
  EXPECT_LT(sp::estimateSurface(tree, q, -Eigen::Vector3d::UnitZ(), 1.0)[0].normal.z(), 0);
}

// A point on the edge of a 1 mm grid with two mixed-pixel streaks hanging below the edge beside
// it (points every 2.2 mm down the sensor's line of sight): among 16 neighbours they tilt the
// fitted plane past what the median refit can tell apart; consensus keeps the face.
TEST(Normals, ConsensusKeepsTheFaceBesideMixedPixelsBelowAnEdge) {
  std::vector<Eigen::Vector3f> pts;
  for (int x = -20; x <= 0; ++x)
    for (int y = -20; y <= 20; ++y) pts.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.f);
  for (int y : {-1, 1})
    for (int k = 1; k <= 6; ++k)
      pts.emplace_back(0.1f * static_cast<float>(k), static_cast<float>(y), -2.2f * static_cast<float>(k));
  const sp::KdTree tree(pts);
  const std::vector<Eigen::Vector3d> q{Eigen::Vector3d::Zero()};
  sp::NormalOptions o;
  o.k = 16;
  auto tilt = [&](const sp::SurfaceEstimate& e) { return std::acos(std::min(1.0, e.normal.z())) * 180 / std::numbers::pi; };
  const double plain = tilt(sp::estimateSurface(tree, q, Eigen::Vector3d::UnitZ(), 1.0, o)[0]);
  o.consensus = true;
  const sp::SurfaceEstimate e = sp::estimateSurface(tree, q, Eigen::Vector3d::UnitZ(), 1.0, o)[0];
  RecordProperty("tilt_without_consensus_deg", std::to_string(plain));
  EXPECT_GT(plain, 10);  // the case is a real one
  EXPECT_LT(tilt(e), 1);
  EXPECT_NEAR(e.point.z(), 0, 1e-3);
  EXPECT_LT(e.rms_mm, 1e-3);
  // On the clean face consensus changes nothing.
  const std::vector<Eigen::Vector3d> inside{Eigen::Vector3d(-10, 0, 0)};
  EXPECT_LT(tilt(sp::estimateSurface(tree, inside, Eigen::Vector3d::UnitZ(), 1.0, o)[0]), 1e-6);
}

TEST(Normals, SphereNormalsAreRadial) {
  std::vector<Eigen::Vector3f> pts;
  const double R = 200;
  for (double th = 0.05; th < std::numbers::pi / 2; th += 0.005)
    for (double ph = 0; ph < 2 * std::numbers::pi; ph += 0.005 / std::sin(th))
      pts.push_back((R * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th))).cast<float>());
  const sp::KdTree tree(pts);
  std::vector<Eigen::Vector3d> q;
  for (double th = 0.2; th < 1.4; th += 0.3) q.push_back(R * Eigen::Vector3d(std::sin(th), 0, std::cos(th)));
  const auto e = sp::estimateSurface(tree, q, Eigen::Vector3d::UnitZ(), sp::medianSpacing(tree));
  for (std::size_t i = 0; i < q.size(); ++i) {
    EXPECT_GT(e[i].normal.dot(q[i].normalized()), std::cos(0.5 * std::numbers::pi / 180));
    // Projection on the fitted plane sits inside a sphere by about r²/(4R), r = 7 mm here: 0.06 mm.
    EXPECT_NEAR(e[i].point.norm(), R, 0.1);
  }
  EXPECT_THROW((void)sp::estimateSurface(tree, q, Eigen::Vector3d::UnitZ(), 1.0, {.k = 2}), sp::Error);
}

// The fit for a floor known only to lie in a range: where it says stable, the fit at any floor in
// the range keeps the same neighbours and gives the same plane to the last bit; and it does not
// say stable where the fits at the range's two ends differ. Neighbourhoods of 21 on a noisy plane
// with a few points hanging below it, noise about the floor, so that both cases come up.
TEST(Normals, RobustFitOverAFloorRangeIsStableOnlyWhereEveryFloorAgrees) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 0.12);
  std::uniform_real_distribution<double> u(-2, 2);
  std::size_t stable_count = 0, unstable_differing = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<Eigen::Vector3f> pts;
    for (int j = 0; j < 21; ++j) pts.emplace_back(u(rng), u(rng), j < 2 + trial % 3 ? -0.4 - 0.5 * u(rng) * u(rng) : g(rng));
    auto fit = [&](double lo, double hi, bool& stable) {
      std::vector<std::uint32_t> idx(pts.size());
      for (std::uint32_t j = 0; j < idx.size(); ++j) idx[j] = j;
      std::size_t got = idx.size();
      const sp::LocalPlane pl = sp::fitLocalPlaneRobust(pts, idx.data(), got, 3.0, lo, hi, 1.5, stable);
      idx.resize(got);
      return std::pair{pl, idx};
    };
    bool stable = true, ignored = true;
    const auto [band_fit, band_idx] = fit(0.2, 0.3, stable);
    if (stable) {
      ++stable_count;
      for (const double f : {0.2, 0.22, 0.25, 0.28, 0.3}) {
        std::vector<std::uint32_t> idx(pts.size());
        for (std::uint32_t j = 0; j < idx.size(); ++j) idx[j] = j;
        std::size_t got = idx.size();
        const sp::LocalPlane pl = sp::fitLocalPlaneRobust(pts, idx.data(), got, 3.0, f, 1.5);
        idx.resize(got);
        ASSERT_EQ(idx, band_idx) << "trial " << trial << " floor " << f;
        ASSERT_EQ(pl.normal, band_fit.normal) << "trial " << trial << " floor " << f;
      }
    } else {
      const auto lo = fit(0.2, 0.2, ignored), hi = fit(0.3, 0.3, ignored);
      if (lo.second != hi.second) ++unstable_differing;
    }
  }
  EXPECT_GT(stable_count, 100u);
  EXPECT_GT(unstable_differing, 10u);
}
