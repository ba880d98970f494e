// spraypath robot place: where to put the robot (see README, Robot models; docs/robots.md).
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "cli.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/robot_placement.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath::cli {

namespace {

struct PlaceArgs {
  std::string robot, output, config, units = "mm", side = "both";
  std::vector<std::string> parts;
  std::vector<double> envelope, across, heights;  // L,W,H; MIN,MAX; H,... (CLI11 splits them at commas)
  double envelope_y = 0, step = 100;
  bool quiet = false;
  int threads = 0;
};

// The tool path of one part: a tool path JSON as it is, a scan planned with the options given.
sp::ToolPath pathOf(const std::string& file, const sp::PlanOptions& o, const std::string& units) {
  if (fs::path(file).extension() == ".json") return sp::readToolPath(file).path;
  const auto in = sp::readFile(file, {sp::parseUnits(units)});
  return sp::plan(in.cloud, o).path;
}

sp::PlacementSearch searchOf(const PlaceArgs& a) {
  sp::PlacementSearch s;
  s.side = a.side == "left" ? -1 : a.side == "right" ? 1 : 0;
  if (!a.across.empty()) s.across_min_mm = a.across[0], s.across_max_mm = a.across[1];
  if (!a.heights.empty()) s.heights_mm = a.heights;
  s.across_step_mm = s.along_step_mm = a.step;
  return s;
}

// The robot file with its base replaced by `base` (position and quaternion), every other key as it was.
std::string placedRobotFile(const std::string& robot_file, const Eigen::Isometry3d& base) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(sp::readAll(robot_file));
  const Eigen::Quaterniond q(base.linear());
  auto r = [](double v) { return std::round(v * 1e6) / 1e6; };
  j["base"] = {{"position_mm", {r(base.translation().x()), r(base.translation().y()), r(base.translation().z())}},
               {"quaternion_wxyz", {r(q.w()), r(q.x()), r(q.y()), r(q.z())}}};
  return j.dump(2) + "\n";
}

void runPlace(const PlaceArgs& a) {
  sp::RobotModel robot = sp::readRobotModel(a.robot);
  sp::PlanOptions o;
  if (!a.config.empty()) o = sp::planOptionsFromJson(sp::readAll(a.config));
  o.threads = a.threads;
  std::vector<sp::ToolPath> paths;
  for (const std::string& f : a.parts) paths.push_back(pathOf(f, o, a.units));
  if (!a.envelope.empty())
    paths.push_back(sp::envelopePath(a.envelope[0], a.envelope[1], a.envelope[2], a.envelope_y, o.pose.standoff_mm));
  if (paths.empty()) usageError("robot place: give at least one part (a scan or a tool path JSON) or --envelope L,W,H");
  const sp::PlacementSearch s = searchOf(a);
  const sp::ScopedThreads threads(a.threads);
  const sp::RobotPlacement p = sp::placeRobot(paths, robot, s);
  if (!p.found)
    throw sp::Error(
        sp::ErrorKind::unsafe,
        fmt::format("robot place: no placement of {} runs every pass ({} tried, across {}-{} mm, heights {}); {}. A "
                    "larger arm, a smaller envelope or wider --across / --heights",
                    robot.name, p.candidates, s.across_min_mm, s.across_max_mm, fmt::join(s.heights_mm, ", "), p.why_not));
  const Eigen::Vector3d t = p.base.translation();
  const double yaw = std::atan2(p.base.linear()(1, 0), p.base.linear()(0, 0)) * 180 / std::numbers::pi;
  if (!a.quiet)
    fmt::print(
        "{}: base at ({:.0f}, {:.0f}, {:.0f}) mm, yaw {:.0f}° (facing the belt); joints 1-3 and 5 at least {:.1f}° from their "
        "limits, wrist at least {:.1f}° from straight; {} of {} placements tried reach every pass{}\n",
        robot.name, t.x(), t.y(), t.z(), yaw, p.joint_margin_deg, p.wrist_deg, p.reaching, p.candidates,
        a.output.empty() ? "" : "; written to " + a.output);
  if (!a.output.empty()) sp::writeFileAtomic(a.output, placedRobotFile(a.robot, p.base));
}

}  // namespace

Command addRobotCommand(CLI::App& app) {
  const auto holder = std::make_shared<PlaceArgs>();
  PlaceArgs& pa = *holder;
  auto* c_robot = app.add_subcommand("robot", "robot cell tools: `robot place` finds where to put the robot");
  c_robot->require_subcommand(1);
  auto* c_place = c_robot->add_subcommand(
      "place", "search the base pose beside the belt from which the arm runs every pass of the parts, with the most margin");
  c_place->add_option("robot", pa.robot, "robot file (spraypath.robot/1, robots/*.json)")->required()->check(CLI::ExistingFile);
  c_place->add_option("parts", pa.parts, "parts: scans (planned with --config) or tool path JSON files")
      ->check(CLI::ExistingFile);
  c_place
      ->add_option("--envelope", pa.envelope,
                   "a part envelope L,W,H mm (along × across the belt, top height) as a part too: its top raster")
      ->delimiter(',')
      ->expected(3);
  c_place->add_option("--envelope-y", pa.envelope_y, "where the envelope starts along the belt, mm (default 0)");
  c_place->add_option("--config", pa.config, "plan options JSON for the scans (as `plan --config`)")->check(CLI::ExistingFile);
  c_place->add_option("--input-units", pa.units, "units of the scans: mm or m (default mm)")->check(CLI::IsMember({"mm", "m"}));
  c_place->add_option("--side", pa.side, "which side of the belt: left (x < 0), right (x > 0) or both (default)")
      ->check(CLI::IsMember({"left", "right", "both"}));
  c_place
      ->add_option("--across", pa.across,
                   "nearest and farthest base distance from the belt's centre line, MIN,MAX mm (default 400,2000)")
      ->delimiter(',')
      ->expected(2);
  c_place->add_option("--heights", pa.heights, "base heights to try, comma-separated mm (default 0,250,500)")->delimiter(',');
  c_place->add_option("--step", pa.step, "grid step across and along the belt, mm (default 100)")->check(CLI::PositiveNumber);
  c_place->add_option("-o,--output", pa.output, "write the robot file with the placement found as its base");
  return {c_robot, [holder, c_place](const Globals& g) {
            holder->quiet = g.quiet, holder->threads = g.threads;
            if (c_place->parsed()) runPlace(*holder);
          }};
}

}  // namespace spraypath::cli
