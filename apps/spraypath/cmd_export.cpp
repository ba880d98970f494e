// spraypath export: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include <memory>

#include "spraypath/delivery.hpp"
#include "spraypath/error.hpp"
#include "spraypath/toolpath_io.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/robot_model.hpp"

namespace spraypath::cli {

namespace {

struct ExportCommandArgs {
  std::string toolpath, output, cloud, units, robot;
  bool quiet = false;
  ExportArgs e;
  CLI::App* cmd = nullptr;
};

// The clearance of the program's own motions (its approach, home and travel may differ from the
// plan's), against what the plan's clearance stage kept clear of in the scan it was planned on; the
// obstacles are kept for the check of its joint moves.
struct ProgramClearance {
  std::unique_ptr<sp::Obstacles> obstacles;
  sp::ClearanceResult result;
};
ProgramClearance programClearance(const ExportCommandArgs& a, const sp::ToolPathDocument& doc, const sp::ExportOptions& o,
                                  std::vector<sp::StageReport>& stages) {
  const std::string cloud_file = !a.cloud.empty() ? a.cloud : doc.source.file;
  if (cloud_file.empty() || !fs::exists(cloud_file))
    throw sp::Error(sp::ErrorKind::bad_input,
                    fmt::format("{}: the clearance check needs the scan the path was planned on ({}): give it with --cloud FILE",
                                a.toolpath, cloud_file.empty() ? "the tool path names none" : "'" + cloud_file + "' not found"));
  sp::StageTimer timer(stages, sp::StageId::clearance);
  const std::string units = a.cmd->count("--input-units") ? a.units : doc.source.units;
  const auto in = sp::readFile(cloud_file, {sp::parseUnits(units)});
  const sp::PointCloud cloud = sp::clearanceObstacles(sp::surfaceToPlan(in, doc.options.mesh, nullptr), doc.options);
  const Eigen::Vector3d up = doc.path.travel ? doc.path.travel->up : Eigen::Vector3d::UnitZ();
  const double spacing = doc.point_spacing_mm > 0 ? doc.point_spacing_mm : sp::medianSpacing(sp::KdTree(cloud.points));
  ProgramClearance pc;
  pc.obstacles = std::make_unique<sp::Obstacles>(cloud.points, up, doc.belt, doc.options.clearance.cellFor(spacing));
  pc.result =
      sp::checkMotions(*pc.obstacles, sp::motionList(doc.path, doc.options.gun_speed_mm_s, o), doc.options.minClearance());
  timer.done(pc.result.motions, pc.result.violations(),
             fmt::format("min {:.1f} mm of {:.1f} required, against {}", pc.result.closest.clearance_mm, pc.result.required_mm,
                         cloud_file));
  return pc;
}

// Why a tool path of this verdict gets no program.
std::string refusal(const std::string& toolpath, const sp::ToolPathDocument& doc) {
  if (doc.verdict == sp::Verdict::unsafe)
    return fmt::format(
        "{}: the tool path failed its clearance check (\"safe\": false, see its \"safety\" block): no robot "
        "program is written for it",
        toolpath);
  return fmt::format("{}: its plan may not be run ({}: {}): no robot program is written for it", toolpath,
                     sp::toString(doc.verdict), doc.verdict_message);
}

void runExport(const ExportCommandArgs& a) {
  std::vector<sp::StageReport> stages;
  sp::StageTimer reading(stages, sp::StageId::read);
  const sp::ToolPathDocument doc = sp::readToolPath(a.toolpath);
  reading.done(doc.path.waypointCount(), doc.path.waypointCount(), a.toolpath);
  if (doc.verdict != sp::Verdict::ok) throw sp::Error(sp::ErrorKind::unsafe, refusal(a.toolpath, doc));
  sp::ExportOptions o = exportOptions(a.e, a.output, a.robot.empty() ? std::nullopt : std::optional(sp::readRobotModel(a.robot)),
                                      doc.trigger);  // tracked: from the part's trigger the plan wrote
  if (!o.brushes) o.brushes = doc.options.brushes;   // the brushes the plan ran with
  if (o.robot) o.joints = doc.checked_joints;        // written as they are where they are this robot's, for these moves
  // The program's own verdict: its motions against the scan.
  const ProgramClearance pc = programClearance(a, doc, o, stages);
  const sp::ClearanceResult& c = pc.result;
  // A gun-off move the robot runs as a joint move: its gun path checked against the same scan.
  o.joint_move_check = sp::jointMoveClearance(*pc.obstacles, doc.options.minClearance());
  o.link_obstacles = pc.obstacles.get();  // and the robot's links, where its joint values are found here
  const sp::Stopwatch exporting;
  const std::optional<sp::ExportResult> x =
      sp::gatedProgram(doc.path, doc.options.gun_speed_mm_s, c.safe ? sp::Verdict::ok : sp::Verdict::unsafe, o);
  if (!x)
    throw sp::Error(sp::ErrorKind::unsafe,
                    fmt::format("unsafe program: {} of {} motions come closer than {:.1f} mm to the part; "
                                "first: {}; no program written",
                                c.violations(), c.motions, c.required_mm, c.problems.empty() ? "-" : c.problems.front()));
  writeProgram(*x, o, a.output, doc.path.waypointCount(), exporting, stages, a.quiet);
  if (!a.quiet) printStages(stages);
}

}  // namespace

Command addExportCommand(CLI::App& app) {
  const auto holder = std::make_shared<ExportCommandArgs>();
  ExportCommandArgs& ex = *holder;
  auto* c_exp =
      app.add_subcommand("export", "write a robot program (RAPID, KRL, URScript, FANUC LS, poses YAML, CSV) for a tool path");
  c_exp->add_option("toolpath", ex.toolpath, "tool path JSON (spraypath.toolpath/1)")->required();
  c_exp->add_option("-o,--output,--program", ex.output, "the program file (others, such as KRL's .dat, are written beside it)")
      ->required();
  addExportOptions(c_exp, ex.e, "--format");
  c_exp->get_option("--format")->required();
  c_exp->add_option("--cloud", ex.cloud,
                    "the scan the path was planned on, for the clearance check (default: the tool path's source file)");
  c_exp->add_option("--robot", ex.robot,
                    "robot model (robots/*.json): every target carries the configuration of the joint values it is checked at "
                    "(RAPID robconf, KRL S/T, FANUC CONFIG, URScript joint moves): the joint values the plan checked where the "
                    "path was planned with this robot (same fingerprint), else checked afresh; a path it cannot run exits 5");
  c_exp->add_option("--input-units", ex.units, "units of --cloud: mm or m (default: as the tool path says)")
      ->check(CLI::IsMember({"mm", "m"}));
  ex.cmd = c_exp;
  return {c_exp, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runExport(*holder);
          }};
}

}  // namespace spraypath::cli
