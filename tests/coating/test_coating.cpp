// Film-thickness simulation against closed forms (cross-profile, superposition, conservation of
// paint), a brute-force O(points × samples) reference, an occlusion case with an analytic shadow,
// and the area-weighted figures.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "support/raster_truth.hpp"
#include "spraypath/coating.hpp"
#include "spraypath/error.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;
using raster_truth::planeGrid;
using raster_truth::straightPass;

namespace {
constexpr double kH = 110;
sp::CoatingOptions options() {
  sp::CoatingOptions o;
  o.standoff_mm = kH;
  o.gun_speed_mm_s = 300;
  return o;
}
// Thickness at the grid point nearest (x, y).
float at(const sp::PointCloud& c, const sp::CoatingResult& r, double x, double y) {
  std::size_t best = 0;
  double bd = 1e300;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double d = std::hypot(c.points[i].x() - x, c.points[i].y() - y);
    if (d < bd) bd = d, best = i;
  }
  return r.thickness_um[best];
}
}  // namespace

TEST(Coating, StraightPassGivesTheClosedFormCrossProfile) {
  for (const sp::SprayModel& m : [] {
         sp::SprayModel b;
         sp::SprayModel d;
         d.kind = sp::SprayModelKind::double_beta;
         d.semi_axis_y_mm = 125, d.semi_axis_x_mm = 70, d.beta1 = 2.0, d.beta2 = 3.0;
         sp::SprayModel flat;
         flat.beta = 1.5;
         return std::vector<sp::SprayModel>{b, d, flat};
       }()) {
    const sp::PointCloud grid = planeGrid(-10, 10, -140, 140, 1);
    sp::ToolPath path;
    path.passes.push_back(straightPass(-400, 400, 0, kH));
    const sp::CoatingResult r = sp::simulateCoating(grid, path, m, options());
    const double peak = m.crossProfile(0, 300) * 1000;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      if (std::abs(grid.points[i].x()) > 0.1f) continue;
      const double y = grid.points[i].y(), want = m.crossProfile(y, 300) * 1000;
      EXPECT_NEAR(r.thickness_um[i], want, std::max(0.01 * want, 0.002 * peak)) << toString(m.kind) << " y " << y;
    }
  }
}

// filmAt, for a few points rather than a cloud (a probe up a wall): the same closed form across
// the pass, and nothing on a face turned away from the gun.
TEST(Coating, FilmAtAFewPointsGivesTheClosedFormCrossProfile) {
  const sp::SprayModel m;
  sp::ToolPath path;
  path.passes.push_back(straightPass(-400, 400, 0, kH));
  // The pass sprays down (−z) at height kH over z = 0: points across it on that plane.
  std::vector<Eigen::Vector3d> points, normals;
  for (double y = -140; y <= 140; y += 10) points.emplace_back(0, y, 0), normals.emplace_back(0, 0, 1);
  points.emplace_back(0, 0, 0), normals.emplace_back(0, 0, -1);  // faces away from the gun
  const std::vector<double> um = sp::filmAt(points, normals, path, m, options());
  ASSERT_EQ(um.size(), points.size());
  const double peak = m.crossProfile(0, 300) * 1000;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const double want = m.crossProfile(points[i].y(), 300) * 1000;
    EXPECT_NEAR(um[i], want, std::max(0.01 * want, 0.002 * peak)) << "y " << points[i].y();
  }
  EXPECT_EQ(um.back(), 0.0);
  EXPECT_THROW((void)sp::filmAt(points, {}, path, m, options()), sp::Error);
}

