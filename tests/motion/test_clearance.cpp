// The clearance stage: the obstacle model against brute force, and whole plans of adversarial
// parts (a dome, an overhang, a tall post beside a low panel, a ragged open rim) checked by an
// independent reference: every motion of the exported program sampled every millimetre and
// measured to every point of the cloud (k-d index, itself tested against brute force) and to the
// belt, or the plan refused with no program.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "spraypath/clearance.hpp"
#include "spraypath/error.hpp"
#include "spraypath/export.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {

// Distance from p to the column under point q (q and everything below it along +z).
double columnDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  const double h = std::hypot(p.x() - q.x(), p.y() - q.y());
  const double dz = std::max(0.0, p.z() - q.z());
  return std::hypot(h, dz);
}

// The smallest distance from any motion of `m` to the cloud points and the belt z = 0, sampled
// every `step` mm along linear motions and on a grid over the box of each joint motion.
double referenceClearance(const std::vector<sp::Motion>& m, const sp::PointCloud& cloud, double step = 1.0) {
  const sp::KdTree tree(cloud.points);
  double best = 1e300;
  auto at = [&](const Eigen::Vector3d& p) {
    std::uint32_t i = 0;
    float d2 = 0;
    tree.knn(p.cast<float>(), 1, &i, &d2);
    best = std::min({best, std::sqrt(static_cast<double>(d2)), p.z()});
  };
  at(m.front().pose.translation());
  for (std::size_t k = 1; k < m.size(); ++k) {
    const Eigen::Vector3d a = m[k - 1].pose.translation(), b = m[k].pose.translation();
    if (m[k].kind == sp::Motion::Kind::joint) {
      const Eigen::Vector3d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
      const Eigen::Vector3d n = ((hi - lo) / 20).cwiseMax(Eigen::Vector3d::Constant(1e-9));
      for (double x = lo.x(); x <= hi.x() + 1e-9; x += n.x())
        for (double y = lo.y(); y <= hi.y() + 1e-9; y += n.y())
          for (double z = lo.z(); z <= hi.z() + 1e-9; z += n.z()) at({x, y, z});
      continue;
    }
    const double len = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int s = 0; s <= steps; ++s) at(a + (b - a) * (static_cast<double>(s) / steps));
  }
  return best;
}

// A safe plan keeps the clearance on every motion of its program (reference above); an unsafe
// one gets no program.
void expectSafeOrUnsafe(const sp::PlanResult& r, const sp::PointCloud& cloud, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(r.path.safe.has_value());
  ::testing::Test::RecordProperty(what, *r.path.safe ? "safe" : "refused");
  if (!*r.path.safe) {
    EXPECT_THROW((void)sp::exportProgram(r.path, r.gun_speed_mm_s), sp::Error);
    EXPECT_GT(r.clearance.violations(), 0u);
    EXPECT_FALSE(r.clearance.problems.empty());
    return;
  }
  const auto motions = sp::motionList(r.path, r.gun_speed_mm_s, sp::ExportOptions{});
  const double ref = referenceClearance(motions, cloud);
  EXPECT_GE(ref, r.clearance.required_mm - 0.3) << "a motion of a path called safe comes too close";
  EXPECT_NO_THROW((void)sp::exportProgram(r.path, r.gun_speed_mm_s));
}

// The same for planning `cloud` from scratch, where a plan may also be refused outright (a path
// that would reach too little of the part once the unsafe waypoints are cut).
void expectSafeOrRefused(const sp::PointCloud& cloud, const std::string& what) {
  try {
    expectSafeOrUnsafe(sp::plan(cloud), cloud, what);
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input) << what << ": " << e.what();
    ::testing::Test::RecordProperty(what, "refused");
  }
}

sp::PointCloud grid(double x0, double x1, double y0, double y1, double step, const std::function<double(double, double)>& z) {
  sp::PointCloud c;
  for (double x = x0; x <= x1 + 1e-9; x += step)
    for (double y = y0; y <= y1 + 1e-9; y += step) c.points.emplace_back(x, y, z(x, y));
  return c;
}

}  // namespace

