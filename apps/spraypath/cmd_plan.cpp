// spraypath plan: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/robot_model.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath::cli {

namespace {

struct PlanArgs {
  std::string input, output, csv, config, units = "mm";
  std::string thickness_out, png;
  bool quiet = false, print_config = false;
  std::deque<SchemaFlag> schema;  // stable addresses: CLI11 writes into them
  ExportArgs program;
  std::string program_out, report, robot;
  CLI::App* cmd = nullptr;
  [[nodiscard]] bool given(const char* flag) const { return cmd->count(flag) > 0; }
};

sp::PlanOptions planOptions(const PlanArgs& a, std::string& units) {
  sp::PlanOptions o;
  if (!a.config.empty()) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(sp::readAll(a.config));
    } catch (const nlohmann::json::exception& e) {
      throw sp::Error(sp::ErrorKind::usage, fmt::format("{}: not valid JSON ({})", a.config, e.what()));
    }
    if (j.is_object() && j.contains("input_units")) {
      if (!j["input_units"].is_string()) usageError(fmt::format("{}: 'input_units' must be \"mm\" or \"m\"", a.config));
      units = j["input_units"].get<std::string>();
      (void)sp::parseUnits(units);
      j.erase("input_units");
    }
    try {
      o = sp::planOptionsFromJson(j.dump(), o);
    } catch (const sp::Error& e) {
      throw sp::Error(sp::ErrorKind::usage, fmt::format("{}: {}", a.config, e.what()));
    }
  }
  if (a.given("--input-units")) units = a.units;
  applySchemaFlags(a.schema, o);  // the flags override the configuration
  if (!a.thickness_out.empty() || !a.png.empty()) o.simulate = true;
  if (!a.robot.empty()) o.robot = sp::readRobotModel(a.robot);
  o.brushes = brushesOf(a.program);  // the film at each brush's flow; the program switches them
  o.validate();
  return o;
}

void runPlan(const PlanArgs& a) {
  std::string units = "mm";
  const sp::PlanOptions o = planOptions(a, units);
  if (!a.report.empty()) requireReport();
  if (a.print_config) {
    auto j = nlohmann::json::parse(sp::planOptionsToJson(o));
    j["input_units"] = units;
    fmt::print("{}\n", j.dump(2));
    return;
  }
  if (a.input.empty()) usageError("plan needs an INPUT cloud (or --print-config)");
  std::string output = a.output;
  if (output.empty()) output = (fs::path(a.input).parent_path() / fs::path(a.input).stem()).string() + ".toolpath.json";
  if (a.cmd->count("--export") && a.cmd->count("--format")) usageError("--export is the old name of --format: give one of them");
  const bool program = !a.program.format.empty() || !a.program_out.empty();
  if (program && (a.program.format.empty() || a.program_out.empty()))
    usageError("--format FORMAT and --program FILE go together (the robot program)");
  // On a line: the part's trigger and, with the conveyor, its start window.
  const auto conveyor = conveyorOf(a.program);
  const auto trigger = triggerOf(a.program);
  if (conveyor && !trigger) usageError("--conveyor needs the part's trigger: --encoder-at-first-frame MM");
  sp::PlanOptions po = o;
  std::optional<sp::ExportOptions> eo;
  if (program) {  // the plan checks (and times) the program's moves; with a robot: the configurations checked
    eo = exportOptions(a.program, a.program_out, o.robot, trigger);
    po.motion = eo->motion(), po.cycle.zone_mm = eo->zone_mm;
  }
  auto t0 = Clock::now();
  const auto in = sp::readFile(a.input, {sp::parseUnits(units)});
  std::vector<sp::StageReport> first{
      {StageId::read, msSince(t0), in.declared_points, in.cloud.size(), std::string(sp::toString(in.format))}};
  const sp::PointCloud surface = surfaceOf(in, po.mesh, &first);
  sp::PlanResult r = sp::plan(surface, po);
  r.path.stages.insert(r.path.stages.begin(), first.begin(), first.end());
  t0 = Clock::now();
  std::optional<sp::PartOnLine> line;
  if (trigger) {
    line = sp::PartOnLine{*trigger, conveyor, std::nullopt, ""};
    if (conveyor) {  // the robot's cycle time, else the program's moves at their speeds
      line->program_time_from = r.cycle ? "robot cycle time" : "path at its speeds";
      line->window = sp::startWindow(
          *conveyor, *trigger, r.cycle ? r.cycle->total_s : sp::motionTime(sp::motionList(r.path, r.gun_speed_mm_s, po.motion)));
    }
  }
  const std::string doc = sp::toolPathToJson(r, o, {a.input, in.cloud.size(), units}, line);
  sp::writeFileAtomic(output, doc);
  if (!a.csv.empty()) sp::writeFileAtomic(a.csv, sp::toolPathToCsv(r.path));
  r.path.stages.push_back({StageId::write, msSince(t0), r.path.waypointCount(), r.path.waypointCount(), output});
  if (r.coating && (!a.thickness_out.empty() || !a.png.empty())) {
    writeCoatingOutputs(r.planned_cloud, *r.coating, r.path, a.thickness_out, a.png, r.path.stages);
  }
  const bool reachable = !r.robot || (r.robot->feasible && r.robot_moves_problem.empty());
  const bool safe = (!r.path.safe || *r.path.safe) && reachable;
  const bool in_window = !line || !line->window || line->window->fits;
  if (eo && safe && in_window) {
    if (eo->robot) eo->joints = r.program_joints;  // the joint values the plan checked, moves and all
    writeProgram(r.path, r.gun_speed_mm_s, *eo, a.program_out, r.path.stages, a.quiet);
  }
  if (!a.report.empty()) {
    // The cloud the path was planned on: the input after the plan's preprocessing.
    const sp::PointCloud& planned = r.planned_cloud.empty() ? in.cloud : r.planned_cloud;
    writeReport(planned, r.coating ? r.coating->thickness_um : std::vector<float>{}, r.path, doc, a.input, 0, a.report,
                r.path.stages);
  }
  if (!reachable && r.robot->feasible)
    throw sp::Error(sp::ErrorKind::unsafe,
                    fmt::format("{} reaches every waypoint but cannot run the program's moves: {}; {} written for "
                                "diagnosis, no robot program (try another --home, --clearance or robot base)",
                                o.robot->name, r.robot_moves_problem, output));
  if (!reachable) {
    printDiagnostics(r.diagnostics);
    std::string passes;
    for (const auto& pj : r.robot->passes)
      if (!pj.feasible) passes += fmt::format("{}{}", passes.empty() ? "" : ", ", pj.pass + 1);
    throw sp::Error(sp::ErrorKind::unsafe,
                    fmt::format("{} cannot run the path: {} of {} waypoints, on passes {}, are out of its reach, joint "
                                "limits or one configuration (the JSON's robot block lists them); {} written for "
                                "diagnosis, no robot program",
                                o.robot->name, r.robot->infeasible_waypoints, r.robot->waypoints, passes, output));
  }
  if (!safe) {
    printDiagnostics(r.diagnostics);
    const auto& c = r.clearance;
    throw sp::Error(
        sp::ErrorKind::unsafe,
        fmt::format("unsafe path: {} of {} motions come closer than {:.1f} mm to the part (closest {:.1f} mm, {} move "
                    "of pass {}); {} written with \"safe\": false for diagnosis, no robot program",
                    c.violations(), c.motions, c.required_mm, c.closest.clearance_mm, sp::toString(c.closest.role),
                    c.closest.pass + 1, output));
  }
  if (!in_window) {
    const sp::StartWindow& w = *line->window;
    throw sp::Error(
        sp::ErrorKind::unsafe,
        fmt::format("the program takes {:.1f} s ({}): picked up at belt position {:.0f} mm, the part would be at {:.0f} "
                    "mm when it ends, {:.0f} mm past the window's end at {:.0f} mm [part_too_long_for_window]; {} "
                    "written for diagnosis, no robot program (a longer window, a faster gun or a slower belt)",
                    w.program_s, line->program_time_from, w.pickup_belt_mm, w.finish_belt_mm, -w.slack_mm, w.end_belt_mm,
                    output));
  }
  if (!a.quiet) {
    printStages(r.path.stages);
    if (r.coating) printCoating(*r.coating, o.spray);
    std::size_t edge = 0;
    for (const auto& p : r.path.passes) edge += p.kind == sp::PassKind::edge;
    fmt::print(
        "{} passes ({} surface, {} edge), {} waypoints, {} slice points; interval {:.3f} mm, gun {:.1f} mm/s; "
        "tool path: {}{}\n",
        r.path.passes.size(), r.path.passes.size() - edge, edge, r.path.waypointCount(), r.slice_points, r.interval_used_mm,
        r.gun_speed_mm_s, output, a.csv.empty() ? "" : ", csv: " + a.csv);
  }
  printDiagnostics(r.diagnostics);
}

}  // namespace

