// Pose adjustment (III.A) on point sets with known axes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/frame.hpp"
#include "spraypath/plan.hpp"

namespace sp = spraypath;

namespace {
// A w × h grid (1 mm) rotated by yaw and tilted slightly, lifted to z = 50.
sp::PointCloud plate(double w, double h, double yaw_deg, double tilt_deg = 0) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(tilt_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  sp::PointCloud c;
  for (double x = -w / 2 + 0.5; x < w / 2; x += 1)
    for (double y = -h / 2 + 0.5; y < h / 2; y += 1)
      c.points.push_back((R * Eigen::Vector3d(x, y, 0) + Eigen::Vector3d(10, 20, 50)).cast<float>());
  return c;
}
}  // namespace

TEST(Frame, AxesFollowTheLongestExtentAndPointUp) {
  const auto r = sp::alignCloud(plate(300, 200, 30, 5));
  const auto& A = r.frame.axes;
  const Eigen::Vector3d long_dir(std::cos(std::numbers::pi / 6), std::sin(std::numbers::pi / 6), 0);
  EXPECT_NEAR(std::abs(A.col(0).dot(long_dir)), 1.0, 1e-6);  // paper: slicing axis = major axis
  EXPECT_GT(A.col(2).z(), 0.99);                             // normal up
  EXPECT_NEAR(A.col(2).z(), std::cos(5 * std::numbers::pi / 180), 1e-6);
  EXPECT_LT((A.col(0).cross(A.col(1)) - A.col(2)).norm(), 1e-9);  // right-handed
  EXPECT_LT((r.frame.centroid - Eigen::Vector3d(10, 20, 50)).norm(), 1e-3);
  EXPECT_NEAR(r.aligned_box.extent().x(), 299, 1e-2);
  EXPECT_NEAR(r.aligned_box.extent().y(), 199, 1e-2);
  EXPECT_GT(r.frame.eigenvalues(0), r.frame.eigenvalues(1));
}

TEST(Frame, LongAndAngleDirections) {
  sp::FrameOptions o;
  o.direction = sp::PassDirection::longest;
  const auto r = sp::alignCloud(plate(300, 200, 0), o);
  EXPECT_NEAR(std::abs(r.frame.axes.col(1).x()), 1.0, 1e-9);  // passes along x, the long side
  o.direction = sp::PassDirection::angle;
  o.angle_deg = 60;
  const auto a = sp::alignCloud(plate(300, 200, 0), o);
  EXPECT_NEAR(a.frame.axes.col(1).x(), 0.5, 1e-9);
  EXPECT_NEAR(a.frame.axes.col(1).y(), std::sqrt(3.0) / 2, 1e-9);
  o.angle_deg = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)sp::alignCloud(plate(10, 10, 0), o), sp::Error);
}

TEST(Frame, DeterministicForSquareParts) {
  // Equal in-plane extents: the eigenvectors are arbitrary; the frame follows base x.
  const auto a = sp::alignCloud(plate(200, 200, 0));
  EXPECT_TRUE(a.frame.in_plane_ambiguous);
  EXPECT_NEAR(a.frame.axes.col(0).x(), 1.0, 1e-9);
  const auto b = sp::alignCloud(plate(200, 200, 0));
  EXPECT_EQ(a.frame.axes, b.frame.axes);
}

TEST(Frame, SignsAreFixedByTheBaseFrame) {
  for (double yaw : {10.0, 170.0, 190.0, 350.0}) {
    const auto r = sp::alignCloud(plate(300, 200, yaw));
    EXPECT_GT(r.frame.axes.col(0).x(), 0) << yaw;
  }
}

TEST(Frame, DegenerateCloudsAreErrors) {
  sp::PointCloud c;
  c.points = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW((void)sp::alignCloud(c), sp::Error);
  for (int i = 0; i < 10; ++i) c.points.emplace_back(static_cast<float>(i), 0, 0);
  EXPECT_THROW((void)sp::alignCloud(c), sp::Error);
}

TEST(Frame, AScanInItsSensorsFrameIsSprayedFromTheSensorSide) {
  // A plate 1 m in front of a camera at the origin looking along +z (a camera-frame cloud).
  sp::PointCloud c;
  for (int i = -50; i <= 50; ++i)
    for (int j = -40; j <= 40; ++j) c.points.emplace_back(6.0f * i, 6.0f * j, 1000.0f + 0.05f * i);
  EXPECT_GT(sp::alignCloud(c).frame.axes.col(2).z(), 0);  // no sensor origin: +z, the base frame's sensor side
  c.sensor_origin = Eigen::Vector3d::Zero();
  const auto f = sp::alignCloud(c).frame;
  EXPECT_TRUE(f.facing_sensor);
  EXPECT_LT(f.axes.col(2).z(), -0.99);                                          // towards the camera
  EXPECT_NEAR(f.axes.col(0).cross(f.axes.col(1)).dot(f.axes.col(2)), 1, 1e-9);  // still right-handed
  // A planned path has every gun between the plate and the camera.
  const sp::PlanResult r = sp::plan(c);
  ASSERT_TRUE(r.path.safe.value_or(false));
  for (const auto& p : r.path.passes)
    for (const auto& w : p.waypoints) EXPECT_LT(w.position.z(), 1000 - 50);
  // An origin inside the cloud's box is a default some tool wrote, not a sensor: ignored.
  c.sensor_origin = Eigen::Vector3d(0, 0, 1000);
  EXPECT_FALSE(sp::alignCloud(c).frame.facing_sensor);
}
