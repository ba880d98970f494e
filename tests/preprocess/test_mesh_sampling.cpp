#include <gtest/gtest.h>

#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/mesh_sampling.hpp"
#include "spraypath/normals.hpp"

namespace sp = spraypath;

namespace {
using Faces = std::vector<std::array<std::uint32_t, 3>>;
// A 600 × 500 mm rectangle tilted about y (z = 0.3 x), as two triangles.
std::vector<Eigen::Vector3f> corners() { return {{0, 0, 0}, {600, 0, 180}, {600, 500, 180}, {0, 500, 0}}; }
const Faces kTwo{{0, 1, 2}, {0, 2, 3}};
}  // namespace

TEST(MeshSampling, ARectangleIsSampledEvenlyOnItsFaces) {
  const auto s = sp::sampleMesh(corners(), kTwo, {});
  const double area = 500 * std::hypot(600.0, 180.0);
  EXPECT_NEAR(s.area_mm2, area, 1e-6 * area);
  EXPECT_DOUBLE_EQ(s.spacing_mm, 2.0);
  EXPECT_EQ(s.faces, 2u);
  // One sample per occupied 2 mm voxel: at least area / 4 mm², at most the voxels the tilted face
  // crosses, area (|nx| + |ny| + |nz|) / 4 mm².
  const double cells = area / 4 * (0.3 + 1) / std::hypot(0.3, 1.0);
  EXPECT_GE(static_cast<double>(s.cloud.size()), area / 4);
  EXPECT_LE(static_cast<double>(s.cloud.size()), cells);
  for (const auto& p : s.cloud.points) {
    ASSERT_NEAR(p.z(), 0.3f * p.x(), 1e-3f);  // on the face (voxel centroids of a plane)
    ASSERT_TRUE(p.x() >= 0 && p.x() <= 600 && p.y() >= 0 && p.y() <= 500);
  }
  // Spread by area: the median nearest-neighbour distance near the spacing, and no empty cell of
  // 5 × 5 mm (in the face's own coordinates) anywhere.
  const sp::KdTree tree(s.cloud.points);
  EXPECT_GT(sp::medianSpacing(tree), 1.5);
  EXPECT_LT(sp::medianSpacing(tree), 2.5);
  const double along = std::hypot(600.0, 180.0);
  const std::size_t nu = static_cast<std::size_t>(along / 5), nv = 100;
  std::vector<int> hits(nu * nv, 0);
  for (const auto& p : s.cloud.points) {
    const double u = std::hypot(static_cast<double>(p.x()), static_cast<double>(p.z()));
    hits[std::min(nu - 1, static_cast<std::size_t>(u / 5)) * nv +
         std::min<std::size_t>(nv - 1, static_cast<std::size_t>(p.y() / 5))]++;
  }
  EXPECT_EQ(std::count(hits.begin(), hits.end(), 0), 0);
}

TEST(MeshSampling, ATriangleSoupGivesTheSamplesOfTheWeldedMesh) {
  const auto welded = sp::sampleMesh(corners(), kTwo, {});
  const auto c = corners();
  const std::vector<Eigen::Vector3f> soup{c[0], c[1], c[2], c[0], c[2], c[3]};
  const auto unwelded = sp::sampleMesh(soup, Faces{{0, 1, 2}, {3, 4, 5}}, {});
  ASSERT_EQ(welded.cloud.size(), unwelded.cloud.size());
  for (std::size_t i = 0; i < welded.cloud.size(); ++i) ASSERT_EQ(welded.cloud.points[i], unwelded.cloud.points[i]);
}

TEST(MeshSampling, ALargeMeshIsSampledMoreCoarselyWithinTheBudget) {
  // noether's wavy sheet read as metres is 10.5 m across: 2 mm would be 27 M samples.
  const std::vector<Eigen::Vector3f> big{{0, 0, 0}, {10500, 0, 0}, {10500, 10500, 0}, {0, 10500, 0}};
  sp::MeshSamplingOptions o;
  o.max_points = 100'000;
  const auto s = sp::sampleMesh(big, kTwo, o);
  EXPECT_NEAR(s.spacing_mm, 10500 / std::sqrt(1e5), 1e-6);
  EXPECT_LE(s.cloud.size(), 105'000u);
  EXPECT_GE(s.cloud.size(), 95'000u);
}

TEST(MeshSampling, FacesWithoutAreaAreSkippedAndCounted) {
  auto v = corners();
  v.emplace_back(std::nanf(""), 0.0f, 0.0f);
  const auto s = sp::sampleMesh(v, Faces{{0, 1, 2}, {0, 0, 1}, {0, 1, 4}, {0, 2, 3}}, {});
  EXPECT_EQ(s.degenerate_faces, 2u);
  EXPECT_EQ(s.faces, 2u);
  EXPECT_EQ(s.cloud.size(), sp::sampleMesh(corners(), kTwo, {}).cloud.size());
  EXPECT_THROW((void)sp::sampleMesh(v, Faces{{0, 0, 1}}, {}), sp::Error);
  EXPECT_THROW((void)sp::sampleMesh(v, Faces{{0, 1, 9}}, {}), sp::Error);  // no such vertex
  sp::MeshSamplingOptions bad;
  bad.spacing_mm = -1;
  EXPECT_THROW((void)sp::sampleMesh(corners(), kTwo, bad), sp::Error);
  bad.spacing_mm = 2, bad.max_points = 10;
  EXPECT_THROW((void)sp::sampleMesh(corners(), kTwo, bad), sp::Error);
}
