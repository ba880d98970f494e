#include "spraypath/toolpath_io.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/options_schema.hpp"
#include "spraypath/io.hpp"

namespace spraypath {
namespace {

using json = nlohmann::json;

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

std::string_view passKindName(PassKind k) { return k == PassKind::edge ? "edge" : "surface"; }

// The passes array as nlohmann's dump(1) lays it out at depth 1 (keys in its sorted order,
// numbers by its own shortest round-trip formatting): the same bytes, without building an object
// per waypoint. The waypoints are most of a tool path file and most of the time its writing took
// (in line mode the latency ends when the file is written).
std::string passesJson(const std::vector<Pass>& passes) {
  std::string out;
  if (passes.empty()) return "[]";
  auto num = [&](double v) {
    if (!std::isfinite(v)) {
      out += "null";
      return;
    }
    std::array<char, 64> buf;
    out.append(buf.data(), nlohmann::detail::to_chars(buf.data(), buf.data() + buf.size(), v));
  };
  auto flag = [&](std::string_view indent, std::string_view key, bool v) {
    out.append(indent).append("\"").append(key).append("\": ").append(v ? "true" : "false").append(",\n");
  };
  auto numbers = [&](std::string_view key, std::initializer_list<double> v, bool last) {
    out.append("     \"").append(key).append("\": [\n");
    std::size_t i = 0;
    for (const double x : v) {
      out += "      ";
      num(x);
      out += ++i < v.size() ? ",\n" : "\n";
    }
    out += last ? "     ]\n" : "     ],\n";
  };
  std::size_t waypoints = 0;
  for (const Pass& p : passes) waypoints += p.waypoints.size();
  out.reserve(128 * passes.size() + 420 * waypoints);  // ~390 bytes a waypoint
  out += "[\n";
  for (std::size_t k = 0; k < passes.size(); ++k) {
    const Pass& p = passes[k];
    out += "  {\n";
    flag("   ", "closed", p.closed);
    flag("   ", "hole", p.hole);
    out.append("   \"kind\": \"").append(passKindName(p.kind)).append("\",\n");
    out.append("   \"part\": ").append(std::to_string(p.part)).append(",\n");
    if (p.region > 0) out.append("   \"region\": ").append(std::to_string(p.region)).append(",\n");
    if (p.via_home) out += "   \"via_home\": true,\n";
    out += "   \"waypoints\": [";
    if (p.waypoints.empty()) {
      out += "]\n";
    } else {
      out += "\n";
      for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
        const Waypoint& w = p.waypoints[i];
        out += "    {\n";
        numbers("normal", {w.normal.x(), w.normal.y(), w.normal.z()}, false);
        flag("     ", "on_part", w.on_part);
        numbers("orientation", {w.orientation.w(), w.orientation.x(), w.orientation.y(), w.orientation.z()}, false);
        numbers("position", {w.position.x(), w.position.y(), w.position.z()}, false);
        if (w.speed_mm_s > 0) {
          out += "     \"speed_mm_s\": ";
          num(w.speed_mm_s);
          out += ",\n";
        }
        flag("     ", "spray", w.spray);
        numbers("surface_point", {w.surface_point.x(), w.surface_point.y(), w.surface_point.z()}, true);
        out += i + 1 < p.waypoints.size() ? "    },\n" : "    }\n";
      }
      out += "   ]\n";
    }
    out += k + 1 < passes.size() ? "  },\n" : "  }\n";
  }
  out += " ]";
  return out;
}

json figuresJson(const CoatingFigures& f) {
  json j{{"points", f.points},
         {"area_mm2", f.area_mm2},
         {"mean_um", f.mean_um},
         {"std_um", f.std_um},
         {"cv", f.cv},
         {"min_um", f.min_um},
         {"max_um", f.max_um},
         {"reference_um", f.reference_um},
         {"within_10pct", f.within_10pct},
         {"below_50pct", f.below_50pct}};
  if (f.points == 0)  // a figure over an empty set is no figure, never 0
    for (const char* k : {"mean_um", "std_um", "cv", "min_um", "max_um", "reference_um", "within_10pct", "below_50pct"})
      j[k] = nullptr;
  else if (!(f.mean_um > 0))
    j["cv"] = nullptr;  // std/mean of no paint
  return j;
}

json diagnosticsJson(const Diagnostics& list) {
  json out = json::array();
  for (const Diagnostic& d : list)
    out.push_back({{"code", toString(d.code)}, {"message", d.message}, {"figures", d.figures}, {"part", d.part}});
  return out;
}

}  // namespace

