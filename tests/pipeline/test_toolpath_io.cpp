// The tool-path file: JSON round trip, DESIGN.md's keys, CSV, and options as JSON.
#include <gtest/gtest.h>

#include <functional>
#include <nlohmann/json.hpp>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/toolpath_io.hpp"

namespace sp = spraypath;

namespace {
sp::PlanResult smallPlan(const sp::PlanOptions& o = {}) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  return sp::plan(sp::synthesize(sp::makePart("holes"), so).cloud, o);
}
}  // namespace

TEST(ToolPathIo, JsonHasTheContractKeysAndReadsBack) {
  const sp::PlanOptions o;
  const auto plan = smallPlan(o);
  const std::string text = sp::toolPathToJson(plan, o, {"scan.ply", 1234, "mm"});
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["schema"], "spraypath.toolpath/1");
  EXPECT_EQ(j["units"], "mm");
  EXPECT_EQ(j["frame"], "base");
  EXPECT_EQ(j["source"]["points"], 1234);
  EXPECT_EQ(j["parameters"]["standoff_mm"], 110.0);
  EXPECT_EQ(j["parameters"]["path_interval_mm"], 133.125);
  for (const char* k : {"position", "surface_point", "normal", "orientation", "spray", "on_part"})
    EXPECT_TRUE(j["passes"][0]["waypoints"][0].contains(k)) << k;
  EXPECT_EQ(j["passes"][0]["kind"], "surface");
  EXPECT_FALSE(j["stages"].empty());
  // Given vs used, one entry per option the planner chose: numbers stay numbers, "auto" a string.
  ASSERT_TRUE(j["resolved"].is_array());
  bool clearance = false;
  for (const auto& v : j["resolved"]) {
    for (const char* k : {"option", "given", "used", "why"}) EXPECT_TRUE(v.contains(k)) << k;
    if (v["option"] == "min_clearance_mm") {
      clearance = true;
      EXPECT_EQ(v["given"], "auto");
      EXPECT_EQ(v["used"], 55.0);
    }
  }
  EXPECT_TRUE(clearance);

  // The passes are written without a document object per waypoint, laid out as the library
  // lays out the rest: the text is the parsed document dumped again, byte for byte.
  EXPECT_EQ(text, j.dump(1) + "\n");
  sp::PlanResult odd = plan;  // a waypoint without a speed, a pass without waypoints, then no passes
  odd.path.passes.front().waypoints.front().speed_mm_s = 0;
  odd.path.passes.emplace_back();
  for (int round = 0; round < 2; ++round, odd.path.passes.clear()) {
    const std::string t = sp::toolPathToJson(odd, o, {"scan.ply", 1234, "mm"});
    EXPECT_EQ(t, nlohmann::json::parse(t).dump(1) + "\n") << round;
  }
  const auto d = sp::parseToolPath(text, "x.json");
  ASSERT_EQ(d.path.passes.size(), plan.path.passes.size());
  for (std::size_t p = 0; p < d.path.passes.size(); ++p) {
    ASSERT_EQ(d.path.passes[p].waypoints.size(), plan.path.passes[p].waypoints.size());
    for (std::size_t i = 0; i < d.path.passes[p].waypoints.size(); ++i) {
      const auto& a = d.path.passes[p].waypoints[i];
      const auto& b = plan.path.passes[p].waypoints[i];
      EXPECT_EQ(a.position, b.position);
      EXPECT_EQ(a.surface_point, b.surface_point);
      EXPECT_EQ(a.normal, b.normal);
      EXPECT_EQ(a.orientation.coeffs(), b.orientation.coeffs());
      EXPECT_EQ(a.spray, b.spray);
      EXPECT_EQ(a.on_part, b.on_part);
      EXPECT_EQ(a.speed_mm_s, b.speed_mm_s);
    }
  }
  EXPECT_EQ(d.options.pose.standoff_mm, 110.0);
  EXPECT_EQ(d.source.file, "scan.ply");
  EXPECT_THROW((void)sp::parseToolPath("{\"schema\": \"other\"}", "x.json"), sp::Error);
  EXPECT_THROW((void)sp::parseToolPath("not json", "x.json"), sp::Error);
  // What fuzz_toolpath found: each a bad file (exit 3), not an abort or a float-to-integer cast.
  for (const char* text : {R"({"schema": {}})", R"({"schema": "spraypath.toolpath/1", "source": {"points": 5e89}, "passes": []})",
                           R"({"schema": "spraypath.toolpath/1", "passes": [{"part": -1, "waypoints": []}]})",
                           R"({"schema": "spraypath.toolpath/1", "passes": [], "stages": [{"in": 1.5}]})"}) {
    try {
      (void)sp::parseToolPath(text, "x.json");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const sp::Error& e) {
      EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input) << text;
    }
  }
  // A number no double holds is a bad file, not a crash (found by fuzz_toolpath: it aborted).
  try {
    (void)sp::parseToolPath(R"({"schema": "spraypath.toolpath/1", "passes": [], "x": 0.7E5516})", "x.json");
    ADD_FAILURE() << "a number overflow was accepted";
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  }
}

