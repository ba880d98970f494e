// KdTree against brute force on random clouds (small ones in one tree, large ones in parallel
// blocks), duplicates and empty input.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <random>
#include <type_traits>

#include "spraypath/kdtree.hpp"

namespace sp = spraypath;

namespace {
std::vector<Eigen::Vector3f> randomPoints(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  std::vector<Eigen::Vector3f> p(n);
  for (auto& x : p) x = {u(rng), u(rng), u(rng) * 0.1f};
  return p;
}
}  // namespace

// The tree keeps a reference to its points: a temporary cloud does not compile.
static_assert(std::is_constructible_v<sp::KdTree, const std::vector<Eigen::Vector3f>&>);
static_assert(!std::is_constructible_v<sp::KdTree, std::vector<Eigen::Vector3f>&&>);
static_assert(!std::is_constructible_v<sp::KdTree, std::vector<Eigen::Vector3f>&&, std::vector<sp::KdBlock>>);

TEST(KdTree, KnnMatchesBruteForce) {
  const auto pts = randomPoints(3000, 1);
  const sp::KdTree tree(pts);
  const auto queries = randomPoints(200, 2);
  const std::size_t k = 12;
  std::vector<std::uint32_t> idx(k);
  std::vector<float> d2(k);
  for (const auto& q : queries) {
    ASSERT_EQ(tree.knn(q, k, idx.data(), d2.data()), k);
    std::vector<float> all;
    for (const auto& p : pts) all.push_back((p - q).squaredNorm());
    std::sort(all.begin(), all.end());
    for (std::size_t j = 0; j < k; ++j) {
      EXPECT_NEAR(d2[j], all[j], 1e-3f);
      EXPECT_NEAR((pts[idx[j]] - q).squaredNorm(), d2[j], 1e-3f);
    }
  }
}

TEST(KdTree, RadiusMatchesBruteForce) {
  const auto pts = randomPoints(3000, 3);
  const sp::KdTree tree(pts);
  std::vector<std::pair<std::uint32_t, float>> hits;
  for (const auto& q : randomPoints(100, 4)) {
    tree.radius(q, 15.f, hits);
    std::vector<std::uint32_t> got, want;
    for (auto& h : hits) got.push_back(h.first);
    for (std::uint32_t i = 0; i < pts.size(); ++i)
      if ((pts[i] - q).squaredNorm() <= 225.f) want.push_back(i);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want);
    EXPECT_TRUE(std::is_sorted(hits.begin(), hits.end(), [](auto& a, auto& b) { return a.second < b.second; }));
  }
}

TEST(KdTree, DuplicatesAndEmptyClouds) {
  std::vector<Eigen::Vector3f> dup(50, Eigen::Vector3f(1, 2, 3));
  const sp::KdTree tree(dup);
  std::uint32_t idx[5];
  float d2[5];
  EXPECT_EQ(tree.knn({1, 2, 3}, 5, idx, d2), 5u);
  EXPECT_EQ(d2[4], 0.f);
  std::vector<Eigen::Vector3f> none;
  const sp::KdTree empty(none);
  EXPECT_EQ(empty.knn({0, 0, 0}, 3, idx, d2), 0u);
  std::vector<std::pair<std::uint32_t, float>> hits;
  EXPECT_EQ(empty.radius({0, 0, 0}, 1.f, hits), 0u);
  // Fewer points than k.
  std::vector<Eigen::Vector3f> two{{0, 0, 0}, {1, 0, 0}};
  const sp::KdTree small(two);
  EXPECT_EQ(small.knn({0, 0, 0}, 5, idx, d2), 2u);
}

// A large cloud is split into blocks built in parallel (as many on one thread as on several):
// queries anywhere, and right at the cuts, still give exactly the brute-force answer.
TEST(KdTree, BlockedTreeMatchesBruteForce) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto pts = randomPoints(200000, 5);
  const sp::KdTree tree(pts);
  omp_set_num_threads(threads);
  auto queries = randomPoints(60, 6);
  for (float x : {-0.01f, 0.f, 0.01f}) queries.emplace_back(x, 3.f, 0.f), queries.emplace_back(3.f, x, 0.f);
  for (const std::size_t k : {1u, 20u, 150u}) {
    std::vector<std::uint32_t> idx(k);
    std::vector<float> d2(k);
    for (const auto& q : queries) {
      ASSERT_EQ(tree.knn(q, k, idx.data(), d2.data()), k);
      std::vector<float> all;
      for (const auto& p : pts) all.push_back((p - q).squaredNorm());
      std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(k), all.end());
      for (std::size_t j = 0; j < k; ++j) {
        ASSERT_NEAR(d2[j], all[j], 1e-3f) << "k " << k << " rank " << j;
        ASSERT_NEAR((pts[idx[j]] - q).squaredNorm(), d2[j], 1e-3f);
      }
    }
  }
  std::vector<std::pair<std::uint32_t, float>> hits;
  for (const auto& q : queries) {
    tree.radius(q, 2.5f, hits);
    std::vector<std::uint32_t> got, want;
    for (auto& h : hits) got.push_back(h.first);
    for (std::uint32_t i = 0; i < pts.size(); ++i)
      if ((pts[i] - q).squaredNorm() < 6.25f) want.push_back(i);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want);
  }
  // Every point is indexed once: a radius that covers the cloud returns each index once.
  tree.radius({0, 0, 0}, 1000.f, hits, false);
  std::vector<std::uint32_t> all;
  for (auto& h : hits) all.push_back(h.first);
  std::sort(all.begin(), all.end());
  ASSERT_EQ(all.size(), pts.size());
  for (std::uint32_t i = 0; i < all.size(); ++i) ASSERT_EQ(all[i], i);
}

