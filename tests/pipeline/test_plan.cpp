// The surface planner on synthetic parts with known geometry (σ = 0.1 mm noise, 1 mm pitch,
// random yaw): surface accuracy, normals, pass spacing, holes, yaw invariance, gun poses.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/export.hpp"
#include "spraypath/mesh_sampling.hpp"
#include "spraypath/plan.hpp"
#include "support/test_files.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/options_schema.hpp"
#include "spraypath/toolpath_io.hpp"
#include "support/diagnostics_check.hpp"
#include "support/part_truth.hpp"

namespace sp = spraypath;

namespace {

double deg(double rad) { return rad * 180 / std::numbers::pi; }
double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return deg(std::atan2(a.cross(b).norm(), a.dot(b))); }
struct Scene {
  sp::PartModel part;
  sp::SynthScan scan;
  sp::PlanResult plan;
};

Scene planPart(const std::string& name, double yaw, const sp::PlanOptions& o = {}, std::uint64_t seed = 11) {
  Scene s{sp::makePart(name), {}, {}};
  sp::ScannerOptions so;
  so.yaw_deg = yaw;
  so.noise_mm = 0.1;
  so.seed = seed;
  s.scan = sp::synthesize(s.part, so);
  s.plan = sp::plan(s.scan.cloud, o);
  return s;
}

// Perpendicular distance of a base-frame point to the true top surface (analytic continuation).
double surfaceDistance(const Scene& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d l = s.scan.part_to_base.inverse() * p;
  const double h = s.part.height(l.x(), l.y());
  const auto hit = s.part.surface(std::clamp(l.x(), s.part.min_uv.x(), s.part.max_uv.x()),
                                  std::clamp(l.y(), s.part.min_uv.y(), s.part.max_uv.y()));
  const double nz = hit ? hit->normal.z() : 1.0;
  return std::abs(l.z() - h) * nz;
}

// True normal at the point (nearest point of the footprint), base frame.
std::optional<Eigen::Vector3d> trueNormal(const Scene& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d l = s.scan.part_to_base.inverse() * p;
  const auto hit = s.part.surface(l.x(), l.y());
  if (!hit) return std::nullopt;
  return s.scan.part_to_base.linear() * hit->normal;
}

const char* kAllParts[] = {"door", "holes", "curved", "raised", "saddle", "lshape"};
bool isFlat(const std::string& n) { return n == "door" || n == "holes" || n == "lshape"; }
double randomYaw(const std::string& name) {
  std::uint32_t seed = 2166136261u;  // FNV-1a of the name: the same yaw with every standard library
  for (const unsigned char c : name) seed = (seed ^ c) * 16777619u;
  std::mt19937 rng(seed);
  return std::uniform_real_distribution<double>(0, 360)(rng);
}

// A synthetic part as a line scan of the floor sees it: 0.1 mm noise and 0.5 % outliers in the air
// round it, at `pitch_mm` and `yaw_deg`.
sp::PointCloud realisticScan(const std::string& name, double yaw_deg, double pitch_mm = 3) {
  sp::ScannerOptions so;
  so.noise_mm = 0.1;
  so.x_pitch_mm = so.frame_pitch_mm = pitch_mm;
  so.air_outliers = 0.005;
  so.yaw_deg = yaw_deg;
  return sp::synthesize(sp::makePart(name), so).cloud;
}
const char* kFilmParts[] = {"door", "holes", "lshape", "curved", "raised", "saddle", "dome"};

}  // namespace

class PlanPart : public ::testing::TestWithParam<const char*> {};