TEST(Clearance, ObstacleDistanceIsALowerBoundWithinACellOfBruteForce) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-100, 100), h(0, 40);
  sp::PointCloud c;
  for (int i = 0; i < 3000; ++i) c.points.emplace_back(u(rng), u(rng), h(rng));
  const double cell = 2;
  const sp::Obstacles obs(c.points, Eigen::Vector3d::UnitZ(), std::nullopt, cell);
  std::uniform_real_distribution<double> q(-150, 150), qz(-20, 150);
  std::size_t checked = 0;
  for (int t = 0; t < 400; ++t) {
    const Eigen::Vector3d p(q(rng), q(rng), qz(rng));
    double brute = 1e300;
    for (const auto& pt : c.points) brute = std::min(brute, columnDistance(p, pt.cast<double>()));
    const double got = obs.distance(p, 1e4);
    EXPECT_LE(got, brute + 1e-6);
    EXPECT_GE(got, brute - cell * std::sqrt(2.0) - 1e-6);
    ++checked;
  }
  EXPECT_EQ(checked, 400u);
  // A box (a joint move's span) against the columns, by brute force: from its nearest point to
  // each column, across and down to the column's top.
  std::uniform_real_distribution<double> size(0, 60);
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3d a(q(rng), q(rng), qz(rng)), b = a + Eigen::Vector3d(size(rng), size(rng), size(rng));
    double brute = 1e300;
    for (const auto& pt : c.points) {
      const Eigen::Vector3d p = pt.cast<double>();
      const double dx = std::max({0.0, a.x() - p.x(), p.x() - b.x()}), dy = std::max({0.0, a.y() - p.y(), p.y() - b.y()});
      brute = std::min(brute, std::sqrt(dx * dx + dy * dy + std::pow(std::max(0.0, a.z() - p.z()), 2)));
    }
    const double got = obs.boxDistance(a, b);
    EXPECT_LE(got, brute + 1e-6) << "box " << t;
    EXPECT_GE(got, brute - cell * std::sqrt(2.0) - 1e-6) << "box " << t;
  }
  // The belt: below it the distance is negative.
  const sp::Obstacles with_belt(c.points, Eigen::Vector3d::UnitZ(), sp::Plane{}, cell);
  EXPECT_LT(with_belt.distance({500, 500, -3}), 0);
  EXPECT_NEAR(with_belt.distance({500, 500, 30}), 30, 1e-9);
  // A box over the cloud is as far as its underside is above the highest point in its footprint.
  EXPECT_NEAR(obs.boxDistance({-300, -300, 100}, {300, 300, 200}), 100 - obs.top(), 1e-3);
}

TEST(Clearance, StraightMovesBetweenPassesCutThroughADomeAndTheTravelPlaneDoesNot) {
  sp::ScannerOptions so;
  so.noise_mm = 0.1;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  const sp::SynthScan scan = sp::synthesize(sp::makePart("dome"), so);
  const sp::PlanResult r = sp::plan(scan.cloud);
  ASSERT_TRUE(r.path.travel);
  EXPECT_NEAR(r.path.travel->height_mm, r.clearance.required_mm + 150 + 10, 1.0);  // dome top at 150 mm
  expectSafeOrUnsafe(r, scan.cloud, "dome");
  EXPECT_TRUE(r.path.safe.value_or(false)) << "a dome is a plain convex part: it must get a safe path";
  // The same passes with the old joint moves straight from pass to pass: the check finds them.
  sp::ToolPath old = r.path;
  old.travel.reset();
  const sp::Obstacles obs(scan.cloud.points, Eigen::Vector3d::UnitZ(), sp::Plane{}, 2.0);
  const sp::ClearanceResult c = sp::checkMotions(obs, sp::motionList(old, 300, sp::MotionOptions{}), r.clearance.required_mm);
  EXPECT_FALSE(c.safe);
  EXPECT_GT(c.violations(), 0u);
}

