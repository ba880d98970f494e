// Euclidean clustering against connected components computed by brute force.
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <numeric>
#include <set>
#include <random>

#include "spraypath/clusters.hpp"
#include "spraypath/error.hpp"

namespace sp = spraypath;

namespace {
// Connected components by brute force (every pair), as root per point.
std::vector<int> bruteComponents(const std::vector<Eigen::Vector3f>& p, double d) {
  std::vector<int> comp(p.size());
  std::iota(comp.begin(), comp.end(), 0);
  std::function<int(int)> find = [&](int x) { return comp[x] == x ? x : comp[x] = find(comp[x]); };
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if ((p[i] - p[j]).norm() < d) comp[find(static_cast<int>(i))] = find(static_cast<int>(j));
  for (std::size_t i = 0; i < p.size(); ++i) comp[i] = find(static_cast<int>(i));
  return comp;
}
}  // namespace

TEST(Clusters, MatchesBruteForceComponents) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(0, 100);
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 600; ++i) p.emplace_back(u(rng), u(rng), 0);
  const double d = 3.0;
  const auto r = sp::euclideanClusters(p, d, 1);
  const std::vector<int> comp = bruteComponents(p, d);
  ASSERT_EQ(r.clusters.size(), std::set<int>(comp.begin(), comp.end()).size());
  for (const auto& c : r.clusters)
    for (auto i : c) EXPECT_EQ(comp[i], comp[c.front()]);
  for (std::size_t k = 1; k < r.clusters.size(); ++k) EXPECT_GE(r.clusters[k - 1].size(), r.clusters[k].size());
  // min_points: a 12 × 12 clump (1 mm grid) added to the scatter is one component of 144 points
  // or more; exactly the brute-force components of 50 points or more are kept, whole.
  for (int x = 0; x < 12; ++x)
    for (int y = 0; y < 12; ++y) p.emplace_back(200.0f + static_cast<float>(x), static_cast<float>(y), 0.0f);
  const std::vector<int> all = bruteComponents(p, d);
  std::map<int, std::size_t> sizes;
  for (int c : all) ++sizes[c];
  std::size_t large = 0, small_points = 0;
  for (const auto& [k, n] : sizes) {
    if (n >= 50)
      ++large;
    else
      small_points += n;
  }
  ASSERT_GE(large, 1u);
  const auto big = sp::euclideanClusters(p, d, 50);
  ASSERT_EQ(big.clusters.size(), large);
  EXPECT_EQ(big.dropped_points, small_points);
  for (const auto& c : big.clusters) EXPECT_EQ(c.size(), sizes.at(all[c.front()]));
  EXPECT_THROW((void)sp::euclideanClusters(p, 0, 1), sp::Error);
}

namespace {
void expectSameComponents(const std::vector<Eigen::Vector3f>& p, double d, std::size_t min_points) {
  const auto comp = bruteComponents(p, d);
  std::map<int, std::size_t> size;
  for (int c : comp) ++size[c];
  std::size_t big = 0;
  for (const auto& [root, n] : size) big += n >= min_points;
  const auto r = sp::euclideanClusters(p, d, min_points);
  ASSERT_GT(big, 0u);
  ASSERT_EQ(r.clusters.size(), big);
  for (const auto& c : r.clusters) {
    EXPECT_EQ(c.size(), size.at(comp[c.front()]));  // the whole component, nothing else
    for (std::size_t k = 0; k < c.size(); ++k) {
      EXPECT_EQ(comp[c[k]], comp[c.front()]);
      if (k) {
        EXPECT_LT(c[k - 1], c[k]);
      }
    }
  }
  for (std::size_t k = 1; k < r.clusters.size(); ++k) EXPECT_GE(r.clusters[k - 1].size(), r.clusters[k].size());
}
}  // namespace

TEST(Clusters, GridAndCrowdedCloudsMatchBruteForceWithRealClustersAboveTheMinimum) {
  std::mt19937 rng(8);
  std::normal_distribution<float> blob(0, 1.5f);
  std::uniform_real_distribution<float> u(0, 120);
  std::vector<Eigen::Vector3f> p;
  for (const Eigen::Vector3f& c : {Eigen::Vector3f(20, 20, 5), Eigen::Vector3f(80, 30, 0), Eigen::Vector3f(50, 90, 10)})
    for (int i = 0; i < 200; ++i) p.push_back(c + Eigen::Vector3f(blob(rng), blob(rng), blob(rng)));
  for (int i = 0; i < 500; ++i) p.emplace_back(u(rng), u(rng), u(rng) / 10);
  expectSameComponents(p, 2.0, 50);  // three blobs of ~200 survive, the scatter is dropped
  expectSameComponents(p, 2.0, 1);
  // Crowded cells (over 512 points in one cell of the distance): the k-d tree path, same answer.
  std::vector<Eigen::Vector3f> crowded;
  for (int i = 0; i < 700; ++i) crowded.push_back(Eigen::Vector3f(blob(rng), blob(rng), blob(rng)) * 0.2f);
  for (int i = 0; i < 300; ++i) crowded.emplace_back(u(rng), u(rng), 0);
  expectSameComponents(crowded, 5.0, 20);
}

// Two halves of a plate with the rows of a sensor dropout missing between them (8 mm at 1 mm
// rows), and a strip beside the plate past the gap: the halves face each other across the gap and
// are one; the strip, 20 mm off across the belt, stays apart, as do the halves for a gap elsewhere.
TEST(Clusters, PiecesFacingEachOtherAcrossAScanGapAreOne) {
  std::vector<Eigen::Vector3f> pts;
  for (int y = 0; y < 48; ++y) {
    if (y > 19 && y < 28) continue;  // frames 20-27 never came
    for (int x = 0; x < 30; ++x) pts.emplace_back(x, y, 0.3f * static_cast<float>(y));
  }
  for (int y = 28; y < 40; ++y)
    for (int x = 50; x < 55; ++x) pts.emplace_back(x, y, 0);
  const sp::ClusterResult apart = sp::euclideanClusters(pts, 2.5);
  ASSERT_EQ(apart.clusters.size(), 3u);
  const sp::ClusterResult joined = sp::joinAcrossGaps(pts, apart, {{19, 28}}, 2.5);
  ASSERT_EQ(joined.clusters.size(), 2u);
  EXPECT_EQ(joined.clusters[0].size(), 40u * 30u) << "both halves of the plate";
  EXPECT_EQ(joined.clusters[1].size(), 60u) << "the strip";
  EXPECT_TRUE(std::is_sorted(joined.clusters[0].begin(), joined.clusters[0].end()));
  EXPECT_EQ(sp::joinAcrossGaps(pts, apart, {{60, 68}}, 2.5).clusters, apart.clusters);
  EXPECT_EQ(sp::joinAcrossGaps(pts, apart, {}, 2.5).clusters, apart.clusters);
  const sp::ClusterResult big = sp::joinAcrossGaps(pts, apart, {{19, 28}}, 2.5, 100);
  EXPECT_EQ(big.clusters.size(), 1u);
  EXPECT_EQ(big.dropped_clusters, 1u);
  EXPECT_EQ(big.dropped_points, 60u);
}
