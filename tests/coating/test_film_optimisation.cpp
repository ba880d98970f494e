// Film-driven gun speeds: the film model is the simulation (its prediction equals simulateCoating's
// thickness at every sample, for the planned speeds and for any others), and the solved speeds keep
// the speed range and the acceleration limit on every segment while the whole facing surface gets
// closer to the target film, as simulateCoating measures it afresh.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "spraypath/coating.hpp"
#include "spraypath/error.hpp"
#include "spraypath/film_optimisation.hpp"
#include "spraypath/normals.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
struct Planned {
  sp::PointCloud cloud;
  sp::PlanResult plan;
  sp::CoatingOptions coating;
};

Planned planned(const std::string& part) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.yaw_deg = 23;
  Planned p;
  p.cloud = sp::synthesize(sp::makePart(part), so).cloud;
  p.plan = sp::plan(p.cloud);
  p.coating.gun_speed_mm_s = p.plan.gun_speed_mm_s;
  return p;
}

// The coating geometry of the plan's path on its cloud, as simulateCoating(cloud, path, ...) makes it.
sp::CoatingGeometry geometry(const Planned& p, const sp::SprayModel& spray) {
  const sp::KdTree tree(p.cloud.points);
  return sp::coatingGeometry(p.cloud, tree, sp::medianSpacing(tree), p.plan.path, spray, p.coating);
}

// Area-weighted share of the facing surface within ±10 % of `target`.
double within10(const sp::CoatingResult& c, double target) {
  double in = 0, all = 0;
  for (std::size_t i = 0; i < c.thickness_um.size(); ++i) {
    if (!c.on_surface[i] || c.wall[i]) continue;
    all += c.area_mm2[i];
    if (std::abs(c.thickness_um[i] - target) <= 0.1 * target) in += c.area_mm2[i];
  }
  return in / all;
}
}  // namespace

TEST(FilmOptimisation, TheModelPredictsTheSimulatedFilmForAnySpeeds) {
  Planned p = planned("holes");
  const sp::SprayModel spray;
  const sp::CoatingResult sim = sp::simulateCoating(p.cloud, p.plan.path, spray, p.coating);
  const sp::FilmModel m = sp::filmModel(p.cloud, geometry(p, spray), p.plan.path, spray, p.coating);
  ASSERT_GT(m.samples.size(), 1000u);
  ASSERT_GT(m.segments.size(), 100u);
  // Every facing point's area is on some sample, and nothing else.
  double facing = 0, sampled = 0;
  for (std::size_t i = 0; i < p.cloud.size(); ++i)
    if (sim.on_surface[i] && !sim.wall[i]) facing += sim.area_mm2[i];
  for (double a : m.area_mm2) sampled += a;
  EXPECT_NEAR(sampled, facing, 1e-6 * facing);
  auto expectSame = [&](const sp::CoatingResult& c, const Eigen::VectorXd& predicted) {
    std::size_t checked = 0;
    for (std::size_t r = 0; r < m.samples.size(); ++r) {
      const double want = c.thickness_um[m.samples[r]];
      if (want <= 0) continue;
      ++checked;
      ASSERT_NEAR(predicted[static_cast<Eigen::Index>(r)], want, 1e-4 * want + 1e-6) << "sample " << r;
    }
    EXPECT_GT(checked, m.samples.size() / 2);
  };
  expectSame(sim, m.film(m.dwell()));
  // Other speeds: every other segment at 450 mm/s; the film is linear in the dwell times.
  sp::ToolPath faster = p.plan.path;
  Eigen::VectorXd dwell = m.dwell();
  for (std::size_t j = 0; j < m.segments.size(); j += 2) {
    faster.passes[m.segments[j].pass].waypoints[m.segments[j].waypoint].speed_mm_s = 450;
    dwell[static_cast<Eigen::Index>(j)] = m.segments[j].length_mm / 450;
  }
  expectSame(sp::simulateCoating(p.cloud, faster, spray, p.coating), m.film(dwell));
}