TEST(Clearance, AdversarialPartsGetASafePathOrARefusal) {
  // Overhang: a shelf 40 mm above one half of a panel, both seen (a multi-view scan).
  {
    sp::PointCloud c = grid(-300, 300, -250, 250, 3, [](double, double) { return 20.0; });
    const sp::PointCloud shelf = grid(0, 300, -250, 250, 3, [](double, double) { return 60.0; });
    c.points.insert(c.points.end(), shelf.points.begin(), shelf.points.end());
    expectSafeOrRefused(c, "overhang");
  }
  // A tall post (80 × 80 mm, 300 mm high, top only as a scanner from above sees it) beside a low panel.
  {
    sp::PointCloud c = grid(-300, 300, -250, 250, 3, [](double, double) { return 20.0; });
    const sp::PointCloud post = grid(320, 400, -40, 40, 3, [](double, double) { return 300.0; });
    c.points.insert(c.points.end(), post.points.begin(), post.points.end());
    const sp::PlanResult r = sp::plan(c);
    expectSafeOrUnsafe(r, c, "post");
    EXPECT_GE(r.path.travel->height_mm, 300 + r.clearance.required_mm);
  }
  // A ragged open rim: one side of a panel cut in a random zig-zag.
  {
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> jag(0, 60);
    std::vector<double> edge(201);
    for (auto& e : edge) e = 250 - jag(rng);
    sp::PointCloud c;
    for (double x = -300; x <= 300; x += 3)
      for (double y = -250; y <= 250; y += 3)
        if (y < edge[static_cast<std::size_t>((x + 300) / 3)]) c.points.emplace_back(x, y, 20);
    expectSafeOrRefused(c, "ragged rim");
  }
}

TEST(Clearance, WaypointsTooCloseAreMovedBackOrCutAndSaidSo) {
  // A bowl: its steep inner wall is closer to a gun over the bottom than the standoff.
  sp::PointCloud c = grid(-250, 250, -250, 250, 3, [](double x, double y) {
    const double r = std::hypot(x, y);
    return r < 120 ? 20.0 : 20 + std::min(90.0, (r - 120) * 1.5);
  });
  sp::PlanOptions o;
  o.min_clearance_mm = 100;
  const sp::PlanResult r = sp::plan(c, o);
  EXPECT_GT(r.clearance.moved_waypoints + r.clearance.cut_waypoints, 0u);
  EXPECT_GT(sp::countDiagnostics(r.diagnostics, sp::DiagnosticCode::waypoints_backed_off) +
                sp::countDiagnostics(r.diagnostics, sp::DiagnosticCode::waypoints_cut) +
                sp::countDiagnostics(r.diagnostics, sp::DiagnosticCode::waypoints_tilted),
            0u);
  EXPECT_LE(r.clearance.max_backoff_used_mm, o.clearance.max_backoff_mm + 1e-9);
  expectSafeOrUnsafe(r, c, "bowl");
}