// Diagnostics are apart from the passes in the file, and read back whole: code, message, figures
// and part; a file of an earlier version (a "warnings" list of strings) still reads.
TEST(ToolPathIo, DiagnosticsRoundTripWithTheirFigures) {
  sp::PointCloud plate;  // 200 × 150 mm, under the spray's 2 R = 250 mm
  for (double x = 0; x <= 200; x += 2)
    for (double y = 0; y <= 150; y += 2) plate.points.emplace_back(static_cast<float>(x), static_cast<float>(y), 10.0f);
  const sp::PlanOptions o;
  const sp::PlanResult r = sp::plan(plate, o);
  const sp::Diagnostic* d = sp::findDiagnostic(r.diagnostics, sp::DiagnosticCode::part_smaller_than_spray);
  ASSERT_NE(d, nullptr);
  EXPECT_NEAR(d->figures.at("length_mm"), 200, 1e-3);  // the plate's own size, its longer side first
  EXPECT_NEAR(d->figures.at("width_mm"), 150, 1e-3);
  EXPECT_EQ(d->part, 1u);
  const std::string text = sp::toolPathToJson(r, o, {"plate.ply", 1, "mm"});
  const auto j = nlohmann::json::parse(text);
  EXPECT_FALSE(j.contains("warnings"));
  ASSERT_EQ(j["diagnostics"].size(), r.diagnostics.size());
  const auto back = sp::parseToolPath(text, "plate.json");
  ASSERT_EQ(back.diagnostics.size(), r.diagnostics.size());
  for (std::size_t i = 0; i < r.diagnostics.size(); ++i) {
    EXPECT_EQ(back.diagnostics[i].code, r.diagnostics[i].code);
    EXPECT_EQ(back.diagnostics[i].message, r.diagnostics[i].message);
    EXPECT_EQ(back.diagnostics[i].figures, r.diagnostics[i].figures);
    EXPECT_EQ(back.diagnostics[i].part, r.diagnostics[i].part);
  }
  const auto old = sp::parseToolPath(R"({"schema": "spraypath.toolpath/1", "passes": [], "warnings": ["a", "b"]})", "old.json");
  ASSERT_EQ(old.diagnostics.size(), 2u);
  EXPECT_EQ(old.diagnostics[1].code, sp::DiagnosticCode::warning);
  EXPECT_EQ(old.diagnostics[1].message, "b");
  EXPECT_THROW((void)sp::parseToolPath(R"({"schema": "spraypath.toolpath/1", "passes": [], "diagnostics": [{}]})", "x.json"),
               sp::Error);  // a diagnostic without its code
}

TEST(ToolPathIo, CsvHasOneRowPerWaypoint) {
  const auto plan = smallPlan();
  const std::string csv = sp::toolPathToCsv(plan.path);
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), plan.path.waypointCount() + 1);
}

TEST(ToolPathIo, OptionsJsonRoundTripAndErrors) {
  sp::PlanOptions o;
  o.slice.interval_mm = 80;
  o.frame.direction = sp::PassDirection::angle;
  o.frame.angle_deg = 33;
  o.preprocess.background.mode = sp::BackgroundMode::automatic;
  o.preprocess.crop = sp::Aabb{{-1, -2, -3}, {4, 5, 6}};
  const sp::PlanOptions back = sp::planOptionsFromJson(sp::planOptionsToJson(o));
  EXPECT_EQ(sp::planOptionsToJson(back), sp::planOptionsToJson(o));
  EXPECT_EQ(back.slice.interval_mm, 80);
  EXPECT_EQ(back.frame.angle_deg, 33);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"standof_mm": 100})"), sp::Error);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"standoff_mm": "far"})"), sp::Error);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"standoff_mm": -5})"), sp::Error);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"([1, 2])"), sp::Error);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"standoff_mm": 1e999})"), sp::Error);
  // The robust-fit and edge-clustering options are keys too, checked as the stages check them.
  const sp::PlanOptions robust =
      sp::planOptionsFromJson(R"({"normal_inlier_sigmas": 0, "edge_inlier_sigmas": 4, "edge_height_weight": 0.5})");
  EXPECT_EQ(robust.normals.inlier_sigmas, 0);
  EXPECT_EQ(robust.edges.boundary.inlier_sigmas, 4);
  EXPECT_EQ(robust.edges.height_weight, 0.5);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"edge_height_weight": 0})"), sp::Error);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"normal_inlier_sigmas": -1})"), sp::Error);
}

