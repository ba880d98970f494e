// The command line as a user runs it: exit codes, one-line errors, no partial output files, and
// the foundation acceptance run (synth → preprocess --background auto) checked with truth labels.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "support/test_files.hpp"
#include "spraypath/io.hpp"
#include "spraypath/options_schema.hpp"
#include "spraypath/scan.hpp"
#include "spraypath/toolpath_io.hpp"

namespace sp = spraypath;
namespace fs = std::filesystem;

namespace {
using spraypath::testing::slurp;
using spraypath::testing::underSanitizer;
fs::path scratch() { return spraypath::testing::scratchDir("spraypath_cli"); }

struct CliRun {
  int code;
  std::string out, err;
};

CliRun run(const std::string& args) {
  const fs::path d = scratch();
  const std::string cmd = std::string(SPRAYPATH_CLI) + " " + args + " >" + (d / "out.txt").string() + " 2>" +
                          (d / "err.txt").string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  CliRun r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(d / "out.txt"), slurp(d / "err.txt")};
  return r;
}

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

void expectFailure(const std::string& args, int code, const std::string& needle) {
  SCOPED_TRACE(args);
  const CliRun r = run(args);
  EXPECT_EQ(r.code, code) << r.err;
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_EQ(r.err.rfind("spraypath: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
}

}  // namespace

TEST(Cli, UsageErrorsExitWith2) {
  expectFailure("", 2, "subcommand");
  expectFailure("info", 2, "file");
  expectFailure("synth teapot -o " + (scratch() / "t.ply").string(), 2, "unknown part 'teapot'");
  const fs::path cloud = scratch() / "small.xyz";
  sp::writeFileAtomic(cloud, "0 0 0\n1 0 0\n0 1 0\n1 1 0\n");
  expectFailure("preprocess " + cloud.string() + " -o " + (scratch() / "x.ply").string() + " --bogus x", 2, "bogus");
  expectFailure("preprocess " + cloud.string() + " -o " + (scratch() / "x.weird").string(), 2, "extension");
  expectFailure("preprocess " + cloud.string() + " -o " + (scratch() / "x.ply").string() + " --crop 1,2,3", 2, "--crop");
  expectFailure("preprocess " + cloud.string() + " -o " + (scratch() / "x.ply").string() + " --voxel -1", 2, "voxel");
  expectFailure("info " + cloud.string() + " --input-units km", 2, "input-units");
  EXPECT_FALSE(fs::exists(scratch() / "x.ply"));
}

TEST(Cli, BadInputExitsWith3AndWritesNothing) {
  const fs::path d = scratch();
  const fs::path truncated = d / "truncated.ply";
  sp::PointCloud c;
  for (int i = 0; i < 100; ++i) c.points.emplace_back(i, i, i);
  const std::string ply = sp::encodeCloud(c, sp::FileFormat::ply, sp::Encoding::binary_little_endian);
  sp::writeFileAtomic(truncated, ply.substr(0, ply.size() - 100));
  const fs::path out = d / "never.ply";
  fs::remove(out);
  expectFailure("info " + truncated.string(), 3, truncated.string());
  expectFailure("preprocess " + truncated.string() + " -o " + out.string(), 3, "truncated");
  expectFailure("preprocess /no/such/file.ply -o " + out.string(), 3, "/no/such/file.ply");
  const fs::path nan = d / "nan.xyz";
  sp::writeFileAtomic(nan, "nan nan nan\ninf 0 0\n");
  expectFailure("preprocess " + nan.string() + " -o " + out.string(), 3, "empty");
  const fs::path good = d / "good.ply";
  sp::writeFileAtomic(good, ply);
  expectFailure("preprocess " + good.string() + " -o " + out.string() + " --crop 500,500,500,600,600,600", 3,
                "no points left after the crop stage");
  const fs::path garbled = d / "garbled.csv";
  sp::writeFileAtomic(garbled, "frame,x,z\nthis is not,a,profile\n");
  expectFailure("assemble " + garbled.string() + " -o " + out.string(), 3, "no valid samples");
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, OutputFailureExitsWith4) {
  const fs::path good = scratch() / "good4.xyz";
  sp::writeFileAtomic(good, "0 0 0\n1 0 0\n0 1 0\n1 1 0\n");
  expectFailure("preprocess " + good.string() + " --no-sor -o /nonexistent/folder/out.ply", 4, "/nonexistent/folder");
  fs::create_directories(scratch() / "adir.ply");
  expectFailure("preprocess " + good.string() + " --no-sor -o " + (scratch() / "adir.ply").string(), 4, "directory");
}

TEST(Cli, InfoReportsFormatCountsAndUnits) {
  const CliRun r = run("info " + std::string(SPRAYPATH_SHARED_DATA) + "/roscon_ring_with_holes_scan.ply --input-units m");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("ply (binary_little_endian)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("points      19190"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("normals     yes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("units       m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-899.500"), std::string::npos) << r.out;  // bbox in mm
}

TEST(Cli, SynthPreprocessAcceptanceWithTruthLabels) {
  const fs::path d = scratch() / "acceptance";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string scan = (d / "d.ply").string(), clean = (d / "c.ply").string(), truth = (d / "t").string();
  CliRun r = run("synth door --yaw 30 --noise 0.1 --background -o " + scan + " --truth " + truth + "/ --profiles " +
                 (d / "p.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  r = run("preprocess " + scan + " -o " + clean + " --background auto");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("background"), std::string::npos);
  const auto raw = sp::readFile(scan).cloud;
  const std::string labels = slurp(fs::path(truth) / "labels.txt");
  ASSERT_EQ(lines(labels), raw.size());
  std::map<std::array<float, 3>, char> label_of;
  std::size_t total[3] = {0, 0, 0};
  for (std::size_t i = 0; i < raw.size(); ++i) {
    label_of[{raw.points[i].x(), raw.points[i].y(), raw.points[i].z()}] = labels[2 * i];
    ++total[labels[2 * i] - '0'];
  }
  std::size_t kept[3] = {0, 0, 0};
  for (const auto& p : sp::readFile(clean).cloud.points) ++kept[label_of.at({p.x(), p.y(), p.z()}) - '0'];
  EXPECT_GE(1.0 - static_cast<double>(kept[1]) / total[1], 0.99) << "belt points removed";
  EXPECT_LE(1.0 - static_cast<double>(kept[0]) / total[0], 0.01) << "part points removed";
  // The profiles reassemble into the same cloud.
  r = run("assemble " + (d / "p.csv").string() + " --sensor-height 600 --speed 100 --rate 100 -o " + (d / "a.ply").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto assembled = sp::readFile(d / "a.ply").cloud;
  ASSERT_EQ(assembled.size(), raw.size());
  float worst = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) worst = std::max(worst, (assembled.points[i] - raw.points[i]).norm());
  EXPECT_LE(worst, 1e-3f);
  EXPECT_TRUE(fs::exists(fs::path(truth) / "mesh.ply"));
  EXPECT_TRUE(fs::exists(fs::path(truth) / "part.json"));
}

TEST(Cli, PlanWritesTheToolPathAndTheStageTable) {
  const fs::path d = scratch() / "plan";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string out = (d / "door.json").string(), csv = (d / "door.csv").string();
  CliRun r = run("plan " + std::string(SPRAYPATH_SAMPLES) + "/door_scan.ply --background auto --sor -o " + out + " --csv " + csv);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* row : {"pose adjustment", "point cloud slice", "sorting of data", "slice point normal",
                          "spray gun surface path", "surface curve fitting", "edge point normal", "edge point sorting",
                          "edge curve fitting", "boundary detection", "clustering"})
    EXPECT_NE(r.out.find(row), std::string::npos) << row;
  const auto doc = sp::readToolPath(out);
  EXPECT_EQ(doc.path.passes.size(), 6u);  // ⌈600 / 133.125⌉ = 5 surface passes and the rim
  EXPECT_EQ(doc.path.passes.back().kind, sp::PassKind::edge);
  // a′ = 600 / 5 once belt and outliers are gone: the extent within 2.5 mm of the 600 mm door (its
  // ends where a quarter of a row of points lies beyond, slicing.cpp; measured 598.0 mm)
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("planes, interval ([0-9.]+) mm"))) << r.out;
  EXPECT_NEAR(std::stod(m[1].str()), 120.0, 0.5);
  EXPECT_TRUE(fs::exists(csv));
  // Quiet mode prints nothing.
  r = run("plan " + std::string(SPRAYPATH_SAMPLES) + "/door_scan.ply --background auto -q -o " + out);
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(r.out.empty()) << r.out;
}

