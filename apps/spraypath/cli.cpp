// Pieces the commands share: argument parsing, the stage table, the plan options schema's and the robot-program
// flags, the film, program and report writers.
#include "cli.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <sstream>

#include "spraypath/heatmap.hpp"
#include "spraypath/io.hpp"
#include "spraypath/line_runner.hpp"
#if SPRAYPATH_HAS_REPORT
#include "spraypath/report.hpp"
#endif

namespace spraypath::cli {

void usageError(const std::string& m) { throw sp::Error(sp::ErrorKind::usage, m); }

std::vector<double> parseList(const std::string& text, std::size_t expected, const char* what) {
  std::vector<double> v;
  std::string item;
  std::stringstream ss(text);
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      usageError(fmt::format("{}: '{}' is not a number", what, item));
    }
  }
  if (v.size() != expected) usageError(fmt::format("{}: expected {} comma-separated numbers, got {}", what, expected, v.size()));
  return v;
}

void printStages(const std::vector<sp::StageReport>& stages) { fmt::print("{}", sp::stageTable(stages)); }

sp::WriteOptions outputOptions(const std::string& encoding, const std::string& units) {
  sp::WriteOptions o;
  o.units = sp::parseUnits(units);
  if (encoding.empty()) return o;
  if (encoding == "ascii")
    o.encoding = sp::Encoding::ascii;
  else if (encoding == "binary")
    o.encoding = sp::Encoding::binary;
  else if (encoding == "binary_big_endian")
    o.encoding = sp::Encoding::binary_big_endian;
  else if (encoding == "binary_compressed")
    o.encoding = sp::Encoding::binary_compressed;
  else
    usageError(fmt::format("unknown --encoding '{}'", encoding));
  return o;
}

// "auto", "none" or a plane height in mm, as --background takes it.
void parseBackground(const std::string& text, sp::BackgroundOptions& bg) {
  if (text == "none")
    bg.mode = sp::BackgroundMode::none;
  else if (text == "auto")
    bg.mode = sp::BackgroundMode::automatic;
  else {
    bg.mode = sp::BackgroundMode::height;
    bg.height_mm = parseList(text, 1, "--background (auto, none or a height in mm)")[0];
  }
}

// ---- flags of the plan options schema (plan, and the spray model in simulate) -------------------

void addSchemaFlags(CLI::App* c, std::deque<SchemaFlag>& flags, bool (*wanted)(const sp::PlanOptionSpec&)) {
  const sp::PlanOptions defaults;
  for (const sp::PlanOptionSpec& spec : sp::planOptionSpecs()) {
    if (spec.flag.empty() || !wanted(spec)) continue;
    SchemaFlag& f = flags.emplace_back();
    f.spec = &spec;
    const std::string help =
        fmt::format("{} (config {}; default {})", spec.describe(), spec.key, sp::planOptionValue(defaults, spec.key));
    const std::string flag(spec.flag);
    f.option = spec.is_switch ? c->add_flag(flag + ",!--no-" + flag.substr(2), f.on, help) : c->add_option(flag, f.text, help);
  }
}

void applySchemaFlags(const std::deque<SchemaFlag>& flags, sp::PlanOptions& o) {
  for (const SchemaFlag& f : flags)
    if (f.option->count() > 0)
      sp::setPlanOption(o, f.spec->key, f.spec->is_switch ? (f.on ? "true" : "false") : sp::cliValueToJson(f.text),
                        f.option->get_name());
}

void printDiagnostics(const sp::Diagnostics& diagnostics) {
  for (const auto& d : diagnostics) fmt::print(stderr, "spraypath: warning: {} [{}]\n", d.message, sp::toString(d.code));
}

