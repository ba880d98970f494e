// Edge patch passes (III.C–III.E) against the synthetic parts' true rims: boundary precision and
// recall, contours per part, distance of the passes to the rim, ragged rims, tilt and offset.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "spraypath/boundary.hpp"
#include "spraypath/contour.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/spline.hpp"
#include "spraypath/synth.hpp"
#include "support/part_truth.hpp"

namespace sp = spraypath;

namespace {

struct Scene {
  sp::PartModel part;
  sp::SynthScan scan;
};

Scene scanPart(const std::string& name, double yaw, double noise = 0.1, double dropouts = 0, std::uint64_t seed = 5) {
  Scene s{sp::makePart(name), {}};
  sp::ScannerOptions o;
  o.yaw_deg = yaw;
  o.noise_mm = noise;
  o.dropouts = dropouts;
  o.seed = seed;
  s.scan = sp::synthesize(s.part, o);
  return s;
}

std::vector<const sp::Pass*> edgePasses(const sp::PlanResult& r) {
  std::vector<const sp::Pass*> out;
  for (const auto& p : r.path.passes)
    if (p.kind == sp::PassKind::edge) out.push_back(&p);
  return out;
}

// The plan with the outer edge pass on the rim itself (the default moves it outward for the film).
sp::PlanResult planOnRim(const sp::PointCloud& cloud) {
  sp::PlanOptions o;
  o.edges.offset_mm = 0;
  return sp::plan(cloud, o);
}
}  // namespace

class EdgePart : public ::testing::TestWithParam<const char*> {};

TEST_P(EdgePart, BoundaryPrecisionAndRecall) {
  const std::string name = GetParam();
  const Scene s = scanPart(name, 23 + 40 * static_cast<double>(name.size()));
  const auto fr = sp::alignCloud(s.scan.cloud);
  const sp::KdTree tree(s.scan.cloud.points);
  const double spacing = sp::medianSpacing(tree);
  const auto b = sp::detectBoundary(s.scan.cloud, tree, fr.frame.axes.col(2), spacing);
  ASSERT_FALSE(b.indices.empty());
  std::size_t near = 0;
  std::vector<Eigen::Vector3f> found;
  for (auto i : b.indices) {
    near += part_truth::rimDistance(s.scan, s.scan.cloud.points[i].cast<double>()) <= 3.0;
    found.push_back(s.scan.cloud.points[i]);
  }
  const sp::KdTree ft(found);
  std::size_t covered = 0, samples = 0;
  for (const auto& rim : s.scan.rims)
    for (const auto& q : rim) {
      std::uint32_t idx;
      float d2;
      ft.knn(Eigen::Vector3f(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())), 1, &idx, &d2);
      covered += std::sqrt(d2) <= 3.0f;
      ++samples;
    }
  const double precision = static_cast<double>(near) / b.indices.size(), recall = static_cast<double>(covered) / samples;
  RecordProperty("precision", std::to_string(precision));
  RecordProperty("recall", std::to_string(recall));
  EXPECT_GE(precision, 0.95) << name;
  EXPECT_GE(recall, 0.95) << name;
  // The prefilter changes nothing but the work done.
  sp::BoundaryOptions all;
  all.prefilter = false;
  EXPECT_EQ(sp::detectBoundary(s.scan.cloud, tree, fr.frame.axes.col(2), spacing, all).indices, b.indices);
}

INSTANTIATE_TEST_SUITE_P(Parts, EdgePart, ::testing::Values("door", "holes", "lshape"),
                         [](const ::testing::TestParamInfo<const char*>& i) { return std::string(i.param); });

TEST(Edges, HolesPanelHasOneOuterAndTwoInnerClosedPasses) {
  const Scene s = scanPart("holes", 67);
  const auto r = planOnRim(s.scan.cloud);
  const auto edges = edgePasses(r);
  ASSERT_EQ(edges.size(), 3u);
  int outer = 0;
  for (const auto& c : r.contours) outer += c.outer;
  EXPECT_EQ(outer, 1);
  std::vector<double> d;
  const double step = sp::PlanOptions{}.spline.step_mm;
  for (const auto* p : edges) {
    EXPECT_TRUE(p->closed);
    EXPECT_EQ(p->waypoints.front().surface_point, p->waypoints.back().surface_point);
    EXPECT_FALSE(p->waypoints.back().spray);
    for (std::size_t i = 0; i < p->waypoints.size(); ++i) {
      d.push_back(part_truth::rimDistance(s.scan, p->waypoints[i].surface_point));
      if (i) {
        EXPECT_LE((p->waypoints[i].surface_point - p->waypoints[i - 1].surface_point).norm(), 3 * step);
      }
    }
  }
  RecordProperty("max_rim_mm", std::to_string(*std::max_element(d.begin(), d.end())));
  RecordProperty("p95_rim_mm", std::to_string(part_truth::percentile(d, 0.95)));
  EXPECT_LE(*std::max_element(d.begin(), d.end()), 2.0);
  EXPECT_LE(part_truth::percentile(d, 0.95), 1.5);
}