TEST(Clearance, AnEdgePassWhoseApproachHitsThePartIsLeftOutASurfacePassNever) {
  // A plate at z = 0 and a wall (seen from above: its top at z = 200) over x in [100, 200].
  sp::PointCloud c = grid(-300, 300, -100, 100, 4, [](double, double) { return 0.0; });
  const sp::PointCloud wall = grid(100, 200, -100, 100, 4, [](double, double) { return 200.0; });
  c.points.insert(c.points.end(), wall.points.begin(), wall.points.end());
  const sp::Obstacles obs(c.points, Eigen::Vector3d::UnitZ(), sp::Plane{}, 2.0);
  // The passes: a safe surface pass 110 mm over the plate's far end, and a pass at x = 40, z = 70
  // (clear of plate and wall) spraying down and away from the wall, so that its approach, back
  // along the gun axis, climbs into the wall.
  auto pass = [](sp::PassKind kind, double x, double z, const Eigen::Vector3d& spray) {
    sp::Pass p;
    p.kind = kind;
    const Eigen::Vector3d zt = spray.normalized(), xt = Eigen::Vector3d::UnitY();
    Eigen::Matrix3d r;
    r.col(0) = xt, r.col(1) = zt.cross(xt), r.col(2) = zt;
    for (double y = -80; y <= 80; y += 5) {
      sp::Waypoint w;
      w.position = {x, y, z};
      w.orientation = Eigen::Quaterniond(r);
      w.surface_point = w.position + 110 * zt;
      p.waypoints.push_back(w);
    }
    return p;
  };
  sp::ToolPath path;
  path.passes.push_back(pass(sp::PassKind::surface, -250, 110, -Eigen::Vector3d::UnitZ()));
  path.passes.push_back(pass(sp::PassKind::edge, 40, 70, Eigen::Vector3d(-1, 0, -1)));
  sp::ToolPath as_edge = path;
  const sp::ClearanceResult r = sp::secureToolPath(as_edge, obs, 55, 300, sp::MotionOptions{});
  EXPECT_TRUE(r.safe);
  EXPECT_EQ(r.dropped_passes, 1u);
  ASSERT_EQ(as_edge.passes.size(), 1u);
  EXPECT_EQ(as_edge.passes[0].kind, sp::PassKind::surface);
  const sp::Diagnostic* left = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::edge_pass_left_out);
  ASSERT_NE(left, nullptr);
  EXPECT_EQ(left->figures.at("pass"), 2);
  EXPECT_EQ(left->figures.at("clearance_mm"), 55);
  // The same pass as a surface pass: it is never dropped, so the path is unsafe.
  path.passes[1].kind = sp::PassKind::surface;
  const sp::ClearanceResult u = sp::secureToolPath(path, obs, 55, 300, sp::MotionOptions{});
  EXPECT_FALSE(u.safe);
  EXPECT_EQ(u.dropped_passes, 0u);
  EXPECT_EQ(path.passes.size(), 2u);
}

TEST(Clearance, AnEdgePassThatDipsOnlyAtItsStartIsShortenedNotLeftOut) {
  // The plate and wall as above; an edge pass at x = 40, z = 70 along y from -80 to 80 whose first
  // waypoints (y < -40) spray down and away from the wall, so that their approach climbs into it;
  // the rest spray straight down (their approach rises 60 mm beside the wall). The start goes, far
  // more than the 4 waypoints of the first rounds; the rest of the rim is still painted.
  sp::PointCloud c = grid(-300, 300, -100, 100, 4, [](double, double) { return 0.0; });
  const sp::PointCloud wall = grid(100, 200, -100, 100, 4, [](double, double) { return 200.0; });
  c.points.insert(c.points.end(), wall.points.begin(), wall.points.end());
  const sp::Obstacles obs(c.points, Eigen::Vector3d::UnitZ(), sp::Plane{}, 2.0);
  sp::Pass edge;
  edge.kind = sp::PassKind::edge;
  for (double y = -80; y <= 80; y += 5) {
    const Eigen::Vector3d zt = (y < -40 ? Eigen::Vector3d(-1, 0, -1) : Eigen::Vector3d(0, 0, -1)).normalized();
    const Eigen::Vector3d xt = Eigen::Vector3d::UnitY();
    Eigen::Matrix3d r;
    r.col(0) = xt, r.col(1) = zt.cross(xt), r.col(2) = zt;
    sp::Waypoint w;
    w.position = {40, y, 70};
    w.orientation = Eigen::Quaterniond(r);
    w.surface_point = w.position + 110 * zt;
    edge.waypoints.push_back(w);
  }
  sp::ToolPath path;
  path.passes.push_back(edge);
  const sp::ClearanceResult r = sp::secureToolPath(path, obs, 55, 300, sp::MotionOptions{});
  EXPECT_TRUE(r.safe);
  EXPECT_EQ(r.dropped_passes, 0u);
  ASSERT_EQ(path.passes.size(), 1u);
  const auto& kept = path.passes[0].waypoints;
  EXPECT_GT(kept.front().position.y(), -45.0);  // every waypoint whose approach hits the wall is gone
  EXPECT_GE(kept.size(), 20u);                  // the 25 beyond y = -40 (less what the new ends needed)
}

