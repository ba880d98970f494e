// spraypath simulate: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "spraypath/error.hpp"
#include "spraypath/toolpath_io.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/simulate.hpp"

namespace spraypath::cli {

namespace {

struct SimulateArgs {
  std::string input, toolpath, output, png, json, units = "mm";
  double gun_speed = 0, standoff = 0, target = 0, step = 0, depth = 0, interior = 0, wall_angle = 75;
  bool occlusion = false, no_preprocess = false, quiet = false;
  std::deque<SchemaFlag> spray;  // the spray model's flags of the plan options schema
  CLI::App* cmd = nullptr;
  [[nodiscard]] bool given(const char* flag) const { return cmd->count(flag) > 0; }
};

void runSimulate(const SimulateArgs& a) {
  std::vector<sp::StageReport> stages;
  const Stopwatch t0;
  const sp::ToolPathDocument doc = sp::readToolPath(a.toolpath);
  sp::PlanOptions o = doc.options;
  applySchemaFlags(a.spray, o);
  sp::CoatingOptions c = sp::planCoatingOptions(o);  // the brushes the plan ran: edge and hole passes at their fluid flow
  if (a.given("--target-thickness")) c.target_thickness_um = a.target;
  if (a.given("--standoff")) c.standoff_mm = a.standoff;
  if (a.given("--step")) c.step_mm = a.step;
  if (a.given("--depth")) c.depth_mm = a.depth;
  if (a.given("--interior-distance")) c.interior_distance_mm = a.interior;
  if (a.given("--wall-angle")) c.wall_angle_deg = a.wall_angle;
  if (a.given("--occlusion")) c.occlusion = a.occlusion;
  sp::SimulateOptions s;
  s.as_planned = !a.no_preprocess;
  if (a.given("--gun-speed")) s.gun_speed_mm_s = a.gun_speed;
  const std::string units = a.given("--input-units") ? a.units : doc.source.units;
  const auto in = sp::readFile(a.input, {sp::parseUnits(units)});
  stages.push_back({StageId::read, t0.ms(), in.declared_points, in.cloud.size(), a.toolpath});
  // The film lies on the cloud the plan laid it on, so the figures are the plan's.
  const sp::SimulatedFilm f = sp::simulateToolPath(in, doc, o, c, s);
  stages.insert(stages.end(), f.stages.begin(), f.stages.end());
  writeCoatingOutputs(f.cloud, f.coating, doc.path, a.output, a.png, stages);
  if (!a.json.empty()) sp::writeFileAtomic(a.json, sp::coatingToJson(f.coating, o.spray) + "\n");
  if (!a.quiet) {
    printStages(stages);
    printCoating(f.coating, o.spray);
  }
  printDiagnostics(f.coating.diagnostics);
}

}  // namespace

Command addSimulateCommand(CLI::App& app) {
  const auto holder = std::make_shared<SimulateArgs>();
  SimulateArgs& sm = *holder;
  auto* c_sim = app.add_subcommand("simulate", "predict the film thickness a tool path lays on a scan, with uniformity figures");
  sm.cmd = c_sim;
  c_sim->add_option("input", sm.input, "the scan the path was planned for (seen as the tool path's plan saw it)")->required();
  c_sim->add_option("toolpath", sm.toolpath, "tool path JSON (spraypath.toolpath/1)")->required();
  c_sim->add_option("-o,--output", sm.output, "cloud with a per-point thickness property, um (.ply, .pcd)");
  c_sim->add_option("--png", sm.png, "top-view heat map with colour bar and the path (PNG)");
  c_sim->add_option("--json", sm.json, "figures as JSON");
  addSchemaFlags(c_sim, sm.spray,
                 [](const sp::PlanOptionSpec& s) { return s.key.starts_with("spray_") || s.key == "deposition_rate_ml_min"; });
  c_sim->add_option("--gun-speed", sm.gun_speed, "gun speed everywhere, mm/s (default: the tool path's)");
  c_sim->add_option("--standoff", sm.standoff, "nominal standoff of the footprint, mm (default: the tool path's)");
  c_sim->add_option("--target-thickness", sm.target, "reference for the +-10 % and <50 % shares, um (default: the mean)");
  c_sim->add_option("--step", sm.step, "gun sample step along the path, mm (default: footprint radius / 25)");
  c_sim->add_option("--depth", sm.depth, "surface deeper than standoff + this gets no paint, mm (default: standoff / 2)");
  c_sim->add_option("--interior-distance", sm.interior, "interior: farther than this from the rim, mm (default R / 2)");
  c_sim->add_option("--wall-angle", sm.wall_angle,
                    "surface steeper than this to the spray side is a wall, reported apart from the figures, deg (default 75; "
                    "90: none)");
  c_sim->add_flag("--occlusion", sm.occlusion, "points hidden from the gun by the part get no paint");
  c_sim->add_flag("--no-preprocess", sm.no_preprocess,
                  "use INPUT as it is (not as the tool path's plan saw it: no preprocessing, isolated points, debris or hidden "
                  "surface left out)");
  c_sim->add_option("--input-units", sm.units, "units of the input: mm or m (default: the tool path's)")
      ->check(CLI::IsMember({"mm", "m"}));
  return {c_sim, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runSimulate(*holder);
          }};
}

}  // namespace spraypath::cli