TEST(Edges, LShapeOuterPassFollowsTheInnerCorner) {
  const Scene s = scanPart("lshape", 151);
  const auto r = planOnRim(s.scan.cloud);
  const auto edges = edgePasses(r);
  ASSERT_EQ(edges.size(), 1u);
  EXPECT_TRUE(edges[0]->closed);
  std::vector<double> d;
  double to_corner = 1e300;
  const Eigen::Vector3d corner = s.scan.part_to_base * Eigen::Vector3d(0, 0, 20);
  for (const auto& w : edges[0]->waypoints) {
    d.push_back(part_truth::rimDistance(s.scan, w.surface_point));
    to_corner = std::min(to_corner, (w.surface_point - corner).head<2>().norm());
  }
  RecordProperty("max_rim_mm", std::to_string(*std::max_element(d.begin(), d.end())));
  RecordProperty("corner_mm", std::to_string(to_corner));
  EXPECT_LE(*std::max_element(d.begin(), d.end()), 2.0);
  EXPECT_LE(part_truth::percentile(d, 0.95), 1.5);
  EXPECT_LE(to_corner, 3.0);  // goes into the inner corner, no shortcut across the notch
}

TEST(Edges, RaggedRimStillGivesOneClosedPassPerContour) {
  const Scene s = scanPart("holes", 31, 0.3, 0.02, 9);
  const auto r = planOnRim(s.scan.cloud);
  const auto edges = edgePasses(r);
  ASSERT_EQ(edges.size(), 3u);
  for (const auto* p : edges) EXPECT_TRUE(p->closed);
}

TEST(Edges, RobustOrderingAgainstThePapersGrowth) {
  // On the door's rim band: the robust contour is as long as the true rim; the paper's head/tail
  // growth zig-zags across the band and jumps.
  const Scene s = scanPart("door", 12);
  const auto fr = sp::alignCloud(s.scan.cloud);
  const sp::KdTree tree(s.scan.cloud.points);
  const double spacing = sp::medianSpacing(tree);
  const auto b = sp::detectBoundary(s.scan.cloud, tree, fr.frame.axes.col(2), spacing);
  std::vector<Eigen::Vector3f> pts;
  for (auto i : b.indices) pts.push_back(s.scan.cloud.points[i]);
  const auto robust = sp::orderContour(pts, spacing);
  const auto paper = sp::orderByGrowth(pts);
  const auto robust_fit = sp::fitAndResampleClosed(robust.points, {.knot_spacing_mm = 10, .step_mm = 5});
  const auto paper_fit = sp::fitAndResample(paper.points, {.knot_spacing_mm = 10, .step_mm = 5});
  const double perimeter = 2 * (600 + 500);
  double paper_jump = 0;
  for (std::size_t i = 1; i < paper.points.size(); ++i)
    paper_jump = std::max(paper_jump, (paper.points[i] - paper.points[i - 1]).norm());
  auto worstRim = [&](const std::vector<Eigen::Vector3d>& c) {
    double w = 0;
    for (const auto& p : c) w = std::max(w, part_truth::rimDistance(s.scan, p));
    return w;
  };
  RecordProperty("robust_polyline_length_ratio", std::to_string(robust.length_mm / perimeter));
  RecordProperty("robust_fitted_length_ratio", std::to_string(robust_fit.length_mm / perimeter));
  RecordProperty("robust_fitted_worst_rim_mm", std::to_string(worstRim(robust_fit.points)));
  RecordProperty("paper_polyline_length_ratio", std::to_string(paper.length_mm / perimeter));
  RecordProperty("paper_fitted_length_ratio", std::to_string(paper_fit.length_mm / perimeter));
  RecordProperty("paper_fitted_worst_rim_mm", std::to_string(worstRim(paper_fit.points)));
  RecordProperty("paper_max_jump_mm", std::to_string(paper_jump));
  EXPECT_TRUE(robust.closed);
  EXPECT_NEAR(robust_fit.length_mm / perimeter, 1.0, 0.02);
  EXPECT_LE(worstRim(robust_fit.points), 2.0);
}

