// spraypath plan: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cstdio>

#include "spraypath/delivery.hpp"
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
  int threads = 0;                // --threads
  std::deque<SchemaFlag> schema;  // stable addresses: CLI11 writes into them
  ExportArgs program;
  std::string program_out, report, robot, cell;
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
  if (!a.cell.empty()) {
    if (!a.robot.empty()) usageError("--cell names its robots: leave out --robot");
    o.cell = sp::readCell(a.cell);
  }
  o.brushes = brushesOf(a.program);  // the film at each brush's flow; the program switches them
  o.threads = a.threads;
  o.validate();
  return o;
}

// The error a plan that may not be run ends the command with: its verdict's reason, what was
// written and what to try.
[[noreturn]] void refuse(const sp::PlanResult& r, const std::string& output) {
  const char* tail = "";
  switch (r.verdict) {
    case sp::Verdict::unsafe:
      tail = " with \"safe\": false";
      break;
    case sp::Verdict::moves_unreachable:
    case sp::Verdict::unreachable:
    case sp::Verdict::too_long_for_window:
    case sp::Verdict::ok:
      break;
  }
  const char* hint = r.verdict == sp::Verdict::moves_unreachable     ? " (try another --home, --clearance or robot base)"
                     : r.verdict == sp::Verdict::too_long_for_window ? " (a longer window, a faster gun or a slower belt)"
                                                                     : "";
  throw sp::Error(sp::ErrorKind::unsafe,
                  fmt::format("{}; {} written{} for diagnosis, no robot program{}", r.verdict_message, output, tail, hint));
}

// What the plan command was asked to write beside the tool path.
struct PlanOutputs {
  std::string output;                            // the tool path
  std::optional<sp::ExportOptions> program;      // --format/--program
  std::vector<sp::ExportOptions> cell_programs;  // --cell: each robot's, written beside the tool path
  sp::DeliveryOptions delivery;
};

// With --cell: each robot's program options (its format and name from the cell file, the moves
// from the export flags, the same for both), and the plan's moves from them.
std::vector<sp::ExportOptions> cellPrograms(const PlanArgs& a, sp::PlanOptions& po,
                                            const std::optional<sp::PartTrigger>& trigger) {
  if (!a.program.format.empty() || !a.program_out.empty())
    usageError(
        "with --cell each robot's program is written beside the tool path as the cell file names it: leave out "
        "--format and --program");
  if (a.program.tracking == "conveyor") usageError("--cell with --tracking conveyor is not supported yet");
  std::vector<sp::ExportOptions> out;
  for (const sp::CellRobot& robot : po.cell->robots) {
    ExportArgs e = a.program;
    e.format = std::string(sp::toString(robot.format));
    sp::ExportOptions& o = out.emplace_back(exportOptions(e, robot.name, robot.robot, trigger));
    o.interlock = sp::ExportOptions::Interlock{{}, {}, robot.progress_output, robot.progress_input};
    o.validate();
  }
  po.motion = out.front().motion(), po.cycle.zone_mm = out.front().zone_mm;
  return out;
}

PlanOutputs planOutputs(const PlanArgs& a, sp::PlanOptions& po) {
  PlanOutputs out;
  out.output =
      a.output.empty() ? (fs::path(a.input).parent_path() / fs::path(a.input).stem()).string() + ".toolpath.json" : a.output;
  if (a.cmd->count("--export") && a.cmd->count("--format")) usageError("--export is the old name of --format: give one of them");
  const bool program = !a.program.format.empty() || !a.program_out.empty();
  if (program && (a.program.format.empty() || a.program_out.empty()))
    usageError("--format FORMAT and --program FILE go together (the robot program)");
  // On a line: the part's trigger and, with the conveyor, its start window.
  out.delivery.conveyor = conveyorOf(a.program);
  out.delivery.trigger = triggerOf(a.program);
  if (out.delivery.conveyor && !out.delivery.trigger)
    usageError("--conveyor needs the part's trigger: --encoder-at-first-frame MM");
  if (po.cell) out.cell_programs = cellPrograms(a, po, out.delivery.trigger);
  if (program) {  // the plan checks (and times) the program's moves; with a robot: the configurations checked
    out.program = exportOptions(a.program, a.program_out, po.robot, out.delivery.trigger);
    po.motion = out.program->motion(), po.cycle.zone_mm = out.program->zone_mm;
  }
  if (a.program.tracking == "conveyor" && po.robot) {  // the robot follows the part: checked on the moving belt
    if (!out.delivery.conveyor) usageError("--tracking conveyor needs the line's conveyor: --conveyor FILE");
    if (!out.delivery.trigger) usageError("--tracking conveyor needs the part's trigger: --encoder-at-first-frame MM");
    po.tracking = sp::ConveyorTracking{*out.delivery.conveyor, *out.delivery.trigger};
  }
  out.delivery.motion = po.motion;
  return out;
}

// Each robot's program of a cell plan, beside the tool path: the joint values its side was checked
// at, and the interlock's counts and waits.
void writeCellPrograms(sp::PlanResult& r, const PlanOutputs& out, bool quiet) {
  const fs::path dir = fs::path(out.output).parent_path();
  for (std::size_t i = 0; i < 2; ++i) {
    const sp::Stopwatch exporting;
    const sp::PlanResult::CellRobotPlan& side = r.cell->robots[i];
    sp::ExportOptions o = out.cell_programs[i];
    o.joints = side.program_joints;
    o.home = sp::Frame6::fromIsometry(side.home);  // the home its plan checked
    if (r.cell->zones && !r.cell->zones->apart) {  // the blocks it counts and the waits, on the cell file's signals
      for (const sp::CellBlock& b : r.cell->zones->robots[i].blocks) {
        o.interlock->block_ends.push_back(b.last_motion);
        if (b.after_other_blocks > 0) o.interlock->waits.emplace_back(b.first_motion, b.after_other_blocks);
      }
    } else {
      o.interlock.reset();
    }
    const sp::ExportResult x = sp::exportProgram(side.path, r.gun_speed_mm_s, o);
    writeProgram(x, o, (dir / x.files.front().name).string(), side.path.waypointCount(), exporting, r.path.stages, quiet);
  }
}

