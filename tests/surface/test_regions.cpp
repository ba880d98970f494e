// Spray regions against parts of known geometry: the rig-scanned box splits into its top and its
// four walls, each facing its true side with about its true area; a closed solid's bottom is
// unreachable; a standing cylinder's wall comes in nearly flat sectors; a wall's normals are
// turned to the side it was seen from; the options say what is wrong with them.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/mesh_sampling.hpp"
#include "spraypath/regions.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {

constexpr double kDeg = std::numbers::pi / 180;

sp::SynthScan rigScan(const std::string& part, double yaw_deg) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.yaw_deg = yaw_deg;
  so.rig = sp::namedRig("top+sides", 600);
  return sp::synthesize(sp::makePart(part), so);
}

// The part's points only (the belt and outliers are another stage's).
sp::PointCloud partPoints(const sp::SynthScan& s) {
  sp::PointCloud c;
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    if (s.cloud.labels[i] == static_cast<std::uint8_t>(sp::PointLabel::part)) c.points.push_back(s.cloud.points[i]);
  return c;
}

}  // namespace

TEST(Regions, ARigScannedBoxIsItsTopAndFourWalls) {
  const double yaw = 17;
  const sp::PointCloud c = partPoints(rigScan("box", yaw));
  const sp::KdTree tree(c.points);
  const sp::RegionResult r = sp::sprayRegions(c, tree, Eigen::Vector3d::UnitZ(), 2.0);
  ASSERT_EQ(r.regions.size(), 5u);
  ASSERT_EQ(r.regions.front().kind, sp::SprayRegion::Kind::top);
  EXPECT_GT(r.regions.front().direction.z(), 0.99);
  EXPECT_NEAR(r.regions.front().area_mm2, 400 * 300, 0.1 * 400 * 300);
  double previous = 1e300;
  for (std::size_t k = 1; k < r.regions.size(); ++k) {
    const sp::SprayRegion& w = r.regions[k];
    EXPECT_EQ(w.kind, sp::SprayRegion::Kind::wall);
    EXPECT_LE(w.area_mm2, previous) << "walls by area";
    previous = w.area_mm2;
    // Its side: the box's ±x (400 mm long walls face ±y, 300 mm ones ±x) turned by the yaw.
    const double heading = std::atan2(w.direction.y(), w.direction.x()) / kDeg - yaw;
    const double quarter = std::remainder(heading, 90.0);
    EXPECT_LT(std::abs(quarter), 3.0) << "wall " << k << " heads " << heading << "°";
    EXPECT_LT(std::abs(w.direction.z()), 0.05) << "level";
    const bool long_side = std::abs(std::remainder(heading, 180.0)) > 45;  // faces ±y: the 400 mm wall
    const double truth = (long_side ? 400 : 300) * 120.0;
    EXPECT_GT(w.area_mm2, 0.75 * truth) << "wall " << k;
    EXPECT_LT(w.area_mm2, 1.1 * truth) << "wall " << k;
  }
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_NEAR(r.normals[i].norm(), 1.0f, 1e-3f);
}

// Sampled all round, the solid's bottom faces the belt: no gun above it reaches it.
TEST(Regions, AClosedSolidsBottomIsUnreachable) {
  const sp::PartModel box = sp::makePart("box");
  const sp::MeshSampling m = sp::sampleMesh(box.solid->vertices, box.solid->faces, {.spacing_mm = 2});
  const sp::KdTree tree(m.cloud.points);
  const sp::RegionResult r = sp::sprayRegions(m.cloud, tree, Eigen::Vector3d::UnitZ(), m.spacing_mm);
  EXPECT_NEAR(r.unreachable_area_mm2, 400 * 300, 0.15 * 400 * 300);
  ASSERT_EQ(r.regions.size(), 5u);
  for (std::size_t k = 1; k < r.regions.size(); ++k) {
    const Eigen::Vector3d d = r.regions[k].direction;
    const double off_axis = std::min(std::abs(d.x()), std::abs(d.y()));
    EXPECT_LT(off_axis, 0.05) << "faces one of ±x, ±y";
  }
}

