// Slicing and ordering (III.B) on grids with known answers, including the known traps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "spraypath/error.hpp"
#include "spraypath/slicing.hpp"

namespace sp = spraypath;

namespace {
sp::SliceOptions withInterval(double a) {
  sp::SliceOptions o;
  o.interval_mm = a;
  return o;
}
// Aligned grid: s in [0, L], t in [0, W], height n = f(s, t); optional hole.
std::vector<Eigen::Vector3f> grid(double L, double W, double pitch, double noise = 0, bool hole = false) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Vector3f> out;
  for (double s = 0; s <= L + 1e-9; s += pitch)
    for (double t = 0; t <= W + 1e-9; t += pitch) {
      if (hole && std::hypot(s - L / 2, t - W / 2) < 50) continue;
      out.emplace_back(static_cast<float>(s), static_cast<float>(t), static_cast<float>(5 + noise * g(rng)));
    }
  return out;
}
}  // namespace

TEST(Slicing, PlanesAreEvenAndWithinHalfAnIntervalOfTheExtremes) {
  const auto pts = grid(600, 100, 1);
  sp::SliceOptions o;
  o.interval_mm = 133.125;
  const auto r = sp::sliceCloud(pts, 1.0, o);
  ASSERT_EQ(r.cuts.size(), 5u);
  EXPECT_NEAR(r.interval_used_mm, 120, 1e-9);
  for (std::size_t j = 0; j < 5; ++j) EXPECT_NEAR(r.cuts[j].s, 60 + 120.0 * j, 1e-9);
}

TEST(Slicing, PlanesThroughSampleColumnsGiveFullPassesWithoutDuplicates) {
  // Trap: with 120 mm spacing on a 1 mm grid every plane passes exactly through a column of points.
  const auto pts = grid(600, 200, 1);
  const auto cuts = sp::sliceCloud(pts, 1.0, {});
  const auto ord = sp::orderSlices(cuts, 1.0, {});
  ASSERT_EQ(ord.slices.size(), 5u);
  for (const auto& s : ord.slices) {
    ASSERT_EQ(s.segments.size(), 1u);
    const auto& seg = s.segments[0];
    EXPECT_NEAR(std::abs(seg.back().y() - seg.front().y()), 200, 1.0);  // full length, not half
    for (std::size_t i = 1; i < seg.size(); ++i) ASSERT_GT((seg[i] - seg[i - 1]).norm(), 1e-6) << "duplicate";
    for (const auto& p : seg) ASSERT_NEAR(p.z(), 5, 1e-6);
  }
}

TEST(Slicing, IntersectionPointsLieOnTheSurfaceAndThePlane) {
  // A sloped surface n = 0.3 s: the intersection (eq. 9-10) interpolates between the pair.
  std::vector<Eigen::Vector3f> pts;
  for (double s = 0.37; s <= 300; s += 1.1)
    for (double t = 0; t <= 50; t += 1.1) pts.emplace_back(s, t, 0.3 * s);
  const auto r = sp::sliceCloud(pts, 1.1, withInterval(100));
  for (const auto& c : r.cuts)
    for (const auto& p : c.points) {
      EXPECT_DOUBLE_EQ(p.x(), c.s);
      EXPECT_NEAR(p.z(), 0.3 * c.s, 1e-4);
    }
}

TEST(Slicing, HolesSplitSlicesAndPassesAlternate) {
  const auto pts = grid(360, 200, 1, 0.05, true);
  sp::SliceOptions o;
  o.interval_mm = 90;  // planes at 45, 135, 225, 315: the middle two cross the hole (r = 50 at s = 180), 5 mm inside its rim
  const auto ord = sp::orderSlices(sp::sliceCloud(pts, 1.0, o), 1.0, o);
  ASSERT_EQ(ord.slices.size(), 4u);
  EXPECT_EQ(ord.slices[0].segments.size(), 1u);
  EXPECT_EQ(ord.slices[1].segments.size(), 2u);
  EXPECT_EQ(ord.slices[2].segments.size(), 2u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(ord.slices[i].reversed, i % 2 == 1);
    const auto& seg = ord.slices[i].segments.front();
    const bool increasing = seg.back().y() > seg.front().y();
    EXPECT_EQ(increasing, i % 2 == 0) << "boustrophedon";
  }
}

TEST(Slicing, AdaptiveBandGivesThePaperBandsSlicePoints) {
  const auto pts = grid(500, 300, 1, 0.1);
  sp::SliceOptions paper;
  paper.band = sp::BandMode::paper;
  const auto a = sp::sliceCloud(pts, 1.0, paper);
  const auto b = sp::sliceCloud(pts, 1.0, {});
  EXPECT_LT(b.band_points * 5, a.band_points);
  ASSERT_EQ(a.cuts.size(), b.cuts.size());
  for (std::size_t j = 0; j < a.cuts.size(); ++j) {
    auto pa = a.cuts[j].points, pb = b.cuts[j].points;
    auto key = [](const auto& x, const auto& y) { return std::tie(x.y(), x.z()) < std::tie(y.y(), y.z()); };
    std::sort(pa.begin(), pa.end(), key);
    std::sort(pb.begin(), pb.end(), key);
    ASSERT_EQ(pa.size(), pb.size());
    for (std::size_t i = 0; i < pa.size(); ++i) ASSERT_LT((pa[i] - pb[i]).norm(), 1e-9);
  }
}