// --robot: the bundled IRB 2400 runs the sample door (a feasibility stage row, the JSON's robot
// block, the program); moved out of reach it exits 5, names the passes and writes no program but
// the tool path for diagnosis; a broken model file is bad input (3).
// plan on a line: the part's trigger and start window in the JSON, a conveyor-tracked program
// (the replay tests of tests/motion/test_conveyor.cpp check its poses); a program that cannot
// finish inside the window exits 5 without one; export takes the trigger from the tool path.
TEST(Cli, PlanOnAConveyorWritesTheTriggerTheWindowAndATrackedProgram) {
  const fs::path d = scratch() / "conveyor";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string door = std::string(SPRAYPATH_SAMPLES) + "/door_scan.ply --background auto";
  sp::writeFileAtomic(d / "belt.json", R"({"sync_distance_mm": 900, "counts_per_mm": 10, "speed_mm_s": 150,
                                           "window_mm": [50, 20000], "unit": 2})");
  CliRun r = run("plan " + door + " -q -o " + (d / "a.json").string() + " --encoder-at-first-frame 1500 --conveyor " +
                 (d / "belt.json").string() + " --tracking conveyor --format rapid --program " + (d / "a.mod").string());
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(slurp(d / "a.json"));
  EXPECT_EQ(j["trigger"]["belt_mm"], 1500.0);
  EXPECT_EQ(j["trigger"]["counts"], 15000.0);
  EXPECT_EQ(j["trigger"]["sync_counts"], 24000.0);
  const auto& w = j["start_window"];
  EXPECT_TRUE(w["fits"].get<bool>());
  EXPECT_EQ(w["pickup_counts"], 24500.0);
  EXPECT_NEAR(w["finish_belt_mm"].get<double>(), 2450 + 150 * w["program_s"].get<double>(), 1e-6);
  const std::string mod = slurp(d / "a.mod");
  EXPECT_NE(mod.find("wobjSpray:=[FALSE,FALSE,\"CNV2\","), std::string::npos);
  EXPECT_NE(mod.find("WaitWObj wobjSpray\\RelDist:=50.000000;"), std::string::npos);
  // export, tracked, with the trigger the tool path carries.
  r = run("export " + (d / "a.json").string() + " -q -o " + (d / "a.script").string() +
          " --format urscript --tracking conveyor --conveyor " + (d / "belt.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(d / "a.script").find("  sync_ticks = 24000.000000\n"), std::string::npos);
  // A window the program cannot finish in: exit 5, the JSON for diagnosis, no program.
  sp::writeFileAtomic(d / "short.json", R"({"sync_distance_mm": 900, "speed_mm_s": 150, "window_mm": [50, 1000]})");
  r = run("plan " + door + " -q -o " + (d / "b.json").string() + " --encoder-at-first-frame 1500 --conveyor " +
          (d / "short.json").string() + " --format rapid --program " + (d / "b.mod").string());
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_NE(r.err.find("part_too_long_for_window"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "b.mod"));
  EXPECT_FALSE(nlohmann::json::parse(slurp(d / "b.json"))["start_window"]["fits"].get<bool>());
  expectFailure("plan " + door + " --tracking conveyor --format rapid --program x.mod --encoder-at-first-frame 5", 2,
                "needs the line's conveyor");
  expectFailure("plan " + door + " --conveyor " + (d / "belt.json").string(), 2, "--encoder-at-first-frame");
  sp::writeFileAtomic(d / "bad.json", R"({"speed_mm_s": 150, "windows_mm": [0, 1]})");
  expectFailure("plan " + door + " --encoder-at-first-frame 5 --conveyor " + (d / "bad.json").string(), 2, "conveyor.windows_mm");
}

// Brushes: the tool path lists the table and where each brush ran, the film is figured at each
// brush's flow (and re-simulated the same from the file alone), the program switches brushes, the
// report shows them.
TEST(Cli, PlanWithBrushesFiguresTheFilmAtEachFlowAndSwitchesThem) {
  const fs::path d = scratch() / "brushes";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string scan = (d / "holes.ply").string();
  ASSERT_EQ(run("synth holes --pitch 2 --noise 0.1 --yaw 20 -o " + scan).code, 0);
  sp::writeFileAtomic(d / "brushes.json", R"({"brushes": [
      {"number": 1, "name": "fill", "fluid_ml_min": 300, "atomising_air_nl_min": 350, "fan_air_nl_min": 300},
      {"number": 2, "name": "rim", "fluid_ml_min": 150, "atomising_air_nl_min": 300, "fan_air_nl_min": 120, "voltage_kv": 60},
      {"number": 5, "name": "off", "fluid_ml_min": 0}],
    "surface": "fill", "edge": "rim", "travel": "off"})");
  CliRun r = run("plan " + scan + " -q --simulate -o " + (d / "a.json").string() + " --brushes " + (d / "brushes.json").string() +
                 " --format rapid --program " + (d / "a.mod").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(d / "a.json"));
  ASSERT_TRUE(j.contains("brushes"));
  EXPECT_EQ(j["brushes"]["uses"]["hole_edge"], "rim");  // holes take the edge brush when none is named
  std::set<std::size_t> edge_passes, rim_passes;
  for (std::size_t i = 0; i < j["passes"].size(); ++i)
    if (j["passes"][i]["kind"] == "edge") edge_passes.insert(i + 1);
  for (const auto& ran : j["brushes"]["ran"])
    if (ran["name"] == "rim")
      for (const auto& p : ran["passes"]) rim_passes.insert(p.get<std::size_t>());
  EXPECT_FALSE(edge_passes.empty());
  EXPECT_EQ(rim_passes, edge_passes);
  // The same path without brushes sprays more: its edge passes at the full flow.
  r = run("plan " + scan + " -q --simulate -o " + (d / "b.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto b = nlohmann::json::parse(slurp(d / "b.json"));
  EXPECT_LT(j["coating"]["sprayed_volume_mm3"].get<double>(), b["coating"]["sprayed_volume_mm3"].get<double>());
  // simulate from the tool path alone gives the plan's film.
  r = run("simulate " + scan + " " + (d / "a.json").string() + " --json " + (d / "sim.json").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto sim = nlohmann::json::parse(slurp(d / "sim.json"));
  EXPECT_NEAR(sim["surface"]["mean_um"].get<double>(), j["coating"]["surface"]["mean_um"].get<double>(), 1e-6);
  const std::string mod = slurp(d / "a.mod");
  EXPECT_NE(mod.find("TriggIO tgBrush2,0\\Start\\GOp:=goBrush,2;"), std::string::npos);
  // export takes the brushes from the tool path.
  r = run("export " + (d / "a.json").string() + " -q -o " + (d / "a.ls").string() + " --format fanuc-ls --brush-out 3");
  ASSERT_EQ(r.code, 0) << r.err;
  bool go = false;
  for (const auto& f : fs::directory_iterator(d))
    if (f.path().extension() == ".ls") go = go || slurp(f.path()).find("  GO[3]=2 ;") != std::string::npos;
  EXPECT_TRUE(go);
  sp::writeFileAtomic(d / "bad.json", R"({"brushes": [{"number": 1, "name": "fill", "fluid_ml_min": 300}], "surface": "flil"})");
  expectFailure("plan " + scan + " --brushes " + (d / "bad.json").string(), 2, "names brush 'flil'");
}

// Issue 36, item 1: the tool path keeps the joint values its plan checked, with the robot's
// fingerprint, and `export --robot` with that robot writes exactly those: the program of `plan
// --program` and of `plan` then `export` are byte-identical, and a value edited in the file (joint
// 6 a whole turn on, the same pose) is what the export writes. Another robot file (its base moved)
// is checked afresh, and the export says so; a copy laid out differently is the same robot.
TEST(Cli, ExportWritesTheJointValuesItsPlanChecked) {
  const fs::path d = scratch() / "checked_joints";
  fs::remove_all(d);
  fs::create_directories(d / "plan");
  fs::create_directories(d / "export");
  const std::string door = std::string(SPRAYPATH_SAMPLES) + "/door_scan.ply";
  const std::string robot = (fs::path(SPRAYPATH_SOURCE_DIR) / "robots" / "abb_irb2400_10.json").string();
  const std::string json = (d / "a.json").string();
  for (const char* f : {"csv", "rapid"}) {
    const std::string name = std::string("door.") + (f == std::string("csv") ? "csv" : "mod");
    CliRun r = run("plan " + door + " --robot " + robot + " -o " + json + " --format " + f + " --program " +
                   (d / "plan" / name).string());
    ASSERT_EQ(r.code, 0) << r.err;
    r = run("export " + json + " --robot " + robot + " --format " + f + " -o " + (d / "export" / name).string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("joint values: as its plan checked them on ABB IRB 2400/10 (fnv1a64:"), std::string::npos) << r.out;
    EXPECT_EQ(slurp(d / "plan" / name), slurp(d / "export" / name)) << f;
  }
  auto j = nlohmann::json::parse(slurp(json));
  const auto& program = j["robot"]["program"];
  ASSERT_TRUE(program.is_object());
  EXPECT_EQ(program["fingerprint"], j["robot"]["fingerprint"]);
  const std::size_t motions = program["motions"].get<std::size_t>();
  ASSERT_GT(motions, 2 * j["passes"].size());
  EXPECT_EQ(program["joints_deg"].size(), motions);

  // The same robot laid out otherwise: the same fingerprint. Joint 6 of motion 3 a turn on: written.
  sp::writeFileAtomic(d / "same.json", nlohmann::json::parse(slurp(robot)).dump(7));
  auto& q6 = j["robot"]["program"]["joints_deg"][3][5];
  const double edited = q6.get<double>() + (q6.get<double>() > 0 ? -360 : 360);
  q6 = edited;
  sp::writeFileAtomic(d / "edited.json", j.dump());
  CliRun r = run("export " + (d / "edited.json").string() + " --robot " + (d / "same.json").string() + " --format csv -o " +
                 (d / "edited.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("as its plan checked them"), std::string::npos) << r.out;
  std::istringstream rows(slurp(d / "edited.csv"));
  std::string row;
  for (int k = 0; k <= 4; ++k) std::getline(rows, row);  // the header, then motions 0 to 3
  std::vector<std::string> cells;
  for (std::istringstream cs(row); std::getline(cs, cells.emplace_back(), ',');) {
  }
  ASSERT_GE(cells.size(), 24u) << row;
  EXPECT_EQ(cells[0], "3");
  EXPECT_NEAR(std::stod(cells[22]), edited, 1e-5) << row;

  // The base moved 20 mm: another robot; its joint values are checked afresh and reach the targets.
  auto moved = nlohmann::json::parse(slurp(robot));
  moved["base"]["position_mm"][0] = moved["base"]["position_mm"][0].get<double>() + 20;
  sp::writeFileAtomic(d / "moved.json", moved.dump());
  r = run("export " + json + " --robot " + (d / "moved.json").string() + " --format csv -o " + (d / "moved.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("joint values: checked afresh on ABB IRB 2400/10"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("this robot file's is fnv1a64:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("links: 4 clear, closest"), std::string::npos) << "and its links along them: " << r.out;
  EXPECT_NE(slurp(d / "moved.csv"), slurp(d / "plan" / "door.csv"));

  // Its upper arm 1.5 m thick: the links checked afresh with the joints come into the part: exit 5, no program.
  for (auto& c : moved["links"]["capsules"])
    if (c["name"] == "upper arm") c["radius_mm"] = 1500;
  sp::writeFileAtomic(d / "fat.json", moved.dump());
  r = run("export " + json + " --robot " + (d / "fat.json").string() + " --format csv -o " + (d / "fat.csv").string());
  EXPECT_EQ(r.code, 5) << r.out;
  EXPECT_NE(r.err.find("links come closer than 10.0 mm"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("upper arm"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "fat.csv"));
}

TEST(Cli, PlanWithARobotChecksItAndRefusesWhatItCannotRun) {
  const fs::path d = scratch() / "robot";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string door = std::string(SPRAYPATH_SAMPLES) + "/door_scan.ply --background auto";
  const std::string robot = (fs::path(SPRAYPATH_SOURCE_DIR) / "robots" / "abb_irb2400_10.json").string();
  CliRun r = run("plan " + door + " --robot " + robot + " -o " + (d / "a.json").string() + " --format rapid --program " +
                 (d / "a.mod").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("robot feasibility"), std::string::npos);
  EXPECT_TRUE(fs::exists(d / "a.mod"));
  auto j = nlohmann::json::parse(slurp(d / "a.json"));
  ASSERT_TRUE(j.contains("robot"));
  EXPECT_TRUE(j["robot"]["feasible"].get<bool>());
  EXPECT_EQ(j["robot"]["passes"].size(), j["passes"].size());
  // The cycle time, beside the gun-on time; the program holds the configurations checked.
  const auto& c = j["robot"]["cycle_time"];
  EXPECT_GT(c["total_s"].get<double>(), c["gun_on_s"].get<double>());
  EXPECT_GE(c["gun_on_s"].get<double>(), c["planned_gun_on_s"].get<double>() - 1e-9);
  EXPECT_EQ(c["passes"].size(), j["passes"].size());
  EXPECT_NE(r.out.find("cycle time"), std::string::npos);
  const std::string mod = slurp(d / "a.mod");
  EXPECT_NE(mod.find("ConfL\\On;"), std::string::npos);
  EXPECT_EQ(mod.find(",[0,0,0,0],"), std::string::npos);
  // export --robot: KRL positions with Status and Turn; the robot's frames, not --work-frame.
  r = run("export " + (d / "a.json").string() + " -o " + (d / "a.src").string() + " --format krl --robot " + robot);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(d / "a_1.dat").find(",S "), std::string::npos);
  expectFailure("export " + (d / "a.json").string() + " -o " + (d / "x.src").string() + " --format krl --robot " + robot +
                    " --work-frame 0,0,0,0,0,0",
                2, "--work-frame");
  auto far = nlohmann::json::parse(slurp(robot));
  far["base"]["position_mm"] = {-950, 3400, 0};
  sp::writeFileAtomic(d / "far.json", far.dump());
  r = run("plan " + door + " --robot " + (d / "far.json").string() + " -o " + (d / "b.json").string() +
          " --format rapid --program " + (d / "b.mod").string());
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_NE(r.err.find("cannot run the path"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("on passes 1, 2"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "b.mod"));
  j = nlohmann::json::parse(slurp(d / "b.json"));
  EXPECT_FALSE(j["robot"]["feasible"].get<bool>());
  EXPECT_EQ(j["verdict"]["status"], "unreachable");
  // The plan's verdict travels with its tool path: export writes no program for it either.
  expectFailure("export " + (d / "b.json").string() + " -o " + (d / "b2.mod").string() + " --format rapid", 5,
                "may not be run (unreachable");
  EXPECT_FALSE(fs::exists(d / "b2.mod"));
  sp::writeFileAtomic(d / "bad.json", R"({"schema": "spraypath.robot/1", "kinematics": {"family": "scara"}})");
  expectFailure("plan " + door + " --robot " + (d / "bad.json").string() + " -o " + (d / "c.json").string(), 3, "'family'");
}

TEST(Cli, EveryPlanFlagSetsItsConfigurationKey) {
  // Each flag of the options schema, given a value other than the default (in command-line form),
  // shows up under its key in --print-config, as that value; a switch also as --no-x.
  const CliRun d = run("plan --print-config");
  ASSERT_EQ(d.code, 0) << d.err;
  const auto defaults = nlohmann::json::parse(d.out);
  // A box on the command line reads back as the zone it is; a mask as its file.
  const auto box = nlohmann::json::parse(R"([{"polygon": [[1, 2], [4, 2], [4, 5], [1, 5]], "z_mm": [3, 6], "frame": "base"}])");
  const std::string mask = SPRAYPATH_SAMPLES "/door_scan.ply";
  const std::map<std::string, std::pair<std::string, nlohmann::json>> special = {
      {"background", {"auto", "auto"}},
      {"part", {"2", 2}},
      {"pass_direction", {"30", 30.0}},
      {"path_interval_mm", {"auto", "auto"}},
      {"slice_band", {"paper", "paper"}},
      {"edges", {"off", "off"}},
      {"edge_offset_mm", {"12.5", 12.5}},
      {"spray_model", {"double-beta", "double-beta"}},
      {"spray_axes_mm", {"100,80", {100.0, 80.0}}},
      {"min_clearance_mm", {"40", 40.0}},
      {"uniformity_tolerance", {"0.05", 0.05}},
      {"min_coverage", {"0.5", 0.5}},
      {"optimise", {"film", "film"}},
      {"regions", {"top", "top"}},
      {"keep_out", {"1,2,3,4,5,6", box}},
      {"paint_only", {"1,2,3,4,5,6", box}},
      {"keep_out_mask", {mask, mask}},
      {"scan_gaps", {"120,130", nlohmann::json::parse("[[120.0, 130.0]]")}}};
  std::size_t flags = 0;
  for (const auto& spec : sp::planOptionSpecs()) {
    if (spec.flag.empty()) continue;
    ++flags;
    const std::string key(spec.key), flag(spec.flag.substr(0, spec.flag.find(',')));
    SCOPED_TRACE(flag);
    const auto& was = defaults[key];
    std::string arg;
    nlohmann::json want;
    if (spec.is_switch) {
      arg = was.get<bool>() ? "--no-" + flag.substr(2) : flag, want = !was.get<bool>();
    } else if (const auto it = special.find(key); it != special.end()) {
      arg = flag + " " + it->second.first, want = it->second.second;
    } else if (was.is_number_integer()) {
      want = was.get<long long>() + 1;
      arg = flag + " " + want.dump();
    } else {
      want = was.get<double>() + 1.5;
      arg = flag + " " + want.dump();
    }
    const CliRun r = run("plan --print-config " + arg);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)[key], want) << arg;
  }
  EXPECT_GE(flags, 30u);
}

TEST(Cli, PlanConfigRoundTripAndOverrides) {
  const fs::path d = scratch() / "config";
  fs::create_directories(d);
  CliRun r = run("plan --print-config --path-interval 90 --pass-direction long --input-units m");
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path cfg = d / "cfg.json";
  sp::writeFileAtomic(cfg, r.out);
  // The printed configuration is accepted back and gives the same configuration.
  CliRun again = run("plan --print-config --config " + cfg.string());
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, r.out);
  EXPECT_NE(r.out.find("\"path_interval_mm\": 90.0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"input_units\": \"m\""), std::string::npos) << r.out;
  // Flags override the file.
  CliRun over = run("plan --print-config --config " + cfg.string() + " --path-interval 70");
  EXPECT_NE(over.out.find("\"path_interval_mm\": 70.0"), std::string::npos) << over.out;
  sp::writeFileAtomic(d / "bad.json", "{\"standof_mm\": 100}");
  expectFailure("plan x.ply --config " + (d / "bad.json").string(), 2, "unknown option 'standof_mm'");
  expectFailure("plan x.ply --standoff -3", 2, "--standoff must be > 0, got -3");
  expectFailure("plan --pass-direction sideways x.ply", 2, "pass-direction");
  expectFailure("plan --part 0 x.ply", 2, "--part");
  expectFailure("plan --part biggest x.ply", 2, "--part");
  expectFailure("plan --mesh-spacing -1 x.ply", 2, "--mesh-spacing must be >= 0, got -1");
  expectFailure("plan /no/such/scan.ply", 3, "/no/such/scan.ply");
}

// The files of ../shared/data, one test each (CTest runs them side by side).
std::vector<std::string> realScans() {
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(SPRAYPATH_SHARED_DATA))
    if (entry.path().filename() != "MANIFEST.md") files.push_back(entry.path().filename().string());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(Cli, TheRealScansAreAllThere) { EXPECT_EQ(realScans().size(), 9u); }

class RealScan : public ::testing::TestWithParam<std::string> {};

TEST_P(RealScan, PlanRunsOnItInMetres) {
  // Each file of ../shared/data, as a user would type it: a safe path with its program, or a
  // refusal (exit 3 or 5) with one line saying why and no program.
  const std::string file = GetParam();
  // Read in metres, noether's unitless sheet is 10.5 m square: 120 passes, a 100 MB tool path, the
  // suite's longest test under the sanitizer (99 s of its 20 minutes). The plain build checks it;
  // the other meshes take the same code under the sanitizer.
  if (file == "noether_wavy_mesh_with_hole.ply" && underSanitizer())
    GTEST_SKIP() << "the 10.5 m sheet is checked by the plain build only";
  const fs::path entry = fs::path(SPRAYPATH_SHARED_DATA) / file;
  const fs::path out = scratch() / (file + ".json"), program = scratch() / (file + ".mod");
  fs::remove(program);  // no program left from an earlier run
  // The ring, the tabletop, the curved scan and the stereo table get paths.
  const bool must_plan = file == "roscon_ring_with_holes_scan.ply" || file == "snp_fanuc_tabletop_box_scan.ply" ||
                         file == "noether_raw_mesh_curved_scan.ply" || file == "pcl_table_scene_mug_stereo_organized.pcd";
  const CliRun r = run("plan " + entry.string() + " --input-units m -q --simulate -o " + out.string() +
                       " --format rapid --program " + program.string());
  if (must_plan) {
    EXPECT_EQ(r.code, 0) << r.err;
  }
  if (r.code == 0) {
    const auto j = nlohmann::json::parse(slurp(out));
    EXPECT_TRUE(j["safe"].get<bool>());
    EXPECT_GE(j["safety"]["closest"]["clearance_mm"].get<double>(), j["safety"]["required_clearance_mm"].get<double>());
    EXPECT_GE(j["parameters"]["coverage"].get<double>(), 0.9);
    EXPECT_TRUE(fs::exists(program));
    // Issue 12: >= 95 % of the surface that faces the gun gets at least half the mean film by the
    // project's simulation (walls seen edge-on are figured apart).
    EXPECT_LE(j["coating"]["surface"]["below_50pct"].get<double>(), 0.05);
    // Every pass names its part, one of those the JSON lists.
    std::set<std::size_t> parts;
    for (const auto& p : j["parts"]) parts.insert(p["number"].get<std::size_t>());
    EXPECT_FALSE(parts.empty());
    for (const auto& p : j["passes"]) EXPECT_TRUE(parts.contains(p["part"].get<std::size_t>()));
    // An open edge pass follows a plausible rim: turning at most 100° within 10 mm (135° between
    // the steps either side of 10 mm here), never reversing (its length is not checked: the clearance stage
    // may have cut a pass into pieces).
    for (const auto& p : j["passes"]) {
      if (p["kind"] != "edge" || p["closed"].get<bool>()) continue;
      std::vector<Eigen::Vector3d> pts;
      for (const auto& w : p["waypoints"])
        if (w["on_part"].get<bool>())
          pts.emplace_back(w["surface_point"][0].get<double>(), w["surface_point"][1].get<double>(),
                           w["surface_point"][2].get<double>());
      for (std::size_t i = 0; i + 3 < pts.size(); ++i) {
        const Eigen::Vector3d a = pts[i + 1] - pts[i], b = pts[i + 3] - pts[i + 2];
        if (a.norm() < 1e-6 || b.norm() < 1e-6) continue;
        EXPECT_GT(a.normalized().dot(b.normalized()), std::cos(135 * std::acos(-1.0) / 180)) << "an open edge pass turns back";
      }
    }
    if (file == "roscon_ring_with_holes_scan.ply") {
      EXPECT_EQ(parts.size(), 5u);  // the ring and its four washers
    }
    // A scan that names its sensor (a PCD VIEWPOINT outside the scene: rosi's 0 0 0 is PCL's
    // default, inside the table) is sprayed from the side the sensor saw.
    const auto in = sp::readFile(entry, {sp::Units::m});
    if (in.cloud.sensor_origin && !sp::boundingBox(in.cloud.points).contains(in.cloud.sensor_origin->cast<float>()) &&
        j["part_frame"]["normal_axis"].is_array()) {
      std::size_t facing = 0, all = 0;
      for (const auto& p : j["passes"])
        for (const auto& w : p["waypoints"]) {
          Eigen::Vector3d g, s;
          for (int k = 0; k < 3; ++k) g[k] = w["position"][k].get<double>(), s[k] = w["surface_point"][k].get<double>();
          facing += (g - s).dot(*in.cloud.sensor_origin - s) > 0, ++all;
        }
      // 95 %: edge passes along the sides of the mug and the table legs see them from the side
      // (measured 97.9-98.9 %; sprayed from behind, it was none).
      EXPECT_GE(static_cast<double>(facing), 0.95 * static_cast<double>(all));
    }
  } else {
    EXPECT_TRUE(r.code == 3 || r.code == 5) << r.code << ": " << r.err;
    EXPECT_NE(r.err.find("spraypath: error: "), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(program));
  }
}

INSTANTIATE_TEST_SUITE_P(Cli, RealScan, ::testing::ValuesIn(realScans()), [](const ::testing::TestParamInfo<std::string>& info) {
  std::string name = info.param;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
});

// plan --optimise film on a scan with outliers round the part, then simulate from the tool path and
// the scan alone: the film figures the plan wrote, exactly (simulate lays the film on the cloud the
// plan saw, outliers and debris left out, at the plan's point spacing).
TEST(Cli, SimulateGivesTheOptimisedPlansFiguresFromTheFileAlone) {
  const fs::path d = scratch();
  const std::string scan = (d / "holes.ply").string(), path = (d / "holes.json").string(), js = (d / "f.json").string();
  ASSERT_EQ(run("synth holes --pitch 2 --noise 0.1 --outliers 0.005 --yaw 40 -o " + scan).code, 0);
  CliRun r = run("plan " + scan + " --optimise film --min-speed 120 --max-speed 800 -q -o " + path);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto plan = nlohmann::json::parse(slurp(path));
  ASSERT_TRUE(plan.contains("optimisation"));
  EXPECT_GE(plan["optimisation"]["min_speed_used_mm_s"].get<double>(), 120 - 1e-9);
  EXPECT_LE(plan["optimisation"]["max_speed_used_mm_s"].get<double>(), 800 + 1e-9);
  EXPECT_GT(plan["coating"]["surface"]["within_10pct"].get<double>(),
            plan["optimisation"]["before"]["surface"]["within_10pct"].get<double>());
  r = run("simulate " + scan + " " + path + " -q --json " + js);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto again = nlohmann::json::parse(slurp(js));
  for (const char* block : {"surface", "interior"})
    for (const char* k : {"mean_um", "cv", "min_um", "within_10pct"})
      EXPECT_EQ(again[block][k], plan["coating"][block][k]) << block << " " << k;
}

TEST(Cli, SimulateWritesFiguresThicknessCloudAndHeatMap) {
  const fs::path d = scratch();
  const std::string scan = (d / "door.ply").string(), path = (d / "door.json").string();
  ASSERT_EQ(run("synth door --pitch 2 --noise 0.1 --yaw 15 -o " + scan).code, 0);
  CliRun r = run("plan " + scan + " --path-interval auto -q -o " + path);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string ply = (d / "t.ply").string(), png = (d / "t.png").string(), js = (d / "f.json").string();
  r = run("simulate " + scan + " " + path + " -o " + ply + " --png " + png + " --json " + js);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* row : {"coating normals and areas", "coating rim", "film thickness", "surface", "interior", "+-10 %"})
    EXPECT_NE(r.out.find(row), std::string::npos) << row << "\n" << r.out;
  // The cloud comes back with one thickness per point, µm.
  const auto t = sp::readFile(ply);
  ASSERT_EQ(t.cloud.scalars.size(), 1u);
  EXPECT_EQ(t.cloud.scalars[0].name, "thickness");
  EXPECT_EQ(t.cloud.scalars[0].values.size(), t.cloud.size());
  const auto figures = nlohmann::json::parse(slurp(js));
  const double mean = figures["surface"]["mean_um"].get<double>();
  EXPECT_GT(mean, 10);
  double sum = 0;
  for (float v : t.cloud.scalars[0].values) sum += v;
  EXPECT_NEAR(sum / static_cast<double>(t.cloud.size()), mean, 0.1 * mean);  // grid scan: areas nearly equal
  EXPECT_LE(figures["interior"]["cv"].get<double>(), 0.05);
  const std::string bytes = slurp(png);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  // A different model and speed change the film as the closed form says: half the speed, twice the film.
  r = run("simulate " + scan + " " + path + " --gun-speed 150 --json " + js + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NEAR(nlohmann::json::parse(slurp(js))["surface"]["mean_um"].get<double>(), 2 * mean, 0.01 * mean);
  r = run("simulate " + scan + " " + path + " --model double-beta --spray-axes 125,60 --beta1 2.5 --beta2 2 -q --json " + js);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(js))["model"], "double-beta");
  expectFailure("simulate " + scan + " " + path + " --beta 0.5", 2, "beta");
  expectFailure("simulate " + scan + " " + scan, 3, "not valid JSON");
  expectFailure("simulate " + scan + " " + path + " --png /no/such/dir/x.png", 4, "/no/such/dir");
}

TEST(Cli, PlanWithAutomaticIntervalTargetThicknessAndSimulation) {
  const fs::path d = scratch();
  const std::string scan = (d / "door.ply").string(), path = (d / "door.json").string();
  ASSERT_EQ(run("synth door --pitch 2 -o " + scan).code, 0);
  const CliRun r = run("plan " + scan +
                       " --path-interval auto --uniformity-tolerance 0.02 --target-thickness 30 "
                       "--deposition-rate 50 --simulate --png " +
                       (d / "m.png").string() + " -o " + path);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* row : {"spray parameter optimisation", "gun speed", "film thickness", "interior"})
    EXPECT_NE(r.out.find(row), std::string::npos) << row;
  const auto j = nlohmann::json::parse(slurp(path));
  EXPECT_EQ(j["parameters"]["path_interval_mm"], "auto");
  EXPECT_EQ(j["spacing"]["tolerance"], 0.02);
  const double a = j["parameters"]["path_interval_used_mm"].get<double>(),
               v = j["parameters"]["gun_speed_used_mm_s"].get<double>();
  EXPECT_NEAR(v, 50 * 1000.0 / 60 / (0.030 * a), 1e-6);
  EXPECT_NEAR(j["coating"]["interior"]["mean_um"].get<double>(), 30, 1.0);
  EXPECT_TRUE(fs::exists(d / "m.png"));
  const CliRun cfg = run("plan --print-config --path-interval auto --spray-model double-beta --edge-offset auto");
  EXPECT_NE(cfg.out.find("\"path_interval_mm\": \"auto\""), std::string::npos) << cfg.out;
  EXPECT_NE(cfg.out.find("\"spray_model\": \"double-beta\""), std::string::npos) << cfg.out;
  expectFailure("plan " + scan + " --path-interval wide", 2, "--path-interval");
  expectFailure("plan " + scan + " --uniformity-tolerance 2", 2, "tolerance");
}

TEST(Cli, ExportWritesEveryProgramFormat) {
  const fs::path d = scratch();
  const std::string scan = (d / "door.ply").string(), path = (d / "door.json").string();
  ASSERT_EQ(run("synth door --pitch 2 -o " + scan).code, 0);
  ASSERT_EQ(run("plan " + scan + " -q -o " + path).code, 0);
  const std::map<std::string, std::string> files{{"rapid", "door.mod"},       {"krl", "door.src"},
                                                 {"urscript", "door.script"}, {"fanuc-ls", "DOOR.ls"},
                                                 {"poses-yaml", "door.yaml"}, {"csv", "door.csv"}};
  for (const auto& [format, file] : files) {
    const fs::path out = d / format / file;
    fs::create_directories(out.parent_path());
    const CliRun r =
        run("export " + path + " --format " + format + " --work-frame 1000,0,400,0,0,90 --zone 2 -o " + out.string());
    ASSERT_EQ(r.code, 0) << format << ": " << r.err;
    EXPECT_NE(r.out.find("robot program"), std::string::npos) << r.out;
    EXPECT_GT(fs::file_size(out), 200u) << format;  // KRL and FANUC main programs call their modules
  }
  EXPECT_TRUE(fs::exists(d / "krl" / "door.dat"));
  EXPECT_TRUE(fs::exists(d / "krl" / "door_1.src"));
  EXPECT_TRUE(fs::exists(d / "fanuc-ls" / "DOOR_1.ls"));
  EXPECT_NE(slurp(d / "rapid" / "door.mod").find("MODULE door"), std::string::npos);
  // plan writes the program in the same run, with export's names (--format, --program; --export is
  // the old name of --format, still read).
  for (const char* flag : {"--format", "--export"}) {
    fs::remove(d / "plan.script");
    const CliRun p = run("plan " + scan + " -o " + path + " " + flag + " urscript --program " + (d / "plan.script").string());
    ASSERT_EQ(p.code, 0) << flag << ": " << p.err;
    EXPECT_NE(slurp(d / "plan.script").find("def plan():"), std::string::npos) << flag;
  }
  ASSERT_EQ(run("export " + path + " --format urscript --program " + (d / "export.script").string() + " -q").code, 0);
  EXPECT_TRUE(fs::exists(d / "export.script"));
  expectFailure("plan " + scan + " --export rapid --format krl --program x.mod", 2, "old name of --format");
  expectFailure("export " + path + " --format gcode -o x.nc", 2, "--format");
  expectFailure("export " + path + " --format krl --gun-out doGun -o " + (d / "x.src").string(), 2, "output number");
  expectFailure("export " + path + " --format rapid --work-frame 1,2,3 -o x.mod", 2, "--work-frame");
  // A cross-option error is found before anything is written.
  const fs::path unwritten = d / "never.json";
  expectFailure("plan " + scan + " -o " + unwritten.string() + " --format rapid", 2, "--program");
  EXPECT_FALSE(fs::exists(unwritten));
}

TEST(Cli, GlobalFlagsGoBeforeOrAfterTheCommand) {
  const fs::path d = scratch();
  const std::string scan = (d / "door.ply").string(), path = (d / "door.json").string();
  for (const std::string& args :
       {"-q --threads 1 synth door --pitch 4 -o " + scan, "synth door --pitch 4 -o " + scan + " -q --threads 1",
        "--threads 1 synth door --pitch 4 -q -o " + scan}) {
    const CliRun r = run(args);
    EXPECT_EQ(r.code, 0) << args << ": " << r.err;
    EXPECT_EQ(r.out, "") << args;  // quiet: no stage table
  }
  CliRun r = run("synth door --pitch 4 -o " + scan);
  EXPECT_NE(r.out.find("stage"), std::string::npos) << "without -q the stage table is printed";
  for (const std::string& args : {"-q plan " + scan + " -o " + path, "plan " + scan + " -o " + path + " --quiet",
                                  "--threads 2 plan -q " + scan + " -o " + path}) {
    r = run(args);
    EXPECT_EQ(r.code, 0) << args << ": " << r.err;
    EXPECT_EQ(r.out, "") << args;
  }
  r = run("plan --help");
  EXPECT_NE(r.out.find("-q/--quiet"), std::string::npos) << "each command's help names the global flags";
}

TEST(Cli, ExportChecksClearanceAgainstTheScanAndRefusesUnsafePaths) {
  const fs::path d = spraypath::testing::scratchDir("spraypath_cli", true);  // no program left from an earlier run
  const std::string scan = (d / "dome.ply").string(), path = (d / "dome.json").string();
  ASSERT_EQ(run("synth dome --pitch 2 -o " + scan).code, 0);
  ASSERT_EQ(run("plan " + scan + " -q -o " + path).code, 0);
  const std::string doc = slurp(path);
  ASSERT_NE(doc.find("\"safe\": true"), std::string::npos);
  // The program's own moves are checked against the scan the tool path names.
  CliRun r = run("export " + path + " --format rapid -o " + (d / "dome.mod").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("clearance"), std::string::npos) << r.out;
  // A home pose inside the dome: the joint moves to and from it are refused.
  r = run("export " + path + " --format rapid --home 0,0,60,180,0,0 -o " + (d / "home_inside.mod").string());
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_NE(r.err.find("unsafe program"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "home_inside.mod"));
  // Without the scan there is no check, so no program; --cloud gives it.
  const fs::path moved = d / "elsewhere.ply";
  fs::rename(scan, moved);
  expectFailure("export " + path + " --format rapid -o " + (d / "x.mod").string(), 3, "--cloud");
  r = run("export " + path + " --format rapid --cloud " + moved.string() + " -o " + (d / "y.mod").string());
  EXPECT_EQ(r.code, 0) << r.err;
  // A tool path that failed its check never gets a program, with or without the scan.
  auto bad = nlohmann::json::parse(doc);
  bad["safe"] = false;
  sp::writeFileAtomic(d / "bad.json", bad.dump());
  expectFailure(
      "export " + (d / "bad.json").string() + " --format krl --cloud " + moved.string() + " -o " + (d / "z.src").string(), 5,
      "clearance check");
  EXPECT_FALSE(fs::exists(d / "z.src"));
}

TEST(Cli, SynthLineWritesProfilesAndTruth) {
  const fs::path d = scratch();
  const CliRun r = run("synth-line --parts 3 --pitch 4 --names door,lshape --drop-frames 50-60 --seed 3 -o " +
                       (d / "line.csv").string() + " --truth " + (d / "truth.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto truth = nlohmann::json::parse(slurp(d / "truth.json"));
  ASSERT_EQ(truth["parts"].size(), 3u);
  EXPECT_EQ(truth["parts"][1]["name"], "lshape");
  const auto profiles = sp::readProfiles(d / "line.csv");
  EXPECT_EQ(profiles.garbled_lines, 0u);
  bool gap = true;
  for (const auto& s : profiles.samples) gap &= s.frame < 50 || s.frame >= 60;
  EXPECT_TRUE(gap) << "dropped frames were written";
  expectFailure("synth-line --names door,teapot -o " + (d / "x.csv").string(), 2, "teapot");
  expectFailure("synth-line --drop-frames 5 -o " + (d / "x.csv").string(), 2, "FROM-TO");
}

// The reference pages of docs/ hold the tables `spraypath docs` prints, made from the tool's own
// tables: a key or a code added without its row fails here.
TEST(Cli, DocsPagesHoldTheTablesTheToolPrints) {
  for (const std::string topic : {"options", "line", "diagnostics"}) {
    const CliRun r = run("docs " + topic);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_GT(std::count(r.out.begin(), r.out.end(), '\n'), 30) << topic;
    const std::string page = slurp(std::filesystem::path(SPRAYPATH_SOURCE_DIR) / "docs" / (topic + ".md"));
    EXPECT_NE(page.find(r.out), std::string::npos) << "docs/" << topic << ".md is not current: spraypath docs " << topic;
  }
  expectFailure("docs nothing", 2, "nothing");
}

// plan --cell: each robot's program beside the tool path, every count one program waits for one
// the other publishes, and the cell's figures in the tool path; --cell with --robot is a usage error.
TEST(Cli, PlanWithACellWritesEachRobotsProgramWithTheirInterlock) {
  const fs::path d = scratch() / "cell";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string door = std::string(SPRAYPATH_SAMPLES) + "/door_scan.ply";
  const std::string cell = (fs::path(SPRAYPATH_SOURCE_DIR) / "robots" / "cells" / "two_irb2400.json").string();
  const std::string json = (d / "door.json").string();
  CliRun r = run("plan " + door + " --cell " + cell + " -o " + json);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("robot program (rapid): " + (d / "left.mod").string()), std::string::npos) << r.out;
  const std::string left = slurp(d / "left.mod"), right = slurp(d / "right.mod");
  // Every wait names a count the other robot sets.
  auto waitsAreSet = [](const std::string& waiter, const std::string& in, const std::string& setter, const std::string& out) {
    std::size_t waits = 0;
    const std::string w = "WaitUntil GInput(" + in + ")>=";
    for (std::size_t at = waiter.find(w); at != std::string::npos; at = waiter.find(w, at + 1), ++waits) {
      const std::string n = waiter.substr(at + w.size(), waiter.find(';', at) - at - w.size());
      EXPECT_NE(setter.find("SetGO " + out + "," + n + ";"), std::string::npos) << n;
    }
    return waits;
  };
  const std::size_t waits =
      waitsAreSet(left, "giRightDone", right, "goRightDone") + waitsAreSet(right, "giLeftDone", left, "goLeftDone");
  auto j = nlohmann::json::parse(slurp(json));
  ASSERT_TRUE(j["cell"].is_object());
  const auto& c = j["cell"];
  EXPECT_EQ(c["verdict"], "ok");
  EXPECT_EQ(c["robots"].size(), 2u);
  std::size_t passes = 0, waiting = 0;
  double slower = 0;
  for (const auto& robot : c["robots"]) {
    passes += robot["passes"]["count"].get<std::size_t>();
    slower = std::max(slower, robot["program_s"].get<double>());
    EXPECT_NEAR(robot["finish_s"].get<double>(), robot["program_s"].get<double>() + robot["waits_s"].get<double>(), 1e-9);
    for (const auto& b : robot["blocks"]) waiting += b["after_other_blocks"].get<std::size_t>() > 0;
  }
  EXPECT_EQ(passes, j["passes"].size());
  EXPECT_EQ(waits, waiting) << "a wait in the programs for each block the cell says waits";
  EXPECT_GE(c["cycle_s"].get<double>(), slower - 1e-9);
  r = run("plan " + door + " --cell " + cell + " --robot " + (fs::path(SPRAYPATH_SOURCE_DIR) / "robots" / "ur10e.json").string() +
          " -o " + json);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--cell names its robots"), std::string::npos) << r.err;
}
