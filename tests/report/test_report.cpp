// The HTML report: one self-contained file (three.js inside, nothing fetched), under 15 MB for a
// 1.2 M-point scan, and, in headless Chromium, no console errors and a view that shows the part.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "support/test_files.hpp"
#include "spraypath/heatmap.hpp"
#include "spraypath/io.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/report.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/toolpath_io.hpp"

namespace sp = spraypath;
namespace fs = std::filesystem;

namespace {
using spraypath::testing::slurp;
fs::path scratch() { return spraypath::testing::scratchDir("spraypath_report"); }
// The JSON payload of a report.
nlohmann::json payload(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"data\">";
  const auto a = html.find(open) + open.size();
  return nlohmann::json::parse(html.substr(a, html.find("</script>", a) - a));
}
}  // namespace

TEST(Report, SelfContainedWithThreeJsInside) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  const sp::PointCloud cloud = sp::synthesize(sp::makePart("holes"), so).cloud;
  sp::PlanOptions o;
  o.simulate = true;
  const sp::PlanResult r = sp::plan(cloud, o);
  const auto tp = nlohmann::json::parse(sp::toolPathToJson(r, o, {"holes.ply", cloud.size(), "mm"}));
  const std::string html =
      sp::reportHtml(r.planned_cloud, r.coating->thickness_um, r.path,
                     {tp["parameters"].dump(), tp["coating"].dump(), "holes.ply", tp["diagnostics"].dump(), "", "", ""});
  // Nothing is fetched at view time: no external scripts, styles, images or URLs.
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_FALSE(std::regex_search(html, std::regex(R"((src|href)\s*=\s*["']?(https?:)?//)")));
  EXPECT_NE(html.find(std::string(sp::bundledThreeJs().substr(0, 200))), std::string::npos);
  EXPECT_GT(sp::bundledThreeJs().size(), 500000u);
  const auto data = payload(html);
  EXPECT_EQ(data["passes"].size(), r.path.passes.size());
  EXPECT_EQ(data["point_count"].get<std::size_t>(), r.planned_cloud.size());  // under the budget: every point
  EXPECT_FALSE(data["film"].is_null());
  EXPECT_EQ(data["coating"]["interior"]["cv"].get<double>(), r.coating->interior_figures.cv);
  EXPECT_FALSE(data["travel"].empty());
  EXPECT_EQ(data["stages"].size(), r.path.stages.size());
  ASSERT_EQ(data["diagnostics"].size(), r.diagnostics.size());
  for (std::size_t i = 0; i < r.diagnostics.size(); ++i)
    EXPECT_EQ(data["diagnostics"][i]["code"], sp::toString(r.diagnostics[i].code));
}

// `plan --report` with preprocessing and no simulation shows the cloud the plan ran on: the belt
// removed (the synthetic scan's own count of part points), not the raw scan.
TEST(Report, PlanReportShowsThePreprocessedCloud) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.background = true;
  const sp::SynthScan scan = sp::synthesize(sp::makePart("holes"), so);
  ASSERT_GT(scan.belt_points, scan.part_points / 10);
  const fs::path d = scratch();
  sp::writeCloud(d / "scan.ply", scan.cloud);
  const std::string cmd = std::string(SPRAYPATH_CLI) + " plan " + (d / "scan.ply").string() + " --background auto -q -o " +
                          (d / "scan.json").string() + " --report " + (d / "r.html").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto shown = payload(slurp(d / "r.html"))["point_count"].get<double>();
  EXPECT_NEAR(shown, static_cast<double>(scan.part_points), 0.01 * static_cast<double>(scan.part_points));
}

TEST(Report, UnderFifteenMegabytesForA1200kPointScan) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 0.5;
  so.noise_mm = 0.1;
  const sp::PointCloud cloud = sp::synthesize(sp::makePart("door"), so).cloud;
  ASSERT_GT(cloud.size(), 1'100'000u);
  const sp::PlanResult r = sp::plan(cloud);
  std::vector<float> t(cloud.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = 20 + cloud.points[i].x() / 100;
  const std::string html = sp::reportHtml(cloud, t, r.path, {});
  EXPECT_LT(html.size(), 15'000'000u);
  const auto data = payload(html);
  EXPECT_LE(data["point_count"].get<std::size_t>(), sp::ReportOptions{}.max_points);
  EXPECT_GT(data["point_count"].get<std::size_t>(), sp::ReportOptions{}.max_points / 3);
  RecordProperty("report_bytes", std::to_string(html.size()));
}

TEST(Report, Errors) {
  EXPECT_THROW((void)sp::reportHtml(sp::PointCloud{}, {}, sp::ToolPath{}, {}), sp::Error);
  sp::PointCloud c;
  c.points = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW((void)sp::reportHtml(c, {1.f}, sp::ToolPath{}, {}), sp::Error);
  sp::ReportOptions o;
  o.max_points = 5;
  EXPECT_THROW((void)sp::reportHtml(c, {}, sp::ToolPath{}, {}, o), sp::Error);
}

// The demo report in a real browser: Debian's Chromium, headless, software WebGL.
TEST(ReportBrowser, OpensWithoutConsoleErrorsAndShowsThePart) {
  if (std::getenv("SPRAYPATH_NO_BROWSER")) GTEST_SKIP() << "SPRAYPATH_NO_BROWSER is set";
  const char* env = std::getenv("SPRAYPATH_CHROMIUM");
  const std::string chromium = env ? env : "/usr/bin/chromium";
  ASSERT_TRUE(fs::exists(chromium)) << chromium << " is missing: scripts/setup.sh --browser installs Debian's chromium";
  const fs::path d = scratch();
  const std::string html = (d / "demo.html").string();
  const std::string plan = std::string(SPRAYPATH_CLI) + " plan " + SPRAYPATH_SAMPLES +
                           "/door_scan.ply --background auto --sor --path-interval auto --simulate -q -o " +
                           (d / "door.json").string() + " --report " + html;
  ASSERT_EQ(std::system(plan.c_str()), 0) << plan;
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --enable-unsafe-swiftshader --use-angle=swiftshader"
      " --disable-quic --no-first-run --disable-background-networking --disable-component-update"
      " --disable-sync --enable-logging=stderr --v=0 --window-size=1400,900 --virtual-time-budget=20000"
      " --user-data-dir=" +
      (d / "profile").string() + " ";
  const std::string dom = (d / "dom.html").string(), log = (d / "console.txt").string(), png = (d / "shot.png").string();
  std::system((chromium + flags + "--dump-dom file://" + html + " >" + dom + " 2>" + log).c_str());
  const std::string page = slurp(dom), console = slurp(log);
  EXPECT_NE(page.find("data-ready=\"1\""), std::string::npos) << "the page never finished drawing:\n" << console;
  EXPECT_NE(page.find("id=\"errors\" hidden"), std::string::npos) << page.substr(0, 2000);
  // Chromium logs console messages as CONSOLE lines; errors carry "ERROR:CONSOLE" or ":ERROR:" with CONSOLE.
  std::stringstream lines(console);
  for (std::string l; std::getline(lines, l);)
    if (l.find("CONSOLE") != std::string::npos) {
      EXPECT_EQ(l.find("ERROR"), std::string::npos) << l;
    }
  std::system((chromium + flags + "--screenshot=" + png + " file://" + html + " >/dev/null 2>&1").c_str());
  ASSERT_TRUE(fs::exists(png));
  const std::string bytes = slurp(png);
  const sp::RgbImage img = sp::decodePng(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), png);
  // The 3-D view is the page left of the 380 px side panel; its background is #1d2024.
  const int view_w = img.width - 380;
  ASSERT_GT(view_w, 100);
  std::size_t drawn = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < view_w; ++x) drawn += img.at(x, y) != 0x1d2024u;
  const double share = static_cast<double>(drawn) / (static_cast<double>(view_w) * img.height);
  EXPECT_GE(share, 0.10) << "only " << 100 * share << " % of the view is drawn";
  RecordProperty("drawn_share", std::to_string(share));
}