void printCoating(const sp::CoatingResult& c, const sp::SprayModel& m) {
  fmt::print("{:<10} {:>9} {:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>12}\n", "film", "mean um", "std um", "CV %", "min um", "max um",
             "+-10 %", "<50 %", "area mm2");
  for (const auto& [name, f] : {std::pair<const char*, const sp::CoatingFigures&>{"surface", c.surface},
                                {"interior", c.interior_figures},
                                {"walls", c.walls}})
    if (f.points == 0 && std::string_view(name) == "walls")
      continue;              // no wall: no row
    else if (f.points == 0)  // no figure over an empty set
      fmt::print("{:<10} {:>9} {:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>12}\n", name, "–", "–", "–", "–", "–", "–", "–", "–");
    else
      fmt::print("{:<10} {:>9.2f} {:>8.2f} {:>7} {:>8.2f} {:>8.2f} {:>8.1f} {:>8.1f} {:>12.0f}\n", name, f.mean_um, f.std_um,
                 f.mean_um > 0 ? fmt::format("{:.2f}", 100 * f.cv) : "–", f.min_um, f.max_um, 100 * f.within_10pct,
                 100 * f.below_50pct, f.area_mm2);
  fmt::print(
      "{} footprint, {} ml/min; reference {:.2f} um; interior beyond {:.1f} mm of the rim; paint sprayed {:.2f} ml, "
      "on the part {:.2f} ml ({} %), gun on {:.2f} s\n",
      sp::toString(m.kind), m.deposition_rate_ml_min, c.surface.reference_um, c.interior_distance_mm, c.sprayed_volume_mm3 / 1000,
      c.deposited_volume_mm3 / 1000,
      c.sprayed_volume_mm3 > 0 ? fmt::format("{:.1f}", 100 * c.deposited_volume_mm3 / c.sprayed_volume_mm3) : "–",
      c.spray_time_s);
}

// Writes the cloud with its `thickness` property (µm) and, when asked, the PNG map.
void writeCoatingOutputs(const sp::PointCloud& cloud, const sp::CoatingResult& c, const sp::ToolPath& path,
                         const std::string& ply, const std::string& png, std::vector<sp::StageReport>& stages) {
  const Stopwatch t0;
  if (!ply.empty()) {
    sp::PointCloud out = cloud;
    out.scalars.erase(std::remove_if(out.scalars.begin(), out.scalars.end(), [](const auto& f) { return f.name == "thickness"; }),
                      out.scalars.end());
    out.scalars.push_back({"thickness", c.thickness_um});
    sp::writeCloud(ply, out);
  }
  if (!png.empty()) {
    sp::HeatmapOptions h;
    h.reference_um = c.surface.reference_um;
    const std::vector<std::uint8_t> bytes = sp::encodePng(sp::renderHeatmap(cloud, c.thickness_um, path, h));
    sp::writeFileAtomic(png, std::string(bytes.begin(), bytes.end()));
  }
  if (!ply.empty() || !png.empty())
    stages.push_back({StageId::write_film, t0.ms(), cloud.size(), cloud.size(),
                      ply.empty()   ? png
                      : png.empty() ? ply
                                    : ply + ", " + png});
}

// csv or binary: as given, else from the extension (.spf or .bin: binary).
sp::FrameDecoder::Format streamFormat(const std::string& given, const std::string& file) {
  if (given == "binary") return sp::FrameDecoder::Format::binary;
  if (given == "csv") return sp::FrameDecoder::Format::csv;
  const std::string ext = fs::path(file).extension().string();
  return ext == ".spf" || ext == ".bin" ? sp::FrameDecoder::Format::binary : sp::FrameDecoder::Format::csv;
}

// ---- robot program flags (export and plan --export) -------------------------------------------

void addExportOptions(CLI::App* c, ExportArgs& e, const char* format_flag) {
  e.cmd = c;
  c->add_option(format_flag, e.format, "robot program: rapid, krl, urscript, fanuc-ls, poses-yaml or csv")
      ->check(CLI::IsMember({"rapid", "krl", "urscript", "fanuc-ls", "poses-yaml", "csv"}));
  c->add_option("--work-frame", e.work_frame,
                "spraypath's base frame in the robot base: X,Y,Z,RX,RY,RZ (mm, degrees, R = Rz Ry Rx)");
  c->add_option("--tool-frame", e.tool_frame, "gun tip in the robot flange frame: X,Y,Z,RX,RY,RZ (mm, degrees)");
  c->add_option("--speed", e.speed, "spray speed, mm/s (default: the tool path's speeds)");
  c->add_option("--travel-speed", e.travel, "approach, retract and moves between passes, mm/s (default 500)");
  c->add_option("--zone", e.zone, "blending, mm (default 5; 0: exact stops)");
  c->add_option("--gun-out", e.gun, "gun signal: RAPID name (default doGun), KRL $OUT / FANUC DO number (1), UR output (0)");
  c->add_option("--clearance", e.clearance, "approach and retract distance back along the spray axis, mm (default 100)");
  c->add_option("--home", e.home, "home pose in the work frame X,Y,Z,RX,RY,RZ (default: above the path, gun down)");
  c->add_option("--name", e.name, "program name (default: the output file's stem)");
  c->add_option("--max-targets", e.max_targets, "targets per KRL module / FANUC program before splitting (default 2000 / 1000)");
  c->add_option("--tracking", e.tracking,
                "static (default) or conveyor: the program follows the part on the moving belt (needs --conveyor; README "
                "\"Conveyor tracking\")")
      ->check(CLI::IsMember({"static", "conveyor"}));
  c->add_option("--conveyor", e.conveyor,
                "the line's conveyor, a JSON file with the line config's \"conveyor\" keys (sync_distance_mm, counts_per_mm, "
                "speed_mm_s, window_mm, frame, unit, part_input): the trigger in counts and the start window");
  c->add_option("--brushes", e.brushes,
                "brush table, JSON: {\"brushes\": [{number, name, fluid_ml_min, atomising_air_nl_min, fan_air_nl_min, "
                "voltage_kv}], \"surface\", \"edge\", \"hole_edge\", \"travel\": brush names}: the film at each brush's "
                "flow, the programs switch brushes (README \"Brushes\")");
  c->add_option("--brush-out", e.brush_out,
                "brush number output: RAPID group signal (default goBrush), KRL first of 8 $OUT (9), FANUC GO (1), UR output "
                "integer register (0)");
  c->add_option("--encoder-at-first-frame", e.encoder_mm,
                "belt position of the part's first profile, mm (the base frame's y there): the part's trigger");
}

