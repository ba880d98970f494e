// spraypath plan: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath::cli {

namespace {

struct PlanArgs {
  std::string input, output, csv, config, units = "mm";
  std::string pass_direction, background, slice_band, edges;
  std::string interval, thickness_out, png;
  std::string edge_offset, part;
  double edge_tilt = 0, hole_offset = 0, tolerance = 0, target = 0;
  double mesh_spacing = 0, standoff = 0, gun_speed = 0, margin = 0, min_clearance = 0, min_coverage = 0, voxel = 0, knots = 0,
         step = 0, smoothing = 0;
  int normal_k = 0;
  bool sor = false, quiet = false, print_config = false, simulate = false, occlusion = false;
  SprayArgs spray;
  ExportArgs program;
  std::string program_out, report;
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
  if (a.given("--path-interval")) {
    if (a.interval == "auto")
      o.auto_interval = true;
    else
      o.auto_interval = false, o.slice.interval_mm = parseList(a.interval, 1, "--path-interval (mm or auto)")[0];
  }
  if (a.given("--uniformity-tolerance")) o.spacing.tolerance = a.tolerance;
  if (a.given("--target-thickness")) o.target_thickness_um = a.target;
  applySprayArgs(a.spray, o.spray);
  if (a.given("--simulate")) o.simulate = a.simulate;
  if (!a.thickness_out.empty() || !a.png.empty()) o.simulate = true;
  if (a.given("--occlusion")) o.coating.occlusion = a.occlusion;
  if (a.given("--standoff")) o.pose.standoff_mm = a.standoff;
  if (a.given("--gun-speed")) o.gun_speed_mm_s = a.gun_speed;
  if (a.given("--margin")) o.margin_mm = a.margin;
  if (a.given("--min-clearance")) o.min_clearance_mm = a.min_clearance;
  if (a.given("--min-coverage")) o.min_coverage = a.min_coverage;
  if (a.given("--mesh-spacing")) o.mesh.spacing_mm = a.mesh_spacing;
  if (a.given("--part")) {
    if (a.part == "all")
      o.part = 0;
    else if (a.part == "largest")
      o.part = 1;
    else {
      const double n = parseList(a.part, 1, "--part (all, largest or a part number)")[0];
      if (!(n >= 1) || n != std::floor(n))
        usageError(fmt::format("--part must be all, largest or a part number >= 1, got {}", a.part));
      o.part = static_cast<std::size_t>(n);
    }
  }
  if (a.given("--voxel")) o.preprocess.voxel_mm = a.voxel;
  if (a.given("--sor")) o.preprocess.sor = a.sor;
  if (a.given("--knot-spacing")) o.spline.knot_spacing_mm = a.knots;
  if (a.given("--step")) o.spline.step_mm = a.step;
  if (a.given("--normal-smoothing")) o.pose.normal_smoothing_mm = a.smoothing;
  if (a.given("--normal-k")) o.normals.k = a.normal_k;
  if (a.given("--slice-band")) o.slice.band = a.slice_band == "paper" ? sp::BandMode::paper : sp::BandMode::adaptive;
  if (a.given("--pass-direction")) {
    if (a.pass_direction == "paper")
      o.frame.direction = sp::PassDirection::paper;
    else if (a.pass_direction == "long")
      o.frame.direction = sp::PassDirection::longest;
    else {
      o.frame.direction = sp::PassDirection::angle;
      o.frame.angle_deg = parseList(a.pass_direction, 1, "--pass-direction (paper, long or degrees)")[0];
    }
  }
  if (a.given("--background")) parseBackground(a.background, o.preprocess.background);
  if (a.given("--edges")) o.edges.mode = sp::parseEdgeMode(a.edges).value();  // CLI11 checked the name
  if (a.given("--edge-tilt")) o.edges.tilt_deg = a.edge_tilt;
  if (a.given("--edge-offset")) {
    if (a.edge_offset == "auto")
      o.edges.offset_mm.reset();
    else
      o.edges.offset_mm = parseList(a.edge_offset, 1, "--edge-offset (mm or auto)")[0];
  }
  if (a.given("--edge-hole-offset")) o.edges.hole_offset_mm = a.hole_offset;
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
  sp::PlanOptions po = o;
  std::optional<sp::ExportOptions> eo;
  if (program) eo = exportOptions(a.program, a.program_out), po.motion = eo->motion();  // the plan checks the program's moves
  auto t0 = Clock::now();
  const auto in = sp::readFile(a.input, {sp::parseUnits(units)});
  std::vector<sp::StageReport> first{
      {"read", msSince(t0), in.declared_points, in.cloud.size(), std::string(sp::toString(in.format))}};
  const sp::PointCloud surface = surfaceOf(in, po.mesh, &first);
  sp::PlanResult r = sp::plan(surface, po);
  r.path.stages.insert(r.path.stages.begin(), first.begin(), first.end());
  t0 = Clock::now();
  const std::string doc = sp::toolPathToJson(r, o, {a.input, in.cloud.size(), units});
  sp::writeFileAtomic(output, doc);
  if (!a.csv.empty()) sp::writeFileAtomic(a.csv, sp::toolPathToCsv(r.path));
  r.path.stages.push_back({"write", msSince(t0), r.path.waypointCount(), r.path.waypointCount(), output});
  if (r.coating && (!a.thickness_out.empty() || !a.png.empty())) {
    writeCoatingOutputs(r.planned_cloud, *r.coating, r.path, a.thickness_out, a.png, r.path.stages);
  }
  const bool safe = !r.path.safe || *r.path.safe;
  if (eo && safe) writeProgram(r.path, r.gun_speed_mm_s, *eo, a.program_out, r.path.stages, a.quiet);
  if (!a.report.empty()) {
    const auto j = nlohmann::json::parse(doc);
    // The cloud the path was planned on: the input after the plan's preprocessing.
    const sp::PointCloud& planned = r.planned_cloud.empty() ? in.cloud : r.planned_cloud;
    writeReport(planned, r.coating ? r.coating->thickness_um : std::vector<float>{}, r.path, j["parameters"].dump(),
                r.coating ? j["coating"].dump() : "", a.input, 0, a.report, r.path.stages);
  }
  if (!safe) {
    for (const auto& w : r.path.warnings) fmt::print(stderr, "spraypath: warning: {}\n", w);
    const auto& c = r.clearance;
    throw sp::Error(
        sp::ErrorKind::unsafe,
        fmt::format("unsafe path: {} of {} motions come closer than {:.1f} mm to the part (closest {:.1f} mm, {} move "
                    "of pass {}); {} written with \"safe\": false for diagnosis, no robot program",
                    c.violations(), c.motions, c.required_mm, c.closest.clearance_mm, sp::toString(c.closest.role),
                    c.closest.pass + 1, output));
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
  for (const auto& w : r.path.warnings) fmt::print(stderr, "spraypath: warning: {}\n", w);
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
  c_plan->add_option("--path-interval", pl.interval,
                     "largest distance between passes, mm (default 133.125), or auto: the fewest passes whose film "
                     "stays within --uniformity-tolerance for the spray model");
  c_plan->add_option("--uniformity-tolerance", pl.tolerance, "largest raster CV for --path-interval auto (default 0.03)");
  c_plan->add_option("--target-thickness", pl.target, "dry film to aim for, um: sets the gun speed from --deposition-rate");
  c_plan->add_option("--standoff", pl.standoff, "gun to surface distance, mm (default 110)");
  c_plan->add_option("--gun-speed", pl.gun_speed, "gun speed, mm/s (default 300)");
  addSprayOptions(c_plan, pl.spray);
  c_plan->add_flag("--simulate", pl.simulate, "simulate the film on the planned cloud and report its uniformity");
  c_plan->add_flag("--occlusion", pl.occlusion, "with --simulate: points hidden from the gun get no paint");
  c_plan->add_option("--thickness", pl.thickness_out, "with --simulate: write the cloud with a thickness property (PLY, PCD)");
  c_plan->add_option("--png", pl.png, "with --simulate: write a top-view heat map of the film (PNG)");
  c_plan->add_option("--min-clearance", pl.min_clearance,
                     "least distance from the gun to the part and belt on every move, mm (default: half the standoff)");
  c_plan->add_option("--mesh-spacing", pl.mesh_spacing,
                     "a mesh input (faces) is planned as samples of its faces this far apart, mm (default 2; coarser "
                     "beyond 500 k samples; 0: its vertices)");
  c_plan->add_option("--part", pl.part,
                     "which objects of the cloud to plan: all (default: each its own passes, one tool path), largest, "
                     "or N (the N-th largest); the others stay obstacles");
  c_plan->add_option("--min-coverage", pl.min_coverage,
                     "least share of the part within reach of a spraying pass, else refuse (default 0.9; 0: no check)");
  c_plan->add_option("--margin", pl.margin,
                     "overspray margin of the surface passes past the edge, mm (default: the spray radius, a quarter "
                     "of it with edge passes)");
  c_plan->add_option("--pass-direction", pl.pass_direction, "paper (across the longest extent), long, or degrees in base xy");
  c_plan->add_option("--background", pl.background, "belt removal before planning: auto, none or a height in mm");
  c_plan->add_option("--voxel", pl.voxel, "voxel downsampling before planning, mm (0: off)");
  c_plan->add_flag("--sor,!--no-sor", pl.sor, "statistical outlier removal before planning (default off)");
  c_plan->add_option("--slice-band", pl.slice_band, "band around each plane: adaptive (default) or paper (a/2)")
      ->check(CLI::IsMember({"adaptive", "paper"}));
  c_plan->add_option("--knot-spacing", pl.knots, "B-spline knot spacing, mm (default 25)");
  c_plan->add_option("--step", pl.step, "waypoint spacing along the passes, mm (default 5)");
  c_plan->add_option("--normal-k", pl.normal_k, "neighbours for normals from the original cloud (default 150)");
  c_plan->add_option("--normal-smoothing", pl.smoothing, "sigma of the spray-axis smoothing along a pass, mm (default 15)");
  c_plan->add_option("--edges", pl.edges, "edge patch passes: after (default), before, off or only the surface passes")
      ->check(CLI::IsMember({"after", "before", "off", "only"}));
  c_plan->add_option("--edge-tilt", pl.edge_tilt, "lean the gun outward over the rim by DEG (30-45 reaches the side faces)");
  c_plan->add_option("--edge-offset", pl.edge_offset,
                     "move the outer edge path outward (+) or inward (-) from the rim, mm, or auto (default): half "
                     "the spray footprint across the pass");
  c_plan->add_option("--edge-hole-offset", pl.hole_offset, "move the edge paths round holes into the hole (+), mm (default 0)");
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
