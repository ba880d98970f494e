// Synthetic parts and the scanner simulator against their analytic geometry.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
sp::ScannerOptions coarse(double pitch = 2.0) {
  sp::ScannerOptions o;
  o.x_pitch_mm = o.frame_pitch_mm = pitch;
  return o;
}

double signedVolume(const sp::Mesh& m) {
  double v = 0;
  for (const auto& f : m.faces)
    v += m.vertices[f[0]].cast<double>().dot(m.vertices[f[1]].cast<double>().cross(m.vertices[f[2]].cast<double>())) / 6;
  return v;
}
}  // namespace

TEST(Synth, FlatDoorGridIsExact) {
  const auto s = sp::synthesize(sp::makePart("door"), coarse());
  // Default placement is half a pitch off the grid: 300 × 250 samples every 2 mm, none on a rim.
  EXPECT_EQ(s.cloud.size(), 300u * 250u);
  EXPECT_EQ(s.part_points, s.cloud.size());
  for (const auto& p : s.cloud.points) ASSERT_NEAR(p.z(), 20.f, 1e-4f);
  const sp::Aabb box = sp::boundingBox(s.cloud.points);
  EXPECT_NEAR(box.extent().x(), 598.f, 1e-3f);
  EXPECT_NEAR(box.extent().y(), 498.f, 1e-3f);
  EXPECT_NEAR(box.min.y(), 32.f, 1e-3f);  // near edge at margin + pitch/2 = 31 mm, first row at 32
}

TEST(Synth, YawAndOffsetPlaceThePart) {
  auto o = coarse();
  o.yaw_deg = 37;
  o.offset = Eigen::Vector2d(100, 600);
  const auto part = sp::makePart("lshape");
  const auto s = sp::synthesize(part, o);
  ASSERT_GT(s.cloud.size(), 50000u);
  const Eigen::Isometry3d inv = s.part_to_base.inverse();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : s.cloud.points) {
    const Eigen::Vector3d l = inv * p.cast<double>();
    ASSERT_LE(std::abs(l.x()), 300.001);
    ASSERT_LE(std::abs(l.y()), 250.001);
    ASSERT_FALSE(l.x() > 1e-6 && l.y() > 1e-6) << "point in the removed quadrant";
    mean += p.cast<double>();
  }
  mean /= static_cast<double>(s.cloud.size());
  // L-shape centroid in the local frame is (-50, -41.67); rotate it and add the offset.
  const Eigen::Vector2d c =
      Eigen::Rotation2Dd(37 * std::numbers::pi / 180) * Eigen::Vector2d(-50, -125.0 / 3) + Eigen::Vector2d(100, 600);
  EXPECT_NEAR(mean.x(), c.x(), 1.0);
  EXPECT_NEAR(mean.y(), c.y(), 1.0);
}

TEST(Synth, HolesAreEmptyAndRimsAreKnown) {
  const auto s = sp::synthesize(sp::makePart("holes"), coarse());
  ASSERT_EQ(s.rims.size(), 3u);
  for (const auto& p : s.cloud.points) {
    const double u = p.x() - 1, v = p.y() - 281;  // yaw 0: base = local + (1, 281)
    ASSERT_GE(std::hypot(u + 150, v), 75 - 1e-3);
    ASSERT_FALSE(u > 80 + 1e-3 && u < 220 - 1e-3 && std::abs(v) < 60 - 1e-3);
  }
  // The circular rim lies on the circle, on the top surface.
  for (const auto& p : s.rims[1]) {
    EXPECT_NEAR(std::hypot(p.x() - 1 + 150, p.y() - 281), 75, 1e-6);
    EXPECT_NEAR(p.z(), 20, 1e-9);
  }
}