TEST_P(PlanPart, SurfacePointsNormalsAndGunPosesMeetTheAcceptanceFigures) {
  const std::string name = GetParam();
  const double yaw = randomYaw(name);
  const Scene s = planPart(name, yaw);
  const sp::PlanOptions o;
  ASSERT_FALSE(s.plan.path.passes.empty());
  std::vector<double> dist, nerr;
  double worst_turn = 0, worst_axis = 0, worst_flat_axis = 0;
  const Eigen::Quaterniond* prev = nullptr;
  for (const auto& pass : s.plan.path.passes) {
    if (pass.kind != sp::PassKind::surface) continue;  // edge passes: test_edges.cpp
    prev = nullptr;
    for (const auto& w : pass.waypoints) {
      ASSERT_TRUE(w.position.allFinite() && w.surface_point.allFinite() && w.normal.allFinite());
      ASSERT_TRUE(w.orientation.coeffs().allFinite());
      ASSERT_NEAR(w.orientation.norm(), 1.0, 1e-9);
      ASSERT_NEAR(w.normal.norm(), 1.0, 1e-9);
      ASSERT_NEAR((w.position - w.surface_point).norm(), o.pose.standoff_mm, 0.1);
      if (prev) worst_turn = std::max(worst_turn, deg(prev->angularDistance(w.orientation)));
      prev = &w.orientation;
      const double axis = angleDeg(w.sprayDirection(), -w.normal);
      worst_axis = std::max(worst_axis, axis);
      if (!w.on_part) continue;
      dist.push_back(surfaceDistance(s, w.surface_point));
      if (const auto n = trueNormal(s, w.surface_point)) nerr.push_back(angleDeg(*n, w.normal));
      if (isFlat(name)) worst_flat_axis = std::max(worst_flat_axis, axis);
      // The gun is on the outward side.
      ASSERT_GT((w.position - w.surface_point).dot(w.normal), 0);
    }
  }
  const double max_dist = *std::max_element(dist.begin(), dist.end());
  RecordProperty("max_surface_mm", std::to_string(max_dist));
  RecordProperty("p95_surface_mm", std::to_string(part_truth::percentile(dist, 0.95)));
  RecordProperty("p95_normal_deg", std::to_string(part_truth::percentile(nerr, 0.95)));
  EXPECT_LE(max_dist, 0.5) << name << " yaw " << yaw;
  EXPECT_LE(part_truth::percentile(dist, 0.95), 0.3) << name;
  EXPECT_LE(part_truth::percentile(nerr, 0.95), isFlat(name) ? 2.0 : 4.0) << name;
  EXPECT_LT(worst_turn, 10.0) << name;
  EXPECT_LE(worst_axis, 25.0) << name;
  if (isFlat(name)) {
    EXPECT_LE(worst_flat_axis, 1.0) << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Parts, PlanPart, ::testing::ValuesIn(kAllParts),
                         [](const ::testing::TestParamInfo<const char*>& i) { return std::string(i.param); });

TEST(Plan, PassSpacingAndExtremesOnFlatAndCurvedParts) {
  for (const char* name : {"door", "curved", "lshape"}) {
    SCOPED_TRACE(name);
    const Scene s = planPart(name, 20);
    const double a = 133.125, a_used = s.plan.interval_used_mm;
    EXPECT_LE(a_used, a);
    // Mean position of each pass's on-part surface points along the slicing axis (aligned s).
    const sp::PartFrame& f = s.plan.frame;
    std::vector<Eigen::Vector3d> centre;
    for (const auto& p : s.plan.path.passes) {
      if (p.kind != sp::PassKind::surface) continue;
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      int n = 0;
      for (const auto& w : p.waypoints)
        if (w.on_part) m += f.toAligned(w.surface_point), ++n;
      centre.push_back(m / n);
    }
    std::sort(centre.begin(), centre.end(), [](auto& x, auto& y) { return x.x() < y.x(); });
    // Neighbouring passes a′ apart, measured along the surface profile between them.
    for (std::size_t i = 1; i < centre.size(); ++i) {
      double along = 0;
      if (std::string(name) == "curved") {
        // Arc of the true cross-section between the two pass centres.
        const double R = 800;
        along = R * std::abs(std::asin(std::clamp(centre[i].x() / R, -1.0, 1.0)) -
                             std::asin(std::clamp(centre[i - 1].x() / R, -1.0, 1.0)));
      } else {
        along = centre[i].x() - centre[i - 1].x();
      }
      EXPECT_NEAR(along, a_used, 0.02 * a_used) << "between passes " << i - 1 << " and " << i;
    }
    float lo = 1e30f, hi = -1e30f;
    for (const auto& p : s.scan.cloud.points) {
      const double x = f.toAligned(p.cast<double>()).x();
      lo = std::min<float>(lo, static_cast<float>(x));
      hi = std::max<float>(hi, static_cast<float>(x));
    }
    // The extent ends where a quarter of a median bin's points lie beyond (slicing.cpp: rim streaks
    // do not stretch it); the lshape's ends are sharp corners, whose last ~9 mm hold fewer.
    const double tip = std::string(name) == "lshape" ? 10 : 1;
    EXPECT_LE(centre.front().x() - lo, a / 2 + tip);
    EXPECT_LE(hi - centre.back().x(), a / 2 + tip);
  }
}

TEST(Plan, NoPassCrossesAHoleWithTheGunOn) {
  // Passes along the long side cross both holes; the interval puts a pass through each.
  sp::PlanOptions o;
  o.frame.direction = sp::PassDirection::longest;
  o.slice.interval_mm = 40;
  o.edges.mode = sp::EdgeMode::off;
  const Scene s = planPart("holes", 0, o);
  const Eigen::Isometry3d inv = s.scan.part_to_base.inverse();
  std::size_t gaps = 0;
  for (const auto& p : s.plan.path.passes)
    for (std::size_t i = 0; i + 1 < p.waypoints.size(); ++i) {
      const auto& w = p.waypoints[i];
      if (!w.spray) {
        ++gaps;
        continue;
      }
      const Eigen::Vector3d a = inv * w.surface_point, b = inv * p.waypoints[i + 1].surface_point;
      for (int k = 0; k <= 20; ++k) {
        const Eigen::Vector3d q = a + (b - a) * (k / 20.0);
        // The middle of each hole: never under a spraying segment.
        ASSERT_GT(std::hypot(q.x() + 150, q.y()), 0.1 * 75) << "spraying across the circular hole";
        ASSERT_FALSE(std::abs(q.x() - 150) < 0.1 * 70 && std::abs(q.y()) < 0.1 * 60) << "spraying across the rectangular hole";
      }
    }
  EXPECT_GE(gaps, 2u);  // the gun goes off across each hole a pass crosses
}

TEST(Plan, SamePathAtAnyYaw) {
  // Compare in the part's own frame: every on-part surface point of a rotated plan lies within
  // 1 mm of the reference plan's passes.
  auto localPasses = [](const Scene& s) {
    std::vector<std::vector<Eigen::Vector3d>> out;
    const Eigen::Isometry3d inv = s.scan.part_to_base.inverse();
    for (const auto& p : s.plan.path.passes) {
      if (p.kind != sp::PassKind::surface) continue;
      out.emplace_back();
      for (const auto& w : p.waypoints)
        if (w.on_part) out.back().push_back(inv * w.surface_point);
    }
    return out;
  };
  for (const char* name : {"door", "lshape"}) {
    SCOPED_TRACE(name);
    const auto ref = localPasses(planPart(name, 0));
    for (double yaw : {37.0, 90.0, 143.0}) {
      const auto got = localPasses(planPart(name, yaw));
      ASSERT_EQ(got.size(), ref.size()) << "yaw " << yaw;
      double worst = 0;
      Eigen::Vector3d worst_at = Eigen::Vector3d::Zero();
      for (const auto& pass : got)
        for (const auto& q : pass) {
          double best = 1e300;
          for (const auto& r : ref)
            for (std::size_t i = 0; i + 1 < r.size(); ++i) {
              const double t = std::clamp((q - r[i]).dot(r[i + 1] - r[i]) / (r[i + 1] - r[i]).squaredNorm(), 0.0, 1.0);
              best = std::min(best, (r[i] + t * (r[i + 1] - r[i]) - q).norm());
            }
          if (best > worst) worst = best, worst_at = q;
        }
      EXPECT_LE(worst, 1.0) << "yaw " << yaw << " worst at " << worst_at.transpose();
    }
  }
}

TEST(Plan, MarginsAreOutsideThePartAndAbove) {
  const Scene s = planPart("saddle", 15);
  const Eigen::Isometry3d inv = s.scan.part_to_base.inverse();
  std::size_t margins = 0;
  for (const auto& p : s.plan.path.passes)
    for (const auto& w : p.waypoints) {
      if (w.on_part || p.kind != sp::PassKind::surface) continue;  // edge passes sit outside the rim by default
      ++margins;
      const Eigen::Vector3d l = inv * w.surface_point;
      const auto hit = s.part.surface(l.x(), l.y());
      if (hit) {
        EXPECT_GT(l.z(), hit->z - 0.5) << "margin waypoint below the part";
      }
      // The default margin is a quarter of the spray radius when edge passes paint the rim band.
      EXPECT_NEAR(part_truth::rimDistance(s.scan, w.surface_point), sp::PlanOptions{}.spray.radius_mm / 4, 3.0);
    }
  std::size_t surface = 0;
  for (const auto& p : s.plan.path.passes) surface += p.kind == sp::PassKind::surface;
  EXPECT_EQ(margins, 2 * surface);
}

TEST(Plan, PassDirectionOptions) {
  sp::PlanOptions o;
  o.edges.mode = sp::EdgeMode::off;
  o.frame.direction = sp::PassDirection::longest;
  const Scene s = planPart("door", 0, o);
  // Passes along the 600 mm side: ⌈500 / 133.125⌉ = 4 passes.
  EXPECT_EQ(s.plan.path.passes.size(), 4u);
  sp::PlanOptions paper_o;
  paper_o.edges.mode = sp::EdgeMode::off;
  const Scene paper = planPart("door", 0, paper_o);
  EXPECT_EQ(paper.plan.path.passes.size(), 5u);  // ⌈600 / 133.125⌉
  o.frame.direction = sp::PassDirection::angle;
  o.frame.angle_deg = 45;
  const Scene diag = planPart("door", 0, o);
  const auto& w = diag.plan.path.passes[0].waypoints;
  const Eigen::Vector3d dir = (w[w.size() / 2 + 1].surface_point - w[w.size() / 2].surface_point).normalized();
  EXPECT_NEAR(std::abs(dir.x()), std::sqrt(0.5), 0.02);
  EXPECT_NEAR(std::abs(dir.y()), std::sqrt(0.5), 0.02);
}

TEST(Plan, EmptyAndDegenerateCloudsAreErrorsWithReasons) {
  EXPECT_THROW((void)sp::plan(sp::PointCloud{}), sp::Error);
  sp::PointCloud line;
  for (int i = 0; i < 100; ++i) line.points.emplace_back(i, 0, 0);
  EXPECT_THROW((void)sp::plan(line), sp::Error);
}

TEST(Plan, ARaggedRimKeepsItsSmoothStretches) {
  // rosi's kinect table (6.8 mm spacing) has ragged rims whose ordered contours turn back here and
  // there: six of them (696-1879 mm) were dropped whole and 11.5 % of the surface got under half
  // the mean film. Their smooth stretches are rim: planned as open passes, never turning back,
  // none running along another. With the gun turned away from the boxes where it would hit them
  // (566 waypoints were cut there) and the boxes' sides figured apart as walls, under 5 % of the
  // surface facing the gun gets less than half the mean film (1.9 %; 7.5 % before both).
  const auto in = sp::readFile(std::filesystem::path(SPRAYPATH_SHARED_DATA) / "rosi_kinect_table_with_boxes.pcd", {sp::Units::m});
  sp::PlanOptions o;
  o.simulate = true;
  const sp::PlanResult r = sp::plan(in.cloud, o);
  ASSERT_TRUE(r.path.safe.value_or(false));
  // None dropped whole; at least two planned in stretches (the rest whole: since the rim's mixed
  // pixels stopped counting as boundary, two of them are open contours planned in one piece; since
  // the boxes' sides are walls of their own, their rims are the top's and fewer are ragged).
  EXPECT_EQ(sp::countDiagnostics(r.diagnostics, sp::DiagnosticCode::edge_contour_left_out), 0u);
  EXPECT_GE(sp::countDiagnostics(r.diagnostics, sp::DiagnosticCode::edge_contour_partly_planned), 2u);
  std::vector<std::vector<Eigen::Vector3d>> open;
  for (const auto& p : r.path.passes) {
    if (p.kind != sp::PassKind::edge || p.closed) continue;
    std::vector<Eigen::Vector3d> pts;
    for (const auto& w : p.waypoints)
      if (w.spray) pts.push_back(w.surface_point);
    for (std::size_t i = 0; i + 3 < pts.size(); ++i) {
      const Eigen::Vector3d a = pts[i + 1] - pts[i], b = pts[i + 3] - pts[i + 2];
      if (a.norm() > 1e-6 && b.norm() > 1e-6) {
        EXPECT_GT(a.normalized().dot(b.normalized()), std::cos(135 * std::numbers::pi / 180));
      }
    }
    open.push_back(std::move(pts));
  }
  // No open pass of 50 mm or more lies mostly within 3 spacings of another (a back-and-forth
  // painted twice; the clearance stage's short leftovers of a cut pass lie beside its ends).
  const double near = 3 * r.point_spacing_mm;
  for (std::size_t a = 0; a < open.size(); ++a)
    for (std::size_t b = 0; b < open.size(); ++b) {
      if (a == b || open[a].size() < 10) continue;
      std::size_t close = 0;
      for (const auto& p : open[a])
        close += std::any_of(open[b].begin(), open[b].end(), [&](const Eigen::Vector3d& q) { return (p - q).norm() < near; });
      EXPECT_LE(2 * close, open[a].size()) << "open edge pass " << a << " runs along " << b;
    }
  ASSERT_TRUE(r.coating.has_value());
  EXPECT_LT(r.coating->surface.below_50pct, 0.05);
  EXPECT_GT(r.clearance.tilted_waypoints, 100u);
  EXPECT_GT(r.coating->walls.points, 0u);
  // The wrist: the spray axis turns no faster than 1°/mm of the gun's travel along 99 % of the
  // gun-on moves (measured by hand here; before the bound, 1.6°/mm, and 15°/mm where the
  // clearance stage's tilts ramped in against the pass); the passes that still turn faster are
  // the ones axis_turn_fast counts.
  std::vector<double> rates;
  std::size_t fast = 0;
  for (const auto& p : r.path.passes) {
    double worst = 0;
    for (std::size_t i = 1; i < p.waypoints.size(); ++i) {
      const sp::Waypoint& a = p.waypoints[i - 1];
      const sp::Waypoint& b = p.waypoints[i];
      if (!a.spray) continue;
      const double turn = std::acos(std::clamp(a.sprayDirection().dot(b.sprayDirection()), -1.0, 1.0)) * 180 / std::numbers::pi;
      rates.push_back(turn / std::max((b.position - a.position).norm(), 1e-3));
      worst = std::max(worst, rates.back());
    }
    fast += worst > 1.05 * o.pose.max_axis_turn_deg_per_mm;
  }
  std::sort(rates.begin(), rates.end());
  EXPECT_LE(rates[rates.size() * 99 / 100], o.pose.max_axis_turn_deg_per_mm);
  const sp::Diagnostic* said = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::axis_turn_fast);
  ASSERT_EQ(said != nullptr, fast > 0);
  if (said) {
    EXPECT_EQ(said->figures.at("passes"), static_cast<double>(fast));
  }
}