TEST(Coating, TwoPassesAddUp) {
  const sp::SprayModel m;
  const sp::PointCloud grid = planeGrid(-5, 5, -200, 300, 2);
  for (double a : {80.0, 133.125}) {
    sp::ToolPath path;
    path.passes.push_back(straightPass(-400, 400, 0, kH));
    path.passes.push_back(straightPass(400, -400, a, kH));  // the way back, boustrophedon
    const sp::CoatingResult r = sp::simulateCoating(grid, path, m, options());
    for (std::size_t i = 0; i < grid.size(); ++i) {
      if (std::abs(grid.points[i].x()) > 0.1f) continue;
      const double y = grid.points[i].y();
      const double want = (m.crossProfile(y, 300) + m.crossProfile(y - a, 300)) * 1000;
      EXPECT_NEAR(r.thickness_um[i], want, std::max(0.01 * want, 0.002 * m.crossProfile(0, 300) * 1000)) << y;
    }
  }
}

TEST(Coating, EachPassLaysItsBrushsFlow) {
  // A surface pass and a hole-edge pass 133 mm beside it, the hole's brush at half the surface
  // brush's fluid flow (flow_scale): the film is the closed-form profile of each, the second halved.
  const sp::SprayModel m;
  const sp::PointCloud grid = planeGrid(-5, 5, -200, 300, 2);
  sp::ToolPath path;
  path.passes.push_back(straightPass(-400, 400, 0, kH));
  path.passes.push_back(straightPass(400, -400, 133, kH));
  path.passes.back().kind = sp::PassKind::edge, path.passes.back().hole = true;
  sp::CoatingOptions o = options();
  o.flow_scale = {1, 0.8, 0.5};
  const sp::CoatingResult r = sp::simulateCoating(grid, path, m, o);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (std::abs(grid.points[i].x()) > 0.1f) continue;
    const double y = grid.points[i].y();
    const double want = (m.crossProfile(y, 300) + 0.5 * m.crossProfile(y - 133, 300)) * 1000;
    EXPECT_NEAR(r.thickness_um[i], want, std::max(0.01 * want, 0.002 * m.crossProfile(0, 300) * 1000)) << y;
  }
  o.flow_scale[2] = 0;
  EXPECT_THROW(o.validate(), sp::Error);
}

TEST(Coating, DepositedVolumeIsFlowTimesSprayTime) {
  // A large plane catches every drop: Σ T·A = Q·t. Also on a plane tilted 30° under a vertical
  // gun (the projection factors conserve paint) and with per-waypoint speeds.
  const sp::SprayModel m;
  for (double tilt_deg : {0.0, 30.0}) {
    sp::PointCloud plane = planeGrid(-400, 400, -450, 400, 2, false);
    const double t = tilt_deg * std::numbers::pi / 180;
    for (auto& p : plane.points) p.z() = static_cast<float>(std::tan(t) * p.y());
    sp::ToolPath path;
    path.passes.push_back(straightPass(-150, 150, 0, kH, 250));
    path.passes.push_back(straightPass(150, -150, 110, kH, 400));
    for (auto& w : path.passes[1].waypoints) w.position.z() += std::tan(t) * 110;
    sp::CoatingOptions o = options();
    o.depth_mm = 250;  // the tilted plane falls away from the gun: its far side is 320 mm deep
    const sp::CoatingResult r = sp::simulateCoating(plane, path, m, o);
    EXPECT_NEAR(r.spray_time_s, 300.0 / 250 + 300.0 / 400, 1e-9);
    EXPECT_NEAR(r.sprayed_volume_mm3, m.flowMm3PerS() * r.spray_time_s, 1e-6);
    EXPECT_NEAR(r.deposited_volume_mm3 / r.sprayed_volume_mm3, 1.0, 0.005) << "tilt " << tilt_deg;
  }
}

