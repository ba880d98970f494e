// The deposition model: footprints integrate to Q, the double-beta reduces to the beta, and the
// closed-form cross-profile matches a numerical integral of the footprint.
#include <gtest/gtest.h>

#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/spray_model.hpp"

namespace sp = spraypath;

namespace {
// ∫∫ rate over the footprint's box by the midpoint rule, mm³/s.
double integrate(const sp::SprayModel& m, int n = 1200) {
  const double ax = m.alongRadius(), ay = m.acrossRadius();
  const double dx = 2 * ax / n, dy = 2 * ay / n;
  double s = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) s += m.rate(-ax + (i + 0.5) * dx, -ay + (j + 0.5) * dy);
  return s * dx * dy;
}
sp::SprayModel doubleBeta(double a, double b, double b1, double b2) {
  sp::SprayModel m;
  m.kind = sp::SprayModelKind::double_beta;
  m.semi_axis_y_mm = a, m.semi_axis_x_mm = b, m.beta1 = b1, m.beta2 = b2;
  return m;
}
}  // namespace

TEST(SprayModel, FootprintsIntegrateToTheFlowRate) {
  for (double beta : {1.0, 1.5, 2.5, 4.0}) {
    sp::SprayModel m;
    m.beta = beta;
    m.radius_mm = 90;
    EXPECT_NEAR(integrate(m) / m.flowMm3PerS(), 1.0, 2e-3) << "beta " << beta;
  }
  for (const auto& m : {doubleBeta(125, 60, 2.5, 1.5), doubleBeta(40, 150, 3.0, 4.0), doubleBeta(100, 100, 1.0, 1.0)})
    EXPECT_NEAR(integrate(m) / m.flowMm3PerS(), 1.0, 2e-3) << m.semi_axis_y_mm << " × " << m.semi_axis_x_mm;
}

TEST(SprayModel, DoubleBetaWithEqualAxesAndExponentsIsTheBeta) {
  sp::SprayModel beta;
  beta.radius_mm = 110, beta.beta = 3.2;
  const sp::SprayModel dbl = doubleBeta(110, 110, 3.2, 3.2);
  for (double x = -120; x <= 120; x += 7.3)
    for (double y = -120; y <= 120; y += 9.1) EXPECT_NEAR(dbl.rate(x, y), beta.rate(x, y), 1e-9 * beta.rate(0, 0));
}

TEST(SprayModel, CrossProfileIsTheIntegralAlongThePass) {
  const double v = 250;
  for (const auto& m : {sp::SprayModel{}, doubleBeta(125, 60, 2.5, 1.5), doubleBeta(50, 140, 1.7, 3.0)}) {
    const double b = m.alongRadius();
    for (double y = -m.acrossRadius(); y <= m.acrossRadius(); y += m.acrossRadius() / 13) {
      const int n = 20000;
      double s = 0;
      for (int i = 0; i < n; ++i) s += m.rate(-b + (i + 0.5) * 2 * b / n, y);
      const double numeric = s * 2 * b / n / v;
      EXPECT_NEAR(m.crossProfile(y, v), numeric, 1e-4 * m.crossProfile(0, v)) << "y " << y;
    }
    EXPECT_EQ(m.crossProfile(m.acrossRadius() * 1.01, v), 0.0);
  }
}

TEST(SprayModel, RasterMeanIsFlowOverSpeedTimesInterval) {
  sp::SprayModel m;
  m.deposition_rate_ml_min = 60;  // 1000 mm³/s
  EXPECT_NEAR(m.rasterMeanThickness(100, 400), 1000.0 / (100 * 400), 1e-15);
}

TEST(SprayModel, ValidateAndNames) {
  sp::SprayModel m;
  EXPECT_NO_THROW(m.validate());
  m.beta = 0.5;
  EXPECT_THROW(m.validate(), sp::Error);
  m = {};
  m.radius_mm = 0;
  EXPECT_THROW(m.validate(), sp::Error);
  m = {};
  m.deposition_rate_ml_min = -1;
  EXPECT_THROW(m.validate(), sp::Error);
  EXPECT_EQ(sp::parseSprayModelKind("double-beta"), sp::SprayModelKind::double_beta);
  EXPECT_EQ(sp::toString(sp::SprayModelKind::beta), "beta");
  EXPECT_FALSE(sp::parseSprayModelKind("gauss"));
}