TEST(Plan, RunsOnTheRealSingleObjectScans) {
  for (const char* file : {"noether_raw_mesh_curved_scan.ply", "roscon_ring_with_holes_scan.ply"}) {
    SCOPED_TRACE(file);
    const auto in = sp::readFile(std::filesystem::path(SPRAYPATH_SHARED_DATA) / file, {sp::Units::m});
    sp::PlanOptions o;
    const auto r = sp::plan(in.cloud, o);
    EXPECT_GE(r.path.passes.size(), 3u);
    for (const auto& p : r.path.passes)
      for (const auto& w : p.waypoints) {
        ASSERT_TRUE(w.position.allFinite());
        // At the standoff, or moved back along the gun axis (at most max_backoff_mm) for clearance.
        const double standoff = (w.position - w.surface_point).norm();
        ASSERT_GE(standoff, 110 - 0.1);
        ASSERT_LE(standoff, 110 + o.clearance.max_backoff_mm + 0.1);
      }
    // A safe path, or a refusal: no robot program for a path that failed the clearance check.
    ASSERT_TRUE(r.path.safe.has_value());
    if (*r.path.safe) {
      EXPECT_GE(r.clearance.closest.clearance_mm, r.clearance.required_mm);
      // An edge pass whose approach dips at an end is shortened there, not left out whole (before,
      // one of these two scans lost one so, its rim unpainted).
      EXPECT_EQ(r.clearance.dropped_passes, 0u);
    } else {
      try {
        (void)sp::exportProgram(r.path, r.gun_speed_mm_s);
        ADD_FAILURE() << "a program was written for an unsafe path";
      } catch (const sp::Error& e) {
        EXPECT_EQ(e.kind(), sp::ErrorKind::unsafe);
      }
    }
  }
}

// Pass placement on a real scan whose layouts need clearance repairs: a layout the repairs leave
// unsafe is no choice (noether's curved scan kept one whose gun switched off at a hole's edge: its
// retract went through the part, and the plan was refused).
TEST(Plan, OptimiseFilmOnARealScanKeepsALayoutTheClearanceStageMakesSafe) {
  if (sp::testing::underSanitizer()) GTEST_SKIP() << "some 20 film layouts of a 0.5 m² scan: the plain build checks it";
  const auto in = sp::readFile(std::filesystem::path(SPRAYPATH_SHARED_DATA) / "noether_raw_mesh_curved_scan.ply", {sp::Units::m});
  sp::PlanOptions o;
  o.optimise = sp::FilmOptimisation::film;
  const auto r = sp::plan(in.cloud, o);
  ASSERT_TRUE(r.path.safe.has_value());
  EXPECT_TRUE(*r.path.safe);
  EXPECT_GE(r.clearance.closest.clearance_mm, r.clearance.required_mm);
  ASSERT_TRUE(r.parts.front().placement);
  const auto& pl = *r.parts.front().placement;
  EXPECT_TRUE(pl.scores[pl.chosen].safe);
  // Which layouts the repairs leave unsafe varies with the build's floating point (the release CLI
  // had one, this suite's build may have none): counted, not asserted.
  RecordProperty("unsafe_layouts", static_cast<int>(std::count_if(pl.scores.begin(), pl.scores.end(),
                                                                  [](const sp::PlacementScore& s) { return !s.safe; })));
}

