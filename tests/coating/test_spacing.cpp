// Path-interval choice: the optimiser's windows agree with its own CV curve, and its widest
// interval agrees within 1 % with a brute-force search that simulates the film of real rasters.
#include <gtest/gtest.h>

#include <cmath>

#include "support/raster_truth.hpp"
#include "spraypath/coating.hpp"
#include "spraypath/error.hpp"
#include "spraypath/spacing.hpp"

namespace sp = spraypath;

namespace {
// CV across one period of a raster of straight passes `a` apart, by the film simulator.
double simulatedCv(const sp::SprayModel& m, double a) {
  const double h = 110;
  sp::PointCloud strip;
  const int rows = 160;
  for (int i = 0; i < rows; ++i)
    for (float x : {-1.f, 0.f, 1.f}) {
      strip.points.emplace_back(x, static_cast<float>((i + 0.5) * a / rows), 0.f);
      strip.normals.emplace_back(0.f, 0.f, 1.f);
    }
  sp::ToolPath path;
  const int k = static_cast<int>(std::ceil(m.acrossRadius() / a)) + 1;
  for (int j = -k; j <= k + 1; ++j) path.passes.push_back(raster_truth::straightPass(-300, 300, j * a, h));
  sp::CoatingOptions o;
  o.standoff_mm = h;
  const sp::CoatingResult r = sp::simulateCoating(strip, path, m, o);
  double s = 0, s2 = 0;
  for (float t : r.thickness_um) s += t, s2 += static_cast<double>(t) * t;
  const double n = static_cast<double>(r.thickness_um.size()), mean = s / n;
  return std::sqrt(std::max(0.0, s2 / n - mean * mean)) / mean;
}
}  // namespace

TEST(Spacing, WindowsFollowTheCvCurve) {
  const sp::SprayModel m;
  const sp::SpacingResult r = sp::optimiseInterval(m);
  ASSERT_FALSE(r.windows.empty());
  EXPECT_DOUBLE_EQ(r.interval_mm, r.windows.back().second);
  EXPECT_LE(r.cv, r.tolerance + 1e-9);
  EXPECT_GT(sp::rasterCv(m, r.interval_mm * 1.001), r.tolerance);  // the widest: just beyond fails
  for (const auto& c : r.curve) {
    bool inside = false;
    for (const auto& [lo, hi] : r.windows) inside |= c.interval_mm >= lo - 1e-9 && c.interval_mm <= hi + 1e-9;
    EXPECT_EQ(inside, c.cv <= r.tolerance) << c.interval_mm;
  }
  // The CV is not monotone: the beta 2.5 footprint has a sweet spot beyond a narrower bad range.
  EXPECT_GE(r.windows.size(), 2u);
  EXPECT_GT(r.interval_mm, m.radius_mm);
}

TEST(Spacing, AgreesWithABruteForceSearchOverSimulatedRasters) {
  for (const double beta : {2.5, 4.0}) {
    sp::SprayModel m;
    m.beta = beta;
    const sp::SpacingResult r = sp::optimiseInterval(m);
    double best = 0;
    for (double a = 0.5 * m.radius_mm; a <= 1.6 * m.radius_mm; a += 1.0)  // 1 mm: 0.7 % of the answer
      if (simulatedCv(m, a) <= r.tolerance) best = a;
    EXPECT_NEAR(r.interval_mm / best, 1.0, 0.01)
        << "beta " << beta << ": optimiser " << r.interval_mm << " mm, brute force " << best;
    RecordProperty("interval_beta_" + std::to_string(static_cast<int>(beta * 10)), std::to_string(r.interval_mm));
  }
}

TEST(Spacing, DoubleBetaIntervalDependsOnTheAcrossAxisOnly) {
  sp::SprayModel m;
  m.kind = sp::SprayModelKind::double_beta;
  m.semi_axis_y_mm = 100, m.semi_axis_x_mm = 40, m.beta1 = 3, m.beta2 = 1.5;
  const double a1 = sp::optimiseInterval(m).interval_mm;
  m.semi_axis_x_mm = 200, m.beta2 = 4;
  EXPECT_NEAR(sp::optimiseInterval(m).interval_mm, a1, 1e-6);
  m.semi_axis_y_mm = 150;
  EXPECT_NEAR(sp::optimiseInterval(m).interval_mm, 1.5 * a1, 1e-3);
}

TEST(Spacing, TighterToleranceNeverWidensTheInterval) {
  const sp::SprayModel m;
  double prev = 1e9;
  for (double tol : {0.08, 0.05, 0.03, 0.01}) {
    sp::SpacingOptions o;
    o.tolerance = tol;
    const double a = sp::optimiseInterval(m, o).interval_mm;
    EXPECT_LE(a, prev + 1e-9);
    prev = a;
  }
}

TEST(Spacing, GunSpeedGivesTheTargetMeanThickness) {
  sp::SprayModel m;
  m.deposition_rate_ml_min = 45;
  const double v = sp::gunSpeedForThickness(m, 120, 30);
  EXPECT_NEAR(m.rasterMeanThickness(120, v) * 1000, 30, 1e-9);
  EXPECT_THROW((void)sp::gunSpeedForThickness(m, 120, 0), sp::Error);
}

TEST(Spacing, Errors) {
  sp::SpacingOptions o;
  o.tolerance = 0;
  EXPECT_THROW((void)sp::optimiseInterval(sp::SprayModel{}, o), sp::Error);
  o = {};
  o.tolerance = 1e-6;
  o.min_ratio = 1.5;  // no interval this wide is that uniform
  try {
    (void)sp::optimiseInterval(sp::SprayModel{}, o);
    FAIL();
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("tolerance"), std::string::npos);
  }
}