TEST(ToolPathIo, SprayOptionsSpeedsAndCoatingBlock) {
  sp::PlanOptions o;
  o.auto_interval = true;
  o.spray.kind = sp::SprayModelKind::double_beta;
  o.spray.semi_axis_y_mm = 110, o.spray.semi_axis_x_mm = 60, o.spray.beta1 = 3, o.spray.beta2 = 2;
  o.target_thickness_um = 35;
  o.simulate = true;
  o.coating.occlusion = true;
  o.edges.offset_mm.reset();
  o.edges.hole_offset_mm = 12;
  const sp::PlanOptions back = sp::planOptionsFromJson(sp::planOptionsToJson(o));
  EXPECT_EQ(sp::planOptionsToJson(back), sp::planOptionsToJson(o));
  EXPECT_TRUE(back.auto_interval);
  EXPECT_EQ(back.spray.kind, sp::SprayModelKind::double_beta);
  EXPECT_EQ(back.spray.semi_axis_x_mm, 60);
  EXPECT_FALSE(back.edges.offset_mm.has_value());
  EXPECT_EQ(back.edges.hole_offset_mm, 12);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"spray_model": "gauss"})"), sp::Error);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"spray_axes_mm": [1]})"), sp::Error);
  EXPECT_THROW((void)sp::planOptionsFromJson(R"({"spray_beta": 0.2})"), sp::Error);

  sp::PlanOptions run;
  run.auto_interval = true;
  run.target_thickness_um = 30;
  run.simulate = true;
  const auto plan = smallPlan(run);
  const auto j = nlohmann::json::parse(sp::toolPathToJson(plan, run, {"scan.ply", 1, "mm"}));
  EXPECT_EQ(j["parameters"]["path_interval_mm"], "auto");
  EXPECT_NEAR(j["parameters"]["gun_speed_used_mm_s"].get<double>(), plan.gun_speed_mm_s, 1e-9);
  EXPECT_NEAR(j["spacing"]["interval_mm"].get<double>(), plan.spacing->interval_mm, 1e-9);
  EXPECT_FALSE(j["spacing"]["cv_curve"].empty());
  EXPECT_NEAR(j["coating"]["interior"]["cv"].get<double>(), plan.coating->interior_figures.cv, 1e-12);
  EXPECT_EQ(j["coating"]["model"], "beta");
  EXPECT_NEAR(j["passes"][0]["waypoints"][0]["speed_mm_s"].get<double>(), plan.gun_speed_mm_s, 1e-9);
  const auto d = sp::parseToolPath(j.dump(), "x.json");
  EXPECT_EQ(d.path.passes[0].waypoints[0].speed_mm_s, plan.gun_speed_mm_s);
  EXPECT_TRUE(d.options.auto_interval);
  auto bad = j;
  bad["passes"][0]["waypoints"][0]["speed_mm_s"] = -3;
  EXPECT_THROW((void)sp::parseToolPath(bad.dump(), "x.json"), sp::Error);
}

TEST(ToolPathIo, AFigureOverAnEmptySetIsNullNeverZero) {
  // A plate smaller than the spray: no point is farther than the interior distance from its rim.
  sp::PointCloud plate;
  for (double x = -40; x <= 40; x += 2)
    for (double y = -30; y <= 30; y += 2) plate.points.emplace_back(x, y, 20);
  sp::PlanOptions o;
  o.simulate = true;
  const sp::PlanResult r = sp::plan(plate, o);
  ASSERT_TRUE(r.coating);
  EXPECT_EQ(r.coating->interior_figures.points, 0u);
  const auto j = nlohmann::json::parse(sp::coatingToJson(*r.coating, o.spray));
  for (const char* k : {"mean_um", "cv", "min_um", "max_um", "within_10pct"}) EXPECT_TRUE(j["interior"][k].is_null()) << k;
  EXPECT_TRUE(j["surface"]["cv"].is_number());
  EXPECT_GT(j["surface"]["points"].get<std::size_t>(), 0u);
  EXPECT_EQ(sp::countDiagnostics(r.diagnostics, sp::DiagnosticCode::film_no_interior), 1u);  // said once, by the coating stage
}

