// Boundary detection (eq. 11-13) on a grid whose edge points are known exactly.
#include <gtest/gtest.h>

#include <algorithm>

#include "spraypath/boundary.hpp"
#include "spraypath/clusters.hpp"
#include "spraypath/contour.hpp"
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

// Samples missing inside a grid (pixels outliers took, points dropped as isolated), apart from
// each other, at every place in the prefilter's cells: no rim opens where one is missing, so the
// prefilter tests no more points than on the whole grid, and finds what testing every point finds.
TEST(Boundary, MissingSamplesAreNoRimAndNoCandidates) {
  sp::PointCloud c, whole;
  std::size_t missing = 0;
  auto gone = [](int v) { return v == 10 || v == 21 || v == 29; };  // every remainder of 3 (cells of 1.5 spacings)
  for (int x = 0; x < 60; ++x)
    for (int y = 0; y < 40; ++y) {
      whole.points.emplace_back(x, y, 0);
      if ((gone(x) || x == 43) && gone(y)) {
        ++missing;
        continue;
      }
      c.points.emplace_back(x, y, 0);
    }
  ASSERT_EQ(missing, 12u);
  const sp::KdTree tree(c.points);
  sp::BoundaryOptions all;
  all.prefilter = false;
  const auto every = sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0, all);
  const auto some = sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0);
  EXPECT_EQ(some.indices, every.indices);
  EXPECT_EQ(every.indices.size(), 2u * (60 + 40) - 4) << "the rim, and no point beside a missing one";
  const sp::KdTree whole_tree(whole.points);
  const auto full = sp::detectBoundary(whole, whole_tree, Eigen::Vector3d::UnitZ(), 1.0);
  EXPECT_EQ(some.tested, full.tested) << "a missing sample makes no candidates round it";
}

// A grid with rows 18-22 never scanned (a sensor dropout: frames 17 and 23 either side): planned
// with that scan gap, its boundary is its rim alone, and none along the gap; without it, the gap's
// two sides are rims too.
TEST(Boundary, AScanGapOpensNoRim) {
  sp::PointCloud c;
  for (int x = 0; x < 60; ++x)
    for (int y = 0; y < 40; ++y)
      if (y < 18 || y > 22) c.points.emplace_back(x, y, 0);
  const sp::KdTree tree(c.points);
  auto rimOnly = [&](const sp::BoundaryResult& r) {
    std::size_t rim = 0;
    for (auto i : r.indices) {
      const auto& p = c.points[i];
      rim += p.x() == 0 || p.y() == 0 || p.x() == 59 || p.y() == 39;
    }
    return rim == r.indices.size();
  };
  sp::BoundaryOptions o;
  const auto without = sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0, o);
  EXPECT_FALSE(rimOnly(without));
  o.scan_gaps = {{17, 23}};
  const auto with = sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0, o);
  EXPECT_TRUE(rimOnly(with));
  EXPECT_EQ(with.indices.size(), 2u * (60 + 35) - 4) << "every rim point but the rows never scanned";
}

// Two streaks of mixed pixels hang below the edge of a grid (a point every 2.2 mm down the
// sensor's line of sight, as a line scan leaves them): they are no rim. The points nearest the rim
// are no boundary points, so the rim's cluster (the edge stage's, 3 spacings) holds no streak and
// orders into a closed contour. Without the consensus fit they tilt every plane fitted near them,
// count as boundary and join the rim.
TEST(Boundary, MixedPixelsBelowTheRimAreNoRim) {
  sp::PointCloud c;
  for (int x = 0; x < 60; ++x)
    for (int y = 0; y < 40; ++y) c.points.emplace_back(x, y, 0);
  const std::size_t grid = c.size();
  for (int y : {10, 30})
    for (int k = 1; k <= 6; ++k)
      c.points.emplace_back(59.1f + 0.1f * static_cast<float>(k), static_cast<float>(y), -2.2f * static_cast<float>(k));
  const sp::KdTree tree(c.points);
  auto rimCluster = [&](const sp::BoundaryResult& r) {  // boundary indices of the largest cluster
    std::vector<Eigen::Vector3f> pts;
    for (auto i : r.indices) pts.push_back(c.points[i]);
    const auto cl = sp::euclideanClusters(pts, 3.0, 1).clusters;
    std::vector<std::uint32_t> out;
    for (auto j : *std::max_element(cl.begin(), cl.end(), [](auto&a, auto&b) { return a.size() < b.size(); }))
      out.push_back(r.indices[j]);
    return out;
  };
  auto streak = [&](const std::vector<std::uint32_t>& v) {
    return std::count_if(v.begin(), v.end(), [&](std::uint32_t i) { return i >= grid; });
  };
  sp::BoundaryOptions plain;
  plain.consensus = 0;
  EXPECT_GT(streak(rimCluster(sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0, plain))), 0);
  const std::vector<std::uint32_t> rim = rimCluster(sp::detectBoundary(c, tree, Eigen::Vector3d::UnitZ(), 1.0));
  EXPECT_EQ(streak(rim), 0);
  EXPECT_GE(rim.size(), 2u * (60 + 40) - 4 - 2);  // the rim points beside the streaks may go either way
  std::vector<Eigen::Vector3f> rim_pts;
  for (auto i : rim) rim_pts.push_back(c.points[i]);
  EXPECT_TRUE(sp::orderContour(rim_pts, 1.0).closed);
}