TEST(Coating, MatchesABruteForceReferenceOnACurvedSurface) {
  // Random curved patch, a wavy pass with a tilting gun; every (point, sample) pair evaluated
  // with the model's own pow-based rate.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  sp::PointCloud c;
  for (double y = -150; y <= 150; y += 3)
    for (double x = -200; x <= 200; x += 3) {
      const double z = 0.0015 * x * x - 0.001 * y * y + 0.3 * u(rng);
      c.points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
      Eigen::Vector3d n(-0.003 * x, 0.002 * y, 1);
      n.normalize();
      c.normals.push_back(n.cast<float>());
    }
  sp::ToolPath path;
  sp::Pass pass;
  for (int i = 0; i <= 40; ++i) {
    const double x = -180 + 9 * i, y = 30 * std::sin(i / 6.0);
    const Eigen::Vector3d axis = Eigen::Vector3d(0.2 * std::sin(i / 5.0), 0.1, -1).normalized();
    Eigen::Matrix3d r;
    r.col(2) = axis;
    r.col(0) = (Eigen::Vector3d::UnitX() - axis * axis.x()).normalized();
    r.col(1) = r.col(2).cross(r.col(0));
    sp::Waypoint w;
    w.position = Eigen::Vector3d(x, y, 0.0015 * x * x + 100 + 10 * std::cos(i / 4.0));
    w.orientation = Eigen::Quaterniond(r);
    w.spray = i < 40 && i != 17;  // one gun-off segment
    w.speed_mm_s = i < 20 ? 0 : 450;
    pass.waypoints.push_back(w);
  }
  path.passes.push_back(pass);
  const sp::SprayModel m;
  sp::CoatingOptions o = options();
  o.step_mm = 2;
  const sp::CoatingResult r = sp::simulateCoating(c, path, m, o);

  std::vector<double> want(c.size(), 0);
  const double dmax = kH * 1.5;
  for (std::size_t i = 0; i + 1 < pass.waypoints.size(); ++i) {
    const auto& a = pass.waypoints[i];
    const auto& b = pass.waypoints[i + 1];
    if (!a.spray) continue;
    const double len = (b.position - a.position).norm(), v = a.speed_mm_s > 0 ? a.speed_mm_s : 300;
    const int k = static_cast<int>(std::ceil(len / 2));
    for (int s = 0; s < k; ++s) {
      const double t = (s + 0.5) / k;
      const Eigen::Vector3d g = a.position + t * (b.position - a.position);
      const Eigen::Matrix3d rot = a.orientation.slerp(t, b.orientation).toRotationMatrix();
      for (std::size_t p = 0; p < c.size(); ++p) {
        const Eigen::Vector3d l = c.points[p].cast<double>() - g, n = c.normals[p].cast<double>();
        const double d = l.dot(rot.col(2));
        if (d <= 0 || d > dmax || -l.dot(n) <= 0) continue;
        const double q = m.rate(l.dot(rot.col(0)) * kH / d, l.dot(rot.col(1)) * kH / d);
        const double cos_t = d / l.norm(), cos_g = -l.dot(n) / l.norm();
        want[p] += q * std::pow(kH / l.norm(), 2) * cos_g / std::pow(cos_t, 3) * len / k / v * 1000;
      }
    }
  }
  double peak = 0;
  for (double w : want) peak = std::max(peak, w);
  ASSERT_GT(peak, 0);
  for (std::size_t p = 0; p < c.size(); ++p) ASSERT_NEAR(r.thickness_um[p], want[p], 0.002 * peak + 0.005 * want[p]) << p;
}

