// Pass placement by simulation: the plane layouts it tries are the raster's least-CV spacings (a
// brute-force scan of the closed-form raster CV agrees), a layout's paint is the deposition rate
// times its gun-on time and its film the simulation's, and the ranking keeps uniformity first,
// then paint, then cycle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "spraypath/coating.hpp"
#include "spraypath/error.hpp"
#include "spraypath/film_optimisation.hpp"
#include "spraypath/placement.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/spacing.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

TEST(Placement, PlaneLayoutsAreTheLeastCvSpacingsThatFitThePart) {
  const sp::SprayModel model;  // beta, R = 125 mm, β = 2.5
  for (const double length : {600.0, 433.0, 780.0}) {
    SCOPED_TRACE(length);
    const auto n0 = static_cast<std::size_t>(std::ceil(length / 133.125));
    const std::vector<sp::PlacementCandidate> c = sp::planeCandidates(length, n0, model, 0.03);
    ASSERT_GE(c.size(), 2u);
    double least = 1;
    for (std::size_t k = 0; k < c.size(); ++k) {
      const std::size_t n = c[k].planes;
      if (k < 2) {
        EXPECT_EQ(n, n0 + k);
      }
      if (k > 0) {
        EXPECT_GT(n, c[k - 1].planes);
      }
      EXPECT_EQ(c[k].edges, sp::EdgeChoice::configured);
      const double lo = length / static_cast<double>(n), hi = std::min(250.0, length / static_cast<double>(n - 1));
      EXPECT_GE(c[k].spacing_mm, lo - 1e-9);
      EXPECT_LE(c[k].spacing_mm, hi + 1e-9);
      EXPECT_GE(c[k].spacing_mm, 0.6 * 125 * (static_cast<double>(n - 1) / static_cast<double>(n)) - 1e-9);
      // No spacing of the range (every 0.1 mm) gives the raster a CV lower by more than the
      // 0.5 mm grid can miss.
      const double cv = sp::rasterCv(model, c[k].spacing_mm);
      for (double s = lo; s <= hi; s += 0.1) EXPECT_GE(sp::rasterCv(model, s), cv - 2e-3) << s;
      // Beyond n0 + 1, only sweet spots: within the tolerance, each more even than all before.
      if (k >= 2) {
        EXPECT_LE(cv, 0.03);
        EXPECT_LT(cv, least);
      }
      least = std::min(least, cv);
    }
    // The closer sweet spot (raster CV under 3 % below 0.77 R) is among them.
    EXPECT_TRUE(std::any_of(c.begin(), c.end(), [&](const sp::PlacementCandidate& p) {
      return p.spacing_mm < 0.8 * 125 && sp::rasterCv(model, p.spacing_mm) <= 0.03;
    }));
  }
  // The door's 600 mm in 5 planes: near Table I's 133.125 mm sweet spot (CV 1.5 %), not the
  // even 120 mm (CV 5.3 %).
  const std::vector<sp::PlacementCandidate> door = sp::planeCandidates(600, 5, model);
  EXPECT_NEAR(door.front().spacing_mm, 134.5, 2.0);
  EXPECT_LT(sp::rasterCv(model, door.front().spacing_mm), 0.02);
  EXPECT_GT(sp::rasterCv(model, 120), 0.05);
  EXPECT_TRUE(sp::planeCandidates(0, 3, model).empty());
}

