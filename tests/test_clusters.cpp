// Euclidean clustering against connected components computed by brute force.
#include <gtest/gtest.h>

#include <functional>
#include <numeric>
#include <set>
#include <random>

#include "spraypath/clusters.hpp"
#include "spraypath/error.hpp"

namespace sp = spraypath;

TEST(Clusters, MatchesBruteForceComponents) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(0, 100);
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 600; ++i) p.emplace_back(u(rng), u(rng), 0);
  const double d = 3.0;
  const auto r = sp::euclideanClusters(p, d, 1);
  std::vector<int> comp(p.size());
  std::iota(comp.begin(), comp.end(), 0);
  std::function<int(int)> find = [&](int x) { return comp[x] == x ? x : comp[x] = find(comp[x]); };
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if ((p[i] - p[j]).norm() <= d) comp[find(static_cast<int>(i))] = find(static_cast<int>(j));
  std::set<int> roots;
  for (std::size_t i = 0; i < p.size(); ++i) roots.insert(find(static_cast<int>(i)));
  ASSERT_EQ(r.clusters.size(), roots.size());
  for (const auto& c : r.clusters)
    for (auto i : c) EXPECT_EQ(find(static_cast<int>(i)), find(static_cast<int>(c.front())));
  for (std::size_t k = 1; k < r.clusters.size(); ++k) EXPECT_GE(r.clusters[k - 1].size(), r.clusters[k].size());
  const auto big = sp::euclideanClusters(p, d, 50);
  for (const auto& c : big.clusters) EXPECT_GE(c.size(), 50u);
  EXPECT_EQ(big.dropped_points + std::accumulate(big.clusters.begin(), big.clusters.end(), std::size_t{0},
                                                 [](std::size_t s, const auto& c) { return s + c.size(); }),
            p.size());
  EXPECT_THROW((void)sp::euclideanClusters(p, 0, 1), sp::Error);
}