TEST(Coating, OcclusionShadowsThePlaneUnderARaisedPlate) {
  // A 100 × 100 mm plate 40 mm above a large plane; a pass straight over the plate. With
  // occlusion, a point of the plane gets paint only from the gun samples whose ray to it misses the
  // plate (checked analytically: where the ray crosses z = 40).
  sp::PointCloud c = planeGrid(-250, 250, -250, 250, 2.5);
  const std::size_t lower = c.size();
  for (double y = -50; y <= 50 + 1e-9; y += 2.5)
    for (double x = -50; x <= 50 + 1e-9; x += 2.5) c.points.emplace_back(x, y, 40.f), c.normals.emplace_back(0.f, 0.f, 1.f);
  const double gz = kH + 40;
  sp::ToolPath path;
  path.passes.push_back(straightPass(-200, 200, 0, gz));
  const sp::SprayModel m;
  sp::CoatingOptions o = options();
  o.depth_mm = 60;
  o.step_mm = 5;
  const sp::CoatingResult open = sp::simulateCoating(c, path, m, o);
  o.occlusion = true;
  const sp::CoatingResult shut = sp::simulateCoating(c, path, m, o);
  EXPECT_GT(shut.occluded_pairs, 0u);
  std::size_t checked = 0, agree = 0, dark = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.points[i].cast<double>();
    if (i >= lower) {  // the plate itself sees the gun everywhere
      EXPECT_NEAR(shut.thickness_um[i], open.thickness_um[i], 1e-3 * open.thickness_um[i] + 1e-6);
      continue;
    }
    double want = 0;
    bool near_edge = false;
    for (double gx = -197.5; gx < 200; gx += 5) {  // the simulator's samples: midpoints of 5 mm pieces
      const Eigen::Vector3d g(gx, 0, gz), l = p - g;
      const double f = (gz - 40) / gz;  // where the ray crosses the plate's plane
      const Eigen::Vector3d x = g + f * l;
      const double margin = std::min(50 - std::abs(x.x()), 50 - std::abs(x.y()));
      near_edge |= std::abs(margin) < 4;
      if (margin > 0) continue;  // blocked by the plate
      const double d = -l.z();
      want += m.rate(l.x() * kH / d, l.y() * kH / d) * (kH * kH) * d / (d * d * d) * 5 / 300 * 1000;
    }
    if (near_edge) continue;
    ++checked;
    if (want == 0) ++dark;
    if (std::abs(shut.thickness_um[i] - want) <= 0.002 * (1 + want)) ++agree;
  }
  EXPECT_GT(dark, 300u);  // a real shadow exists
  EXPECT_GE(static_cast<double>(agree), 0.995 * static_cast<double>(checked)) << agree << " of " << checked;
  // Without occlusion the shadowed points are painted through the plate.
  EXPECT_GT(at(c, open, 0, 20), 1.f);
  EXPECT_EQ(at(c, shut, 0, 20), 0.f);
}

TEST(Coating, OcclusionIsExactOnAnOpenPlane) {
  const sp::PointCloud c = planeGrid(-200, 200, -200, 200, 2);
  sp::ToolPath path;
  path.passes.push_back(straightPass(-150, 150, 0, kH));
  path.passes.push_back(straightPass(150, -150, 120, kH));
  sp::CoatingOptions o = options();
  const sp::CoatingResult a = sp::simulateCoating(c, path, sp::SprayModel{}, o);
  o.occlusion = true;
  const sp::CoatingResult b = sp::simulateCoating(c, path, sp::SprayModel{}, o);
  const sp::CoatingResult b2 = sp::simulateCoating(c, path, sp::SprayModel{}, o);
  EXPECT_EQ(b.occluded_pairs, 0u);
  EXPECT_EQ(a.pairs, b.pairs);
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_NEAR(a.thickness_um[i], b.thickness_um[i], 1e-4f * (1 + a.thickness_um[i]));
    EXPECT_EQ(b.thickness_um[i], b2.thickness_um[i]);  // deterministic bit for bit
  }
}

