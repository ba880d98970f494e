// Robot model files (spraypath.robot/1): the bundled ones load, errors name the key, and the TCP
// and flange frames invert each other.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/robot_model.hpp"

namespace sp = spraypath;

TEST(RobotModel, TheBundledModelsLoad) {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(SPRAYPATH_ROBOTS_DIR)) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().string());
    const sp::RobotModel m = sp::readRobotModel(e.path());
    EXPECT_FALSE(m.name.empty());
    EXPECT_FALSE(m.source.empty());
    EXPECT_GT(m.max_tcp_speed_mm_s, 0);
    ++n;
  }
  EXPECT_EQ(n, 4u);
}

TEST(RobotModel, TcpAndFlangeFramesInvertEachOther) {
  const sp::RobotModel m = sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json");
  const sp::Joints q{0.2, 0.1, -0.3, 0.4, 0.5, 0.6};
  const Eigen::Isometry3d tcp = m.tcpAt(q);
  const Eigen::Isometry3d flange = sp::forwardKinematics(m.arm, q);
  EXPECT_LT((m.flangeFor(tcp).matrix() - flange.matrix()).norm(), 1e-9);
  // The bundled gun sits on a 45° bracket: its spray axis 45° off the flange's z axis, its TCP at
  // the tool frame's origin carried by the flange, in the belt's frame.
  EXPECT_NEAR((tcp.translation() - m.base * (flange * m.tool.translation())).norm(), 0, 1e-9);
  EXPECT_NEAR(tcp.linear().col(2).dot((m.base.linear() * flange.linear()).col(2)), std::cos(std::acos(-1.0) / 4), 1e-9);
  EXPECT_TRUE(m.withinLimits(q));
  EXPECT_FALSE(m.withinLimits({0, 0, 2.0, 0, 0, 0}));  // joint 3 stops at 65°
}

TEST(RobotModel, ErrorsNameTheKey) {
  auto message = [](const std::string& text) {
    try {
      (void)sp::parseRobotModel(text, "r.json");
    } catch (const sp::Error& e) {
      EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string joint = R"({"min_deg": -90, "max_deg": 90, "max_speed_deg_s": 100, "max_accel_deg_s2": 500})";
  const std::string joints = "[" + joint + "," + joint + "," + joint + "," + joint + "," + joint + "," + joint + "]";
  const std::string opw =
      R"({"family": "opw", "a1_mm": 100, "a2_mm": -135, "b_mm": 0, "c1_mm": 615, "c2_mm": 705, "c3_mm": 755, "c4_mm": 85})";
  const std::string tcp = R"({"max_speed_mm_s": 1000, "max_accel_mm_s2": 5000})";
  auto doc = [&](const std::string& k, const std::string& j, const std::string& t) {
    return R"({"schema": "spraypath.robot/1", "kinematics": )" + k + R"(, "joints": )" + j + R"(, "tcp": )" + t + "}";
  };
  EXPECT_NO_THROW((void)sp::parseRobotModel(doc(opw, joints, tcp), "r.json"));
  EXPECT_NE(message("{}").find("spraypath.robot/1"), std::string::npos);
  EXPECT_NE(message("not json").find("not JSON"), std::string::npos);
  EXPECT_NE(message(doc(R"({"family": "scara"})", joints, tcp)).find("'family'"), std::string::npos);
  EXPECT_NE(message(doc(R"({"family": "opw", "a1_mm": 1})", joints, tcp)).find("'a2_mm'"), std::string::npos);
  EXPECT_NE(message(doc(opw, "[" + joint + "]", tcp)).find("6 joints"), std::string::npos);
  EXPECT_NE(message(doc(opw, joints, "{}")).find("max_speed_mm_s"), std::string::npos);
  const std::string backwards = R"({"min_deg": 90, "max_deg": -90, "max_speed_deg_s": 100, "max_accel_deg_s2": 500})";
  EXPECT_NE(message(doc(opw, "[" + backwards + "," + joint + "," + joint + "," + joint + "," + joint + "," + joint + "]", tcp))
                .find("joint 1 limits"),
            std::string::npos);
}

// What fuzz_robot found (its seed fuzz/corpus/robot/crash-2c75c258...): a number no double holds
// aborted the reader; it is a bad file (exit 3) naming the file.
TEST(RobotModel, ANumberNoDoubleHoldsIsABadFile) {
  try {
    (void)sp::parseRobotModel("1e895", "arm.json");
    ADD_FAILURE() << "accepted";
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("arm.json: not JSON"), std::string::npos) << e.what();
  }
}

// What fuzz_robot found next (fuzz/corpus/robot/crash-c4fb1a...): a key of the wrong type (a
// second "schema", an array) aborted the reader; it is a bad file naming the file.
TEST(RobotModel, AKeyOfTheWrongTypeIsABadFile) {
  for (const char* text : {R"({"schema": ["spraypath.robot/1"]})", R"({"schema": "spraypath.robot/1", "name": 5})",
                           R"({"schema": "spraypath.robot/1", "kinematics": {"family": ["opw"]}})"}) {
    try {
      (void)sp::parseRobotModel(text, "arm.json");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const sp::Error& e) {
      EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input) << text;
      EXPECT_NE(std::string(e.what()).find("arm.json: malformed robot model"), std::string::npos) << e.what();
    }
  }
}

