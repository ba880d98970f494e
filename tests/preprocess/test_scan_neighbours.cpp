// Neighbourhoods while scanning against what plan() computes on the finished cloud: the median
// spacing, radiusInliers and euclideanClusters of the inliers (each tested against brute force in
// its own file), for every spacing in the band, on scans with what real ones have: outliers in the
// air round the part, debris beside it, repeated points, holes, a tilted sensor.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "spraypath/clusters.hpp"
#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/preprocess.hpp"
#include "spraypath/scan_neighbours.hpp"

namespace sp = spraypath;

namespace {
struct Scan {
  std::vector<std::vector<Eigen::Vector3f>> rows;  // one per profile, in belt order
  std::vector<double> belt;
};

// A wavy panel 160 × 120 mm with a hole, scanned at `pitch` mm a frame and 0.6 mm across, noise
// 0.1 mm; outliers in the air above and beside it (0.5 %), a debris clump 6 mm off its side,
// repeated points; `tilt` shifts each point along the belt by tilt × z (a sensor leaning forward).
Scan makeScan(double pitch, double tilt, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0, 0.1f);
  std::uniform_real_distribution<float> u(0, 1);
  Scan s;
  const int frames = static_cast<int>(120 / pitch);
  auto y_of = [tilt](double belt, float z) { return static_cast<float>(belt) + static_cast<float>(tilt) * z; };
  for (int f = 0; f < frames; ++f) {
    const double belt = f * pitch;
    std::vector<Eigen::Vector3f> row;
    for (float x = 0; x <= 160; x += 0.6f) {
      const auto y = static_cast<float>(belt);
      if (std::hypot(x - 80, y - 60) < 15) continue;  // the hole
      const float z = 20 + 6 * std::sin(x / 25) + noise(rng);
      row.emplace_back(x, y + static_cast<float>(tilt) * z, z);
      if (u(rng) < 0.01f) row.push_back(row.back());  // a repeated point
      if (u(rng) < 0.005f)                            // a reflection in the air
        row.emplace_back(u(rng) * 200 - 20, y + static_cast<float>(tilt) * 60, 30 + 40 * u(rng));
    }
    if (belt >= 40 && belt < 52)  // debris 6 mm off the side, 1 mm apart
      for (float x = 166; x <= 172; x += 1) row.emplace_back(x, static_cast<float>(belt) + static_cast<float>(tilt) * 18, 18.0f);
    if (belt >= 70 && belt < 80)  // a strip whose gap to the panel (1.5 mm) lies inside the band of piece distances
      for (float x = 161.1f; x <= 163.1f; x += 0.5f)
        row.emplace_back(x, static_cast<float>(belt) + static_cast<float>(tilt) * 20, 20 + 6 * std::sin(160.0f / 25));
    if (belt >= 90 && belt < 100)  // two clumps 10 mm apart, off the panel's side
      for (float x = 0; x <= 5; x += 0.5f)
        row.emplace_back(170 + x, y_of(belt, 18), 18.0f), row.emplace_back(185 + x, y_of(belt, 18), 18.0f);
    if (f == 95)  // ... bridged by a chain of points 1.2 mm apart: kept (4 others within) only at radii above 2.4 mm
      for (float x = 176.2f; x < 185; x += 1.2f) row.emplace_back(x, y_of(belt, 18), 18.0f);
    s.rows.push_back(std::move(row));
    s.belt.push_back(belt);
  }
  return s;
}

// Feeds the rows as line mode does (each appended, then handed over).
std::vector<Eigen::Vector3f> feed(const Scan& s, sp::ScanNeighbours& nb, std::size_t* pending_before_end = nullptr) {
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t f = 0; f < s.rows.size(); ++f) {
    const std::size_t begin = pts.size();
    pts.insert(pts.end(), s.rows[f].begin(), s.rows[f].end());
    nb.addRow(pts, begin, pts.size(), s.belt[f]);
  }
  if (pending_before_end) *pending_before_end = nb.pendingPoints();
  nb.finish(pts);
  return pts;
}

// Returns how many different piece counts the distances in the band gave.
std::size_t expectPlansAnswers(const std::vector<Eigen::Vector3f>& pts, const sp::ScanNeighbours& nb) {
  EXPECT_TRUE(nb.usable()) << nb.abandoned();
  if (!nb.usable()) return 0;
  sp::PointCloud cloud;
  cloud.points = pts;
  const sp::KdTree tree(cloud.points);
  const double s = sp::medianSpacing(tree);
  EXPECT_TRUE(nb.medianSpacing().has_value());
  if (!nb.medianSpacing()) return 0;
  EXPECT_EQ(*nb.medianSpacing(), s);  // the same samples, the same distances: to the last bit
  std::set<std::size_t> pieces_seen;
  for (const double f : {0.85, 1.0, 1.15}) {
    const double radius = 4 * s * f;
    const std::vector<bool> keep = sp::radiusInliers(cloud, tree, {radius, 4});
    const auto got = nb.inliers(radius, 4);
    EXPECT_TRUE(got.has_value()) << "radius " << radius;
    if (!got) return 0;
    EXPECT_EQ(*got, keep) << "radius " << radius;
    const auto dropped = std::count(keep.begin(), keep.end(), false);
    EXPECT_GT(dropped, 10) << "the scan has outliers in the air: some must go";
    const sp::PointCloud kept = sp::select(cloud, sp::indicesWhere(keep));
    for (const double g : {0.85, 1.0, 1.15}) {
      const double distance = sp::kPieceSpacings * s * g;
      const sp::ClusterResult want = sp::euclideanClusters(kept.points, distance, 1);
      const auto pieces = nb.pieces(radius, distance);
      EXPECT_TRUE(pieces.has_value());
      if (!pieces) return 0;
      EXPECT_EQ(pieces->clusters, want.clusters) << "radius " << radius << ", distance " << distance;
      EXPECT_GE(want.clusters.size(), 2u) << "the debris is a piece of its own";
      pieces_seen.insert(want.clusters.size());
    }
  }
  // Outside the band the answers are none (plan() does the work itself), never a guess.
  EXPECT_FALSE(nb.inliers(4 * s * 2, 4).has_value());
  EXPECT_FALSE(nb.inliers(4 * s, 5).has_value());
  EXPECT_FALSE(nb.pieces(4 * s, sp::kPieceSpacings * s / 2).has_value());
  return pieces_seen.size();
}
}  // namespace