TEST(Coating, FiguresAreAreaWeighted) {
  // Thickness 10 on a quarter of the area, 20 on the rest; the 10-region is sampled 4× denser.
  std::vector<float> t, area;
  for (int i = 0; i < 400; ++i) t.push_back(10), area.push_back(0.25f);  // 100 mm²
  for (int i = 0; i < 300; ++i) t.push_back(20), area.push_back(1.f);    // 300 mm²
  const sp::CoatingFigures f = sp::coatingFigures(t, area);
  EXPECT_EQ(f.points, 700u);
  EXPECT_NEAR(f.area_mm2, 400, 1e-9);
  EXPECT_NEAR(f.mean_um, 17.5, 1e-9);
  EXPECT_NEAR(f.std_um, std::sqrt(0.25 * 7.5 * 7.5 + 0.75 * 2.5 * 2.5), 1e-9);
  EXPECT_NEAR(f.cv, f.std_um / 17.5, 1e-12);
  EXPECT_EQ(f.min_um, 10);
  EXPECT_EQ(f.max_um, 20);
  EXPECT_DOUBLE_EQ(f.within_10pct, 0.0);  // 17.5 ± 1.75 holds neither value
  EXPECT_DOUBLE_EQ(f.below_50pct, 0.0);
  const sp::CoatingFigures g = sp::coatingFigures(t, area, {}, 20);
  EXPECT_DOUBLE_EQ(g.within_10pct, 0.75);
  EXPECT_DOUBLE_EQ(g.reference_um, 20);
  const sp::CoatingFigures h = sp::coatingFigures(t, area, {}, 25);
  EXPECT_DOUBLE_EQ(h.below_50pct, 0.25);
  std::vector<std::uint8_t> mask(700, 0);
  mask[699] = 1;
  EXPECT_EQ(sp::coatingFigures(t, area, mask).mean_um, 20);
}

TEST(Coating, AreasDoNotDependOnScanDensity) {
  // Half the plane scanned at 1 mm, half at 2 mm: each point's area follows its own density.
  sp::PointCloud c = planeGrid(-150, -0.5, -100, 100, 1);
  const sp::PointCloud coarse = planeGrid(0.5, 150, -100, 100, 2);
  c.points.insert(c.points.end(), coarse.points.begin(), coarse.points.end());
  c.normals.insert(c.normals.end(), coarse.normals.begin(), coarse.normals.end());
  sp::ToolPath path;
  path.passes.push_back(straightPass(-100, 100, 0, kH));
  const sp::CoatingResult r = sp::simulateCoating(c, path, sp::SprayModel{}, options());
  double fine = 0, thick = 0;
  for (std::size_t i = 0; i < c.size(); ++i) (c.points[i].x() < 0 ? fine : thick) += r.area_mm2[i];
  EXPECT_NEAR(fine, 150 * 200, 0.03 * 150 * 200);
  EXPECT_NEAR(thick, 150 * 200, 0.03 * 150 * 200);
}

TEST(Coating, InteriorExcludesABandAlongTheRim) {
  const sp::PointCloud c = planeGrid(-200, 200, -150, 150, 2);
  sp::ToolPath path;
  path.passes.push_back(straightPass(-300, 300, 0, kH));
  const sp::CoatingResult r = sp::simulateCoating(c, path, sp::SprayModel{}, options());
  EXPECT_DOUBLE_EQ(r.interior_distance_mm, 62.5);
  EXPECT_GT(r.rim_points, 500u);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double rim = std::min({200 - std::abs(c.points[i].x()), 150 - std::abs(c.points[i].y())});
    if (rim > 66) {
      EXPECT_EQ(r.interior[i], 1) << c.points[i].transpose();
    } else if (rim < 59) {
      EXPECT_EQ(r.interior[i], 0) << c.points[i].transpose();
    }
  }
}

TEST(Coating, EstimatesNormalsWhenTheCloudHasNone) {
  sp::PointCloud c = planeGrid(-200, 200, -200, 200, 2, false);
  sp::ToolPath path;
  path.passes.push_back(straightPass(-300, 300, 0, kH));
  const sp::CoatingResult r = sp::simulateCoating(c, path, sp::SprayModel{}, options());
  EXPECT_NEAR(at(c, r, 0, 0), sp::SprayModel{}.crossProfile(0, 300) * 1000, 0.01 * sp::SprayModel{}.crossProfile(0, 300) * 1000);
  EXPECT_NEAR(at(c, r, 0, 60), sp::SprayModel{}.crossProfile(60, 300) * 1000,
              0.01 * sp::SprayModel{}.crossProfile(60, 300) * 1000);
}