void printStagesAndFilm(const sp::PlanResult& r, const sp::PlanOptions& o, double wall_ms) {
  fmt::print("{}", sp::stageTable(r.path.stages, wall_ms));
  if (r.coating) printCoating(*r.coating, o.spray);
  std::fflush(stdout);  // the warnings (stderr) come after it
}

void printClosingLine(const sp::PlanResult& r, const PlanArgs& a, const std::string& output) {
  std::size_t edge = 0, wall = 0;
  for (const auto& p : r.path.passes) edge += p.kind == sp::PassKind::edge, wall += p.kind != sp::PassKind::edge && p.region > 0;
  fmt::print(
      "{} passes ({} surface, {}{} edge), {} waypoints, {} slice points; interval {:.3f} mm, gun {:.1f} mm/s; "
      "tool path: {}{}{}\n",
      r.path.passes.size(), r.path.passes.size() - edge - wall, wall > 0 ? fmt::format("{} wall, ", wall) : "", edge,
      r.path.waypointCount(), r.slice_points, r.interval_used_mm, r.gun_speed_mm_s, output,
      a.csv.empty() ? "" : ", csv: " + a.csv,
      r.unpainted_area_mm2 > 0
          ? fmt::format("; {:.0f} mm² of wall left unpainted (out of the robot's reach)", r.unpainted_area_mm2)
          : "");
}

void runPlan(const PlanArgs& a) {
  std::string units = "mm";
  sp::PlanOptions o = planOptions(a, units);
  if (!a.report.empty()) requireReport();
  if (a.print_config) {
    auto j = nlohmann::json::parse(sp::planOptionsToJson(o));
    j["input_units"] = units;
    fmt::print("{}\n", j.dump(2));
    return;
  }
  if (a.input.empty()) usageError("plan needs an INPUT cloud (or --print-config)");
  sp::PlanOptions po = o;  // as planned: with the program's moves
  PlanOutputs out = planOutputs(a, po);
  const sp::Stopwatch wall;
  std::vector<sp::StageReport> first;
  sp::StageTimer reading(first, sp::StageId::read);
  const auto in = sp::readFile(a.input, {sp::parseUnits(units)});
  reading.done(in.declared_points, in.cloud.size(), std::string(sp::toString(in.format)));
  const sp::PointCloud surface = sp::surfaceToPlan(in, po.mesh, &first);
  sp::PlanResult r = sp::plan(surface, po);
  r.path.stages.insert(r.path.stages.begin(), first.begin(), first.end());
  sp::StageTimer writing(r.path.stages, sp::StageId::write);
  out.delivery.source = {a.input, in.cloud.size(), units};
  const sp::Delivery d = sp::deliver(r, o, out.delivery);  // the verdict of the start window too
  sp::writeFileAtomic(out.output, d.toolpath_json);
  if (!a.csv.empty()) sp::writeFileAtomic(a.csv, sp::toolPathToCsv(r.path));
  writing.done(r.path.waypointCount(), r.path.waypointCount(), out.output);
  if (r.coating && (!a.thickness_out.empty() || !a.png.empty()))
    writeCoatingOutputs(r.planned_cloud, *r.coating, r.path, a.thickness_out, a.png, r.path.stages);
  if (out.program) {  // only where the verdict lets the path run
    const sp::Stopwatch exporting;
    if (const std::optional<sp::ExportResult> x = sp::deliverProgram(r, *out.program))
      writeProgram(*x, *out.program, a.program_out, r.path.waypointCount(), exporting, r.path.stages, a.quiet);
  }
  if (r.cell && r.usable()) writeCellPrograms(r, out, a.quiet);
  if (!a.report.empty()) {
    // The cloud the path was planned on: the input after the plan's preprocessing.
    const sp::PointCloud& planned = r.planned_cloud.empty() ? in.cloud : r.planned_cloud;
    writeReport(planned, r.coating ? r.coating->thickness_um : std::vector<float>{}, r.path, d.toolpath_json, a.input, 0,
                a.report, r.path.stages);
  }
  if (!r.usable()) {
    printDiagnostics(r.diagnostics);
    refuse(r, out.output);
  }
  if (!a.quiet) printStagesAndFilm(r, o, wall.ms());
  printDiagnostics(r.diagnostics);  // before the closing line
  if (!a.quiet) printClosingLine(r, a, out.output);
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
  c_plan->add_option("--cell", pl.cell,
                     "a two-robot cell file (spraypath.cell/1, docs/robots.md): the part shared between its robots, each "
                     "robot's program (its format, its runs in the shared zone behind an interlock) written beside the tool "
                     "path as NAME.EXT");
  c_plan->add_option("--report", pl.report, "write the self-contained HTML report (3-D view, stages, figures)");
  return {c_plan, [holder](const Globals& g) {
            holder->quiet = g.quiet, holder->threads = g.threads;
            runPlan(*holder);
          }};
}

}  // namespace spraypath::cli
