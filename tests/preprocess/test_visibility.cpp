#include <gtest/gtest.h>

#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/visibility.hpp"

namespace sp = spraypath;

namespace {
// A plate on a 2 mm grid over [x0, x1] × [0, 200] at height z(x).
template <class Height>
void plate(std::vector<Eigen::Vector3f>& out, double x0, double x1, Height z) {
  for (double x = x0; x <= x1 + 1e-9; x += 2)
    for (double y = 0; y <= 200 + 1e-9; y += 2)
      out.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z(x)));
}
}  // namespace

TEST(Visibility, OneSurfaceHidesNothingEvenWhereItIsSteep) {
  std::vector<Eigen::Vector3f> pts;
  plate(pts, 0, 100, [](double) { return 0.0; });
  // A ramp of 80° (points 2 mm apart along the surface), then a plateau 100 mm up.
  const double t = std::tan(80 * std::acos(-1.0) / 180);
  for (double s = 0; s <= 102; s += 2) {
    const double x = 100 + s * std::cos(80 * std::acos(-1.0) / 180);
    for (double y = 0; y <= 200; y += 2)
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>((x - 100) * t));
  }
  const auto r = sp::visibleFromAbove(pts, 2.0);
  EXPECT_EQ(r.hidden, 0u);
  EXPECT_EQ(r.layered_columns, 0u);
  EXPECT_DOUBLE_EQ(r.gap_mm, 6.0);
  EXPECT_DOUBLE_EQ(r.cell_mm, 6.0);
}

TEST(Visibility, TheUndersideOfASlabAndWhatAFlangeCoversAreHidden) {
  std::vector<Eigen::Vector3f> pts;
  plate(pts, 0, 300, [](double) { return 20.0; });  // the top of a 20 mm slab
  const std::size_t top = pts.size();
  plate(pts, 0, 300, [](double) { return 0.0; });  // its underside, from a multi-view mesh
  auto r = sp::visibleFromAbove(pts, 2.0);
  // Every underside point but those of the last, part-filled columns (a layer of fewer than
  // min_layer_points there) is hidden; no top point is.
  EXPECT_GE(r.hidden, (pts.size() - top) * 98 / 100);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i < top) {
      ASSERT_TRUE(r.visible[i]) << i;
    } else if (pts[i].x() < 300 - r.cell_mm && pts[i].y() < 200 - r.cell_mm) {
      ASSERT_FALSE(r.visible[i]) << pts[i].transpose();
    }
  }

  // A flange over [0, 100] at z = 50 above a plate over [60, 300] at z = 0: the plate is hidden
  // where the flange covers it (to within a column), seen beyond.
  pts.clear();
  plate(pts, 0, 100, [](double) { return 50.0; });
  const std::size_t flange = pts.size();
  plate(pts, 60, 300, [](double) { return 0.0; });
  r = sp::visibleFromAbove(pts, 2.0);
  std::size_t under = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i < flange) {
      ASSERT_TRUE(r.visible[i]);
    } else if (pts[i].x() < 100 - r.cell_mm && pts[i].y() < 200 - r.cell_mm) {
      ASSERT_FALSE(r.visible[i]) << pts[i].transpose();
      ++under;
    } else if (pts[i].x() > 100 + r.cell_mm) {
      ASSERT_TRUE(r.visible[i]) << pts[i].transpose();
    }
  }
  EXPECT_GT(under, 1000u);
}

TEST(Visibility, StrayPointsAboveASurfaceHideNothing) {
  // Outliers a few mm to 40 mm over a plate (what the isolated-point pass leaves of the air round
  // a part): one or two per column, fewer than the surface's points there.
  std::vector<Eigen::Vector3f> pts;
  plate(pts, 0, 200, [](double) { return 0.0; });
  for (double x = 3; x < 200; x += 20)
    for (double y = 3; y < 200; y += 20)
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(8 + x / 6));
  const auto r = sp::visibleFromAbove(pts, 2.0);
  EXPECT_EQ(r.hidden, 0u);
}

TEST(Visibility, OffAndBadArguments) {
  std::vector<Eigen::Vector3f> pts{{0, 0, 0}, {0, 0, 50}, {0, 0, 51}, {0, 0, 52}};
  sp::VisibilityOptions o;
  EXPECT_EQ(sp::visibleFromAbove(pts, 2.0, o).hidden, 1u);
  o.gap_spacings = 0;
  EXPECT_EQ(sp::visibleFromAbove(pts, 2.0, o).hidden, 0u);
  EXPECT_THROW((void)sp::visibleFromAbove(pts, 0.0), sp::Error);
  o.gap_spacings = -1;
  EXPECT_THROW((void)sp::visibleFromAbove(pts, 2.0, o), sp::Error);
  o.gap_spacings = 3, o.min_gap_mm = 0;
  EXPECT_THROW((void)sp::visibleFromAbove(pts, 2.0, o), sp::Error);
  o.min_gap_mm = 3, o.min_layer_points = 0;
  EXPECT_THROW((void)sp::visibleFromAbove(pts, 2.0, o), sp::Error);
}