TEST(Coating, EstimatedNormalsFaceTheGunWhateverTheSensorSide) {
  // A scan whose sensor sat below the part (a PCD VIEWPOINT outside its box) orients the part frame
  // towards the sensor; paint still comes from the gun above: the same closed-form film. (A coarse
  // resample of rosi's table, whose viewpoint 0 0 0 fell just outside it, got 9 % of its area
  // painted instead of 88 %.)
  for (const double z : {-500.0, 500.0}) {
    sp::PointCloud c = planeGrid(-200, 200, -200, 200, 2, false);
    c.sensor_origin = Eigen::Vector3d(0, 0, z);
    sp::ToolPath path;
    path.passes.push_back(straightPass(-300, 300, 0, kH));
    const sp::CoatingResult r = sp::simulateCoating(c, path, sp::SprayModel{}, options());
    const double want = sp::SprayModel{}.crossProfile(0, 300) * 1000;
    EXPECT_NEAR(at(c, r, 0, 0), want, 0.01 * want) << "sensor at z " << z;
  }
}

TEST(Coating, Errors) {
  const sp::PointCloud c = planeGrid(-10, 10, -10, 10, 1);
  sp::ToolPath path;
  path.passes.push_back(straightPass(-300, 300, 0, kH));
  for (auto& w : path.passes[0].waypoints) w.spray = false;
  try {
    (void)sp::simulateCoating(c, path, sp::SprayModel{}, options());
    FAIL();
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("never switches the gun on"), std::string::npos);
  }
  EXPECT_THROW((void)sp::simulateCoating(sp::PointCloud{}, path, sp::SprayModel{}), sp::Error);
  sp::CoatingOptions o;
  o.gun_speed_mm_s = 0;
  EXPECT_THROW((void)sp::simulateCoating(c, path, sp::SprayModel{}, o), sp::Error);
}

// ---- Acceptance on planned paths (synthetic parts, 2 mm scan pitch, noise 0.1 mm, yaw 20°) ----
namespace {
sp::PlanResult planAndCoat(const std::string& part, sp::PlanOptions o) {
  sp::ScannerOptions so;
  so.yaw_deg = 20, so.noise_mm = 0.1, so.x_pitch_mm = 2, so.frame_pitch_mm = 2, so.seed = 5;
  const sp::SynthScan scan = sp::synthesize(sp::makePart(part), so);
  o.simulate = true;
  return sp::plan(scan.cloud, o);
}
}  // namespace

TEST(CoatingAcceptance, FlatDoorWithAutomaticInterval) {
  sp::PlanOptions o;
  o.auto_interval = true;
  o.edges.mode = sp::EdgeMode::off;
  const sp::PlanResult raster = planAndCoat("door", o);
  ASSERT_TRUE(raster.coating && raster.spacing);
  const auto& in = raster.coating->interior_figures;
  EXPECT_LE(in.cv, 0.05);
  EXPECT_GE(in.within_10pct, 0.95);
  // The planned interval is one the optimiser admits, and no fewer passes would do.
  EXPECT_LE(sp::rasterCv(o.spray, raster.interval_used_mm), o.spacing.tolerance + 1e-6);
  EXPECT_LE(raster.interval_used_mm, raster.spacing->interval_mm + 1e-9);

  o.edges.mode = sp::EdgeMode::after;  // the default: edge passes on
  const sp::PlanResult full = planAndCoat("door", o);
  const auto& f = full.coating->surface;
  EXPECT_GE(f.min_um, 0.7 * f.mean_um) << "min " << f.min_um << " mean " << f.mean_um;
  EXPECT_LE(full.coating->interior_figures.cv, 0.05);
  EXPECT_GE(full.coating->interior_figures.within_10pct, 0.95);
  RecordProperty("door_interior_cv", std::to_string(in.cv));
  RecordProperty("door_edges_min_over_mean", std::to_string(f.min_um / f.mean_um));
}