TEST(FilmOptimisation, SpeedsKeepTheirLimitsAndEvenTheWholeSurface) {
  for (const std::string part : {"door", "curved"}) {
    SCOPED_TRACE(part);
    Planned p = planned(part);
    const sp::SprayModel spray;
    const sp::CoatingResult before = sp::simulateCoating(p.cloud, p.plan.path, spray, p.coating);
    const sp::FilmModel m = sp::filmModel(p.cloud, geometry(p, spray), p.plan.path, spray, p.coating);
    sp::SpeedOptions so;
    so.min_speed_mm_s = 150, so.max_speed_mm_s = 600, so.max_accel_mm_s2 = 2000;
    const sp::SpeedResult s = sp::optimiseSpeeds(m, p.plan.path, p.plan.gun_speed_mm_s, so);
    EXPECT_LT(s.rms_after_um, 0.8 * s.rms_before_um);
    EXPECT_GT(s.max_speed_used_mm_s - s.min_speed_used_mm_s, 10.0);  // the speeds do vary
    sp::ToolPath path = p.plan.path;
    sp::applySpeeds(path, m, s);
    // Every spraying segment within the range; between consecutive segments of a pass the speed
    // changes no faster than the limit allows over the half-lengths between their midpoints.
    std::size_t pairs = 0;
    for (const auto& pass : path.passes) {
      const auto& ws = pass.waypoints;
      double prev_v = 0, prev_len = 0;
      for (std::size_t i = 0; i + 1 < ws.size(); ++i) {
        const double len = (ws[i + 1].position - ws[i].position).norm();
        if (!(len > 1e-9)) continue;
        const double v = ws[i].speed_mm_s > 0 ? ws[i].speed_mm_s : p.plan.gun_speed_mm_s;
        if (ws[i].spray) {
          ASSERT_GE(v, so.min_speed_mm_s - 1e-9);
          ASSERT_LE(v, so.max_speed_mm_s + 1e-9);
        }
        if (prev_v > 0) {
          ++pairs;
          ASSERT_LE(std::abs(v * v - prev_v * prev_v), 2 * so.max_accel_mm_s2 * (len + prev_len) / 2 * (1 + 1e-9) + 1e-9)
              << "waypoint " << i << ": " << prev_v << " -> " << v << " mm/s";
        }
        prev_v = v, prev_len = len;
      }
    }
    EXPECT_GT(pairs, 100u);
    // Measured afresh by the simulation: the whole facing surface nearer the target.
    const sp::CoatingResult after = sp::simulateCoating(p.cloud, path, spray, p.coating);
    EXPECT_GT(within10(after, s.target_um), within10(before, s.target_um) + 0.03);
    // Deterministic.
    const sp::SpeedResult again = sp::optimiseSpeeds(m, p.plan.path, p.plan.gun_speed_mm_s, so);
    EXPECT_EQ(again.speed_mm_s, s.speed_mm_s);
  }
}