// What CTest's fuzz_robot run found (fuzz/corpus/robot/crash-081bbd...): an OPW sign of 7.8e58 was
// cast to int (undefined behaviour) before the model was validated; it is a bad file.
TEST(RobotModel, ASignThatIsNotOneIsABadFile) {
  auto j = std::string(R"({"schema": "spraypath.robot/1", "kinematics": {"family": "opw", "a1_mm": 100, "a2_mm": -135,
    "b_mm": 0, "c1_mm": 615, "c2_mm": 705, "c3_mm": 755, "c4_mm": 85, "signs": [1, 1, 7.8e58, 1, 1, 1]}})");
  try {
    (void)sp::parseRobotModel(j, "arm.json");
    ADD_FAILURE() << "accepted";
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("signs[2] must be 1 or -1"), std::string::npos) << e.what();
  }
}

// The arm's links: the bundled OPW arms ship four capsules between named points of their chain
// (the UR10e none: its tubes stand off its DH chain by up to its shoulder offset, which a capsule
// between two chain points cannot follow); a point the chain does not have, a radius that is not
// positive and a link that starts where it ends are bad files naming the link; the links are part
// of the robot's identity, and a file without them keeps the identity it had before they existed.
TEST(RobotModel, LinksAreCapsulesBetweenNamedPointsOfTheChain) {
  for (const char* file : {"abb_irb2400_10.json", "kuka_kr6_r700_sixx.json", "fanuc_m20ia.json"}) {
    const sp::RobotModel m = sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / file);
    ASSERT_EQ(m.links.size(), 4u) << file;
    EXPECT_EQ(m.links[1].name, "upper arm");
    EXPECT_EQ(m.pointNames()[m.links[1].from], "elbow");
    EXPECT_EQ(m.pointNames()[m.links[1].to], "wrist");
    EXPECT_EQ(m.pointNames()[m.links[3].to], "tcp");
    EXPECT_EQ(m.link_clearance_mm, 10);
  }
  EXPECT_TRUE(sp::readRobotModel(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "ur10e.json").links.empty());

  const std::string text = sp::readAll(std::filesystem::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json");
  auto with = [&](const std::string& capsule) {
    std::string t = text;
    const std::size_t at = t.find(R"({"name": "gun")");
    t.replace(at, t.find('}', at) + 1 - at, capsule);
    return t;
  };
  auto message = [&](const std::string& capsule) {
    try {
      (void)sp::parseRobotModel(with(capsule), "r.json");
    } catch (const sp::Error& e) {
      EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"name": "gun", "from": "flange", "to": "nozzle", "radius_mm": 30})")
                .find("'to' must name a point of the opw arm's chain (base, shoulder, elbow, wrist, flange, tcp)"),
            std::string::npos);
  EXPECT_NE(message(R"({"name": "gun", "from": "flange", "to": "tcp", "radius_mm": 0})").find("link 'gun' radius"),
            std::string::npos);
  EXPECT_NE(message(R"({"name": "gun", "from": "tcp", "to": "tcp", "radius_mm": 30})").find("link 'gun' must run"),
            std::string::npos);

  const sp::RobotModel m = sp::parseRobotModel(text, "a");
  const sp::RobotModel thicker =
      sp::parseRobotModel(with(R"({"name": "gun", "from": "flange", "to": "tcp", "radius_mm": 31})"), "b");
  EXPECT_NE(sp::robotFingerprint(m), sp::robotFingerprint(thicker));
  sp::RobotModel bare = m, bare_other_clearance = m;
  bare.links.clear(), bare_other_clearance.links.clear(), bare_other_clearance.link_clearance_mm = 50;
  EXPECT_EQ(sp::robotFingerprint(bare), sp::robotFingerprint(bare_other_clearance)) << "no links: nothing of them checked";
  EXPECT_NE(sp::robotFingerprint(bare), sp::robotFingerprint(m));
}