TEST(CoatingAcceptance, TargetThicknessSetsTheGunSpeed) {
  sp::PlanOptions o;
  o.auto_interval = true;
  o.edges.mode = sp::EdgeMode::off;
  o.target_thickness_um = 40;
  o.spray.deposition_rate_ml_min = 45;
  const sp::PlanResult r = planAndCoat("door", o);
  EXPECT_NEAR(r.gun_speed_mm_s, 45 * 1000.0 / 60 / (0.040 * r.interval_used_mm), 1e-9);
  for (const auto& p : r.path.passes)
    for (const auto& w : p.waypoints) EXPECT_EQ(w.speed_mm_s, r.gun_speed_mm_s);
  EXPECT_NEAR(r.coating->interior_figures.mean_um, 40, 0.03 * 40);  // the interior mean is the target
  EXPECT_GE(r.coating->interior_figures.within_10pct, 0.95);
}

TEST(CoatingAcceptance, CurvedRaisedAndSaddleInteriorCv) {
  for (const std::string part : {"curved", "raised", "saddle"}) {
    const sp::PlanResult r = planAndCoat(part, sp::PlanOptions{});
    ASSERT_TRUE(r.coating);
    EXPECT_LE(r.coating->interior_figures.cv, 0.10) << part;
    EXPECT_GT(r.coating->interior_figures.points, 1000u) << part;
    EXPECT_GT(r.coating->deposited_volume_mm3, 0.3 * r.coating->sprayed_volume_mm3) << part;
    RecordProperty(part + "_interior_cv", std::to_string(r.coating->interior_figures.cv));
  }
}

TEST(Coating, StrayPointsAreLeftOutOfTheFigures) {
  // A 2 mm grid with five points displaced 12 mm below or above it (range outliers SOR can miss).
  sp::PointCloud c = planeGrid(-200, 200, -150, 150, 2, false);
  const std::size_t n = c.size();
  for (std::size_t k = 0; k < 5; ++k) c.points[n / 7 * (k + 1) + 3].z() += k % 2 ? 12.f : -12.f;
  sp::ToolPath path;
  for (int j = -2; j <= 2; ++j) path.passes.push_back(straightPass(-350, 350, j * 100.0, kH));
  const sp::CoatingResult r = sp::simulateCoating(c, path, sp::SprayModel{}, options());
  EXPECT_EQ(r.off_surface_points, 5u);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(r.on_surface[n / 7 * (k + 1) + 3], 0);
  const sp::Diagnostic* off = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::off_surface_points);
  ASSERT_NE(off, nullptr);
  EXPECT_EQ(off->figures.at("points"), 5);
  EXPECT_NE(off->message.find("5 point(s) lie off the surface"), std::string::npos);
  EXPECT_EQ(r.surface.points, n - 5);
}

// Streaks of mixed pixels hanging below the rim of a plate (points every 2 mm down the line of
// sight, as a line scanner leaves them): they are not surface, and the rim beside them keeps the
// film the clean plate gets (estimated normals: one shared per cell would tilt with them).
TEST(Coating, MixedPixelStreaksBelowARimAreNotSurface) {
  const sp::PointCloud clean = planeGrid(-200, 200, -150, 150, 2, false);
  sp::PointCloud c = clean;
  for (double y : {-101.0, -41.0, 19.0, 79.0})
    for (int k = 1; k <= 6; ++k)
      c.points.emplace_back(200.f + 0.1f * static_cast<float>(k), static_cast<float>(y), -2.f * static_cast<float>(k));
  sp::ToolPath path;
  for (int j = -2; j <= 2; ++j) path.passes.push_back(straightPass(-350, 350, j * 100.0, kH));
  const sp::CoatingResult want = sp::simulateCoating(clean, path, sp::SprayModel{}, options());
  const sp::CoatingResult got = sp::simulateCoating(c, path, sp::SprayModel{}, options());
  EXPECT_EQ(got.surface.points, clean.size());  // every streak point off the surface or a wall
  EXPECT_NEAR(got.surface.min_um, want.surface.min_um, 0.01 * want.surface.min_um);
  EXPECT_NEAR(got.surface.mean_um, want.surface.mean_um, 0.001 * want.surface.mean_um);
  for (std::size_t i = 0; i < clean.size(); ++i)
    if (clean.points[i].x() > 195) {
      ASSERT_NEAR(got.thickness_um[i], want.thickness_um[i], 0.01 * want.thickness_um[i]) << i;
    }
}