// A part painted in spray regions: its wall passes are drawn apart from the top's, and the film
// table has each region's own figures (the tool path's parts block).
TEST(Report, ShowsSprayRegionsApart) {
  sp::ScannerOptions so;
  so.x_pitch_mm = so.frame_pitch_mm = 2;
  so.rig = sp::namedRig("top+sides", 600);
  so.yaw_deg = 17;  // turned on the belt: the side sensors see all four walls
  const sp::PointCloud cloud = sp::synthesize(sp::makePart("box"), so).cloud;
  sp::PlanOptions o;
  o.simulate = true;
  const sp::PlanResult r = sp::plan(cloud, o);
  ASSERT_EQ(r.parts.size(), 5u) << "the top and four walls";
  const auto tp = nlohmann::json::parse(sp::toolPathToJson(r, o, {"box.ply", cloud.size(), "mm"}));
  const auto data = payload(sp::reportHtml(r.planned_cloud, r.coating->thickness_um, r.path,
                                           {.parameters_json = tp["parameters"].dump(),
                                            .coating_json = tp["coating"].dump(),
                                            .source = "box.ply",
                                            .diagnostics_json = tp["diagnostics"].dump(),
                                            .robot_json = "",
                                            .brushes_json = "",
                                            .parts_json = tp["parts"].dump()}));
  std::size_t wall_passes = 0, planned_wall_passes = 0;
  for (const auto& p : data["passes"]) wall_passes += p["kind"] == "wall" ? 1 : 0;
  for (const sp::Pass& p : r.path.passes) planned_wall_passes += p.region > 0 ? 1 : 0;
  EXPECT_GT(wall_passes, 0u);
  EXPECT_EQ(wall_passes, planned_wall_passes);
  ASSERT_EQ(data["parts"].size(), 5u);
  double area = 0;
  for (const auto& p : data["parts"]) {
    ASSERT_TRUE(p.contains("film")) << "each region's film";
    EXPECT_GT(p["film"]["mean_um"].get<double>(), 0.5 * r.coating->surface.mean_um);
    area += p["film"]["area_mm2"].get<double>();
  }
  EXPECT_NEAR(area, r.coating->surface.area_mm2 + r.coating->walls.area_mm2, 0.02 * r.coating->surface.area_mm2)
      << "the regions share the surface out";
}
