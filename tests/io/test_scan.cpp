// Scan assembly (paper eq. 1-2) against hand-computed points and the simulator's own cloud.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/scan.hpp"
#include "spraypath/synth.hpp"
#include "support/test_files.hpp"

namespace sp = spraypath;

TEST(Assemble, Equation1And2) {
  sp::ScanOptions o;
  o.sensor_height_mm = 500;
  o.speed_mm_s = 200;
  o.rate_hz = 50;  // 4 mm per frame
  const std::vector<sp::ProfileSample> s{{0, -10, 480}, {3, 25.5, 450}, {10, 0, 500}};
  const auto r = sp::assemble(s, o);
  ASSERT_EQ(r.cloud.size(), 3u);
  EXPECT_EQ(r.cloud.points[0], Eigen::Vector3f(-10, 0, 20));
  EXPECT_EQ(r.cloud.points[1], Eigen::Vector3f(25.5f, 12, 50));
  EXPECT_EQ(r.cloud.points[2], Eigen::Vector3f(0, 40, 0));
  EXPECT_EQ(r.first_frame, 0);
  EXPECT_EQ(r.last_frame, 10);
}

TEST(Assemble, EncoderPitchReplacesSpeedOverRate) {
  sp::ScanOptions o;
  o.pitch_mm_per_frame = 0.5;
  const auto r = sp::assemble({{8, 0, 100}}, o);
  EXPECT_FLOAT_EQ(r.cloud.points[0].y(), 4.0f);
}

TEST(Assemble, InvalidSamplesAreSkippedAndCounted) {
  sp::ScanOptions o;
  o.min_range_mm = 100;
  o.max_range_mm = 550;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto r = sp::assemble({{0, 0, nan}, {0, 1, 0}, {0, 2, -5}, {0, 3, 50}, {0, 4, 580}, {0, 5, 300}}, o);
  EXPECT_EQ(r.cloud.size(), 1u);
  EXPECT_EQ(r.no_return, 3u);
  EXPECT_EQ(r.out_of_range, 2u);
}

TEST(Assemble, FullExtrinsicTiltedSensor) {
  // Sensor 700 mm up, looking down, tilted 20° about x, shifted 50 mm along x.
  const double a = 20 * std::numbers::pi / 180;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix() * Eigen::Vector3d(1, -1, -1).asDiagonal();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(50, 0, 700);
  sp::ScanOptions o;
  o.extrinsic = T;
  o.pitch_mm_per_frame = 2;
  const auto r = sp::assemble({{5, 10, 400}}, o);
  const Eigen::Vector3d expect = T.topLeftCorner<3, 3>() * Eigen::Vector3d(10, 0, 400) + Eigen::Vector3d(50, 10, 700);
  EXPECT_LT((r.cloud.points[0].cast<double>() - expect).norm(), 1e-3);
  // Default transform equals eq. 1 with the height measured down from the sensor.
  o.extrinsic.reset();
  o.sensor_height_mm = 700;
  EXPECT_NEAR(sp::assemble({{0, 10, 400}}, o).cloud.points[0].z(), 300.f, 1e-4f);
}

TEST(Assemble, RejectsBadOptions) {
  sp::ScanOptions o;
  o.rate_hz = 0;
  EXPECT_THROW((void)sp::assemble({}, o), sp::Error);
  o = {};
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(0, 0) = 2;  // not a rotation
  o.extrinsic = T;
  EXPECT_THROW((void)sp::assemble({}, o), sp::Error);
}

TEST(Profiles, ParsesHeadersSeparatorsNoReturnsAndGarbledLines) {
  const auto d = sp::parseProfiles("frame,x,z\n0,1.5,300\n0,2.5,nan\n0;3.5;301\nbroken line\n1\t1.5\t299\n1,2,\n1,x,3\n");
  ASSERT_EQ(d.samples.size(), 5u);
  EXPECT_EQ(d.samples[2].x, 3.5);
  EXPECT_TRUE(std::isnan(d.samples[1].z));
  EXPECT_TRUE(std::isnan(d.samples[4].z));  // empty z: no return
  EXPECT_EQ(d.garbled_lines, 2u);
  EXPECT_EQ(d.first_garbled_line, 5u);
}

TEST(Assemble, SimulatorProfilesReassembleToTheSimulatorCloud) {
  sp::ScannerOptions so;
  so.yaw_deg = 23;
  so.noise_mm = 0.1;
  so.background = true;
  so.dropouts = 0.02;
  so.outliers = 0.005;
  so.x_pitch_mm = so.frame_pitch_mm = 2.0;
  const auto s = sp::synthesize(sp::makePart("holes"), so);
  // Through the CSV text, as the command line does.
  const auto parsed = sp::parseProfiles(sp::encodeProfiles(s.profiles));
  EXPECT_EQ(parsed.garbled_lines, 0u);
  const auto r = sp::assemble(parsed.samples, s.scan);
  ASSERT_EQ(r.cloud.size(), s.cloud.size());
  EXPECT_EQ(r.no_return, s.dropped);
  float worst = 0;
  for (std::size_t i = 0; i < r.cloud.size(); ++i) worst = std::max(worst, (r.cloud.points[i] - s.cloud.points[i]).norm());
  EXPECT_LE(worst, 1e-3f);
}

