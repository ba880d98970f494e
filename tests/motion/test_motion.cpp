// The motion list every program writer runs: how the gun comes to a pass and leaves it (back along
// the spray axis from above, up along a wall), and the moves between passes (across the travel
// plane, or by the home pose), on a hand-made path whose every pose is known.
#include <gtest/gtest.h>

#include <cmath>

#include "spraypath/motion.hpp"

namespace sp = spraypath;

namespace {

// A waypoint at `p` spraying along `axis` (tool z), tool x as near `x` as the axis allows.
sp::Waypoint aimed(const Eigen::Vector3d& p, const Eigen::Vector3d& axis, const Eigen::Vector3d& x) {
  Eigen::Matrix3d r;
  r.col(2) = axis.normalized();
  r.col(0) = (x - x.dot(r.col(2)) * r.col(2)).normalized();
  r.col(1) = r.col(2).cross(r.col(0));
  sp::Waypoint w;
  w.position = p, w.surface_point = p + 110 * r.col(2), w.normal = -r.col(2);
  w.orientation = Eigen::Quaterniond(r);
  return w;
}

// A top pass 110 mm over z = 100 (gun down) and a band along a wall facing −y (gun level, 50 mm up),
// the travel plane at z = 300.
sp::ToolPath topThenWall() {
  sp::ToolPath path;
  sp::Pass& top = path.passes.emplace_back();
  for (double x : {0.0, 200.0}) top.waypoints.push_back(aimed({x, 0, 210}, -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX()));
  sp::Pass& wall = path.passes.emplace_back();
  wall.region = 1;
  for (double x : {200.0, 0.0})
    wall.waypoints.push_back(aimed({x, -260, 50}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()));
  path.travel = sp::TravelPlane{Eigen::Vector3d::UnitZ(), 300};
  return path;
}

std::vector<sp::Motion> between(const std::vector<sp::Motion>& m, std::size_t pass) {
  std::vector<sp::Motion> out;
  for (const sp::Motion& x : m)
    if (x.pass == pass && (x.role == sp::Motion::Role::travel || x.role == sp::Motion::Role::approach)) out.push_back(x);
  return out;
}

}  // namespace

TEST(Motion, AGunPointingDownComesAndGoesAlongItsAxisAWallsBandAlongTheWall) {
  const sp::ToolPath path = topThenWall();
  sp::MotionOptions o;
  o.approach_mm = 100;
  const std::vector<sp::Motion> m = sp::motionList(path, 300, o);
  for (const sp::Motion& x : m) {
    if (x.role != sp::Motion::Role::approach && x.role != sp::Motion::Role::retract) continue;
    const sp::Waypoint& w =
        x.role == sp::Motion::Role::approach ? path.passes[x.pass].waypoints.front() : path.passes[x.pass].waypoints.back();
    // Down-pointing: 100 mm back along the axis, i.e. up; level: 100 mm up along the wall, the
    // standoff kept (not 100 mm out into the cell).
    EXPECT_LE((x.pose.translation() - (w.position + Eigen::Vector3d(0, 0, 100))).norm(), 1e-9)
        << sp::toString(x.role) << " of pass " << x.pass + 1;
    EXPECT_TRUE(x.pose.rotation().isApprox(w.orientation.toRotationMatrix(), 1e-12)) << "the gun keeps its pose";
  }
}

TEST(Motion, APassMarkedViaHomeIsReachedByHomeTheOthersAcrossThePlane) {
  using K = sp::Motion::Kind;
  sp::ToolPath path = topThenWall();
  const sp::MotionOptions o;  // approach 100 mm
  const std::vector<sp::Motion> straight = sp::motionList(path, 300, o);
  const Eigen::Isometry3d home = straight.front().pose;
  auto expect = [&](const std::vector<sp::Motion>& got, const std::vector<std::pair<K, Eigen::Vector3d>>& want,
                    const char* what) {
    ASSERT_EQ(got.size(), want.size()) << what;
    for (std::size_t k = 0; k < want.size(); ++k) {
      EXPECT_EQ(got[k].kind, want[k].first) << what << ", move " << k;
      EXPECT_LE((got[k].pose.translation() - want[k].second).norm(), 1e-9) << what << ", move " << k;
    }
    EXPECT_EQ(got.back().role, sp::Motion::Role::approach) << what;
  };
  const Eigen::Vector3d above(200, -260, 300), approach(200, -260, 150);
  // The top's retract (z 310) is above the plane: straight across to the plane over the approach, down.
  expect(between(straight, 1), {{K::linear, above}, {K::linear, approach}}, "across");
  path.passes[1].via_home = true;
  expect(between(sp::motionList(path, 300, o), 1), {{K::joint, home.translation()}, {K::joint, above}, {K::linear, approach}},
         "by home");
  path.passes[0].waypoints.back().position.z() -= 150;  // its retract (z 160) under the plane: up to it first
  std::vector<sp::Motion> m = sp::motionList(path, 300, o);
  expect(between(m, 1),
         {{K::linear, Eigen::Vector3d(200, 0, 300)},
          {K::joint, m.front().pose.translation()},
          {K::joint, above},
          {K::linear, approach}},
         "up, by home");
  for (sp::Waypoint& w : path.passes[1].waypoints) w.position.z() += 300;  // its approach (z 450) above the plane
  m = sp::motionList(path, 300, o);
  expect(between(m, 1),
         {{K::linear, Eigen::Vector3d(200, 0, 300)},
          {K::joint, m.front().pose.translation()},
          {K::joint, Eigen::Vector3d(200, -260, 450)}},
         "an approach above the plane is reached from home as the first pass's is");
  path.passes[1].via_home = false;
  EXPECT_EQ(between(sp::motionList(path, 300, o), 1).back().kind, K::linear) << "without: straight from the plane";
}