Command addPlanCommand(CLI::App& app) {
  const auto holder = std::make_shared<PlanArgs>();
  PlanArgs& pl = *holder;
  auto* c_plan = app.add_subcommand("plan", "plan surface raster passes for a scan and write the tool path JSON");
  pl.cmd = c_plan;
  c_plan->add_option("input", pl.input, "input cloud (PLY, PCD, XYZ, ...)");
  c_plan->add_option("-o,--output", pl.output, "tool path JSON (default: INPUT stem + .toolpath.json)");
  c_plan->add_option("--csv", pl.csv, "also write one CSV row per waypoint");
  c_plan->add_option("--config", pl.config, "JSON file of options (see --print-config); flags override it");
  c_plan->add_flag("--print-config", pl.print_config, "print the effective options as JSON and exit");
  c_plan->add_option("--input-units", pl.units, "units of the input: mm or m")->check(CLI::IsMember({"mm", "m"}));
  addSchemaFlags(c_plan, pl.schema, [](const sp::PlanOptionSpec&) { return true; });  // every option with a flag
  c_plan->add_option("--thickness", pl.thickness_out, "with --simulate: write the cloud with a thickness property (PLY, PCD)");
  c_plan->add_option("--png", pl.png, "with --simulate: write a top-view heat map of the film (PNG)");
  c_plan->add_option("--robot", pl.robot,
                     "robot model (spraypath.robot/1, robots/*.json): check every pass for reach, joint limits, one "
                     "configuration and the wrist; a path it cannot run exits 5 and writes no program");
  // The robot program: --format and --program, as in `spraypath export` (--export: the old name of --format).
  addExportOptions(c_plan, pl.program, "--format");
  c_plan->add_option("--export", pl.program.format, "the old name of --format")
      ->check(CLI::IsMember({"rapid", "krl", "urscript", "fanuc-ls", "poses-yaml", "csv"}))
      ->group("");
  c_plan->add_option("--program", pl.program_out, "with --format: the robot program file");
  c_plan->add_option("--report", pl.report, "write the self-contained HTML report (3-D view, stages, figures)");
  return {c_plan, [holder](bool quiet) {
            holder->quiet = quiet;
            runPlan(*holder);
          }};
}

}  // namespace spraypath::cli