// The rim rows sit on the part's outline, one at each corner (the door's, from its known size and
// the scan's part pose), add no area, and leave the cube rows as they were.
TEST(FilmOptimisation, RimSamplesSitOnTheOutlineAndTheCorners) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.yaw_deg = 23;
  const sp::SynthScan scan = sp::synthesize(sp::makePart("door"), so);
  Planned p;
  p.cloud = scan.cloud;
  p.plan = sp::plan(p.cloud);
  p.coating.gun_speed_mm_s = p.plan.gun_speed_mm_s;
  const sp::SprayModel spray;
  const sp::CoatingGeometry g = geometry(p, spray);
  sp::FilmModelOptions plain;
  plain.rim_samples = false;
  const sp::FilmSamples cubes = sp::filmSamples(p.cloud, g, plain), all = sp::filmSamples(p.cloud, g);
  ASSERT_GT(all.samples.size(), cubes.samples.size() + 100);  // the rim of 2.2 m in 8 mm cubes
  EXPECT_TRUE(std::equal(cubes.samples.begin(), cubes.samples.end(), all.samples.begin()));
  EXPECT_TRUE(std::equal(cubes.area_mm2.begin(), cubes.area_mm2.end(), all.area_mm2.begin()));
  const Eigen::Isometry3d to_part = scan.part_to_base.inverse();
  std::array<double, 4> corner_gap{1e9, 1e9, 1e9, 1e9};
  for (std::size_t r = cubes.samples.size(); r < all.samples.size(); ++r) {
    EXPECT_EQ(all.area_mm2[r], 0);
    EXPECT_EQ(all.interior[r], 0);
    const Eigen::Vector3d q = to_part * p.cloud.points[all.samples[r]].cast<double>();
    // On the outline (|u| = 300 or |v| = 250) within two pitches.
    EXPECT_LT(std::min(300 - std::abs(q.x()), 250 - std::abs(q.y())), 4.0) << q.transpose();
    const std::size_t quadrant = (q.x() > 0 ? 1 : 0) + (q.y() > 0 ? 2 : 0);  // the corner on its side
    corner_gap[quadrant] = std::min(corner_gap[quadrant], std::hypot(std::abs(q.x()) - 300, std::abs(q.y()) - 250));
  }
  for (int c = 0; c < 4; ++c) EXPECT_LT(corner_gap[c], 4.0) << "corner " << c;
}

// The floor lifts the thinnest point of the film, measured afresh by the simulation, at a little
// RMS: an L-shaped panel's outer corners, where a cube's sample (its centroid a few mm inside)
// does not see how thin the film gets.
TEST(FilmOptimisation, TheFloorLiftsTheThinnestPoint) {
  Planned p = planned("lshape");
  const sp::SprayModel spray;
  const sp::CoatingGeometry g = geometry(p, spray);
  const sp::FilmModel m = sp::filmModel(p.cloud, g, p.plan.path, spray, p.coating);
  sp::SpeedOptions plain;
  plain.floor_weight = 0;
  const sp::SpeedOptions floor;
  struct Film {
    sp::SpeedResult speeds;
    sp::CoatingResult sim;
  };
  auto solve = [&](const sp::SpeedOptions& so) {
    sp::ToolPath path = p.plan.path;
    Film f{sp::optimiseSpeeds(m, path, p.plan.gun_speed_mm_s, so), {}};
    sp::applySpeeds(path, m, f.speeds);
    f.sim = sp::simulateCoating(p.cloud, path, spray, p.coating);
    return f;
  };
  const Film a = solve(plain), b = solve(floor);
  const double target = a.speeds.target_um;
  ASSERT_EQ(b.speeds.target_um, target);
  RecordProperty("min_plain", std::to_string(a.sim.surface.min_um / target));
  RecordProperty("min_floor", std::to_string(b.sim.surface.min_um / target));
  EXPECT_GT(b.sim.surface.min_um, a.sim.surface.min_um + 0.02 * target);
  EXPECT_GE(b.sim.surface.min_um, floor.floor * 0.85 * target);
  EXPECT_LT(b.speeds.rms_after_um, 1.5 * a.speeds.rms_after_um);
}

TEST(FilmOptimisation, OptionsAreChecked) {
  sp::SpeedOptions o;
  o.max_speed_mm_s = 50;  // below the minimum
  EXPECT_THROW(o.validate(), sp::Error);
  o = {};
  o.max_accel_mm_s2 = 0;
  EXPECT_THROW(o.validate(), sp::Error);
  sp::FilmModelOptions f;
  f.sample_spacing_mm = 0;
  EXPECT_THROW(f.validate(), sp::Error);
  o = {};
  o.floor = 1.5;
  EXPECT_THROW(o.validate(), sp::Error);
  o = {};
  o.floor_weight = -1;
  EXPECT_THROW(o.validate(), sp::Error);
}