TEST(Plan, SurfacePassesRunPastTheRimByTheMargin) {
  // The 600 × 500 door: each surface pass starts and ends this far outside the true rim, along
  // the pass (within one 5 mm waypoint step): the spray radius R = 125 mm when the raster alone
  // must paint the rim, R / 4 with edge passes, a double-beta footprint's semi-axis along the pass,
  // or what margin_mm says.
  struct Case {
    sp::EdgeMode edges;
    double along_mm, margin_mm, want_mm;
  };
  for (const Case c : {Case{sp::EdgeMode::off, 0, -1, 125}, Case{sp::EdgeMode::after, 0, -1, 31.25},
                       Case{sp::EdgeMode::off, 70, -1, 70}, Case{sp::EdgeMode::after, 0, 10, 10}}) {
    sp::PlanOptions o;
    o.edges.mode = c.edges;
    o.margin_mm = c.margin_mm;
    if (c.along_mm > 0) o.spray.kind = sp::SprayModelKind::double_beta, o.spray.semi_axis_x_mm = c.along_mm;
    const Scene s = planPart("door", 0, o);
    SCOPED_TRACE(::testing::Message() << "edges " << sp::toString(c.edges) << ", want " << c.want_mm << " mm");
    std::size_t checked = 0;
    for (const auto& p : s.plan.path.passes) {
      if (p.kind != sp::PassKind::surface) continue;
      const Eigen::Vector3d a = s.scan.part_to_base.inverse() * p.waypoints.front().surface_point;
      const Eigen::Vector3d b = s.scan.part_to_base.inverse() * p.waypoints.back().surface_point;
      const int k = std::abs(b.x() - a.x()) > std::abs(b.y() - a.y()) ? 0 : 1;  // the axis the pass runs along
      const double lo = s.part.min_uv[k], hi = s.part.max_uv[k];
      EXPECT_NEAR(lo - std::min(a[k], b[k]), c.want_mm, 5.0);
      EXPECT_NEAR(std::max(a[k], b[k]) - hi, c.want_mm, 5.0);
      ++checked;
    }
    EXPECT_GE(checked, 4u);
  }
}

// Surface pass positions along the slicing axis: the mean of each pass's on-part surface points,
// the pieces of a pass the clearance check cut apart (within 1 mm of each other) as one.
std::vector<double> planePositions(const sp::PlanResult& r, const Eigen::Vector3d& axis) {
  std::vector<std::pair<double, int>> s;  // (sum, count) per plane
  for (const auto& p : r.path.passes) {
    if (p.kind != sp::PassKind::surface) continue;
    double sum = 0;
    int n = 0;
    for (const auto& w : p.waypoints)
      if (w.on_part) sum += axis.dot(w.surface_point), ++n;
    if (!n) continue;
    const auto same =
        std::find_if(s.begin(), s.end(), [&](const auto& q) { return std::abs(q.first / q.second - sum / n) < 1.0; });
    if (same != s.end())
      same->first += sum, same->second += n;
    else
      s.emplace_back(sum, n);
  }
  std::vector<double> at;
  for (const auto& [sum, n] : s) at.push_back(sum / n);
  std::sort(at.begin(), at.end());
  return at;
}

TEST(Plan, RealisticOutliersRoundThePartChangeNeitherPoseNorPlanes) {
  for (const std::string& name : sp::testing::partsUnderTest({"door", "holes", "curved", "raised", "saddle", "lshape", "dome"})) {
    SCOPED_TRACE(name);
    sp::ScannerOptions so;
    so.noise_mm = 0.1;
    so.x_pitch_mm = so.frame_pitch_mm = 1;
    so.yaw_deg = 17 + 11 * static_cast<double>(name.size());
    const sp::SynthScan clean = sp::synthesize(sp::makePart(name), so);
    so.air_outliers = 0.005;
    const sp::SynthScan dirty = sp::synthesize(sp::makePart(name), so);
    ASSERT_GT(dirty.outlier_points, clean.part_points / 250);  // the outliers are there (0.5 %)
    const auto a = sp::plan(clean.cloud), b = sp::plan(dirty.cloud);
    const Eigen::Vector3d axis = a.frame.axes.col(0);
    const auto pa = planePositions(a, axis), pb = planePositions(b, axis);
    ASSERT_EQ(pa.size(), pb.size());
    ASSERT_FALSE(pa.empty());
    // The same slicing axis up to sign, and the same planes within 1 mm (issue 12; before the
    // robust extent in slicing.cpp 8.7 mm on the lshape, 1.9 mm on the dome).
    const double dot = a.frame.axes.col(0).dot(b.frame.axes.col(0));
    EXPECT_GT(std::abs(dot), std::cos(1.0 * std::numbers::pi / 180));
    double worst = 0;
    for (std::size_t i = 0; i < pa.size(); ++i) worst = std::max(worst, std::abs(pa[i] - pb[i]));
    RecordProperty(name + "_plane_shift_mm", std::to_string(worst));
    EXPECT_LE(worst, 1.0);
    // The same boundary: as many edge passes, each as long (the gun's path) within 2 %.
    auto edgeLengths = [](const sp::PlanResult& r) {
      std::vector<double> l;
      for (const auto& p : r.path.passes)
        if (p.kind == sp::PassKind::edge) {
          double s = 0;
          for (std::size_t k = 1; k < p.waypoints.size(); ++k)
            s += (p.waypoints[k].position - p.waypoints[k - 1].position).norm();
          l.push_back(s);
        }
      std::sort(l.begin(), l.end());
      return l;
    };
    const auto ea = edgeLengths(a), eb = edgeLengths(b);
    ASSERT_EQ(ea.size(), eb.size());
    for (std::size_t i = 0; i < ea.size(); ++i) EXPECT_NEAR(eb[i], ea[i], 0.02 * ea[i]) << "edge pass " << i;
    // Surface points and normals of the dirty scan's passes against the true part.
    const Scene truth{sp::makePart(name), dirty, b};
    std::vector<double> dist, nerr;
    for (const auto& pass : b.path.passes) {
      if (pass.kind != sp::PassKind::surface) continue;
      for (const auto& w : pass.waypoints) {
        if (!w.on_part) continue;
        dist.push_back(surfaceDistance(truth, w.surface_point));
        if (const auto n = trueNormal(truth, w.surface_point)) nerr.push_back(angleDeg(*n, w.normal));
      }
    }
    RecordProperty(name + "_p95_surface_mm", std::to_string(part_truth::percentile(dist, 0.95)));
    RecordProperty(name + "_p95_normal_deg", std::to_string(part_truth::percentile(nerr, 0.95)));
    EXPECT_LE(part_truth::percentile(dist, 0.95), 0.3);
    EXPECT_LE(part_truth::percentile(nerr, 0.95), 2.0);
    EXPECT_TRUE(b.path.safe.value_or(false));
  }
}

namespace {
// The faces of `mesh` whose unit normal (counter-clockwise) has z above `min_z`.
std::vector<std::array<std::uint32_t, 3>> facesUp(const sp::Mesh& mesh, float min_z) {
  std::vector<std::array<std::uint32_t, 3>> out;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3f n = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    if (n.z() > min_z * n.norm()) out.push_back(f);
  }
  return out;
}
}  // namespace