std::string planOptionsToJson(const PlanOptions& o) {
  json j = json::object();
  for (const PlanOptionSpec& spec : planOptionSpecs()) j[std::string(spec.key)] = json::parse(planOptionValue(o, spec.key));
  return j.dump(2);
}

PlanOptions planOptionsFromJson(std::string_view text, const PlanOptions& base) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::usage, fmt::format("configuration is not valid JSON: {}", e.what()));
  }
  if (!j.is_object()) throw Error(ErrorKind::usage, "configuration must be a JSON object of options");
  PlanOptions o = base;
  for (const auto& item : j.items())  // an unknown key is refused by the schema
    setPlanOption(o, item.key(), item.value().dump(), fmt::format("configuration: '{}'", item.key()));
  o.validate();
  return o;
}

namespace {

// The brush table, and where each brush ran: its motions, gun-on length and time.
void brushesBlock(json& j, const PlanResult& plan, const PlanOptions& options) {
  if (options.brushes) {  // the table, and where each brush ran: its motions, gun-on length and time
    const BrushTable& t = *options.brushes;
    json table = json::array();
    for (const Brush& b : t.brushes)
      table.push_back({{"number", b.number},
                       {"name", b.name},
                       {"fluid_ml_min", b.fluid_ml_min},
                       {"atomising_air_nl_min", b.atomising_air_nl_min},
                       {"fan_air_nl_min", b.fan_air_nl_min},
                       {"voltage_kv", b.voltage_kv}});
    json uses = json::object();
    for (BrushUse u : {BrushUse::surface, BrushUse::edge, BrushUse::hole_edge, BrushUse::travel}) {
      const Brush* b = t.brushFor(u);
      uses[toString(u)] = b ? json(b->name) : json(nullptr);
    }
    json ran = json::array();
    if (!plan.path.passes.empty())
      for (const BrushRun& r : brushRuns(motionList(plan.path, plan.gun_speed_mm_s, options.motion), plan.path, t))
        ran.push_back({{"name", r.brush->name},
                       {"motions", r.motions},
                       {"passes", r.passes},
                       {"gun_on_mm", r.gun_on_mm},
                       {"gun_on_s", r.gun_on_s}});
    j["brushes"] = {{"table", table}, {"uses", uses}, {"ran", ran}};
  }
}

// On a line: where the part's first profile was taken (its tracked program's frame starts there)
// and, on the conveyor, where the program starts and ends on the belt.
void lineBlocks(json& j, const std::optional<PartOnLine>& line) {
  if (line) {
    j["trigger"] = {{"frame", line->trigger.frame}, {"belt_mm", line->trigger.belt_mm}};
    if (line->conveyor) {
      const ConveyorOptions& c = *line->conveyor;
      j["trigger"]["counts"] = line->trigger.belt_mm * c.counts_per_mm;
      j["trigger"]["sync_counts"] = (line->trigger.belt_mm + c.sync_distance_mm) * c.counts_per_mm;
    }
  }
  if (line && line->window && line->conveyor) {
    const StartWindow& w = *line->window;
    const double k = line->conveyor->counts_per_mm;
    j["start_window"] = {{"pickup_belt_mm", w.pickup_belt_mm},
                         {"pickup_counts", w.pickup_belt_mm * k},
                         {"pickup_s_after_trigger", w.pickup_s},
                         {"program_s", w.program_s},
                         {"program_time_from", line->program_time_from},
                         {"finish_belt_mm", w.finish_belt_mm},
                         {"finish_counts", w.finish_belt_mm * k},
                         {"window_end_belt_mm", w.end_belt_mm},
                         {"slack_mm", w.slack_mm},
                         {"fits", w.fits}};
  }
}

// The options, what the plan used of them, and given vs used (numbers as numbers).
void parametersBlock(json& j, const PlanResult& plan, const PlanOptions& options) {
  j["parameters"] = json::parse(planOptionsToJson(options));
  j["parameters"]["margin_used_mm"] = plan.parts.empty() ? options.effectiveMargin() : plan.parts.front().margin_used_mm;
  j["parameters"]["path_interval_used_mm"] = plan.interval_used_mm;
  j["parameters"]["gun_speed_used_mm_s"] = plan.gun_speed_mm_s;
  j["parameters"]["point_spacing_mm"] = plan.point_spacing_mm;
  j["parameters"]["coverage"] = plan.coverage;
  // Given vs used: what the planner chose or replaced (numbers as numbers).
  json resolved = json::array();
  for (const ResolvedOption& v : resolvedOptions(plan, options)) {
    auto value = [](const std::string& t) -> json {
      char* end = nullptr;
      const double d = std::strtod(t.c_str(), &end);
      return !t.empty() && end == t.c_str() + t.size() && std::isfinite(d) ? json(d) : json(t);
    };
    resolved.push_back({{"option", v.key}, {"given", value(v.given)}, {"used", value(v.used)}, {"why", v.why}});
  }
  j["resolved"] = std::move(resolved);
  if (plan.spacing) {
    const SpacingResult& sr = *plan.spacing;
    json curve = json::array();
    for (std::size_t i = 0; i < sr.curve.size(); i += 5) curve.push_back({sr.curve[i].interval_mm, sr.curve[i].cv});
    json windows = json::array();
    for (const auto& [lo, hi] : sr.windows) windows.push_back({lo, hi});
    j["parameters"]["path_interval_max_mm"] = sr.interval_mm;
    j["spacing"] = {{"interval_mm", sr.interval_mm},
                    {"cv", sr.cv},
                    {"tolerance", sr.tolerance},
                    {"windows_mm", std::move(windows)},
                    {"cv_curve", std::move(curve)}};
  }
}

// With optimise film: how the coating block's film came about.
void optimisationBlock(json& j, const PlanResult& plan) {
  if (plan.optimisation) {  // the coating block is the optimised film; this one says how it came about
    const auto& op = *plan.optimisation;
    const SpeedResult& sr = op.speeds;
    j["optimisation"] = {
        {"mode", "film"},
        {"target_um", sr.target_um},
        {"rms_before_um", sr.rms_before_um},
        {"rms_after_um", sr.rms_after_um},
        {"min_speed_used_mm_s", sr.min_speed_used_mm_s},
        {"max_speed_used_mm_s", sr.max_speed_used_mm_s},
        {"sweeps", sr.sweeps},
        {"samples", op.samples},
        {"segments", op.segments},
        {"nonzeros", op.nonzeros},
        {"before", {{"surface", figuresJson(op.surface_before)}, {"interior", figuresJson(op.interior_before)}}}};
  }
}

// The clearance stage's verdict.
void safetyBlock(json& j, const PlanResult& plan) {
  if (plan.path.safe) {
    const ClearanceResult& c = plan.clearance;
    j["safe"] = *plan.path.safe;
    json closest = {{"clearance_mm", c.closest.clearance_mm}, {"motion", c.closest.motion},
                    {"role", toString(c.closest.role)},       {"pass", c.closest.pass},
                    {"waypoint", c.closest.waypoint},         {"position", vec(c.closest.position)}};
    if (!std::isfinite(c.closest.clearance_mm)) closest = nullptr;
    j["safety"] = {{"safe", *plan.path.safe},
                   {"required_clearance_mm", c.required_mm},
                   {"closest", std::move(closest)},
                   {"motions_checked", c.motions},
                   {"violations", c.violations()},
                   {"moved_waypoints", c.moved_waypoints},
                   {"max_backoff_used_mm", c.max_backoff_used_mm},
                   {"tilted_waypoints", c.tilted_waypoints},
                   {"max_tilt_used_deg", c.max_tilt_used_deg},
                   {"cut_waypoints", c.cut_waypoints},
                   {"dropped_edge_passes", c.dropped_passes},
                   {"belt_plane", c.belt ? json{{"normal", vec(c.belt->normal)}, {"offset_mm", c.belt->offset}} : json(nullptr)},
                   {"problems", c.problems}};
  }
}

// The joint values the plan checked, per motion of the program, degrees (`robot.program`).
json checkedJointsJson(const CheckedJoints& c) {
  json q = json::array(), conf = json::array();
  for (const Joints& j : c.joints.joints) {
    json row = json::array();
    for (double v : j) row.push_back(v * 180 / std::numbers::pi);
    q.push_back(std::move(row));
  }
  for (std::uint8_t b : c.joints.branch) conf.push_back(b);
  json j = {{"robot", c.robot},           {"fingerprint", c.fingerprint},     {"motions", c.joints.joints.size()},
            {"joints_deg", std::move(q)}, {"configuration", std::move(conf)}, {"joint_moves", c.joints.joint_moves}};
  if (c.belt)  // on the moving belt: where the part was when each target was reached
    j["belt"] = {{"speed_mm_s", c.belt->speed_mm_s},
                 {"trigger_mm", c.belt->trigger_mm},
                 {"pickup_mm", c.belt->pickup_mm},
                 {"arrival_s", c.belt->arrival_s}};
  return j;
}

// Conveyor tracking with the robot: the pickups on the moving belt (`robot.belt`).
json beltJson(const PlanResult::OnTheBelt& b) {
  return {{"reached", b.reached},
          {"pickup_mm", b.pickup_mm},
          {"serves_mm", b.reached ? json::array({b.from_mm, b.to_mm}) : json(nullptr)},
          {"latest_pickup_mm", b.latest_pickup_mm},
          {"pickups_tried", b.pickups_tried},
          {"pickups_reached", b.pickups_reached},
          {"problem", b.problem.empty() ? json(nullptr) : json(b.problem)}};
}

// The arm's links along the program (`robot.links`): each link's closest approach.
json linksJson(const LinkClearanceResult& l) {
  auto spot = [](const LinkSpot& s) {
    return json{{"link", s.link},           {"clearance_mm", s.clearance_mm},
                {"farther", s.farther},     {"motion", s.motion},
                {"role", toString(s.role)}, {"pass", s.pass},
                {"waypoint", s.waypoint},   {"position_mm", {s.position.x(), s.position.y(), s.position.z()}}};
  };
  json per = json::array();
  for (const LinkSpot& s : l.per_link) per.push_back(spot(s));
  return {{"checked", l.checked},
          {"safe", l.safe},
          {"required_mm", l.required_mm},
          {"samples", l.samples},
          {"closest", l.checked ? spot(l.closest) : json(nullptr)},
          {"per_link", std::move(per)},
          {"unsafe_motions", l.unsafe_motions.size()},
          {"problems", l.problems}};
}

// The robot feasibility stage (--robot) and the program's time on the robot.
void robotBlock(json& j, const PlanResult& plan, const PlanOptions& options) {
  if (plan.robot) {  // the robot feasibility stage (--robot)
    const FeasibilityResult& f = *plan.robot;
    json passes = json::array();
    for (const PassJoints& pj : f.passes) {
      json bad = json::array();
      for (std::size_t k = 0; k < std::min<std::size_t>(pj.infeasible.size(), 50); ++k) bad.push_back(pj.infeasible[k]);
      passes.push_back({{"pass", pj.pass},
                        {"feasible", pj.feasible},
                        {"configuration", pj.branch},
                        {"spin_deg", pj.spin_varies ? json(nullptr) : json(pj.spin_deg)},
                        {"spin_varies", pj.spin_varies},
                        {"min_wrist_deg", pj.feasible ? json(pj.min_wrist_deg) : json(nullptr)},
                        {"infeasible_waypoints", pj.infeasible.size()},
                        {"first_infeasible", std::move(bad)},
                        {"reason", pj.reason}});
    }
    j["robot"] = {{"name", options.robot ? options.robot->name : std::string()},
                  {"fingerprint", options.robot ? robotFingerprint(*options.robot) : std::string()},
                  {"feasible", f.feasible && plan.robot_moves_problem.empty()},
                  {"waypoints", f.waypoints},
                  {"infeasible_waypoints", f.infeasible_waypoints},
                  {"min_wrist_deg", f.min_wrist_deg},
                  {"moves_problem", plan.robot_moves_problem.empty() ? json(nullptr) : json(plan.robot_moves_problem)},
                  {"passes", std::move(passes)},
                  {"cycle_time", nullptr},
                  {"program", plan.program_joints ? checkedJointsJson(*plan.program_joints) : json(nullptr)},
                  {"belt", plan.belt ? beltJson(*plan.belt) : json(nullptr)},
                  {"links", plan.links ? linksJson(*plan.links) : json(nullptr)}};
    if (plan.cycle) {  // the program's time on the robot
      const CycleTimeResult& c = *plan.cycle;
      json per = json::array(), slow = json::array();
      for (const PassTime& p : c.passes)
        per.push_back({{"pass", p.pass},
                       {"start_s", p.start_s},
                       {"duration_s", p.duration_s},
                       {"gun_on_s", p.gun_on_s},
                       {"planned_gun_on_s", p.planned_gun_on_s}});
      for (std::size_t k = 0; k < std::min<std::size_t>(c.slow.size(), 100); ++k)
        slow.push_back({{"pass", c.slow[k].pass},
                        {"waypoint", c.slow[k].waypoint},
                        {"planned_mm_s", c.slow[k].planned_mm_s},
                        {"mean_mm_s", c.slow[k].mean_mm_s},
                        {"limited_by", c.slow[k].limited_by}});
      j["robot"]["cycle_time"] = {{"total_s", c.total_s},
                                  {"gun_on_s", c.gun_on_s},
                                  {"planned_gun_on_s", c.planned_gun_on_s},
                                  {"joint_moves_s", c.joint_moves_s},
                                  {"zone_mm", options.cycle.zone_mm},
                                  {"slow_moves", c.slow.size()},
                                  {"first_slow_moves", std::move(slow)},
                                  {"passes", std::move(per)}};
    }
  }
}

// A two-robot cell (`cell`): the split, each robot's side (its passes in the path's `passes`, the
// first robot's first), program and interlock, and the cell's cycle.
void cellBlock(json& j, const PlanResult& plan, const PlanOptions& options) {
  if (!plan.cell || !options.cell) return;
  const PlanResult::CellPlan& c = *plan.cell;
  json robots = json::array();
  std::size_t first = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    const PlanResult::CellRobotPlan& side = c.robots[i];
    json blocks = json::array();
    if (c.zones)
      for (const CellBlock& b : c.zones->robots[i].blocks)
        blocks.push_back({{"motions", {b.first_motion, b.last_motion}},
                          {"start_s", b.start_s},
                          {"end_s", b.end_s},
                          {"after_other_blocks", b.after_other_blocks},
                          {"wait_s", b.wait_s}});
    robots.push_back({{"name", side.name},
                      {"robot", options.cell->robots[i].robot.name},
                      {"fingerprint", robotFingerprint(options.cell->robots[i].robot)},
                      {"format", toString(options.cell->robots[i].format)},
                      {"passes", {{"first", first}, {"count", side.path.passes.size()}}},
                      {"order", side.order},
                      {"verdict", toString(side.verdict)},
                      {"verdict_message", side.verdict_message.empty() ? json(nullptr) : json(side.verdict_message)},
                      {"program_s", side.cycle ? json(side.cycle->total_s) : json(nullptr)},
                      {"finish_s", c.zones ? json(c.zones->robots[i].finish_s) : json(nullptr)},
                      {"waits_s", c.zones ? json(c.zones->robots[i].waits_s) : json(nullptr)},
                      {"blocks", std::move(blocks)},
                      {"program", side.program_joints ? checkedJointsJson(*side.program_joints) : json(nullptr)},
                      {"links", side.links ? linksJson(*side.links) : json(nullptr)}});
    first += side.path.passes.size();
  }
  j["cell"] = {{"name", c.name},
               {"axis", vec(c.axis)},
               {"split_mm", c.split_mm},
               {"loop_split_mm", c.loop_split_mm},
               {"cut_passes", c.cut_passes},
               {"verdict", toString(c.verdict)},
               {"cycle_s", c.zones ? json(c.zones->cycle_s) : json(nullptr)},
               {"apart", c.zones ? json(c.zones->apart) : json(nullptr)},
               {"closest_mm", c.zones ? json(c.zones->closest_mm) : json(nullptr)},
               {"clearance_mm", options.cell->clearance_mm},
               {"conflicting_blocks", c.zones ? json(c.zones->conflicting_blocks) : json(nullptr)},
               {"robots", std::move(robots)}};
}