// A rig's profiles reassemble sensor by sensor to the simulator's cloud, through the rig file.
TEST(Assemble, ARigsProfilesReassembleToTheSimulatorCloud) {
  sp::ScannerOptions so;
  so.yaw_deg = 31;
  so.noise_mm = 0.1;
  so.dropouts = 0.01;
  so.x_pitch_mm = so.frame_pitch_mm = 3.0;
  so.rig = sp::namedRig("top+sides", 600);
  const auto s = sp::synthesize(sp::makePart("tray"), so);
  const sp::ScanRig rig = sp::scanRigFromJson(sp::scanRigToJson(*so.rig));
  ASSERT_EQ(rig.sensors.size(), 3u);
  std::vector<std::vector<sp::ProfileSample>> profiles;
  for (const auto& p : s.rig_profiles) profiles.push_back(sp::parseProfiles(sp::encodeProfiles(p)).samples);
  const auto r = sp::assembleRig(profiles, rig, s.scan);
  ASSERT_EQ(r.cloud.size(), s.cloud.size());
  ASSERT_EQ(r.cloud.scalars.size(), 1u);
  float worst = 0;
  for (std::size_t i = 0; i < r.cloud.size(); ++i) {
    worst = std::max(worst, (r.cloud.points[i] - s.cloud.points[i]).norm());
    ASSERT_EQ(r.cloud.scalars[0].values[i], s.cloud.scalars[0].values[i]);
  }
  EXPECT_LE(worst, 1e-3f);
  EXPECT_EQ(r.no_return, s.dropped);
}

// A named rig's side sensors look down at 45° and cross the belt's centre line on the belt; a rig
// file gives poses or matrices, and refuses what is no rigid transform.
TEST(Assemble, RigsNamedAndFromFiles) {
  const sp::ScanRig rig = sp::namedRig("top+sides", 500);
  ASSERT_EQ(rig.sensors.size(), 3u);
  for (std::size_t k = 1; k < 3; ++k) {
    const Eigen::Matrix4d& T = rig.sensors[k].extrinsic;
    const Eigen::Vector3d o = T.block<3, 1>(0, 3), d = T.block<3, 1>(0, 2);
    EXPECT_NEAR(d.z(), -std::sqrt(0.5), 1e-12);
    const Eigen::Vector3d on_belt = o + (-o.z() / d.z()) * d;
    EXPECT_NEAR(on_belt.x(), 0, 1e-9);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    EXPECT_NEAR(R.determinant(), 1, 1e-12);
  }
  const sp::ScanRig posed = sp::scanRigFromJson(
      R"({"sensors": [{"name": "a", "pose": [0, 0, 600, 180, 0, 0]}, {"name": "b", "extrinsic": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "max_range_mm": 900}]})");
  EXPECT_NEAR(posed.sensors[0].extrinsic(2, 2), -1, 1e-12) << "RX 180: looking down";
  EXPECT_EQ(posed.sensors[1].max_range_mm, 900);
  EXPECT_THROW((void)sp::scanRigFromJson(R"({"sensors": [{"extrinsic": [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})"), sp::Error);
  EXPECT_THROW((void)sp::scanRigFromJson(R"({"sensors": [{"name": "a"}, {"name": "a"}]})"), sp::Error);
  EXPECT_THROW((void)sp::scanRigFromJson(R"({"sensors": [{"name": "a", "colour": 1}]})"), sp::Error);
  EXPECT_THROW((void)sp::namedRig("sides"), sp::Error);
}

// The rig file docs/scan.md shows is one the reader takes: two sensors, the first by its pose
// (600 mm up, turned 180° about x: looking straight down), the second by its extrinsic.
TEST(Scan, TheDocsRigFileReads) {
  const std::string page = sp::testing::slurp(std::filesystem::path(SPRAYPATH_SOURCE_DIR) / "docs" / "scan.md");
  const auto begin = page.find("```json\n"), end = page.find("```", begin + 8);
  ASSERT_NE(begin, std::string::npos) << "docs/scan.md shows no rig file";
  const sp::ScanRig rig = sp::scanRigFromJson(page.substr(begin + 8, end - begin - 8));
  ASSERT_EQ(rig.sensors.size(), 2u);
  EXPECT_EQ(rig.sensors[0].name, "top");
  const Eigen::Vector3d down = rig.sensors[0].extrinsic.block<3, 3>(0, 0) * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(down.z(), -1, 1e-9);
  EXPECT_NEAR(rig.sensors[0].extrinsic(2, 3), 600, 1e-9);
  EXPECT_EQ(rig.sensors[1].max_range_mm, 1500);
}