std::optional<sp::ConveyorOptions> conveyorOf(const ExportArgs& e) {
  if (e.conveyor.empty()) return std::nullopt;
  sp::ConveyorOptions c;
  try {
    c = sp::conveyorOptionsFromJson(sp::readAll(e.conveyor));
  } catch (const sp::Error& x) {
    if (x.kind() != sp::ErrorKind::usage) throw;
    throw sp::Error(sp::ErrorKind::usage, fmt::format("--conveyor {}: {}", e.conveyor, x.what()));
  }
  if (!(c.speed_mm_s > 0))
    usageError(fmt::format("--conveyor {}: give the belt's speed_mm_s (> 0) for the start window", e.conveyor));
  return c;
}

std::optional<sp::BrushTable> brushesOf(const ExportArgs& e) {
  if (e.brushes.empty()) return std::nullopt;
  try {
    return sp::brushTableFromJson(sp::readAll(e.brushes));
  } catch (const sp::Error& x) {
    if (x.kind() != sp::ErrorKind::usage) throw;
    throw sp::Error(sp::ErrorKind::usage, fmt::format("--brushes {}: {}", e.brushes, x.what()));
  }
}

std::optional<sp::PartTrigger> triggerOf(const ExportArgs& e, const std::optional<sp::PartTrigger>& fallback) {
  if (e.cmd->count("--encoder-at-first-frame")) return sp::PartTrigger{0, e.encoder_mm};
  return fallback;
}