// The planned parts in execution order ("part" on each pass refers to "number"), with the layouts
// pass placement simulated.
json partsBlock(const PlanResult& plan) {
  json parts = json::array();  // in execution order; "part" on each pass refers to "number"
  for (const PartSummary& s : plan.parts) {
    parts.push_back({{"number", s.number},
                     {"points", s.points},
                     {"centroid", vec(s.centroid)},
                     {"slicing_axis", vec(s.frame.axes.col(0))},
                     {"normal_axis", vec(s.frame.axes.col(2))},
                     {"interval_used_mm", s.interval_used_mm > 0 ? json(s.interval_used_mm) : json(nullptr)},
                     {"gun_speed_mm_s", s.gun_speed_mm_s},
                     {"passes", s.passes},
                     {"coverage", s.coverage},
                     {"edges", toString(s.edges)},
                     {"margin_used_mm", s.margin_used_mm}});
    if (s.area_mm2 > 0)  // a part split into spray regions: which one this is ("region" on its passes)
      parts.back()["region"] = {{"number", s.region},
                                {"kind", s.region == 0 ? "top" : "wall"},
                                {"direction", vec(s.direction)},
                                {"area_mm2", s.area_mm2}};
    if (s.area_mm2 > 0 && s.region == 0) parts.back()["region"]["unreachable_area_mm2"] = s.unreachable_area_mm2;
    if (s.unreachable_by_robot) parts.back()["region"]["unreachable_by_robot"] = true;
    if (s.film) parts.back()["film"] = figuresJson(*s.film);
    if (!s.placement) continue;
    json tried = json::array();  // the layouts pass placement simulated, the first as configured
    for (std::size_t k = 0; k < s.placement->candidates.size(); ++k) {
      const PlacementCandidate& c = s.placement->candidates[k];
      const PlacementScore& f = s.placement->scores[k];
      tried.push_back({{"layout", c.describe()},
                       {"planes", c.planes > 0 ? json(c.planes) : json(nullptr)},
                       {"spacing_mm", c.planes > 1 ? json(c.spacing_mm) : json(nullptr)},
                       {"outer_spacing_mm", c.outer_spacing_mm > 0 ? json(c.outer_spacing_mm) : json(nullptr)},
                       {"edge_passes", toString(c.edges)},
                       {"margin_mm", c.margin_mm >= 0 ? json(c.margin_mm) : json(nullptr)},
                       {"edge_offset_mm", c.edge_offset_mm ? json(*c.edge_offset_mm) : json(nullptr)},
                       {"edge_tilt_deg", c.edge_tilt_deg ? json(*c.edge_tilt_deg) : json(nullptr)},
                       {"gap_margin_share", c.gap_margin_share >= 0 ? json(c.gap_margin_share) : json(nullptr)},
                       {"within_10pct", f.within_10pct},
                       {"cv", f.cv},
                       {"interior_cv", f.interior_cv},
                       {"min_share", f.min_share},
                       {"paint_ml", f.paint_ml},
                       {"cycle_s", f.cycle_s},
                       {"safe", f.safe}});
    }
    parts.back()["placement"] = {{"chosen", s.placement->chosen}, {"candidates", std::move(tried)}};
  }
  return parts;
}