TEST(Placement, UniformityFirstThenPaintThenCycle) {
  const sp::PlacementOptions o;  // 1 pp of share, 0.5 pp of CV, 1 % of paint are equal
  sp::PlacementScore base;
  base.within_10pct = 0.95, base.cv = 0.05, base.min_share = 0.9, base.paint_ml = 15, base.cycle_s = 20;
  auto with = [&](double within, double cv, double paint, double cycle) {
    sp::PlacementScore s = base;
    s.within_10pct = within, s.cv = cv, s.paint_ml = paint, s.cycle_s = cycle;
    return s;
  };
  const auto paint = sp::PlacementGoal::uniformity_then_paint, even = sp::PlacementGoal::uniformity;
  EXPECT_TRUE(sp::betterPlacement(with(0.95, 0.03, 20, 30), base, o, paint));   // more even, more paint: even wins
  EXPECT_TRUE(sp::betterPlacement(with(0.98, 0.052, 20, 30), base, o, paint));  // more in tolerance, CV as low
  EXPECT_FALSE(sp::betterPlacement(with(0.98, 0.052, 20, 30), base, o, even));  // uniformity alone: no higher CV at all
  EXPECT_TRUE(sp::betterPlacement(with(0.98, 0.05, 20, 30), base, o, even));
  EXPECT_FALSE(sp::betterPlacement(with(0.98, 0.07, 10, 10), base, o, paint));   // more in tolerance but a CV higher
  EXPECT_TRUE(sp::betterPlacement(with(0.945, 0.052, 12, 30), base, o, paint));  // as even: less paint
  EXPECT_FALSE(sp::betterPlacement(with(0.945, 0.052, 12, 30), base, o, even));  // uniformity alone: a tie keeps b
  EXPECT_TRUE(sp::betterPlacement(with(0.95, 0.05, 15.1, 19), base, o, paint));  // equal paint: the shorter cycle
  EXPECT_FALSE(sp::betterPlacement(with(0.95, 0.05, 15.1, 21), base, o, paint));
  // Uniformity alone never takes a smaller share within ±10 %, however low the CV.
  EXPECT_FALSE(sp::betterPlacement(with(0.949, 0.01, 5, 5), base, o, even));
  EXPECT_TRUE(sp::betterPlacement(with(0.949, 0.01, 5, 5), base, o, paint));
  EXPECT_FALSE(sp::betterPlacement(base, base, o, paint));
  // Both in spec (CV <= 3 %, >= 98 % within ±10 %): paint decides, however much more even the other.
  const sp::PlacementScore good = with(0.99, 0.025, 10, 20), better = with(1.0, 0.005, 20, 20);
  EXPECT_TRUE(sp::betterPlacement(good, better, o, paint));
  EXPECT_TRUE(sp::betterPlacement(better, good, o, even));
  EXPECT_TRUE(sp::betterPlacement(good, with(0.97, 0.02, 5, 5), o, paint));  // in spec beats out of it
  EXPECT_FALSE(sp::betterPlacement(with(0.97, 0.02, 5, 5), good, o, paint));
  sp::PlacementScore thin = good;  // a sample under 80 % of the reference: out of spec
  thin.min_share = 0.7, thin.paint_ml = 1;
  EXPECT_TRUE(sp::betterPlacement(good, thin, o, paint));
  // In spec beats out of spec even where the other is more even by the CV band (the L-shape kept a
  // layout with a CV 0.5 pp lower but a sample at 0.78, over one at 0.87).
  sp::PlacementScore thin_even = with(0.992, 0.0206, 10.7, 16.6), fine = with(0.999, 0.0259, 17.2, 25.1);
  thin_even.min_share = 0.779, fine.min_share = 0.869;
  EXPECT_TRUE(sp::betterPlacement(fine, thin_even, o, paint));
  EXPECT_FALSE(sp::betterPlacement(thin_even, fine, o, paint));
  // An interior CV over 3 % is out of spec, however even the whole (the saddle's outer passes
  // 1.15 spacings out: whole CV 2.8 % and 5 % less paint at the samples, interior 3.2 %; 3.04 %
  // fully simulated, over issue 13's 3 %).
  sp::PlacementScore uneven_interior = with(1.0, 0.0276, 18.56, 20), even_interior = with(1.0, 0.0237, 19.56, 20);
  uneven_interior.interior_cv = 0.0322, even_interior.interior_cv = 0.0211;
  EXPECT_TRUE(sp::betterPlacement(even_interior, uneven_interior, o, paint));
  uneven_interior.interior_cv = 0.029;
  EXPECT_TRUE(sp::betterPlacement(uneven_interior, even_interior, o, paint));  // both in spec: less paint
  // A layout the clearance stage cannot make safe loses to any safe one, however good its film.
  sp::PlacementScore unsafe = better;
  unsafe.safe = false;
  EXPECT_TRUE(sp::betterPlacement(thin, unsafe, o, paint));
  EXPECT_TRUE(sp::betterPlacement(thin, unsafe, o, even));
  EXPECT_FALSE(sp::betterPlacement(unsafe, thin, o, paint));
  sp::PlacementOptions bad;
  bad.sweeps = 0;
  EXPECT_THROW(bad.validate(), sp::Error);
  bad = {};
  bad.outer_spacings = {0};
  EXPECT_THROW(bad.validate(), sp::Error);
  bad = {};
  bad.edge_tilts_deg = {90};
  EXPECT_THROW(bad.validate(), sp::Error);
}

TEST(Placement, AScoreIsTheFilmAndPaintOfItsPath) {
  // A plan of the door, its film model on 12 mm samples: the score's paint is Q × gun-on time of
  // the path and its figures those of the model's film at the path's speeds.
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 3;
  const sp::PointCloud cloud = sp::synthesize(sp::makePart("door"), so).cloud;
  sp::PlanOptions o;
  sp::PlanResult r = sp::plan(cloud, o);
  const sp::KdTree tree(cloud.points);
  const double spacing = sp::medianSpacing(tree);
  sp::CoatingOptions c;
  const sp::CoatingGeometry g = sp::coatingGeometry(cloud, tree, spacing, r.path, o.spray, c);
  sp::FilmModelOptions fo;
  fo.sample_spacing_mm = 12;
  const sp::FilmModel m = sp::filmModel(cloud, g, r.path, o.spray, c, fo);
  double on_s = 0;
  for (const auto& p : r.path.passes)
    for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i)
      if (p.waypoints[i].spray)
        on_s += (p.waypoints[i + 1].position - p.waypoints[i].position).norm() / p.waypoints[i].speed_mm_s;
  sp::ToolPath path = r.path;
  const sp::PlacementScore s = sp::scorePlacement(m, path, o.spray, 300, 0, nullptr, {}, {});
  EXPECT_NEAR(s.paint_ml, o.spray.flowMm3PerS() * on_s / 1000, 1e-9 * s.paint_ml);
  const Eigen::VectorXd film = m.film(m.dwell());
  const std::vector<float> t(film.data(), film.data() + film.size()), a(m.area_mm2.begin(), m.area_mm2.end());
  const sp::CoatingFigures f = sp::coatingFigures(t, a);
  EXPECT_DOUBLE_EQ(s.within_10pct, f.within_10pct);
  EXPECT_DOUBLE_EQ(s.cv, f.cv);
  EXPECT_GT(s.cycle_s, on_s);  // the motions between passes take time too
  // With the speeds solved, they go into the path and stay within the range.
  sp::SpeedOptions speeds;
  const sp::PlacementScore solved = sp::scorePlacement(m, path, o.spray, 300, 0, &speeds, {}, {});
  for (const auto& p : path.passes)
    for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i)
      if (p.waypoints[i].spray && (p.waypoints[i + 1].position - p.waypoints[i].position).norm() > 1e-9) {
        EXPECT_GE(p.waypoints[i].speed_mm_s, speeds.min_speed_mm_s - 1e-9);
        EXPECT_LE(p.waypoints[i].speed_mm_s, speeds.max_speed_mm_s + 1e-9);
      }
  EXPECT_LE(solved.cv, s.cv);
}