TEST(Slicing, ArcLengthSpacingOnACurvedProfile) {
  // n = sqrt(R² − s²): an arc of radius 400 over s in [−200, 200].
  std::vector<Eigen::Vector3f> pts;
  const double R = 400;
  for (double s = -200; s <= 200; s += 1)
    for (double t = 0; t <= 100; t += 1) pts.emplace_back(s, t, std::sqrt(R * R - s * s));
  const auto r = sp::sliceCloud(pts, 1.0, withInterval(100));
  const double arc = 2 * R * std::asin(200 / R);
  EXPECT_NEAR(r.surface_length_mm, arc, 1.0);
  for (std::size_t j = 1; j < r.cuts.size(); ++j) {
    const double d = R * (std::asin(r.cuts[j].s / R) - std::asin(r.cuts[j - 1].s / R));
    EXPECT_NEAR(d, r.interval_used_mm, 0.01 * r.interval_used_mm);
  }
}

// A given count of planes, evenly spaced or with the end planes nearer to (or farther from) their
// neighbours, centred on the part either way; along the surface on a curved profile.
TEST(Slicing, GivenPlanesWithTheOuterOnesNearerOrFarther) {
  const auto pts = grid(600, 100, 1);
  sp::SliceOptions o;
  o.plane_count = 5, o.plane_spacing_mm = 120;
  for (const double outer : {0.0, 90.0, 150.0}) {
    SCOPED_TRACE(outer);
    o.outer_plane_spacing_mm = outer;
    const auto r = sp::sliceCloud(pts, 1.0, o);
    ASSERT_EQ(r.cuts.size(), 5u);
    const double e = outer > 0 ? outer : 120;
    const std::vector<double> want{300 - e - 120, 300 - 120, 300, 300 + 120, 300 + 120 + e};
    for (std::size_t j = 0; j < 5; ++j) EXPECT_NEAR(r.cuts[j].s, want[j], 1e-9) << j;
  }
  std::vector<Eigen::Vector3f> arc;
  const double R = 400;
  for (double s = -200; s <= 200; s += 1)
    for (double t = 0; t <= 100; t += 1) arc.emplace_back(s, t, std::sqrt(R * R - s * s));
  o.plane_count = 4, o.plane_spacing_mm = 110, o.outer_plane_spacing_mm = 130;
  const auto r = sp::sliceCloud(arc, 1.0, o);
  ASSERT_EQ(r.cuts.size(), 4u);
  auto along = [&](double s) { return R * std::asin(s / R); };  // arc length from the crest
  EXPECT_NEAR(along(r.cuts[1].s) - along(r.cuts[0].s), 130, 1.5);
  EXPECT_NEAR(along(r.cuts[2].s) - along(r.cuts[1].s), 110, 1.5);
  EXPECT_NEAR(along(r.cuts[3].s) - along(r.cuts[2].s), 130, 1.5);
  EXPECT_NEAR(along(r.cuts[0].s) + along(r.cuts[3].s), 0, 1.5);  // centred
}

TEST(Slicing, BadOptions) {
  const auto pts = grid(10, 10, 1);
  EXPECT_THROW((void)sp::sliceCloud(pts, 1.0, withInterval(0)), sp::Error);
  EXPECT_THROW((void)sp::sliceCloud(pts, 0.0, {}), sp::Error);
  sp::SliceOptions o;
  o.plane_count = 2, o.plane_spacing_mm = 5, o.outer_plane_spacing_mm = 4;  // no inner planes to differ from
  EXPECT_THROW((void)sp::sliceCloud(pts, 1.0, o), sp::Error);
  o.plane_count = 3, o.outer_plane_spacing_mm = -1;
  EXPECT_THROW((void)sp::sliceCloud(pts, 1.0, o), sp::Error);
}

TEST(Slicing, SmallestAdmissibleInterval) {
  const std::vector<std::pair<double, double>> w{{10, 50}, {70, 80}};
  EXPECT_DOUBLE_EQ(sp::smallestAdmissible(w, 5), 10);
  EXPECT_DOUBLE_EQ(sp::smallestAdmissible(w, 30), 30);
  EXPECT_DOUBLE_EQ(sp::smallestAdmissible(w, 60), 70);
  EXPECT_DOUBLE_EQ(sp::smallestAdmissible(w, 81), -1);
}

// A wall's bands from end to end: the end planes two spacings in from its ends (where pairs are
// still found), the rest evenly between, no two further apart than a; a wall of half an interval
// or less gets one band in the middle.
TEST(Slicing, SpanningTheEndsPutsAPlaneAtEachEnd) {
  sp::SliceOptions o;
  o.span_ends = true;
  for (const double length : {117.0, 300.0}) {
    const auto r = sp::sliceCloud(grid(length, 200, 1), 1.0, o);
    const std::size_t n = 1 + static_cast<std::size_t>(std::ceil((length - 4) / o.interval_mm));
    ASSERT_EQ(r.cuts.size(), n) << length;
    EXPECT_NEAR(r.cuts.front().s, 2, 1e-9);
    EXPECT_NEAR(r.cuts.back().s, length - 2, 1e-9);
    EXPECT_LE(r.interval_used_mm, o.interval_mm);
    for (const auto& cut : r.cuts) EXPECT_FALSE(cut.points.empty()) << "a band at " << cut.s << " finds the surface";
  }
  const auto low = sp::sliceCloud(grid(60, 200, 1), 1.0, o);
  ASSERT_EQ(low.cuts.size(), 1u);
  EXPECT_NEAR(low.cuts.front().s, 30, 1e-9);
}