// A part split into spray regions: each pass names its region, each part summary says which
// region it is, its kind, direction and area; a pass of the top (or of a part not split) names none.
TEST(ToolPathIo, RegionsOfAPartAreWrittenAndReadBack) {
  const sp::PlanOptions o;
  sp::PlanResult plan = smallPlan(o);
  ASSERT_GE(plan.path.passes.size(), 2u);
  plan.path.passes.back().region = 2;
  plan.path.passes.back().via_home = true;
  sp::PartSummary wall = plan.parts.empty() ? sp::PartSummary{} : plan.parts.front();
  if (!plan.parts.empty()) plan.parts.front().area_mm2 = 90000;  // the top
  wall.number = plan.path.passes.back().part, wall.region = 2, wall.area_mm2 = 36000;
  wall.direction = Eigen::Vector3d(0, -1, 0);
  plan.parts.push_back(wall);
  const std::string text = sp::toolPathToJson(plan, o, {"scan.ply", 1234, "mm"});
  const auto j = nlohmann::json::parse(text);
  EXPECT_FALSE(j["passes"][0].contains("region"));
  EXPECT_EQ(j["passes"].back()["region"], 2);
  const auto& w = j["parts"].back()["region"];
  EXPECT_EQ(w["number"], 2);
  EXPECT_EQ(w["kind"], "wall");
  EXPECT_EQ(w["area_mm2"], 36000.0);
  EXPECT_EQ(w["direction"][1], -1.0);
  if (j["parts"].size() > 1) {
    EXPECT_EQ(j["parts"][0]["region"]["kind"], "top");
    EXPECT_TRUE(j["parts"][0]["region"].contains("unreachable_area_mm2")) << "the top says what no direction sees";
  }
  EXPECT_FALSE(w.contains("unreachable_area_mm2"));
  const auto d = sp::parseToolPath(text, "x.json");
  EXPECT_EQ(d.path.passes.back().region, 2u);
  EXPECT_EQ(d.path.passes.front().region, 0u);
  EXPECT_FALSE(j["passes"][0].contains("via_home"));
  EXPECT_EQ(j["passes"].back()["via_home"], true);
  EXPECT_TRUE(d.path.passes.back().via_home) << "a move by home is written and read back, so export makes the same moves";
  EXPECT_FALSE(d.path.passes.front().via_home);
}

// Issue 36, item 1: the joint values a plan checked on its robot travel in `robot.program` (degrees,
// a configuration per motion, the motions run as joint moves, the robot's name and fingerprint)
// and read back as they were, to a rounding of the degrees; a malformed block is a bad file.
TEST(ToolPathIo, TheCheckedJointValuesReadBack) {
  const sp::PlanOptions o;
  sp::PlanResult plan = smallPlan(o);
  plan.robot = sp::FeasibilityResult{};
  sp::ProgramJoints pj;
  pj.joints = {{0, 0.5, -0.25, 3.5, -1.2, 6.9}, {0.1, 0.2, 0.3, -0.4, 0.5, -6.6}, {1, 1, 1, 1, 1, 1}};
  pj.branch = {4, 4, 0};
  pj.joint_moves = {1};
  pj.via.assign(3, {});
  pj.complete = true;
  plan.program_joints = sp::CheckedJoints{"arm", "fnv1a64:0123456789abcdef", pj, std::nullopt};
  const std::string text = sp::toolPathToJson(plan, o, {"scan.ply", 1234, "mm"});
  const auto d = sp::parseToolPath(text, "x.json");
  ASSERT_TRUE(d.checked_joints.has_value());
  EXPECT_EQ(d.checked_joints->robot, "arm");
  EXPECT_EQ(d.checked_joints->fingerprint, "fnv1a64:0123456789abcdef");
  const sp::ProgramJoints& got = d.checked_joints->joints;
  ASSERT_EQ(got.joints.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(got.joints[k][i], pj.joints[k][i], 1e-14) << k << " " << i;
  EXPECT_EQ(got.branch, pj.branch);
  EXPECT_EQ(got.joint_moves, pj.joint_moves);
  EXPECT_EQ(got.via.size(), 3u);
  EXPECT_TRUE(got.complete);
  const auto j = nlohmann::json::parse(text);
  EXPECT_NEAR(j["robot"]["program"]["joints_deg"][0][1].get<double>(), 0.5 * 180 / std::numbers::pi, 1e-12);
  EXPECT_TRUE(j["robot"]["program"]["joint_moves"] == nlohmann::json::array({1}));

  auto broken = [&](const std::function<void(nlohmann::json&)>& edit, const std::string& needle) {
    auto b = j;
    edit(b["robot"]["program"]);
    try {
      (void)sp::parseToolPath(b.dump(), "x.json");
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const sp::Error& e) {
      EXPECT_EQ(e.kind(), sp::ErrorKind::bad_input);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  broken([](nlohmann::json& p) { p["joints_deg"][2].erase(5); }, "must hold 6 joint values");
  broken([](nlohmann::json& p) { p["motions"] = 4; }, "must hold 4 rows");
  broken([](nlohmann::json& p) { p["configuration"][0] = 9; }, "must be 0 to 7");
  broken([](nlohmann::json& p) { p["joint_moves"][0] = 3; }, "names a motion past its last");
  broken([](nlohmann::json& p) { p["joints_deg"][0][0] = "x"; }, "malformed");
}