TEST(Plan, SparseMeshesSampledOnTheirFacesPlanLikeADenseScan) {
  // A reconstruction of a part's top as a sparse mesh (triangles of ~9 mm, a few thousand
  // vertices), placed where the dense scan saw it: sampled on its faces it gets the dense scan's
  // passes, surface points and normals (issue 12: p95 0.3 mm, 3°, passes within 2 mm).
  for (const std::string name : {"door", "curved", "dome"}) {
    SCOPED_TRACE(name);
    const Scene dense = planPart(name, 0);
    const sp::Mesh closed = sp::tessellate(dense.part, 9.0);
    std::vector<Eigen::Vector3f> vertices;
    for (const auto& v : closed.vertices) vertices.push_back((dense.scan.part_to_base * v.cast<double>()).cast<float>());
    const auto top = facesUp(closed, 0.05f);  // the faces the sensor sees
    ASSERT_LT(vertices.size(), 10000u);
    const sp::MeshSampling sampled = sp::sampleMesh(vertices, top);
    const Scene sparse{dense.part, dense.scan, sp::plan(sampled.cloud)};
    std::vector<double> dist, nerr;
    for (const auto& pass : sparse.plan.path.passes) {
      if (pass.kind != sp::PassKind::surface) continue;
      for (const auto& w : pass.waypoints) {
        if (!w.on_part) continue;
        dist.push_back(surfaceDistance(sparse, w.surface_point));
        if (part_truth::rimDistance(dense.scan, w.surface_point) < 20) continue;  // away from the rims
        if (const auto n = trueNormal(sparse, w.surface_point)) nerr.push_back(angleDeg(*n, w.normal));
      }
    }
    ASSERT_GT(dist.size(), 100u);
    ASSERT_GT(nerr.size(), 100u);
    RecordProperty(name + "_p95_surface_mm", std::to_string(part_truth::percentile(dist, 0.95)));
    RecordProperty(name + "_p95_normal_deg", std::to_string(part_truth::percentile(nerr, 0.95)));
    EXPECT_LE(part_truth::percentile(dist, 0.95), 0.3);
    EXPECT_LE(part_truth::percentile(nerr, 0.95), 3.0);
    const Eigen::Vector3d axis = dense.plan.frame.axes.col(0);
    const auto pd = planePositions(dense.plan, axis), ps = planePositions(sparse.plan, axis);
    ASSERT_EQ(pd.size(), ps.size());
    for (std::size_t i = 0; i < pd.size(); ++i) EXPECT_NEAR(pd[i], ps[i], 2.0) << "pass " << i;
    EXPECT_TRUE(sparse.plan.path.safe.value_or(false));
  }
}

TEST(Plan, TheUndersideOfAClosedMeshIsNotPlanned) {
  // A multi-view mesh of the door: top, side walls and underside. The gun sees the top and the
  // walls (the faces not facing down): the underside is hidden (counted in the stage table) and
  // the passes are those of the faces it sees.
  const sp::PartModel door = sp::makePart("door");
  const sp::Mesh closed = sp::tessellate(door, 9.0);
  const auto top = facesUp(closed, -0.05f);  // top and walls
  const sp::MeshSampling all = sp::sampleMesh(closed.vertices, closed.faces), seen = sp::sampleMesh(closed.vertices, top);
  const sp::PlanResult a = sp::plan(all.cloud), t = sp::plan(seen.cloud);
  const auto row =
      std::find_if(a.path.stages.begin(), a.path.stages.end(), [](const auto& s) { return s.id == sp::StageId::visibility; });
  ASSERT_NE(row, a.path.stages.end());
  // About the underside's 600 × 500 mm at 2 mm (one sample per voxel) is hidden.
  EXPECT_GT(static_cast<double>(row->in - row->out), 0.9 * 600 * 500 / 4);
  EXPECT_LT(static_cast<double>(row->in - row->out), 1.1 * 600 * 500 / 4);
  const sp::Diagnostic* hidden = sp::findDiagnostic(a.diagnostics, sp::DiagnosticCode::hidden_points);
  ASSERT_NE(hidden, nullptr);
  EXPECT_EQ(hidden->figures.at("points"), static_cast<double>(row->in - row->out));
  EXPECT_EQ(sp::findDiagnostic(t.diagnostics, sp::DiagnosticCode::hidden_points),
            nullptr);  // nothing under the top when only it is seen
  EXPECT_TRUE(a.path.safe.value_or(false));
  const Eigen::Vector3d axis = t.frame.axes.col(0);
  const auto pa = planePositions(a, axis), pt = planePositions(t, axis);
  ASSERT_EQ(pa.size(), pt.size());
  ASSERT_FALSE(pa.empty());
  for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_NEAR(pa[i], pt[i], 2.0) << "pass " << i;
  for (const auto& p : a.path.passes)
    for (const auto& w : p.waypoints) ASSERT_GT(w.position.z(), door.thickness_mm) << "a gun position below the top";
}

TEST(Plan, APartSmallerThanTheSprayGetsAMinimalPath) {
  // A 150 × 100 mm plate (under 2 R = 250 mm): one pass across it with the full overspray margin,
  // no ring of edge passes laying most of the paint; the film still covers all of it.
  sp::PointCloud plate;
  for (double x = 0; x <= 150; x += 1)
    for (double y = 0; y <= 100; y += 1) plate.points.emplace_back(static_cast<float>(x), static_cast<float>(y), 10.0f);
  sp::PlanOptions o;
  o.simulate = true;
  const sp::PlanResult r = sp::plan(plate, o);
  std::size_t surface = 0, edge = 0;
  for (const auto& p : r.path.passes) (p.kind == sp::PassKind::surface ? surface : edge)++;
  EXPECT_GE(surface, 1u);
  EXPECT_LE(surface, 2u);
  EXPECT_EQ(edge, 0u);
  EXPECT_TRUE(r.path.safe.value_or(false));
  EXPECT_GE(r.coverage, 0.99);
  const sp::Diagnostic* small = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::part_smaller_than_spray);
  ASSERT_NE(small, nullptr);
  EXPECT_EQ(small->figures.at("footprint_mm"), 2 * o.spray.acrossRadius());
  EXPECT_LT(std::max(small->figures.at("length_mm"), small->figures.at("width_mm")), 2 * o.spray.acrossRadius());
  EXPECT_EQ(small->part, 1u);
  ASSERT_TRUE(r.coating.has_value());
  EXPECT_LT(r.coating->surface.below_50pct, 0.05);  // painted all over
  // Given vs used: the edges were turned off and the margin is the full radius, and it says so
  // (the surface passes run the full radius past the plate's ends, within one waypoint step).
  std::map<std::string, sp::ResolvedOption> used;
  for (const auto& v : sp::resolvedOptions(r, o)) used[v.key] = v;
  ASSERT_TRUE(used.contains("edges"));
  EXPECT_EQ(used["edges"].given, "after");
  EXPECT_EQ(used["edges"].used, "off");
  ASSERT_TRUE(used.contains("margin_mm"));
  EXPECT_EQ(used["margin_mm"].used, "125");
  EXPECT_FALSE(used.contains("edge_offset_mm"));  // no edge passes, no offset
  double lo = 1e9, hi = -1e9;
  for (const auto& p : r.path.passes)
    for (const auto& w : p.waypoints) {
      const double t = r.frame.axes.col(1).dot(w.surface_point - r.frame.centroid);
      lo = std::min(lo, t), hi = std::max(hi, t);
    }
  const double along = std::abs(r.frame.axes.col(1).x()) > 0.5 ? 150 : 100;  // the plate's length along the pass
  EXPECT_NEAR(hi - lo, along + 2 * 125, 2 * 5.0);
}