// Pass placement plans the edge passes at several offsets and tilts on one geometry (the contours
// and the surface under them): each set equals what planEdges plans afresh, however many were
// planned before it on that geometry.
TEST(Edges, PassesAtEachOffsetAndTiltFromOneGeometryAreThoseOfAFreshPlan) {
  const Scene s = scanPart("holes", 17);
  const auto fr = sp::alignCloud(s.scan.cloud);
  const sp::KdTree tree(s.scan.cloud.points);
  const double spacing = sp::medianSpacing(tree);
  const Eigen::Vector3d start = fr.frame.centroid + 110 * fr.frame.axes.col(2);
  sp::EdgeOptions eo;
  const sp::EdgeGeometry g = sp::edgeGeometry(s.scan.cloud, tree, fr.frame, spacing, {}, {}, eo);
  ASSERT_EQ(g.contours.size(), 3u);  // the rim and two holes
  for (const auto& [offset, tilt] : std::vector<std::pair<double, double>>{{62.5, 0}, {0, 0}, {62.5, 30}, {-5, 15}}) {
    SCOPED_TRACE(::testing::Message() << "offset " << offset << " tilt " << tilt);
    eo.offset_mm = offset, eo.tilt_deg = tilt, eo.hole_offset_mm = offset / 10;
    const sp::EdgeResult shared = sp::edgePasses(g, start, {}, eo);
    const sp::EdgeResult fresh = sp::planEdges(s.scan.cloud, tree, fr.frame, spacing, start, {}, {}, {}, eo);
    ASSERT_EQ(shared.passes.size(), fresh.passes.size());
    EXPECT_EQ(shared.hole, fresh.hole);
    EXPECT_EQ(shared.contours.size(), fresh.contours.size());
    for (std::size_t p = 0; p < fresh.passes.size(); ++p) {
      ASSERT_EQ(shared.passes[p].waypoints.size(), fresh.passes[p].waypoints.size());
      for (std::size_t w = 0; w < fresh.passes[p].waypoints.size(); ++w) {
        EXPECT_EQ(shared.passes[p].waypoints[w].position, fresh.passes[p].waypoints[w].position);
        EXPECT_EQ(shared.passes[p].waypoints[w].orientation.coeffs(), fresh.passes[p].waypoints[w].orientation.coeffs());
      }
    }
  }
}

TEST(Edges, TiltOffsetAndModes) {
  const Scene s = scanPart("door", 0);
  sp::PlanOptions o;
  o.edges.tilt_deg = 40;
  o.edges.offset_mm = 10;
  o.edges.mode = sp::EdgeMode::only;
  const auto r = sp::plan(s.scan.cloud, o);
  ASSERT_EQ(r.path.passes.size(), 1u);
  const Eigen::Vector3d centre = s.scan.part_to_base * Eigen::Vector3d(0, 0, 20);
  std::vector<double> off;
  for (const auto& w : r.path.passes[0].waypoints) {
    const double tilt = std::acos(std::clamp(w.sprayDirection().dot(-w.normal), -1.0, 1.0)) * 180 / std::numbers::pi;
    // Within 3°: at two corners of the offset outline the gun stays nearly in place while the
    // axis swings (11°/mm unbounded), and the wrist bound (max_axis_turn_deg_per_mm) leans it by up to 2.4°.
    EXPECT_NEAR(tilt, 40, 3.0);
    off.push_back(part_truth::rimDistance(s.scan, w.surface_point));
    EXPECT_NEAR(off.back(), 10, 4.0);  // moved outward by the offset (corners are rounded)
    EXPECT_FALSE(w.on_part);
    // The gun leans out: its in-plane distance from the centre exceeds the surface point's.
    EXPECT_GT((w.position - centre).head<2>().norm(), (w.surface_point - centre).head<2>().norm() + 30)
        << w.surface_point.transpose() << " / " << w.position.transpose() << " / " << centre.transpose();
  }
  EXPECT_NEAR(part_truth::percentile(off, 0.5), 10, 1.0);
  o = {};
  o.edges.mode = sp::EdgeMode::before;
  const auto before = sp::plan(s.scan.cloud, o);
  EXPECT_EQ(before.path.passes.front().kind, sp::PassKind::edge);
  EXPECT_EQ(before.path.passes.back().kind, sp::PassKind::surface);
  o.edges.mode = sp::EdgeMode::off;
  EXPECT_TRUE(edgePasses(sp::plan(s.scan.cloud, o)).empty());
}
