// Preprocessing against the simulator's truth labels and brute-force references.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>
#include <numeric>
#include <random>

#include "spraypath/error.hpp"
#include "spraypath/preprocess.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
struct Counts {
  std::size_t kept[3] = {0, 0, 0};
  std::size_t total[3] = {0, 0, 0};
  [[nodiscard]] double keptShare(sp::PointLabel l) const {
    const auto i = static_cast<std::size_t>(l);
    return total[i] ? static_cast<double>(kept[i]) / total[i] : 0.0;
  }
};
Counts count(const sp::PointCloud& input, const std::vector<std::uint32_t>& source) {
  Counts c;
  for (auto l : input.labels) ++c.total[l];
  for (auto s : source) ++c.kept[input.labels[s]];
  return c;
}
}  // namespace

TEST(Background, RemovesTheBeltUnderARotatedDoor) {
  // The acceptance scenario: synth door --yaw 30 --noise 0.1 --background, preprocess --background auto.
  sp::ScannerOptions o;
  o.yaw_deg = 30;
  o.noise_mm = 0.1;
  o.background = true;
  const auto s = sp::synthesize(sp::makePart("door"), o);
  sp::PreprocessOptions p;
  p.background.mode = sp::BackgroundMode::automatic;
  const auto r = sp::preprocess(s.cloud, p);
  const Counts c = count(s.cloud, r.source);
  EXPECT_LE(c.keptShare(sp::PointLabel::belt), 0.01) << "belt removed must be >= 99 %";
  EXPECT_GE(c.keptShare(sp::PointLabel::part), 0.99) << "part removed must be <= 1 %";
  ASSERT_TRUE(r.background_plane);
  EXPECT_NEAR(r.background_plane->normal.z(), 1.0, 1e-4);
  EXPECT_NEAR(r.background_plane->offset, 0.0, 0.05);
}

TEST(Background, FindsATiltedBeltUnderACurvedPart) {
  sp::ScannerOptions o;
  o.noise_mm = 0.1;
  o.background = true;
  o.x_pitch_mm = o.frame_pitch_mm = 2;
  auto s = sp::synthesize(sp::makePart("curved"), o);
  const Eigen::Matrix3f R = Eigen::AngleAxisf(0.05f, Eigen::Vector3f(1, 1, 0).normalized()).toRotationMatrix();
  for (auto& p : s.cloud.points) p = R * p;
  sp::BackgroundOptions b;
  b.mode = sp::BackgroundMode::automatic;
  const auto r = sp::removeBackground(s.cloud, b);
  const Counts c = count(s.cloud, r.kept);
  EXPECT_LE(c.keptShare(sp::PointLabel::belt), 0.01);
  EXPECT_GE(c.keptShare(sp::PointLabel::part), 0.99);
}

TEST(Background, APartWithoutBeltIsNotMistakenForOne) {
  const auto s = sp::synthesize(sp::makePart("door"), {});
  sp::BackgroundOptions b;
  b.mode = sp::BackgroundMode::automatic;
  const auto r = sp::removeBackground(s.cloud, b);
  EXPECT_EQ(r.kept.size(), s.cloud.size());
  EXPECT_FALSE(r.plane);
  EXPECT_FALSE(r.note.empty());
}

TEST(Background, KnownHeight) {
  sp::ScannerOptions o;
  o.background = true;
  o.x_pitch_mm = o.frame_pitch_mm = 4;
  const auto s = sp::synthesize(sp::makePart("raised"), o);
  sp::BackgroundOptions b;
  b.mode = sp::BackgroundMode::height;
  b.height_mm = 0;
  const Counts c = count(s.cloud, sp::removeBackground(s.cloud, b).kept);
  EXPECT_EQ(c.kept[1], 0u);
  EXPECT_EQ(c.kept[0], c.total[0]);
}

TEST(Sor, DropsInjectedOutliersAndKeepsThePart) {
  sp::ScannerOptions o;
  o.noise_mm = 0.1;
  o.outliers = 0.01;
  o.yaw_deg = 12;
  const auto s = sp::synthesize(sp::makePart("holes"), o);
  const auto r = sp::preprocess(s.cloud, {});
  const Counts c = count(s.cloud, r.source);
  EXPECT_LE(c.keptShare(sp::PointLabel::outlier), 0.10) << "must drop >= 90 % of outliers";
  EXPECT_GE(c.keptShare(sp::PointLabel::part), 0.98) << "must drop <= 2 % of part points";
  EXPECT_EQ(sp::findStages(r.stages, sp::StageId::preprocess_index).size(), 1u);
}