TEST(Synth, CurvedRaisedAndSaddleFollowTheirFormulas) {
  {
    const auto s = sp::synthesize(sp::makePart("curved"), coarse(4));
    const double R = 800, ze = std::sqrt(R * R - 300 * 300);
    for (const auto& p : s.cloud.points) {
      const double u = p.x() - 2;  // default offset: half a pitch
      ASSERT_NEAR(p.z(), 20 + std::sqrt(R * R - u * u) - ze, 1e-3);
    }
  }
  {
    const auto part = sp::makePart("saddle");
    const auto hit = part.surface(100, 50);
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->z, 60 + 5 - 50.0 * 50 / 1600, 1e-9);
    const Eigen::Vector3d n = Eigen::Vector3d(-0.1, 50.0 / 800, 1).normalized();
    EXPECT_LT((hit->normal - n).norm(), 1e-12);
  }
  {
    const auto part = sp::makePart("raised");
    EXPECT_NEAR(part.surface(0, 0)->z, 32, 1e-12);
    EXPECT_NEAR(part.surface(290, 0)->z, 20, 1e-12);
    EXPECT_NEAR(part.surface(0, 250 - 100)->z, 26, 1e-12);  // half way up the bevel
    EXPECT_NEAR(std::acos(part.surface(0, 150)->normal.z()) * 180 / std::numbers::pi, std::atan(0.3) * 180 / std::numbers::pi,
                1e-9);
  }
}