TEST(Plan, ResolvedOptionsSayWhatWasGivenAndWhatWasUsed) {
  sp::PlanOptions o;
  o.target_thickness_um = 30;
  const Scene s = planPart("door", 0, o);
  std::map<std::string, sp::ResolvedOption> used;
  for (const auto& v : sp::resolvedOptions(s.plan, o)) used[v.key] = v;
  // The 600 × 500 door: the interval a′ the passes are apart, measured on them, not the 133.125 given.
  ASSERT_TRUE(used.contains("path_interval_mm"));
  EXPECT_EQ(used["path_interval_mm"].given, "133.125");
  std::vector<double> at;
  for (const auto& p : s.plan.path.passes)
    if (p.kind == sp::PassKind::surface)
      at.push_back(s.plan.frame.axes.col(0).dot(p.waypoints[p.waypoints.size() / 2].surface_point));
  std::sort(at.begin(), at.end());
  ASSERT_GE(at.size(), 2u);
  EXPECT_NEAR(std::stod(used["path_interval_mm"].used), (at.back() - at.front()) / static_cast<double>(at.size() - 1), 0.5);
  EXPECT_LT(std::stod(used["path_interval_mm"].used), 133.125);
  EXPECT_EQ(used["margin_mm"].used, "31.25");
  EXPECT_EQ(used["edge_offset_mm"].used, "62.5");
  EXPECT_EQ(used["min_clearance_mm"].used, "55");
  // The gun speed for 30 µm (CoatingAcceptance checks the film it lays): what the waypoints carry.
  ASSERT_TRUE(used.contains("gun_speed_mm_s"));
  EXPECT_EQ(used["gun_speed_mm_s"].given, "300");
  EXPECT_NEAR(std::stod(used["gun_speed_mm_s"].used), s.plan.path.passes.front().waypoints.front().speed_mm_s, 0.01);
  EXPECT_GT(std::abs(std::stod(used["gun_speed_mm_s"].used) - 300), 1.0);
  // Given explicitly, nothing is replaced but the interval, which follows the part.
  o.target_thickness_um = 0;
  o.margin_mm = 20, o.edges.offset_mm = 40, o.min_clearance_mm = 60;
  const Scene t = planPart("door", 0, o);
  for (const auto& v : sp::resolvedOptions(t.plan, o))
    EXPECT_EQ(v.key, "path_interval_mm") << v.key << " " << v.given << " -> " << v.used;
  // The stage table has the row.
  bool row = false;
  for (const auto& st : s.plan.path.stages)
    row = row || (st.id == sp::StageId::options_used && st.note.find("margin_mm auto -> 31.25") != std::string::npos);
  EXPECT_TRUE(row);
}

TEST(Plan, EachObjectOfACloudGetsItsOwnSafePasses) {
  // A door and a dome side by side in one scan: one set of passes per object, each on its own
  // object and the same as that object planned alone; --part picks one.
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.offset = Eigen::Vector2d(0, 300);
  const sp::SynthScan door = sp::synthesize(sp::makePart("door"), so);
  so.offset = Eigen::Vector2d(700, 300);
  so.yaw_deg = 20;
  const sp::SynthScan dome = sp::synthesize(sp::makePart("dome"), so);
  sp::PointCloud both = door.cloud;
  both.points.insert(both.points.end(), dome.cloud.points.begin(), dome.cloud.points.end());
  both.labels.insert(both.labels.end(), dome.cloud.labels.begin(), dome.cloud.labels.end());
  const sp::PlanResult r = sp::plan(both);
  ASSERT_EQ(r.parts.size(), 2u);
  EXPECT_EQ(r.pieces, 2u);
  EXPECT_TRUE(r.path.safe.value_or(false));
  EXPECT_GE(r.coverage, 0.9);
  const sp::PlanResult alone[2] = {sp::plan(door.cloud), sp::plan(dome.cloud)};
  const sp::SynthScan* scans[2] = {&door, &dome};
  for (std::size_t number : {1u, 2u}) {  // 1: the door (the larger), 2: the dome
    SCOPED_TRACE(number);
    sp::Aabb box = sp::boundingBox(scans[number - 1]->cloud.points);  // its own object, grown by 5 mm
    box.min.array() -= 5, box.max.array() += 5;
    std::size_t passes = 0;
    for (const auto& p : r.path.passes) {
      if (p.part != number) continue;
      ++passes;
      for (const auto& w : p.waypoints) {
        if (w.on_part && p.kind == sp::PassKind::surface) {
          ASSERT_TRUE(box.contains(w.surface_point.cast<float>()));
        }
      }
    }
    EXPECT_EQ(passes, alone[number - 1].path.passes.size());
    const Eigen::Vector3d axis = alone[number - 1].frame.axes.col(0);
    sp::PlanResult mine;
    for (const auto& p : r.path.passes)
      if (p.part == number) mine.path.passes.push_back(p);
    const auto pa = planePositions(alone[number - 1], axis), pm = planePositions(mine, axis);
    ASSERT_EQ(pa.size(), pm.size());
    ASSERT_FALSE(pa.empty());
    // Within 1 mm: the point spacing (and so the neighbourhoods) is measured on the whole cloud.
    for (std::size_t i = 0; i < pa.size(); ++i) EXPECT_NEAR(pa[i], pm[i], 1.0) << "pass " << i;
  }
  // Only the largest: the dome stays an obstacle.
  sp::PlanOptions o;
  o.part = 1;
  const sp::PlanResult largest = sp::plan(both, o);
  ASSERT_EQ(largest.parts.size(), 1u);
  for (const auto& p : largest.path.passes) EXPECT_EQ(p.part, 1u);
  const sp::Diagnostic* one = sp::findDiagnostic(largest.diagnostics, sp::DiagnosticCode::one_part_planned);
  ASSERT_NE(one, nullptr);
  EXPECT_EQ(one->part, 1u);
  EXPECT_EQ(one->figures.at("parts"), 2);
  EXPECT_EQ(largest.path.passes.size(), alone[0].path.passes.size());
  o.part = 3;
  EXPECT_THROW((void)sp::plan(both, o), sp::Error);
}

TEST(Plan, APathThatReachesLittleOfThePartIsRefused) {
  // noether's wavy test sheet read as metres: 10.5 m across, 757 vertices about 200 mm apart. Two
  // fragments of passes survive the slicing; they cannot paint a 10 m sheet. (Its vertices alone,
  // as one part: they are too far apart to link into one piece. Sampled on its faces, as the
  // command line does, it is a sheet and gets a path: Cli/RealScan.PlanRunsOnItInMetres.)
  const auto in = sp::readFile(std::filesystem::path(SPRAYPATH_SHARED_DATA) / "noether_wavy_mesh_with_hole.ply", {sp::Units::m});
  sp::PlanOptions one;
  one.outliers.separate_parts = false;
  try {
    (void)sp::plan(in.cloud, one);
    ADD_FAILURE() << "a plan reaching a few % of the part was returned";
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("reaches only"), std::string::npos) << e.what();
  }
  sp::PlanOptions o = one;
  o.min_coverage = 0;  // asked for anyway: returned, with the figure
  const auto r = sp::plan(in.cloud, o);
  EXPECT_LT(r.coverage, 0.5);
  // A dense scan of the door is reached everywhere.
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  EXPECT_GT(sp::plan(sp::synthesize(sp::makePart("door"), so).cloud).coverage, 0.99);
}

TEST(Plan, OneAndTwoThreadsWriteTheSameToolPath) {
  // A curved panel with realistic outliers, its coordinates on a 0.25 mm lattice (equal neighbour
  // distances everywhere): planned on one thread and on two, the tool path JSON is byte for byte the same once
  // the stage timings (which differ from run to run) and their side-by-side marks (only two threads run
  // stages side by side) are cleared.
  sp::ScannerOptions so;
  so.noise_mm = 0;
  so.yaw_deg = 0;
  so.air_outliers = 0.005;
  sp::SynthScan scan = sp::synthesize(sp::makePart("curved"), so);
  for (auto& p : scan.cloud.points) p = (p * 4).array().round().matrix() / 4;  // a 0.25 mm lattice
  auto planned = [&](int threads, bool& beside) {
    sp::PlanOptions o;
    o.threads = threads;
    sp::PlanResult r = sp::plan(scan.cloud, o);
    beside = false;
    for (auto& s : r.path.stages) beside = beside || s.beside, s.ms = 0, s.beside = false;
    return sp::toolPathToJson(r, o, {});
  };
  const int caller = omp_get_max_threads();
  bool beside_one = true, beside_two = false;
  const std::string one = planned(1, beside_one), two = planned(2, beside_two);
  EXPECT_EQ(omp_get_max_threads(), caller) << "the plan gives the caller's thread count back";
  // The option reaches the side-by-side stages: none on one thread, the raster beside the edges on two.
  EXPECT_FALSE(beside_one);
  EXPECT_TRUE(beside_two);
  ASSERT_FALSE(one.empty());
  EXPECT_TRUE(one == two) << "the tool paths differ from byte "
                          << std::distance(one.begin(), std::mismatch(one.begin(), one.end(), two.begin(), two.end()).first);
}