TEST(Clearance, APassIsSplitWhereAMoveAlongItDipsBetweenSafeWaypoints) {
  // A plate at z = 0 with a post to z = 60 at the origin; a surface pass at z = 110 along y with
  // waypoints 50 mm apart that each keep 55 mm from the post's top (70 mm), the move across it not (50 mm).
  sp::PointCloud c = grid(-300, 300, -300, 300, 4, [](double, double) { return 0.0; });
  for (double z = 0; z <= 60; z += 2) c.points.emplace_back(0.0f, 0.0f, static_cast<float>(z));
  const sp::Obstacles obs(c.points, Eigen::Vector3d::UnitZ(), sp::Plane{}, 2.0);
  sp::Pass p;
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d::UnitY(), r.col(1) = Eigen::Vector3d::UnitX(), r.col(2) = -Eigen::Vector3d::UnitZ();
  for (double y : {-150.0, -100.0, -50.0, 50.0, 100.0, 150.0}) {
    sp::Waypoint w;
    w.position = {0, y, 110};
    w.orientation = Eigen::Quaterniond(r);
    w.surface_point = {0, y, 0};
    p.waypoints.push_back(w);
  }
  sp::ToolPath path;
  path.passes.push_back(p);
  const sp::ClearanceResult res = sp::secureToolPath(path, obs, 55, 300, sp::MotionOptions{});
  EXPECT_TRUE(res.safe);
  EXPECT_GE(res.closest.clearance_mm, 55);
  ASSERT_EQ(path.passes.size(), 2u);  // the two sides of the post, each its own pass
  EXPECT_EQ(path.passes[0].waypoints.size(), 3u);
  EXPECT_EQ(path.passes[1].waypoints.size(), 3u);
  EXPECT_FALSE(path.passes[0].waypoints.back().spray);  // the gun is off across the cut
  EXPECT_EQ(path.passes[0].kind, sp::PassKind::surface);
  const sp::Diagnostic* trimmed = sp::findDiagnostic(res.diagnostics, sp::DiagnosticCode::pass_ends_trimmed);
  ASSERT_NE(trimmed, nullptr);
  EXPECT_EQ(trimmed->figures.at("passes_split"), 1);
}