json stagesBlock(const PlanResult& plan) {
  json stages = json::array();
  for (const auto& s : plan.path.stages) {
    json st = {{"name", s.name()}, {"ms", s.ms}, {"in", s.in}, {"out", s.out}};
    if (!s.note.empty()) st["note"] = s.note;
    if (s.beside) st["beside"] = true;
    stages.push_back(std::move(st));
  }
  return stages;
}

}  // namespace

std::string toolPathToJson(const PlanResult& plan, const PlanOptions& options, const ToolPathSource& source,
                           const std::optional<PartOnLine>& line) {
  json j;
  j["schema"] = "spraypath.toolpath/1";
  j["units"] = "mm";
  j["frame"] = "base";
  j["source"] = {{"file", source.file}, {"points", source.points}, {"units", source.units}};
  lineBlocks(j, line);
  brushesBlock(j, plan, options);
  parametersBlock(j, plan, options);
  if (plan.coating) j["coating"] = json::parse(coatingToJson(*plan.coating, options.spray));
  optimisationBlock(j, plan);
  j["verdict"] = {{"status", toString(plan.verdict)},
                  {"message", plan.verdict_message.empty() ? json(nullptr) : json(plan.verdict_message)}};
  safetyBlock(j, plan);
  robotBlock(j, plan, options);
  cellBlock(j, plan, options);
  if (plan.path.travel) j["travel"] = {{"up", vec(plan.path.travel->up)}, {"height_mm", plan.path.travel->height_mm}};
  j["part_frame"] = {{"centroid", vec(plan.frame.centroid)},
                     {"slicing_axis", vec(plan.frame.axes.col(0))},
                     {"pass_axis", vec(plan.frame.axes.col(1))},
                     {"normal_axis", vec(plan.frame.axes.col(2))}};
  j["parts"] = partsBlock(plan);
  if (plan.unpainted_area_mm2 > 0) j["unpainted_area_mm2"] = plan.unpainted_area_mm2;  // walls the robot cannot spray
  j["parts_found"] = plan.pieces;
  j["passes"] = json::array();  // written in place of this, below
  j["stages"] = stagesBlock(plan);
  j["diagnostics"] = diagnosticsJson(plan.diagnostics);
  std::string text = j.dump(1) + "\n";
  const std::string_view slot = "\n \"passes\": []";  // the top level's key (deeper keys are indented more)
  const std::size_t at = text.find(slot);
  if (at == std::string::npos)
    throw Error(ErrorKind::output, "tool path: internal error: no place for the passes in the document");
  text.replace(at + slot.size() - 2, 2, passesJson(plan.path.passes));
  return text;
}