// optimise film on every synthetic part with realistic outliers round it and a random yaw: the
// whole facing surface nearer the target film than at the planned speed, and the figures hold
// when the written tool path is simulated again from the file alone.
TEST(Plan, OptimiseFilmEvensTheWholeSurfaceAndHoldsFromTheFile) {
  for (const std::string& name : sp::testing::partsUnderTest({std::begin(kFilmParts), std::end(kFilmParts)})) {
    SCOPED_TRACE(name);
    const sp::PointCloud cloud = realisticScan(name, 13 + 7 * static_cast<double>(name.size()));
    sp::PlanOptions o;
    o.optimise = sp::FilmOptimisation::film;
    const sp::PlanResult r = sp::plan(cloud, o);
    ASSERT_TRUE(r.optimisation && r.coating);
    const auto& after = r.coating->surface;
    EXPECT_LT(r.optimisation->speeds.rms_after_um, r.optimisation->speeds.rms_before_um);
    // Against the default plan's film (fixed layout and speed): the whole surface more even
    // (issue 13: >= 90 % within ±10 %, interior CV <= 3 %). Paint comes after uniformity: not checked.
    sp::PlanOptions fixed;
    fixed.simulate = true;
    const sp::PlanResult d = sp::plan(cloud, fixed);
    ASSERT_TRUE(d.coating);
    EXPECT_GT(after.within_10pct, std::min(0.97, d.coating->surface.within_10pct + 0.02));
    EXPECT_GE(after.within_10pct, 0.9);
    EXPECT_LE(r.coating->interior_figures.cv, 0.03);
    RecordProperty(name + "_min_of_reference", std::to_string(after.min_um / after.reference_um));
    // Nowhere thin (issue 13: 0.8), mixed pixels hanging below the rims included (they are not
    // surface; counted, they took the door's and the panel's figure to 0.48 and 0.06). The outer
    // corners, which a cube's sample does not see, were at 0.76 before the rim samples and the
    // speed solve's floor; now 0.86-0.96 here.
    EXPECT_GE(after.min_um, 0.8 * after.reference_um);
    // Issue 13: the door's transfer efficiency >= 60 % at that uniformity (46 % before).
    if (name == "door") {
      EXPECT_GE(r.coating->deposited_volume_mm3, 0.6 * r.coating->sprayed_volume_mm3);
    }
    // Pass placement simulated several layouts, the configured one first.
    ASSERT_TRUE(r.parts.front().placement);
    const auto& tried = r.parts.front().placement->candidates;
    EXPECT_GE(tried.size(), 3u);
    // The edge passes were tried tilted too (15° and 30°), on a layout that keeps them (all seven
    // parts here have a closed rim; open passes are planned without tilt, and not tried so).
    if (std::any_of(tried.begin(), tried.end(), [](const auto& c) { return c.edges != sp::EdgeChoice::none; })) {
      for (const double tilt : {15.0, 30.0}) {
        EXPECT_TRUE(std::any_of(tried.begin(), tried.end(), [&](const auto& c) {
          return c.edge_tilt_deg == tilt && c.edges != sp::EdgeChoice::none;
        })) << tilt;
      }
    }
    // Where the passes cross holes, the gun was tried off sooner over them (at their edges, and 20 %
    // of the gap past them).
    if (name == "holes") {
      for (const double share : {0.0, 0.2}) {
        EXPECT_TRUE(std::any_of(tried.begin(), tried.end(), [&](const auto& c) { return c.gap_margin_share == share; })) << share;
      }
    }
    // From the file and the scan alone (as spraypath simulate does it): the same film, bit for bit.
    const sp::ToolPathDocument doc = sp::parseToolPath(sp::toolPathToJson(r, o, {name, cloud.size(), "mm"}), name);
    sp::CoatingOptions c = doc.options.coating;
    c.gun_speed_mm_s = doc.options.gun_speed_mm_s, c.standoff_mm = doc.options.pose.standoff_mm;
    const sp::FilmCloud fc = sp::filmCloud(cloud, doc.options);
    EXPECT_EQ(fc.cloud.points, r.planned_cloud.points);
    const sp::CoatingResult again =
        sp::simulateCoating(fc.cloud, sp::KdTree(fc.cloud.points), fc.spacing_mm, doc.path, doc.options.spray, c);
    EXPECT_EQ(again.surface.within_10pct, after.within_10pct);
    EXPECT_EQ(again.surface.mean_um, after.mean_um);
  }
}

// Issue 13: --path-interval auto (pass placement by simulation at the fixed gun speed) never
// gives a less even whole surface than the fixed default, by the full simulation, on any
// synthetic part.
TEST(Plan, AutoIntervalIsNeverLessEvenThanTheDefault) {
  for (const std::string& name : sp::testing::partsUnderTest({std::begin(kFilmParts), std::end(kFilmParts)})) {
    SCOPED_TRACE(name);
    const sp::PointCloud cloud = realisticScan(name, 29 + 11 * static_cast<double>(name.size()));
    sp::PlanOptions fixed;
    fixed.simulate = true;
    sp::PlanOptions automatic = fixed;
    automatic.auto_interval = true;
    const sp::PlanResult d = sp::plan(cloud, fixed), a = sp::plan(cloud, automatic);
    ASSERT_TRUE(d.coating && a.coating);
    EXPECT_GE(a.coating->surface.within_10pct, d.coating->surface.within_10pct);
    EXPECT_LE(a.coating->surface.cv, d.coating->surface.cv);
    ASSERT_TRUE(a.parts.front().placement);
    EXPECT_FALSE(d.parts.front().placement);
  }
}

// A path too long to try layouts of is planned as configured, and says so.
TEST(Plan, PlacementIsSkippedOnAPathOfTooManyWaypoints) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 4;
  const sp::PointCloud cloud = sp::synthesize(sp::makePart("door"), so).cloud;
  sp::PlanOptions o;
  o.auto_interval = true;
  o.placement.max_waypoints = 100;
  const sp::PlanResult r = sp::plan(cloud, o);
  EXPECT_FALSE(r.parts.front().placement);
  const sp::Diagnostic* d = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::placement_skipped);
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->figures.at("waypoints"), static_cast<double>(r.path.waypointCount()));
  EXPECT_EQ(d->figures.at("max_waypoints"), 100.0);
  // The default layout: the even rule at the configured interval, as without auto.
  sp::PlanOptions fixed;
  EXPECT_EQ(sp::plan(cloud, fixed).interval_used_mm, r.interval_used_mm);
}

