// Boundary detection (eq. 11-13) on a grid whose edge points are known exactly.
#include <gtest/gtest.h>

#include "spraypath/boundary.hpp"
#include "spraypath/error.hpp"

namespace sp = spraypath;

TEST(Boundary, ExactlyTheOutermostRowsOfAGrid) {
  sp::PointCloud c;
  for (int x = 0; x < 60; ++x)
    for (int y = 0; y < 40; ++y) c.points.emplace_back(x, y, 0);
  const sp::KdTree tree(c.points);
  for (bool prefilter : {true, false}) {
    sp::BoundaryOptions o;
    o.prefilter = prefilter;
    const auto r = sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0, o);
    std::size_t rim = 0;
    for (auto i : r.indices) {
      const auto& p = c.points[i];
      rim += p.x() == 0 || p.y() == 0 || p.x() == 59 || p.y() == 39;
    }
    EXPECT_EQ(rim, 2u * (60 + 40) - 4) << "every rim point found";
    EXPECT_EQ(r.indices.size(), rim) << "no interior point";
    if (prefilter) {
      EXPECT_LT(r.tested, c.size() / 3);
    }
  }
  sp::BoundaryOptions by_radius;
  by_radius.radius_mm = 2.5;
  const auto rr = sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0, by_radius);
  EXPECT_EQ(rr.indices.size(), 2u * (60 + 40) - 4);
  sp::BoundaryOptions bad;
  bad.k = 2;
  EXPECT_THROW((void)sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0, bad), sp::Error);
}