// A standing cylinder's wall has no faces: it comes in sectors, each within twice the group angle
// of its direction, and their directions go all round.
TEST(Regions, ACylindersWallComesInNearlyFlatSectors) {
  const sp::PointCloud c = partPoints(rigScan("cylinder_up", 0));
  const sp::KdTree tree(c.points);
  sp::RegionOptions o;
  o.min_area_mm2 = 2000;
  const sp::RegionResult r = sp::sprayRegions(c, tree, Eigen::Vector3d::UnitZ(), 2.0, o);
  ASSERT_GE(r.regions.size(), 4u);
  double x_min = 1, x_max = -1, y_min = 1, y_max = -1;
  for (const sp::SprayRegion& w : r.regions) {
    if (w.kind != sp::SprayRegion::Kind::wall) continue;
    x_min = std::min(x_min, w.direction.x()), x_max = std::max(x_max, w.direction.x());
    y_min = std::min(y_min, w.direction.y()), y_max = std::max(y_max, w.direction.y());
    for (const auto i : w.points)
      EXPECT_GT(r.normals[i].cast<double>().dot(w.direction), std::cos(2 * o.group_angle_deg * kDeg) - 0.05);
  }
  EXPECT_GT(x_max - x_min, 1.2) << "sectors all round";
  EXPECT_GT(y_max - y_min, 1.2);
}

// Normals of a closed solid's walls, flipped at random, are turned outward: to the side no surface
// is near.
TEST(Regions, WallNormalsAreTurnedToTheirFreeSide) {
  const sp::PartModel box = sp::makePart("box");
  const sp::MeshSampling m = sp::sampleMesh(box.solid->vertices, box.solid->faces, {.spacing_mm = 2});
  std::vector<Eigen::Vector3f> normals;
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < m.cloud.size(); ++i) {
    const Eigen::Vector3f p = m.cloud.points[i];
    // The true outward normal of the face the sample lies on (box: |x| 200, |y| 150, z 0..120).
    Eigen::Vector3f n = std::abs(std::abs(p.x()) - 200) < 0.5f   ? Eigen::Vector3f(p.x() > 0 ? 1 : -1, 0, 0)
                        : std::abs(std::abs(p.y()) - 150) < 0.5f ? Eigen::Vector3f(0, p.y() > 0 ? 1 : -1, 0)
                                                                 : Eigen::Vector3f(0, 0, p.z() > 60 ? 1 : -1);
    if (i % 3 == 0) n = -n, ++flipped;
    normals.push_back(n);
  }
  ASSERT_GT(flipped, 0u);
  sp::faceFreeSide(m.cloud, Eigen::Vector3d::UnitZ(), m.spacing_mm, 75, normals);
  std::size_t walls = 0, outward = 0;
  for (std::size_t i = 0; i < m.cloud.size(); ++i) {
    const Eigen::Vector3f p = m.cloud.points[i];
    if (std::abs(normals[i].z()) > 0.5f || p.z() < 4 || p.z() > 116) continue;  // the top and bottom stay as given
    ++walls;
    const Eigen::Vector3f out(p.x(), p.y(), 0);
    if (normals[i].dot(out) > 0) ++outward;
  }
  ASSERT_GT(walls, 10000u);
  EXPECT_GT(static_cast<double>(outward), 0.99 * static_cast<double>(walls));
}

TEST(Regions, OptionsAndNames) {
  EXPECT_EQ(sp::parseRegionMode(sp::toString(sp::RegionMode::top)), sp::RegionMode::top);
  EXPECT_EQ(sp::parseRegionMode(sp::toString(sp::RegionMode::all)), sp::RegionMode::all);
  EXPECT_EQ(sp::parseRegionMode(sp::toString(sp::RegionMode::automatic)), sp::RegionMode::automatic);
  EXPECT_FALSE(sp::parseRegionMode("walls").has_value());
  sp::RegionOptions o;
  EXPECT_NO_THROW(o.validate());
  o.wall_angle_deg = 0;
  EXPECT_THROW(o.validate(), sp::Error);
  o = {};
  o.group_angle_deg = 120;
  EXPECT_THROW(o.validate(), sp::Error);
  o = {};
  o.min_area_mm2 = -1;
  EXPECT_THROW(o.validate(), sp::Error);
}