// Every diagnostic plans raise keeps to its code's entry in the table (only the figures it names),
// on realistic scans and real files that raise many of them: outliers, debris and parts, hidden
// surface, a small part, a gun speed out of range, clearance repairs, film figures.
TEST(Plan, EveryDiagnosticKeepsToItsCodesEntry) {
  std::set<sp::DiagnosticCode> seen;
  auto check = [&](const sp::PlanResult& r) {
    sp::test::expectDocumented(r.diagnostics, r.parts.size());
    for (const auto& d : r.diagnostics) seen.insert(d.code);
  };
  sp::PlanOptions film;
  film.simulate = true;
  for (const char* name : {"door", "holes", "lshape", "dome"}) check(sp::plan(realisticScan(name, 25), film));
  sp::PlanOptions fast = film;
  fast.target_thickness_um = 0.5;  // a gun speed far outside 10-2000 mm/s
  check(sp::plan(realisticScan("door", 10), fast));
  for (const char* file :
       {"roscon_ring_with_holes_scan.ply", "rosi_kinect_table_with_boxes.pcd", "snp_fanuc_tabletop_box_scan.ply"}) {
    SCOPED_TRACE(file);
    const auto in = sp::readFile(std::filesystem::path(SPRAYPATH_SHARED_DATA) / file, {sp::Units::m});
    sp::PlanOptions o;
    o.min_coverage = 0;
    check(sp::plan(in.cloud, o));
  }
  EXPECT_GE(seen.size(), 8u) << "the plans above raise many codes";
  EXPECT_TRUE(seen.count(sp::DiagnosticCode::isolated_points_dropped));
  EXPECT_TRUE(seen.count(sp::DiagnosticCode::gun_speed_out_of_range));
}

// A part of several that cannot be planned (here a rod: a line of points, nothing to slice) is
// skipped with a diagnostic naming it, and the others are planned as they are alone; asked for by
// --part it still refuses.
TEST(Plan, APartOfSeveralThatCannotBePlannedIsSkippedWithItsReason) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.offset = Eigen::Vector2d(0, 300);
  const sp::SynthScan door = sp::synthesize(sp::makePart("door"), so);
  sp::PointCloud both = door.cloud;
  const std::size_t rod = 2000;  // more than the debris share of the door's points
  for (std::size_t i = 0; i < rod; ++i) both.points.emplace_back(500.f + 0.2f * static_cast<float>(i), 800.f, 30.f);
  both.labels.clear();
  const sp::PlanResult r = sp::plan(both);
  ASSERT_EQ(r.pieces, 2u);
  ASSERT_EQ(r.parts.size(), 1u) << "the door planned, the rod skipped";
  EXPECT_EQ(r.parts.front().number, 1u);
  const sp::Diagnostic* skipped = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::part_skipped);
  ASSERT_NE(skipped, nullptr);
  EXPECT_EQ(skipped->part, 2u);
  EXPECT_EQ(skipped->figures.at("points"), static_cast<double>(rod));
  EXPECT_NEAR(skipped->figures.at("y_mm"), 800, 1);
  EXPECT_TRUE(r.path.safe.value_or(false));
  const sp::PlanResult alone = sp::plan(door.cloud);
  EXPECT_EQ(r.path.passes.size(), alone.path.passes.size());
  sp::PlanOptions only_rod;
  only_rod.part = 2;
  EXPECT_THROW((void)sp::plan(both, only_rod), sp::Error) << "--part asking for exactly that part refuses";
}

// A part scanned by a top sensor and two side sensors: their interleaved lattices make any point's
// nearest neighbour far nearer than a sensor's pitch; sized from each sensor's own lattice the
// neighbourhoods keep the walls, and the part stays one part.
TEST(Plan, ARigsInterleavedLatticesKeepThePartWhole) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.air_outliers = 0.005;
  so.yaw_deg = 20;
  so.rig = sp::namedRig("top+sides", 600);
  const sp::SynthScan s = sp::synthesize(sp::makePart("box"), so);
  const sp::PlanResult r = sp::plan(s.cloud);
  EXPECT_NEAR(r.point_spacing_mm, 2, 0.3) << "each sensor's own pitch";
  EXPECT_EQ(r.pieces, 1u);
  ASSERT_FALSE(r.parts.empty());
  for (const auto& part : r.parts) EXPECT_EQ(part.number, 1u) << "one part: its top and its walls";
  const sp::Diagnostic* isolated = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::isolated_points_dropped);
  ASSERT_NE(isolated, nullptr);
  EXPECT_LT(isolated->figures.at("points"), 2.0 * static_cast<double>(s.outlier_points)) << "walls are not outliers";
}

// Where two sensors see the same surface (the box's top, seen by all three) they agree to the
// noise; one sensor 2 mm off (a miscalibrated extrinsic) is said so, with the figure.
TEST(Plan, SensorsThatDisagreeOnOneSurfaceAreSaidSo) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.noise_mm = 0.1;
  so.rig = sp::namedRig("top+sides", 600);
  sp::SynthScan s = sp::synthesize(sp::makePart("box"), so);
  sp::PlanOptions o;
  o.min_coverage = 0;
  const sp::PlanResult calibrated = sp::plan(s.cloud, o);
  const sp::StageReport* row = sp::findStage(calibrated.path.stages, sp::StageId::sensor_agreement);
  ASSERT_NE(row, nullptr);
  EXPECT_GT(row->out, 1000u) << "points of the top seen by two sensors";
  EXPECT_EQ(sp::findDiagnostic(calibrated.diagnostics, sp::DiagnosticCode::sensors_disagree), nullptr) << row->note;
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    if (s.cloud.scalars[0].values[i] == 2) s.cloud.points[i].z() += 2;
  const sp::PlanResult off = sp::plan(s.cloud, o);
  const sp::Diagnostic* d = sp::findDiagnostic(off.diagnostics, sp::DiagnosticCode::sensors_disagree);
  ASSERT_NE(d, nullptr);
  EXPECT_NEAR(d->figures.at("p95_mm"), 2, 0.5);
}

// An offline scan with frames missing across the part (a saved line part, a recorded stream): a
// 4 mm band across the door holds no points. Planned as it is, the door is two parts, each with
// its own rim along the cut; with the band given as a scan gap (`scan_gaps`, `--scan-gap`), one
// part whose edge pass runs round the door only, as the whole door's does.
TEST(Plan, AScanGapGivenOfflineKeepsThePartWhole) {
  sp::PointCloud cloud = realisticScan("door", 0, 2);
  float lo = 1e9f, hi = -1e9f, left = 1e9f, right = -1e9f;
  for (const auto& p : cloud.points)
    if (p.z() > 5)
      lo = std::min(lo, p.y()), hi = std::max(hi, p.y()), left = std::min(left, p.x()), right = std::max(right, p.x());
  const double mid = 0.5 * (lo + hi);
  std::erase_if(cloud.points, [&](const Eigen::Vector3f& p) { return std::abs(p.y() - mid) < 2; });
  cloud.labels.clear();
  const sp::PlanResult cut = sp::plan(cloud);
  EXPECT_EQ(cut.parts.size(), 2u);
  sp::PlanOptions o;
  sp::setPlanOption(o, "scan_gaps", fmt::format("[[{}, {}]]", mid - 3, mid + 3), "scan_gaps");
  ASSERT_EQ(o.scan_gaps.size(), 1u);
  const sp::PlanResult whole = sp::plan(cloud, o);
  ASSERT_EQ(whole.parts.size(), 1u);
  std::size_t edges = 0;
  for (const sp::Pass& p : whole.path.passes) {
    if (p.kind != sp::PassKind::edge) continue;
    ++edges;
    for (const sp::Waypoint& w : p.waypoints)  // round the door, never along the band: near it only at the door's sides
      if (std::abs(w.surface_point.y() - mid) < 20) {
        EXPECT_LT(std::min(std::abs(w.surface_point.x() - left), std::abs(w.surface_point.x() - right)), 30)
            << w.surface_point.transpose();
      }
  }
  EXPECT_EQ(edges, 1u);
  EXPECT_NE(sp::planOptionsToJson(o).find("\"scan_gaps\""), std::string::npos);
  EXPECT_THROW(sp::setPlanOption(o, "scan_gaps", "[[130, 120]]", "scan_gaps"), sp::Error);  // to before from
  EXPECT_THROW(sp::setPlanOption(o, "scan_gaps", "\"120,130\"", "scan_gaps"), sp::Error);
}