TEST(Sor, MatchesABruteForceReference) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 50);
  sp::PointCloud c;
  for (int i = 0; i < 400; ++i) c.points.emplace_back(u(rng), u(rng), 0.f);
  c.points.emplace_back(25.f, 25.f, 30.f);  // one far outlier
  const sp::KdTree tree(c.points);
  sp::SorOptions o{.k = 8, .std_ratio = 1.0};
  const auto keep = sp::statisticalInliers(c, tree, o);
  std::vector<double> mean(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    std::vector<double> d;
    for (std::size_t j = 0; j < c.size(); ++j)
      if (j != i) d.push_back((c.points[i] - c.points[j]).norm());
    std::sort(d.begin(), d.end());
    mean[i] = std::accumulate(d.begin(), d.begin() + 8, 0.0) / 8;
  }
  const double mu = std::accumulate(mean.begin(), mean.end(), 0.0) / mean.size();
  double var = 0;
  for (double m : mean) var += (m - mu) * (m - mu);
  const double limit = mu + std::sqrt(var / (mean.size() - 1));
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(keep[i], mean[i] <= limit) << i;
  EXPECT_FALSE(keep.back());
}

TEST(Voxel, CentroidsMatchABruteForceGrid) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-20, 20);
  sp::PointCloud c;
  for (int i = 0; i < 5000; ++i) c.points.emplace_back(u(rng), u(rng), u(rng));
  const double voxel = 3.0;
  const auto r = sp::voxelDownsample(c, voxel);
  const sp::Aabb box = sp::boundingBox(c.points);
  std::map<std::array<long, 3>, std::pair<Eigen::Vector3d, int>> ref;
  for (const auto& p : c.points) {
    const Eigen::Vector3d d = (p - box.min).cast<double>() / voxel;
    auto& cell = ref.try_emplace({static_cast<long>(d.x()), static_cast<long>(d.y()), static_cast<long>(d.z())},
                                 Eigen::Vector3d::Zero(), 0)
                     .first->second;
    cell.first += p.cast<double>();
    ++cell.second;
  }
  ASSERT_EQ(r.cloud.size(), ref.size());
  std::size_t i = 0;
  for (const auto& [key, cell] : ref) {  // both ordered by (x, y, z) voxel index
    EXPECT_LT((r.cloud.points[i].cast<double>() - cell.first / cell.second).norm(), 1e-4);
    ++i;
  }
  EXPECT_THROW((void)sp::voxelDownsample(c, 0), sp::Error);
  EXPECT_THROW((void)sp::voxelDownsample(c, 1e-12), sp::Error);
}

TEST(Radius, RemovesIsolatedPoints) {
  sp::PointCloud c;
  for (int x = 0; x < 20; ++x)
    for (int y = 0; y < 20; ++y) c.points.emplace_back(x, y, 0);
  c.points.emplace_back(100, 100, 0);
  const sp::KdTree tree(c.points);
  const auto keep = sp::radiusInliers(c, tree, {.radius_mm = 1.5, .min_neighbors = 3});
  EXPECT_EQ(std::count(keep.begin(), keep.end(), true), 400);
  EXPECT_FALSE(keep.back());
}

TEST(Radius, TheSameAsCountingEveryNeighbour) {
  // Dense clumps (their cubes skip the search), a sparse spread and points on cube edges, against
  // a brute-force count of the others strictly within the radius.
  sp::PointCloud c;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  for (int i = 0; i < 3000; ++i) c.points.emplace_back(40 * u(rng), 40 * u(rng), 4 * u(rng));
  for (int i = 0; i < 600; ++i) c.points.emplace_back(5 + u(rng), 5 + u(rng), 1 + u(rng));
  for (int i = 0; i < 50; ++i) c.points.emplace_back(static_cast<float>(i), 0.0f, 0.0f);
  const sp::KdTree tree(c.points);
  for (const double radius : {0.7, 1.5, 3.0})
    for (const int least : {1, 4, 10}) {
      const auto keep = sp::radiusInliers(c, tree, {.radius_mm = radius, .min_neighbors = least});
      std::size_t kept = 0, dropped = 0;
      for (std::size_t i = 0; i < c.size(); ++i) {
        int others = 0;
        for (std::size_t j = 0; j < c.size(); ++j)
          others += j != i && (c.points[i] - c.points[j]).squaredNorm() < static_cast<float>(radius * radius);
        ASSERT_EQ(keep[i], others >= least) << "point " << i << " radius " << radius << " least " << least;
        (keep[i] ? kept : dropped)++;
      }
      EXPECT_GT(kept, 0u);
      if (radius < 3.0) {
        EXPECT_GT(dropped, 0u);
      }
    }
}

TEST(Preprocess, CropAndEmptyResultsAreErrorsWithReasons) {
  sp::PointCloud c;
  for (int i = 0; i < 100; ++i) c.points.emplace_back(i, 0, 0);
  sp::PreprocessOptions o;
  o.sor = false;
  o.crop = sp::Aabb{{10, -1, -1}, {19, 1, 1}};
  EXPECT_EQ(sp::preprocess(c, o).cloud.size(), 10u);
  o.crop = sp::Aabb{{1000, 0, 0}, {2000, 1, 1}};
  try {
    (void)sp::preprocess(c, o);
    FAIL();
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("crop"), std::string::npos);
  }
  EXPECT_THROW((void)sp::preprocess(sp::PointCloud{}, {}), sp::Error);
  o.crop = sp::Aabb{{5, 0, 0}, {1, 1, 1}};
  EXPECT_THROW((void)sp::preprocess(c, o), sp::Error);  // inverted box: usage
}