TEST(KdTree, LargeCloudOfEqualPoints) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(4);
  const std::vector<Eigen::Vector3f> same(100000, Eigen::Vector3f(1, 2, 3));
  const sp::KdTree tree(same);
  omp_set_num_threads(threads);
  std::uint32_t idx[3];
  float d2[3];
  ASSERT_EQ(tree.knn({1, 2, 4}, 3, idx, d2), 3u);
  EXPECT_FLOAT_EQ(d2[2], 1.f);
  std::vector<std::pair<std::uint32_t, float>> hits;
  EXPECT_EQ(tree.radius({1, 2, 3}, 0.5f, hits), same.size());
}

// Blocks built over ranges of a growing cloud (one shifted as if its cloud had been appended to
// another, a range left uncovered) give the same answers as one index over the whole cloud.
TEST(KdTree, FromBlocksMatchesBruteForce) {
  const auto pts = randomPoints(30000, 7);
  std::vector<sp::KdBlock> blocks;
  blocks.emplace_back(pts, 0, 8000);
  blocks.emplace_back(pts, 8000, 15000);
  const std::vector<Eigen::Vector3f> tail(pts.begin() + 20000, pts.end());
  blocks.emplace_back(tail, 0, tail.size());
  blocks.back().shift(20000);  // [20000, 30000); [15000, 20000) is left for the tree to index
  EXPECT_EQ(blocks.back().begin(), 20000u);
  const sp::KdTree tree(pts, std::move(blocks));
  std::vector<std::uint32_t> idx(30);
  std::vector<float> d2(30);
  std::vector<std::pair<std::uint32_t, float>> hits;
  for (const auto& q : randomPoints(100, 8)) {
    ASSERT_EQ(tree.knn(q, 30, idx.data(), d2.data()), 30u);
    std::vector<std::pair<float, std::uint32_t>> all;
    for (std::uint32_t i = 0; i < pts.size(); ++i) all.emplace_back((pts[i] - q).squaredNorm(), i);
    std::partial_sort(all.begin(), all.begin() + 30, all.end());
    for (std::size_t j = 0; j < 30; ++j) {
      EXPECT_NEAR(d2[j], all[j].first, 1e-3f);
      EXPECT_NEAR((pts[idx[j]] - q).squaredNorm(), d2[j], 1e-3f);
    }
    tree.radius(q, 8.f, hits, false);
    std::size_t want = 0;
    for (const auto& [d, i] : all) want += d < 64.f;
    EXPECT_EQ(hits.size(), want);
    for (const auto& [i, d] : hits) EXPECT_NEAR((pts[i] - q).squaredNorm(), d, 1e-3f);
  }
  std::vector<sp::KdBlock> overlapping;
  overlapping.emplace_back(pts, 0, 100);
  overlapping.emplace_back(pts, 50, 200);
  EXPECT_THROW(sp::KdTree(pts, std::move(overlapping)), std::invalid_argument);
}

TEST(KdTree, CountWithinMatchesBruteForceUpToItsCap) {
  // One tree (3,000 points) and parallel blocks (200,000): the count of points strictly inside the
  // ball, stopped at the cap, is the brute-force count capped.
  for (const std::size_t n : {std::size_t{3000}, std::size_t{200000}}) {
    const auto pts = randomPoints(n, 7);
    const sp::KdTree tree(pts);
    const auto queries = randomPoints(100, 8);
    const float r = n > 10000 ? 3.0f : 12.0f;  // about 27 points in the ball either way
    for (const auto& q : queries)
      for (const std::size_t cap : {std::size_t{1}, std::size_t{5}, std::size_t{1000000}}) {
        std::size_t brute = 0;
        for (const auto& p : pts) brute += (p - q).squaredNorm() < r * r;
        ASSERT_EQ(tree.countWithin(q, r, cap), std::min(brute, cap)) << "n " << n << " cap " << cap;
      }
  }
  const std::vector<Eigen::Vector3f> none;
  EXPECT_EQ(sp::KdTree(none).countWithin({0, 0, 0}, 1, 5), 0u);
}