TEST(Clearance, AWaypointBesideAWallTurnsAboutItsAimPointInsteadOfBeingCut) {
  // A plate at z = 0 and a block over x in [100, 200] whose top is at z = 200. A pass along y at
  // x = 70 sprays straight down 110 mm over the plate, 30 mm from the block's face: backing off
  // (up) cannot clear 55 mm, turning the gun away from the block about the spot it paints can:
  // sin θ · 110 >= 57 − 30 gives θ = 15° (5° steps). A second pass along x runs up to the block
  // and ramps its tilt in at most tilt_rate_deg_per_mm per mm of the gun's travel.
  sp::PointCloud c = grid(-300, 300, -150, 150, 4, [](double, double) { return 0.0; });
  const sp::PointCloud block = grid(100, 200, -150, 150, 4, [](double, double) { return 200.0; });
  c.points.insert(c.points.end(), block.points.begin(), block.points.end());
  const sp::Obstacles obs(c.points, Eigen::Vector3d::UnitZ(), sp::Plane{}, 2.0);
  auto down = [](const Eigen::Vector3d& travel) {
    Eigen::Matrix3d r;
    r.col(0) = travel, r.col(2) = -Eigen::Vector3d::UnitZ(), r.col(1) = r.col(2).cross(r.col(0));
    return Eigen::Quaterniond(r);
  };
  auto waypoint = [](double x, double y, const Eigen::Quaterniond& q) {
    sp::Waypoint w;
    w.position = {x, y, 110};
    w.surface_point = {x, y, 0};
    w.orientation = q;
    return w;
  };
  sp::ToolPath path;
  path.passes.emplace_back();
  for (double y = -100; y <= 100; y += 5) path.passes[0].waypoints.push_back(waypoint(70, y, down(Eigen::Vector3d::UnitY())));
  path.passes.emplace_back();
  for (double x = -200; x <= 75; x += 5) path.passes[1].waypoints.push_back(waypoint(x, -120, down(Eigen::Vector3d::UnitX())));
  const sp::ToolPath given = path;
  const sp::ClearanceOptions o;
  const sp::ClearanceResult r = sp::secureToolPath(path, obs, 55, 300, sp::MotionOptions{}, o);
  EXPECT_TRUE(r.safe);
  EXPECT_EQ(r.cut_waypoints, 0u);
  EXPECT_GT(r.tilted_waypoints, given.passes[0].waypoints.size());
  EXPECT_LE(r.max_tilt_used_deg, o.max_tilt_deg + 1e-9);
  ASSERT_EQ(path.passes.size(), 2u);
  // Distance to the block (a column from z = 200 down) by hand.
  auto to_block = [](const Eigen::Vector3d& p) {
    const double dx = std::max({100 - p.x(), p.x() - 200, 0.0}), dy = std::max({-150 - p.y(), p.y() - 150, 0.0}),
                 dz = std::max(p.z() - 200, 0.0);
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  auto tilt_deg = [](const sp::Waypoint& w) {
    return std::acos(std::clamp(-w.sprayDirection().z(), -1.0, 1.0)) * 180 / std::numbers::pi;
  };
  for (std::size_t p = 0; p < 2; ++p) {
    const auto& ws = path.passes[p].waypoints;
    ASSERT_EQ(ws.size(), given.passes[p].waypoints.size());
    for (std::size_t i = 0; i < ws.size(); ++i) {
      const sp::Waypoint& w = ws[i];
      EXPECT_GE(to_block(w.position), 55.0) << p << " " << i;
      // The axis still meets the plate at the same spot, 110 mm away.
      const Eigen::Vector3d aim = given.passes[p].waypoints[i].surface_point;
      EXPECT_NEAR((w.position + 110 * w.sprayDirection() - aim).norm(), 0.0, 1e-6) << p << " " << i;
      EXPECT_LE(w.position.x(), given.passes[p].waypoints[i].position.x() + 1e-9);  // away from the block
      if (i > 0) {  // the axis turns no faster than tilt_rate_deg_per_mm per mm the gun moves
        const double turn =
            std::acos(std::clamp(w.sprayDirection().dot(ws[i - 1].sprayDirection()), -1.0, 1.0)) * 180 / std::numbers::pi;
        EXPECT_LE(turn, o.tilt_rate_deg_per_mm * (w.position - ws[i - 1].position).norm() + 1e-6) << p << " " << i;
      }
    }
  }
  EXPECT_NEAR(tilt_deg(path.passes[0].waypoints[20]), 15.0, 1e-6);
  EXPECT_NEAR(tilt_deg(path.passes[1].waypoints[0]), 0.0, 1e-9);  // far from the block: untouched
  // Without tilting the first pass is cut away whole and the second loses its end.
  sp::ToolPath untilted = given;
  sp::ClearanceOptions none;
  none.max_tilt_deg = 0;
  const sp::ClearanceResult u = sp::secureToolPath(untilted, obs, 55, 300, sp::MotionOptions{}, none);
  EXPECT_EQ(u.tilted_waypoints, 0u);
  EXPECT_GE(u.cut_waypoints, given.passes[0].waypoints.size());
}