TEST(Coating, WallsSeenEdgeOnAreFiguredApart) {
  // A box lid seen from above: its top (z = 0, normals up) and one side (x = 200, z in [-100, -2],
  // normals along +x) that a gun held straight down sees edge-on. The side is a wall: it is left
  // out of the surface and interior figures and figured on its own, with a warning; at 90° every
  // point counts again. Also without normals (PCA), where the cells along the fold are mixed.
  for (bool with_normals : {true, false}) {
    sp::PointCloud c = planeGrid(-200, 200, -200, 200, 2, with_normals);
    const std::size_t top = c.size();
    for (double z = -100; z <= -2 + 1e-9; z += 2)
      for (double y = -200; y <= 200 + 1e-9; y += 2) {
        c.points.emplace_back(200.f, static_cast<float>(y), static_cast<float>(z));
        if (with_normals) c.normals.emplace_back(1.f, 0.f, 0.f);
      }
    const std::size_t side = c.size() - top;
    sp::ToolPath path;
    for (int j = -2; j <= 2; ++j) path.passes.push_back(straightPass(-350, 350, j * 100.0, kH));
    sp::CoatingOptions o = options();
    o.depth_mm = 200;  // the whole side is within reach
    const sp::CoatingResult r = sp::simulateCoating(c, path, sp::SprayModel{}, o);
    std::vector<std::uint8_t> top_only(c.size(), 0);
    std::fill(top_only.begin(), top_only.begin() + static_cast<std::ptrdiff_t>(top), 1);
    if (with_normals) {
      EXPECT_EQ(r.walls.points, side);
      EXPECT_EQ(r.surface.points, top);
      const sp::CoatingFigures want = sp::coatingFigures(r.thickness_um, r.area_mm2, top_only);
      EXPECT_DOUBLE_EQ(r.surface.mean_um, want.mean_um);
      EXPECT_DOUBLE_EQ(r.surface.below_50pct, want.below_50pct);
    } else {  // within a PCA cell (6 mm) of the fold either way
      EXPECT_NEAR(static_cast<double>(r.walls.points), static_cast<double>(side), 0.06 * static_cast<double>(side));
      EXPECT_NEAR(static_cast<double>(r.surface.points), static_cast<double>(top), 0.02 * static_cast<double>(top));
    }
    EXPECT_EQ(r.walls.reference_um, r.surface.reference_um);
    EXPECT_LT(r.walls.mean_um, 0.5 * r.surface.mean_um);  // seen edge-on: little paint
    const sp::Diagnostic* walls = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::walls);
    ASSERT_NE(walls, nullptr);
    EXPECT_EQ(walls->figures.at("points"), static_cast<double>(r.walls.points));
    EXPECT_DOUBLE_EQ(walls->figures.at("share"), r.walls.area_mm2 / (r.walls.area_mm2 + r.surface.area_mm2));
    EXPECT_EQ(walls->figures.at("wall_angle_deg"), 75);
    o.wall_angle_deg = 90;
    const sp::CoatingResult all = sp::simulateCoating(c, path, sp::SprayModel{}, o);
    EXPECT_EQ(all.walls.points, 0u);
    EXPECT_EQ(all.surface.points, c.size());
  }
  sp::CoatingOptions bad = options();
  bad.wall_angle_deg = 0;
  EXPECT_THROW(bad.validate(), sp::Error);
}