TEST(ScanNeighbours, AnswersAsThePlanDoesForEverySpacingInTheBand) {
  const Scan scan = makeScan(1.0, 0, 11);
  sp::ScanNeighbours nb;
  std::size_t pending = 0;
  const auto pts = feed(scan, nb, &pending);
  EXPECT_GT(pts.size(), 20000u);
  // The work was done while scanning: what is left at the end is the last few profiles' worth.
  EXPECT_LT(pending, pts.size() / 10) << pending << " of " << pts.size();
  EXPECT_EQ(nb.pendingPoints(), 0u);
  EXPECT_GE(expectPlansAnswers(pts, nb), 2u) << "the strip joins the panel at some distances in the band, not at others";
}

TEST(ScanNeighbours, ExactWithATiltedSensorAndFinePitch) {
  const Scan scan = makeScan(0.5, 0.4, 12);  // points lean along the belt by 0.4 × height
  sp::ScanNeighbours nb;
  const auto pts = feed(scan, nb);
  EXPECT_GE(expectPlansAnswers(pts, nb), 1u);
}

TEST(ScanNeighbours, ASmallPartIsDoneAtTheEnd) {
  Scan scan = makeScan(1.0, 0, 13);
  scan.rows.resize(5), scan.belt.resize(5);  // under estimate_points: nothing can start early
  sp::ScanNeighbours nb;
  std::size_t pending = 0;
  const auto pts = feed(scan, nb, &pending);
  EXPECT_EQ(pending, pts.size());
  ASSERT_TRUE(nb.usable());
  sp::PointCloud cloud;
  cloud.points = pts;
  const sp::KdTree tree(cloud.points);
  const double s = sp::medianSpacing(tree);
  EXPECT_EQ(*nb.medianSpacing(), s);
  EXPECT_EQ(*nb.inliers(4 * s, 4), sp::radiusInliers(cloud, tree, {4 * s, 4}));
}

TEST(ScanNeighbours, GivesUpRatherThanGuess) {
  const Scan scan = makeScan(1.0, 0, 14);
  {  // the belt going back
    sp::ScanNeighbours nb;
    std::vector<Eigen::Vector3f> pts;
    for (std::size_t f = 0; f < 40; ++f) {
      const std::size_t begin = pts.size();
      pts.insert(pts.end(), scan.rows[f].begin(), scan.rows[f].end());
      nb.addRow(pts, begin, pts.size(), f == 30 ? 0.0 : scan.belt[f]);
    }
    nb.finish(pts);
    EXPECT_FALSE(nb.usable());
    EXPECT_NE(nb.abandoned().find("belt went back"), std::string::npos) << nb.abandoned();
    EXPECT_FALSE(nb.medianSpacing().has_value());
    EXPECT_FALSE(nb.inliers(4, 4).has_value());
  }
  {  // a profile whose points reach back over points already done (its belt position is wrong)
    sp::ScanNeighbours nb;
    std::vector<Eigen::Vector3f> pts;
    for (std::size_t f = 0; f < 60; ++f) {
      const std::size_t begin = pts.size();
      auto row = scan.rows[f];
      if (f == 59)
        for (auto& p : row) p.y() = 2;
      pts.insert(pts.end(), row.begin(), row.end());
      nb.addRow(pts, begin, pts.size(), scan.belt[f]);
    }
    nb.finish(pts);
    EXPECT_FALSE(nb.usable());
    EXPECT_NE(nb.abandoned().find("reaches back"), std::string::npos) << nb.abandoned();
  }
  {  // rows out of step with the cloud (another part's points appended)
    sp::ScanNeighbours nb;
    std::vector<Eigen::Vector3f> pts = scan.rows[0];
    nb.addRow(pts, 0, pts.size(), 0);
    pts.insert(pts.end(), scan.rows[1].begin(), scan.rows[1].end());
    pts.insert(pts.end(), scan.rows[2].begin(), scan.rows[2].end());
    nb.addRow(pts, pts.size() - scan.rows[2].size(), pts.size(), 2);
    nb.finish(pts);
    EXPECT_FALSE(nb.usable());
  }
  EXPECT_THROW((void)sp::ScanNeighbours(sp::ScanNeighbourOptions{4, 4, 2.5, 1.0, 4096}), sp::Error);
  EXPECT_THROW((void)sp::ScanNeighbours(sp::ScanNeighbourOptions{4, 0, 2.5, 1.25, 4096}), sp::Error);
}