std::string diagnosticsToJson(const Diagnostics& diagnostics) { return diagnosticsJson(diagnostics).dump(); }

std::string coatingToJson(const CoatingResult& c, const SprayModel& model) {
  json j = {{"model", toString(model.kind)},
            {"deposition_rate_ml_min", model.deposition_rate_ml_min},
            {"surface", figuresJson(c.surface)},
            {"interior", figuresJson(c.interior_figures)},
            {"walls", figuresJson(c.walls)},
            {"interior_distance_mm", c.interior_distance_mm},
            {"deposited_volume_mm3", c.deposited_volume_mm3},
            {"sprayed_volume_mm3", c.sprayed_volume_mm3},
            {"transfer_share", c.sprayed_volume_mm3 > 0 ? json(c.deposited_volume_mm3 / c.sprayed_volume_mm3) : json(nullptr)},
            {"spray_time_s", c.spray_time_s},
            {"gun_samples", c.gun_samples},
            {"rim_points", c.rim_points},
            {"off_surface_points", c.off_surface_points},
            {"occluded_pairs", c.occluded_pairs}};
  if (model.kind == SprayModelKind::beta)
    j["radius_mm"] = model.radius_mm, j["beta"] = model.beta;
  else
    j["axes_mm"] = {model.semi_axis_y_mm, model.semi_axis_x_mm}, j["beta1"] = model.beta1, j["beta2"] = model.beta2;
  return j.dump(2);
}

std::string toolPathToCsv(const ToolPath& path) {
  std::string out = "pass,index,kind,x,y,z,surface_x,surface_y,surface_z,normal_x,normal_y,normal_z,qw,qx,qy,qz,spray,on_part\n";
  for (std::size_t p = 0; p < path.passes.size(); ++p) {
    const Pass& pass = path.passes[p];
    for (std::size_t i = 0; i < pass.waypoints.size(); ++i) {
      const Waypoint& w = pass.waypoints[i];
      out += fmt::format(
          "{},{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.9f},{:.9f},{:.9f},{:.9f},{:.9f},{:.9f},{:.9f},{},{}\n", p, i,
          passKindName(pass.kind), w.position.x(), w.position.y(), w.position.z(), w.surface_point.x(), w.surface_point.y(),
          w.surface_point.z(), w.normal.x(), w.normal.y(), w.normal.z(), w.orientation.w(), w.orientation.x(), w.orientation.y(),
          w.orientation.z(), w.spray ? 1 : 0, w.on_part ? 1 : 0);
    }
  }
  return out;
}

}  // namespace spraypath