sp::Frame6 parseFrame(const std::string& text, const char* flag) {
  const auto v = parseList(text, 6, flag);
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

// The export options the flags give (the program name defaults to the output's stem).
sp::ExportOptions exportOptions(const ExportArgs& e, const std::string& output, const std::optional<sp::RobotModel>& robot,
                                const std::optional<sp::PartTrigger>& trigger) {
  auto given = [&](const char* f) { return e.cmd->count(f) > 0; };
  if (robot && (given("--work-frame") || given("--tool-frame")))
    usageError(
        "with --robot the robot model's base and tool are the work and tool frames: leave out --work-frame and "
        "--tool-frame (or edit the model's \"base\" and \"tool\")");
  sp::ExportOptions o;
  o.robot = robot;
  o.format = sp::parseProgramFormat(e.format).value();  // CLI11 checked the name
  if (given("--work-frame")) o.work_frame = parseFrame(e.work_frame, "--work-frame");
  if (given("--tool-frame")) o.tool_frame = parseFrame(e.tool_frame, "--tool-frame");
  if (given("--home")) o.home = parseFrame(e.home, "--home");
  if (given("--speed")) o.speed_mm_s = e.speed;
  if (given("--travel-speed")) o.travel_speed_mm_s = e.travel;
  if (given("--zone")) o.zone_mm = e.zone;
  if (given("--gun-out")) o.gun_output = e.gun;
  if (given("--clearance")) o.clearance_mm = e.clearance;
  if (given("--max-targets")) o.max_targets = e.max_targets;
  o.brushes = brushesOf(e);
  if (given("--brush-out")) o.brush_output = e.brush_out;
  if (e.tracking == "conveyor") {
    const auto conveyor = conveyorOf(e);
    const auto t = triggerOf(e, trigger);
    if (!conveyor) usageError("--tracking conveyor needs the line's conveyor: --conveyor FILE");
    if (!t)
      usageError("--tracking conveyor needs the part's trigger: --encoder-at-first-frame MM (or a tool path planned with it)");
    o.tracking = sp::ConveyorTracking{*conveyor, *t};
  }
  if (given("--name")) {
    o.name = e.name;
  } else {  // the output's stem, made a valid name
    std::string n;
    for (char c : fs::path(output).stem().string()) n += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    if (n.empty() || !std::isalpha(static_cast<unsigned char>(n[0]))) n = "sp_" + n;
    o.name = n.substr(0, 20);
  }
  o.validate();
  return o;
}

void writeProgram(const sp::ExportResult& r, const sp::ExportOptions& o, const std::string& output, std::size_t waypoints,
                  const sp::Stopwatch& since, std::vector<sp::StageReport>& stages, bool quiet) {
  const fs::path dir = fs::path(output).parent_path();
  for (std::size_t i = 0; i < r.files.size(); ++i)
    sp::writeFileAtomic(i == 0 ? fs::path(output) : dir / r.files[i].name, r.files[i].text);
  stages.push_back(
      {sp::StageId::robot_program, since.ms(), waypoints, r.motions,
       fmt::format("{} ({} file(s), {} module(s), {} gun switches{})", sp::toString(o.format), r.files.size(), r.modules,
                   r.gun_switches, r.configured ? ", configurations of " + o.robot->name : std::string())});
  if (quiet) return;
  fmt::print("robot program ({}): {}{}\n", sp::toString(o.format), output,
             r.files.size() > 1 ? fmt::format(" and {} more file(s) beside it", r.files.size() - 1) : "");
  if (r.joints_as_checked)
    fmt::print("joint values: as its plan checked them on {} ({})\n", o.robot->name, sp::robotFingerprint(*o.robot));
  else if (r.configured)
    fmt::print("joint values: checked afresh on {} ({}): {}\n", o.robot->name, sp::robotFingerprint(*o.robot),
               r.checked_afresh_because);
  if (r.links_checked)
    fmt::print("links: {} clear, closest {:.1f} mm ({}), {:.1f} mm required\n", r.links_checked->links,
               r.links_checked->closest.clearance_mm, r.links_checked->closest.link, r.links_checked->required_mm);
  else if (r.configured && !r.joints_as_checked && !o.robot->links.empty())
    fmt::print("links: not checked\n");
}

void requireReport() {
#if !SPRAYPATH_HAS_REPORT
  throw sp::Error(sp::ErrorKind::usage,
                  "this spraypath was built without the HTML report (SPRAYPATH_BUILD_REPORT=OFF): run 'npm ci' in report/ "
                  "and configure with -DSPRAYPATH_BUILD_REPORT=ON");
#endif
}

void writeReport(const sp::PointCloud& cloud, const std::vector<float>& thickness, const sp::ToolPath& path,
                 const std::string& toolpath_json, const std::string& source, std::size_t max_points, const std::string& output,
                 std::vector<sp::StageReport>& stages) {
  requireReport();
#if SPRAYPATH_HAS_REPORT
  const Stopwatch t0;
  sp::ReportOptions ro;
  if (max_points) ro.max_points = max_points;
  ro.title = "spraypath: " + fs::path(source).filename().string();
  const auto j = nlohmann::json::parse(toolpath_json);
  auto block = [&](const char* key, const char* absent) { return j.contains(key) ? j[key].dump() : std::string(absent); };
  const std::string html = sp::reportHtml(cloud, thickness, path,
                                          {block("parameters", "{}"), block("coating", ""), source, block("diagnostics", "[]"),
                                           block("robot", ""), block("brushes", ""), block("parts", "")},
                                          ro);
  sp::writeFileAtomic(output, html);
  stages.push_back({StageId::report, t0.ms(), cloud.size(), std::min(cloud.size(), ro.max_points),
                    fmt::format("{} ({:.1f} MB)", output, static_cast<double>(html.size()) / 1e6)});
#else
  (void)cloud, (void)thickness, (void)path, (void)toolpath_json, (void)source, (void)max_points, (void)output, (void)stages;
#endif
}

void addCloudOutputOptions(CLI::App* c, std::string& encoding, std::string& units) {
  c->add_option("--encoding", encoding,
                "output encoding: ascii, binary (PLY little endian, PCD binary), binary_big_endian (PLY), "
                "binary_compressed (PCD); default binary")
      ->check(CLI::IsMember({"ascii", "binary", "binary_big_endian", "binary_compressed"}));
  c->add_option("--output-units", units, "units of the written coordinates: mm or m")->check(CLI::IsMember({"mm", "m"}));
}

}  // namespace spraypath::cli