TEST(Synth, NoiseLabelsAndDeterminism) {
  auto o = coarse();
  o.noise_mm = 0.1;
  o.background = true;
  o.outliers = 0.01;
  o.seed = 42;
  const auto a = sp::synthesize(sp::makePart("door"), o);
  const auto b = sp::synthesize(sp::makePart("door"), o);
  EXPECT_EQ(a.cloud.points, b.cloud.points);
  o.seed = 43;
  EXPECT_NE(sp::synthesize(sp::makePart("door"), o).cloud.points, a.cloud.points);
  double sum2 = 0;
  std::size_t n = 0, belt = 0;
  for (std::size_t i = 0; i < a.cloud.size(); ++i) {
    const auto l = static_cast<sp::PointLabel>(a.cloud.labels[i]);
    if (l == sp::PointLabel::part) sum2 += std::pow(a.cloud.points[i].z() - 20.0, 2), ++n;
    if (l == sp::PointLabel::belt) {
      ++belt;
      EXPECT_LT(std::abs(a.cloud.points[i].z()), 1.0f);
    }
    if (l == sp::PointLabel::outlier) {
      const auto& p = a.cloud.points[i];
      const auto truth = sp::surfaceAt(sp::makePart("door"), a.part_to_base, p.x(), p.y());
      EXPECT_GT(std::abs(p.z() - (truth ? truth->z : 0.0)), 2.0);
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.1, 0.005);
  EXPECT_EQ(belt, a.belt_points);
  EXPECT_NEAR(static_cast<double>(a.outlier_points) / a.cloud.size(), 0.01, 0.002);
}

TEST(Synth, TessellationIsWatertightWithTheRightVolume) {
  for (const char* name : {"door", "holes", "lshape", "curved"}) {
    SCOPED_TRACE(name);
    const auto part = sp::makePart(name);
    const sp::Mesh m = sp::tessellate(part, 5.0);
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    for (const auto& f : m.faces)
      for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
    for (const auto& [e, count] : directed) {
      ASSERT_EQ(count, 1) << "edge used twice in the same direction";
      ASSERT_EQ(directed.count({e.second, e.first}), 1u) << "open edge";
    }
    const double area = std::string(name) == "holes"    ? 600 * 500 - std::numbers::pi * 75 * 75 - 140 * 120
                        : std::string(name) == "lshape" ? 600 * 500 - 300 * 250
                                                        : 600 * 500;
    EXPECT_NEAR(signedVolume(m), area * 20, area * 20 * 0.002);
  }
}

TEST(Synth, MeshScanMatchesTheAnalyticScan) {
  auto o = coarse(3);
  o.yaw_deg = 37;
  for (const char* name : {"door", "curved"}) {
    SCOPED_TRACE(name);
    const auto part = sp::makePart(name);
    const auto analytic = sp::synthesize(part, o);
    const auto meshed = sp::synthesize(sp::meshPart(sp::tessellate(part, 2.0), name), o);
    // The mesh part is re-centred on its bounding box, which is the part's own: same placement.
    ASSERT_NEAR(static_cast<double>(meshed.cloud.size()), static_cast<double>(analytic.cloud.size()),
                0.002 * analytic.cloud.size());
    std::size_t checked = 0;
    for (const auto& p : meshed.cloud.points) {
      const auto h = sp::surfaceAt(part, analytic.part_to_base, p.x(), p.y());
      if (!h) continue;
      ASSERT_NEAR(p.z(), h->z, 0.01);
      ++checked;
    }
    EXPECT_GT(checked, meshed.cloud.size() * 99 / 100);
  }
}

TEST(Synth, RejectsUnknownPartsAndBadOptions) {
  EXPECT_THROW((void)sp::makePart("teapot"), sp::Error);
  auto o = coarse();
  o.x_pitch_mm = 0;
  EXPECT_THROW((void)sp::synthesize(sp::makePart("door"), o), sp::Error);
  EXPECT_THROW((void)sp::meshPart(sp::Mesh{}, "empty"), sp::Error);
}

// The parts with walls: closed solids of the right volume; their top view where their top is.
TEST(Synth, WallPartsAreClosedSolidsOfTheRightVolume) {
  const double pi = std::numbers::pi;
  const std::map<std::string, double> volume{{"box", 400.0 * 300 * 120},
                                             {"tray", 600.0 * 400 * 60 - 570.0 * 370 * 50},
                                             {"drawer_front", 500.0 * 300 * 40 - 460.0 * 260 * 20},
                                             {"cylinder_up", pi * 125 * 125 * 200}};
  for (const auto& [name, v] : volume) {
    SCOPED_TRACE(name);
    const auto part = sp::makePart(name);
    ASSERT_TRUE(part.solid);
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    for (const auto& f : part.solid->faces)
      for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
    for (const auto& [e, count] : directed) {
      ASSERT_EQ(count, 1) << "edge used twice in the same direction";
      ASSERT_EQ(directed.count({e.second, e.first}), 1u) << "open edge";
    }
    // A 180-gon's area is 0.02 % under the circle's.
    EXPECT_NEAR(signedVolume(*part.solid), v, v * (name == "cylinder_up" ? 3e-4 : 1e-9));
  }
  auto top = [](const char* name, double u, double v) {
    const auto hit = sp::makePart(name).surface(u, v);
    return hit ? hit->z : -1.0;
  };
  EXPECT_NEAR(top("box", 0, 0), 120, 1e-9);
  EXPECT_NEAR(top("tray", 292, 0), 60, 1e-9) << "the rim";
  EXPECT_NEAR(top("tray", 0, 0), 10, 1e-9) << "the floor inside";
  EXPECT_NEAR(top("drawer_front", 240, 140), 40, 1e-9);
  EXPECT_NEAR(top("cylinder_up", 100, 0), 200, 1e-9);
  EXPECT_EQ(top("cylinder_up", 100, 100), -1.0) << "outside the circle";
}

namespace {
// Distance from p to the nearest face of a mesh (brute force).
double toMesh(const sp::Mesh& m, const Eigen::Vector3d& p) {
  double best = 1e300;
  for (const auto& f : m.faces) {
    const Eigen::Vector3d a = m.vertices[f[0]].cast<double>(), b = m.vertices[f[1]].cast<double>(),
                          c = m.vertices[f[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d q = p - n.dot(p - a) * n;  // on the face's plane
    const Eigen::Vector3d w = (b - a).cross(q - a), u = (c - b).cross(q - b), t = (a - c).cross(q - c);
    if (w.dot(n) >= 0 && u.dot(n) >= 0 && t.dot(n) >= 0) best = std::min(best, (p - q).norm());
  }
  return best;
}
}  // namespace

// A rig of a top sensor and two looking in at 45°: every point on the box's surface, each side
// sensor seeing the walls that face it and not the far ones, the top sensor no wall (edge-on).
TEST(Synth, EachSensorOfARigSeesWhatFacesIt) {
  sp::ScannerOptions o;
  o.x_pitch_mm = o.frame_pitch_mm = 3;
  o.noise_mm = 0.05;
  o.rig = sp::namedRig("top+sides", 600);
  const sp::PartModel box = sp::makePart("box");
  const sp::SynthScan s = sp::synthesize(box, o);
  ASSERT_EQ(s.rig_profiles.size(), 3u);
  ASSERT_EQ(s.cloud.scalars.size(), 1u);
  ASSERT_EQ(s.cloud.scalars[0].name, "sensor");
  const auto& sensor = s.cloud.scalars[0].values;
  const Eigen::Isometry3d inv = s.part_to_base.inverse();
  std::map<int, std::map<std::string, int>> seen;  // sensor -> face -> points
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    const Eigen::Vector3d l = inv * s.cloud.points[i].cast<double>();
    ASSERT_LT(toMesh(*box.solid, l), 0.5) << "a point off the box's surface";
    const std::string face = l.z() > 119 ? "top" : l.x() < -199 ? "-x" : l.x() > 199 ? "+x" : l.y() < -149 ? "-y" : "+y";
    ++seen[static_cast<int>(sensor[i])][face];
  }
  EXPECT_GT(seen[0]["top"], 10000);
  EXPECT_EQ(seen[0]["-x"] + seen[0]["+x"], 0) << "the top sensor sees the walls edge-on";
  EXPECT_GT(seen[1]["-x"], 2500) << "the left sensor sees the wall facing it (100 frames, 28 samples up its 45° view)";
  EXPECT_EQ(seen[1]["+x"], 0) << "and not the one beyond";
  EXPECT_GT(seen[2]["+x"], 2500);
  EXPECT_EQ(seen[2]["-x"], 0);
  EXPECT_GT(seen[1]["top"], 5000) << "the side sensors see the top too";
}

// Issue 35, item 2: synth-line's realistic outliers. The same seed with and without them gives the
// same layout and noise, so the samples that differ are exactly the outliers: about the share asked
// for of the parts' samples, every one within a part's box grown by 80 mm (reflections within
// 50 mm, blobs within 80 mm of it, streaks off its rims), none below the belt, and some of each
// kind: in the air above a part's top, between belt and top beside a rim, just above the belt.
TEST(SynthLine, RealisticOutliersLieWhereARealSensorPutsThem) {
  sp::LineStreamOptions o;
  o.parts = 3, o.pitch_mm = 2, o.side_by_side = 0, o.names = {"box", "door"}, o.seed = 11;
  const sp::LineStream clean = sp::synthesizeLine(o);
  o.air_outliers = 0.01;
  const sp::LineStream noisy = sp::synthesizeLine(o);
  ASSERT_EQ(clean.profiles.size(), noisy.profiles.size());
  std::size_t on_parts = 0, changed = 0, air = 0, rim = 0, belt = 0;
  for (std::size_t i = 0; i < clean.profiles.size(); ++i) {
    const sp::ProfileSample &a = clean.profiles[i], &b = noisy.profiles[i];
    ASSERT_EQ(a.frame, b.frame);
    const double za = 600 - a.z, zb = 600 - b.z;
    on_parts += za > 5;
    if (a.z == b.z) continue;
    ++changed;
    const double x = b.x, y = static_cast<double>(b.frame) * o.pitch_mm;
    bool near = false;
    for (const auto& p : noisy.parts)
      near = near || (x > p.min.x() - 80 && x < p.max.x() + 80 && y > p.min.y() - 80 && y < p.max.y() + 80);
    EXPECT_TRUE(near) << "an outlier at " << x << ", " << y << " far from every part";
    EXPECT_GT(zb, -0.5) << "below the belt at " << x << ", " << y;
    air += zb > za + 1 && za > 5;          // above a part's top
    rim += za < 5 && zb > 10;              // over the belt, well up: a reflection or a streak off a rim
    belt += za < 5 && zb > 0.5 && zb < 9;  // a blob just above the belt
  }
  const double share = static_cast<double>(changed) / static_cast<double>(on_parts);
  EXPECT_GT(share, 0.5 * o.air_outliers) << changed << " of " << on_parts;
  EXPECT_LT(share, 3.0 * o.air_outliers) << changed << " of " << on_parts;
  EXPECT_GT(air, 0u);
  EXPECT_GT(rim, 0u);
  EXPECT_GT(belt, 0u);
}