TEST(KdTree, AViewOfAnotherTreeAnswersForItsOwnPointsAsBruteForce) {
  // A cloud indexed in one tree (3,000 points) and in spatial blocks (200,000), then viewed on the
  // points left after dropping every 7th and a ball of them (outliers, debris), and a view of that
  // view on every other point left: knn, radius and countWithin answer for the view's points, under
  // its indices, as brute force over those points does.
  for (const std::size_t n : {std::size_t{3000}, std::size_t{200000}}) {
    const auto pts = randomPoints(n, 11);
    const sp::KdTree tree(pts);
    std::vector<std::uint32_t> from;
    for (std::uint32_t i = 0; i < n; ++i)
      if (i % 7 != 3 && (pts[i] - Eigen::Vector3f(20, 20, 0)).norm() > 15) from.push_back(i);
    std::vector<Eigen::Vector3f> kept;
    for (const auto i : from) kept.push_back(pts[i]);
    const sp::KdTree view(kept, tree, from);
    std::vector<std::uint32_t> from2;
    std::vector<Eigen::Vector3f> kept2;
    for (std::uint32_t t = 0; t < kept.size(); t += 2) from2.push_back(t), kept2.push_back(kept[t]);
    const sp::KdTree view2(kept2, view, from2);
    const float r = n > 10000 ? 3.0f : 12.0f;
    for (const auto* v : {&view, &view2}) {
      const auto& vp = v->points();
      ASSERT_EQ(v->size(), vp.size());
      std::vector<std::uint32_t> idx(10);
      std::vector<float> d2(10);
      std::vector<std::pair<std::uint32_t, float>> hits;
      for (const auto& q : randomPoints(60, 12)) {
        std::vector<std::pair<float, std::uint32_t>> all;
        for (std::uint32_t i = 0; i < vp.size(); ++i) all.emplace_back((vp[i] - q).squaredNorm(), i);
        std::sort(all.begin(), all.end());
        ASSERT_EQ(v->knn(q, 10, idx.data(), d2.data()), 10u);
        for (std::size_t j = 0; j < 10; ++j) {
          EXPECT_NEAR(d2[j], all[j].first, 1e-3f);
          EXPECT_NEAR((vp[idx[j]] - q).squaredNorm(), d2[j], 1e-3f);  // an index of the view's own points
        }
        v->radius(q, r, hits, false);
        std::vector<std::uint32_t> got, want;
        for (const auto& [i, d] : hits) got.push_back(i);
        for (const auto& [d, i] : all)
          if (d < r * r) want.push_back(i);
        std::sort(got.begin(), got.end());
        std::sort(want.begin(), want.end());
        EXPECT_EQ(got, want);
        const std::size_t strictly = want.size();
        EXPECT_EQ(v->countWithin(q, r, 1000000), strictly);
        EXPECT_EQ(v->countWithin(q, r, 2), std::min<std::size_t>(strictly, 2));
      }
      // Asking for more neighbours than the view holds gives them all.
      if (vp.size() < 2000) {
        std::vector<std::uint32_t> every(vp.size() + 5);
        std::vector<float> dd(every.size());
        EXPECT_EQ(v->knn({0, 0, 0}, every.size(), every.data(), dd.data()), vp.size());
      }
    }
    EXPECT_THROW(sp::KdTree(kept, tree, std::vector<std::uint32_t>(kept.size(), 0)), std::invalid_argument);  // not distinct
    std::vector<std::uint32_t> wrong = from;
    std::swap(wrong[0], wrong[1]);  // not the same points
    EXPECT_THROW(sp::KdTree(kept, tree, wrong), std::invalid_argument);
  }
}

// Three sensors' lattices at 1 mm interleaved 0.3 mm apart: the nearest neighbour of any point is
// 0.3 mm away, each sensor's own is 1 mm; the spacing within sensors is the sparsest sensor's.
TEST(KdTree, SpacingWithinSensorsIsEachLatticesOwn) {
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> sensor;
  for (int s = 0; s < 3; ++s)
    for (int i = 0; i < 60; ++i)
      for (int j = 0; j < 60; ++j) {
        const float pitch = s == 2 ? 1.5f : 1.0f;  // the third sensor sees the surface sparser
        pts.emplace_back(pitch * static_cast<float>(i) + 0.3f * static_cast<float>(s), pitch * static_cast<float>(j), 0.f);
        sensor.push_back(static_cast<float>(s));
      }
  const sp::KdTree tree(pts);
  EXPECT_LT(sp::medianSpacing(tree), 0.5) << "interleaved: any sensor's point is near";
  EXPECT_NEAR(sp::medianSpacingWithin(tree, sensor), 1.5, 1e-5) << "the sparsest sensor's own lattice";
  const std::vector<float> one(pts.size(), 0.f);
  EXPECT_NEAR(sp::medianSpacingWithin(tree, one), sp::medianSpacing(tree), 1e-6) << "one sensor: the plain median";
  EXPECT_THROW((void)sp::medianSpacingWithin(tree, std::vector<float>(3, 0.f)), std::invalid_argument);
}
