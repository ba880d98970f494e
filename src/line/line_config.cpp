#include "spraypath/line_config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath {

namespace fs = std::filesystem;
using json = nlohmann::json;

void LineConfig::validate() const {
  if (sensor_sources.empty()) source.validate();
  for (const SensorSource& s : sensor_sources) s.source.validate();
  if (!sensor_sources.empty() && (!line.rig || line.rig->sensors.size() != sensor_sources.size()))
    throw Error(ErrorKind::usage, "line: every sensor of scan.sensors needs its source");
  line.validate();
  plan.validate();
  if (!plan.scan_gaps.empty())
    throw Error(ErrorKind::usage,
                "line: plan.scan_gaps is each part's own (its frames_missing_in_part, found while scanning): leave it out of "
                "the line config");
  if (output.program) output.program->validate();
  if (conveyor) conveyor->validate();
  if (output.track_conveyor && !conveyor)
    throw Error(ErrorKind::usage, "line: output.program.tracking \"conveyor\" needs the \"conveyor\" block (docs/conveyor.md)");
  if (conveyor && !(conveyor->speed_mm_s > 0))
    throw Error(ErrorKind::usage,
                "line: the conveyor's start window needs the belt speed (conveyor.speed_mm_s or scan.speed_mm_s)");
  if (output.folder.empty()) throw Error(ErrorKind::usage, "line: output.folder must not be empty");
  if (!(stall_timeout_s > 0) || !std::isfinite(stall_timeout_s))
    throw Error(ErrorKind::usage, fmt::format("line: source.stall_timeout_s must be > 0, got {}", stall_timeout_s));
  if (workers < 1 || workers > 16)
    throw Error(ErrorKind::usage, fmt::format("line: workers must be in [1, 16], got {}", workers));
  const bool from_file = std::any_of(sensor_sources.begin(), sensor_sources.end(),
                                     [](const SensorSource& s) { return s.source.kind == SourceOptions::Kind::file; }) ||
                         (sensor_sources.empty() && source.kind == SourceOptions::Kind::file);
  if (from_file && realtime && !(line.scan.rate_hz > 0))
    throw Error(ErrorKind::usage, "line: replaying a file in real time needs scan.rate_hz > 0");
}

namespace {

// Ranges of the table, as the options schema writes them.
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr OptionRange gt(double a) { return {a, kInf, true, false}; }
constexpr OptionRange ge(double a) { return {a, kInf, false, false}; }
constexpr OptionRange in(double a, double b) { return {a, b, false, false}; }
constexpr OptionRange finite() { return {}; }

fs::path resolvePath(const std::string& p, const fs::path& base) {
  const fs::path path(p);
  return path.is_absolute() || base.empty() ? path : base / path;
}

json frameJson(const Frame6& f) { return json::array({f.x, f.y, f.z, f.rx, f.ry, f.rz}); }
Frame6 frameOf(const ConfigValue& v) {
  const auto f = v.numbers(6);
  return {f[0], f[1], f[2], f[3], f[4], f[5]};
}
// An output number given as a number or as text (a signal name): its text.
std::string signalOf(const ConfigValue& v) { return v.isNumber() ? std::to_string(v.integer()) : v.text(); }

// The sub-structs the program and conveyor blocks fill (made when their block is read).
ExportOptions& program(LineConfig& c) { return c.output.program ? *c.output.program : c.output.program.emplace(); }
ConveyorOptions& conveyor(LineConfig& c) { return c.conveyor ? *c.conveyor : c.conveyor.emplace(); }
const ExportOptions& program(const LineConfig& c) {
  static const ExportOptions none;
  return c.output.program ? *c.output.program : none;
}
const ConveyorOptions& conveyor(const LineConfig& c) {
  static const ConveyorOptions none;
  return c.conveyor ? *c.conveyor : none;
}

struct Entry {
  LineConfigKey key;
  json (*get)(const LineConfig&);
  void (*set)(LineConfig&, const ConfigValue&, const fs::path& base);
};

// One number member, of the block's struct reached by `at`.
#define LINE_NUMBER(block, key, at, member, range, help)                                            \
  Entry {                                                                                           \
    {block, {key, "", false, help, range}}, [](const LineConfig& c) { return json(at(c).member); }, \
        [](LineConfig& c, const ConfigValue& v, const fs::path&) { at(c).member = v.number(); }     \
  }
#define LINE_INTEGER(block, key, at, member, range, help)                                           \
  Entry {                                                                                           \
    {block, {key, "", false, help, range}}, [](const LineConfig& c) { return json(at(c).member); }, \
        [](LineConfig& c, const ConfigValue& v, const fs::path&) { at(c).member = v.integer(); }    \
  }
#define LINE_COUNT(block, key, at, member, range, help)                                             \
  Entry {                                                                                           \
    {block, {key, "", false, help, range}}, [](const LineConfig& c) { return json(at(c).member); }, \
        [](LineConfig& c, const ConfigValue& v, const fs::path&) { at(c).member = v.count(); }      \
  }
#define LINE_SWITCH(block, key, at, member, help)                                                \
  Entry {                                                                                        \
    {block, {key, "", true, help}}, [](const LineConfig& c) { return json(at(c).member); },      \
        [](LineConfig& c, const ConfigValue& v, const fs::path&) { at(c).member = v.boolean(); } \
  }

// scan.sensors: the rig (as a rig file has it) with each sensor's source block.
json sensorsJson(const LineConfig& c);
void readSensors(LineConfig& c, const ConfigValue& v, const fs::path& base);

// The blocks' structs.
LineConfig& top(LineConfig& c) { return c; }
const LineConfig& top(const LineConfig& c) { return c; }
SourceOptions& source(LineConfig& c) { return c.source; }
const SourceOptions& source(const LineConfig& c) { return c.source; }
ScanOptions& scan(LineConfig& c) { return c.line.scan; }
const ScanOptions& scan(const LineConfig& c) { return c.line.scan; }
LineOptions& separation(LineConfig& c) { return c.line; }
const LineOptions& separation(const LineConfig& c) { return c.line; }
LineOutputOptions& output(LineConfig& c) { return c.output; }
const LineOutputOptions& output(const LineConfig& c) { return c.output; }

const std::vector<Entry>& table() {
  static const std::vector<Entry> entries = {
      // The top level (its blocks are read by readBlock).
      LINE_COUNT("", "workers", top, workers, in(1, 16),
                 "planning threads: two plan a part that ends while another is planning beside it"),
      Entry{{"", {"threads", "", false, "each worker's planning threads (0: all cores)", in(0, 1024)}},
            [](const LineConfig& c) { return json(c.plan.threads); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) { c.plan.threads = v.integer(); }},
      Entry{{"", {"robot", "", false, "the robot model file (robots/*.json): every part checked on it and timed"}},
            [](const LineConfig&) { return json(nullptr); },
            [](LineConfig& c, const ConfigValue& v, const fs::path& base) {
              c.plan.robot = readRobotModel(resolvePath(v.text(), base));
            }},
      Entry{{"", {"brushes", "", false, "a brush table, or the file that holds one (docs/brushes.md)"}},
            [](const LineConfig&) { return json(nullptr); },
            [](LineConfig& c, const ConfigValue& v, const fs::path& base) {
              c.plan.brushes = brushTableFromJson(v.isString() ? readAll(resolvePath(v.text(), base)) : v.json());
            }},
      // Where the profiles come from.
      Entry{{"source", {"type", "", false, "\"file\", \"stdin\" or \"tcp\""}},
            [](const LineConfig& c) {
              return json(c.source.kind == SourceOptions::Kind::file  ? "file"
                          : c.source.kind == SourceOptions::Kind::tcp ? "tcp"
                                                                      : "stdin");
            },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) {
              if (v.is("file"))
                c.source.kind = SourceOptions::Kind::file;
              else if (v.is("stdin"))
                c.source.kind = SourceOptions::Kind::stdin_stream;
              else if (v.is("tcp"))
                c.source.kind = SourceOptions::Kind::tcp;
              else
                v.bad("file, stdin or tcp");
            }},
      Entry{{"source", {"format", "", false, "\"csv\" (profile CSV) or \"binary\" (binary frames)"}},
            [](const LineConfig& c) { return json(c.format == FrameDecoder::Format::csv ? "csv" : "binary"); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) {
              if (v.is("csv"))
                c.format = FrameDecoder::Format::csv;
              else if (v.is("binary"))
                c.format = FrameDecoder::Format::binary;
              else
                v.bad("csv or binary");
            }},
      Entry{{"source", {"path", "", false, "file: the recorded stream (relative to the config file)"}},
            [](const LineConfig& c) { return json(c.source.path.string()); },
            [](LineConfig& c, const ConfigValue& v, const fs::path& base) { c.source.path = resolvePath(v.text(), base); }},
      LINE_SWITCH("source", "realtime", top, realtime, "file: frames released at the recorded rate (scan.rate_hz)"),
      Entry{{"source", {"host", "", false, "tcp: the address to connect to, or to listen on"}},
            [](const LineConfig& c) { return json(c.source.host); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) { c.source.host = v.text(); }},
      LINE_INTEGER("source", "port", source, port, in(0, 65535), "tcp: the port (listen: 0 picks a free one)"),
      LINE_SWITCH("source", "listen", source, listen, "tcp: wait for the sender to connect"),
      LINE_SWITCH("source", "reconnect", source, reconnect, "tcp: after a disconnect, connect (or accept) again"),
      LINE_NUMBER("source", "reconnect_interval_s", source, reconnect_interval_s, gt(0),
                  "tcp: the wait between connection attempts, s"),
      LINE_NUMBER("source", "stall_timeout_s", top, stall_timeout_s, gt(0), "no bytes for this long is logged as a stall, s"),
      // The sensor.
      LINE_NUMBER("scan", "sensor_height_mm", scan, sensor_height_mm, gt(0), "the sensor above the belt (paper eq. 1), mm"),
      LINE_NUMBER("scan", "speed_mm_s", scan, speed_mm_s, gt(0), "the belt speed (eq. 2), mm/s"),
      LINE_NUMBER("scan", "rate_hz", scan, rate_hz, gt(0), "the frame rate (eq. 2), Hz"),
      LINE_NUMBER("scan", "pitch_mm_per_frame", scan, pitch_mm_per_frame, ge(0),
                  "encoder pitch, mm per frame (> 0 replaces speed / rate)"),
      LINE_NUMBER("scan", "min_range_mm", scan, min_range_mm, ge(0), "samples nearer the sensor are out of range, mm"),
      LINE_NUMBER("scan", "max_range_mm", scan, max_range_mm, ge(0), "samples farther are out of range, mm (0: no limit)"),
      Entry{{"scan", {"extrinsic", "", false, "the sensor-to-base transform, 16 numbers row-major, or null (eq. 1)", finite()}},
            [](const LineConfig& c) {
              if (!c.line.scan.extrinsic) return json(nullptr);
              json m = json::array();
              for (int i = 0; i < 16; ++i) m.push_back((*c.line.scan.extrinsic)(i / 4, i % 4));
              return m;
            },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) {
              if (v.isNull()) {
                c.line.scan.extrinsic.reset();
                return;
              }
              const auto m = v.numbers(16);
              Eigen::Matrix4d t;
              for (int i = 0; i < 16; ++i) t(i / 4, i % 4) = m[static_cast<std::size_t>(i)];
              c.line.scan.extrinsic = t;
            }},
      Entry{{"scan",
             {"sensors", "", false,
              "several line sensors on one encoder, merged by frame counter: [{name, pose [X,Y,Z,RX,RY,RZ] or extrinsic "
              "(16), min_range_mm, max_range_mm, fov_mm, source: {type, path, format, host, port, listen, reconnect, "
              "reconnect_interval_s}}, ...] (docs/line.md, \"A rig\"); null: the one sensor of this block",
              finite()}},
            [](const LineConfig& c) { return sensorsJson(c); },
            [](LineConfig& c, const ConfigValue& v, const fs::path& base) { readSensors(c, v, base); }},
      // Part separation.
      LINE_NUMBER("separation", "belt_height_mm", separation, belt_height_mm, finite(),
                  "the belt's height in the base frame, mm"),
      LINE_NUMBER("separation", "belt_tolerance_mm", separation, belt_tolerance_mm, gt(0),
                  "points up to this above the belt are belt, mm"),
      LINE_NUMBER("separation", "gap_mm", separation, gap_mm, gt(0),
                  "a part is complete once this much belt has passed without its points, mm"),
      LINE_NUMBER("separation", "end_on_belt_mm", separation, end_on_belt_mm, ge(0),
                  "or once this much belt is seen right across it, mm (0: gap_mm alone)"),
      LINE_NUMBER("separation", "side_gap_mm", separation, side_gap_mm, gt(0),
                  "part points closer than this across the belt belong to one part, mm"),
      LINE_NUMBER("separation", "max_length_mm", separation, max_length_mm, gt(0),
                  "a part longer than this along the belt is cut here, with a warning, mm"),
      LINE_NUMBER("separation", "edge_margin_mm", separation, edge_margin_mm, ge(0),
                  "a part this close to the scan's side edge is flagged, mm"),
      LINE_COUNT("separation", "min_points", separation, min_points, ge(1), "parts with fewer points are debris"),
      Entry{{"separation", {"neighbours_while_scanning", "", true, "find isolated points and pieces profile by profile"}},
            [](const LineConfig& c) { return json(c.line.neighbours.has_value()); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) {
              if (!v.boolean())
                c.line.neighbours.reset();
              else if (!c.line.neighbours)
                c.line.neighbours.emplace();
            }},
      Entry{{"separation", {"boundary_while_scanning", "", true, "find the boundary verdicts profile by profile"}},
            [](const LineConfig& c) { return json(c.line.boundary.has_value()); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) {
              if (!v.boolean())
                c.line.boundary.reset();
              else if (!c.line.boundary)
                c.line.boundary.emplace();
            }},
      LINE_COUNT("separation", "index_block_points", separation, index_block_points, ge(0),
                 "a part's k-d index is built in blocks of this many points while it is scanned (0: off)"),
      // What is written.
      Entry{{"output", {"folder", "", false, "parts go to FOLDER/000001/, FOLDER/000002/, ... (relative to the config file)"}},
            [](const LineConfig& c) { return json(c.output.folder.string()); },
            [](LineConfig& c, const ConfigValue& v, const fs::path& base) { c.output.folder = resolvePath(v.text(), base); }},
      Entry{{"output", {"events", "", false, "the JSON-lines event log (\"\": FOLDER/events.jsonl, \"-\": standard output)"}},
            [](const LineConfig& c) { return json(c.output.events.string()); },
            [](LineConfig& c, const ConfigValue& v, const fs::path& base) {
              const std::string e = v.text();
              c.output.events = e == "-" ? fs::path("-") : resolvePath(e, base);
            }},
      LINE_SWITCH("output", "save_cloud", output, save_cloud, "also each part's cloud (cloud.ply)"),
      LINE_SWITCH("output", "csv", output, csv, "also toolpath.csv (one row per waypoint)"),
      // The robot program of every part (the block given: a program is written).
      Entry{{"output.program", {"format", "", false, "rapid, krl, urscript, fanuc-ls, poses-yaml or csv (required)"}},
            [](const LineConfig& c) { return json(toString(program(c).format)); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) {
              const auto f = parseProgramFormat(v.text());
              if (!f) v.bad("rapid, krl, urscript, fanuc-ls, poses-yaml or csv");
              program(c).format = *f;
            }},
      Entry{{"output.program", {"tracking", "", false, "\"static\", or \"conveyor\": the program follows the part on the belt"}},
            [](const LineConfig& c) { return json(c.output.track_conveyor ? "conveyor" : "static"); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) {
              if (!v.is("static") && !v.is("conveyor")) v.bad("static or conveyor");
              c.output.track_conveyor = v.is("conveyor");
            }},
      Entry{{"output.program",
             {"work_frame", "", false, "spraypath's base frame in the robot base [X, Y, Z, RX, RY, RZ], mm, deg"}},
            [](const LineConfig& c) { return frameJson(program(c).work_frame); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) { program(c).work_frame = frameOf(v); }},
      Entry{{"output.program", {"tool_frame", "", false, "the gun tip in the robot flange frame [X, Y, Z, RX, RY, RZ]"}},
            [](const LineConfig& c) { return frameJson(program(c).tool_frame); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) { program(c).tool_frame = frameOf(v); }},
      Entry{{"output.program",
             {"home", "", false, "the home pose in the work frame [X, Y, Z, RX, RY, RZ] (default: above the path)"}},
            [](const LineConfig& c) { return program(c).home ? frameJson(*program(c).home) : json(nullptr); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) { program(c).home = frameOf(v); }},
      LINE_NUMBER("output.program", "speed_mm_s", program, speed_mm_s, ge(0), "spray speed, mm/s (0: the tool path's)"),
      LINE_NUMBER("output.program", "travel_speed_mm_s", program, travel_speed_mm_s, gt(0),
                  "approach, retract and moves between passes, mm/s"),
      LINE_NUMBER("output.program", "zone_mm", program, zone_mm, in(0, 200), "blending, mm (0: exact stops)"),
      LINE_NUMBER("output.program", "clearance_mm", program, clearance_mm, ge(0),
                  "approach and retract distance (back along the spray axis, up for a gun turned over 60° from down), mm"),
      Entry{{"output.program", {"gun_output", "", false, "the gun signal: a RAPID name, or an output number (KRL, FANUC, UR)"}},
            [](const LineConfig& c) { return json(program(c).gun_output); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) { program(c).gun_output = signalOf(v); }},
      Entry{{"output.program", {"brush_output", "", false, "the brush number output: a RAPID group name, or a number"}},
            [](const LineConfig& c) { return json(program(c).brush_output); },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) { program(c).brush_output = signalOf(v); }},
      LINE_COUNT("output.program", "max_targets", program, max_targets, ge(0),
                 "targets per KRL module / FANUC program before splitting (0: the format's)"),
      // The conveyor.
      LINE_NUMBER("conveyor", "sync_distance_mm", conveyor, sync_distance_mm, ge(0),
                  "belt travel from the laser line to the sync point, mm"),
      LINE_NUMBER("conveyor", "counts_per_mm", conveyor, counts_per_mm, gt(0), "encoder counts per mm of belt travel"),
      LINE_NUMBER("conveyor", "speed_mm_s", conveyor, speed_mm_s, ge(0),
                  "belt speed for the start window, mm/s (0: scan.speed_mm_s)"),
      Entry{{"conveyor",
             {"window_mm", "", false, "[start, end]: where the robot picks the part up and must have finished, mm", finite()}},
            [](const LineConfig& c) {
              return json::array({conveyor(c).window_start_mm, conveyor(c).window_end_mm});
            },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) {
              const auto w = v.numbers(2);
              conveyor(c).window_start_mm = w[0], conveyor(c).window_end_mm = w[1];
            }},
      Entry{{"conveyor",
             {"frame", "", false, "the controller's conveyor base frame in the robot base [X, Y, Z, RX, RY, RZ]", finite()}},
            [](const LineConfig& c) {
              return conveyor(c).frame ? frameJson(Frame6::fromIsometry(*conveyor(c).frame)) : json(nullptr);
            },
            [](LineConfig& c, const ConfigValue& v, const fs::path&) { conveyor(c).frame = frameOf(v).isometry(); }},
      LINE_INTEGER("conveyor", "unit", conveyor, unit, ge(1), "which conveyor (ABB CNV<n>, KUKA conveyor n, FANUC schedule n)"),
      LINE_INTEGER("conveyor", "part_input", conveyor, part_input, ge(1),
                   "the KRL $IN / FANUC DI number that says the part is at the pickup position"),
  };
  return entries;
}

#undef LINE_NUMBER
#undef LINE_INTEGER
#undef LINE_COUNT
#undef LINE_SWITCH

const Entry* find(std::string_view block, std::string_view key) {
  for (const Entry& e : table())
    if (e.key.block == block && e.key.spec.key == key) return &e;
  return nullptr;
}

// Reads the keys of `block` from `j`; `where` names the block in messages ("line config: 'scan"
// -> "line config: 'scan.rate_hz'").
void readBlock(const json& j, std::string_view block, const std::string& where, LineConfig& c, const fs::path& base);

// A block inside the top level or the output block, read on its own.
bool readSubBlock(std::string_view block, const std::string& key, const json& v, LineConfig& c, const fs::path& base) {
  if (block.empty() && (key == "source" || key == "scan" || key == "separation" || key == "output" || key == "conveyor")) {
    if (key == "conveyor") (void)conveyor(c);
    readBlock(v, key, "line config: '" + key, c, base);
  } else if (block.empty() && key == "plan") {
    c.plan = planOptionsFromJson(v.dump(), c.plan);
  } else if (block == "output" && key == "program") {
    if (v.is_null()) {
      c.output.program.reset();
      return true;
    }
    c.output.program.emplace();
    readBlock(v, "output.program", "line config: 'output.program", c, base);
    if (!v.contains("format"))
      throw Error(ErrorKind::usage,
                  "line config: output.program needs a format (rapid, krl, urscript, fanuc-ls, poses-yaml or csv)");
  } else {
    return false;
  }
  return true;
}

void readBlock(const json& j, std::string_view block, const std::string& where, LineConfig& c, const fs::path& base) {
  const std::string name = block.empty() ? std::string("(top level)") : std::string(block);
  if (!j.is_object()) throw Error(ErrorKind::usage, fmt::format("line config: '{}' must be a JSON object", name));
  for (const auto& [key, v] : j.items()) {
    if (readSubBlock(block, key, v, c, base)) continue;
    const Entry* e = find(block, key);
    if (!e)
      throw Error(ErrorKind::usage,
                  fmt::format("line config: unknown key '{}.{}' (docs/line.md lists them, `spraypath docs line`)", name, key));
    e->set(c,
           ConfigValue(v.dump(), block.empty() ? fmt::format("line config: '{}'", key) : fmt::format("{}.{}'", where, key),
                       e->key.spec.range),
           base);
  }
}

json sensorsJson(const LineConfig& c) {
  if (c.sensor_sources.empty()) return nullptr;
  json sensors = json::parse(scanRigToJson(*c.line.rig))["sensors"];
  for (std::size_t k = 0; k < sensors.size(); ++k) {
    LineConfig one;
    one.source = c.sensor_sources[k].source, one.format = c.sensor_sources[k].format;
    json& src = sensors[k]["source"] = json::object();
    for (const Entry& e : table()) {
      if (e.key.block != "source" || e.key.spec.key == "realtime" || e.key.spec.key == "stall_timeout_s") continue;
      const json value = e.get(one);
      if (!(value.is_string() && value.get<std::string>().empty())) src[std::string(e.key.spec.key)] = value;
    }
  }
  return sensors;
}

void readSensors(LineConfig& c, const ConfigValue& v, const fs::path& base) {
  c.sensor_sources.clear();
  c.line.rig.reset();
  if (v.isNull()) return;
  json sensors = json::parse(v.json());
  if (!sensors.is_array() || sensors.empty()) v.bad("an array of sensors, each with its source");
  for (std::size_t k = 0; k < sensors.size(); ++k) {
    json& s = sensors[k];
    const std::string where = fmt::format("line config: 'scan.sensors[{}].source", k);
    if (!s.is_object() || !s.contains("source"))
      throw Error(ErrorKind::usage, fmt::format("line config: scan.sensors[{}] needs its source (a source block)", k));
    for (const char* shared : {"realtime", "stall_timeout_s"})
      if (s["source"].is_object() && s["source"].contains(shared))
        throw Error(
            ErrorKind::usage,
            fmt::format("line config: scan.sensors[{}].source.{}: give it once, in the top-level source block", k, shared));
    LineConfig one;
    readBlock(s["source"], "source", where, one, base);
    c.sensor_sources.push_back({one.source, one.format});
    s.erase("source");
  }
  c.line.rig = scanRigFromJson(json{{"sensors", sensors}}.dump());
}

// The blocks' defaults, with a program and a conveyor, for the docs.
LineConfig withEveryBlock() {
  LineConfig c;
  c.output.program.emplace();
  c.conveyor.emplace();
  return c;
}

}  // namespace

const std::vector<LineConfigKey>& lineConfigKeys() {
  static const std::vector<LineConfigKey> keys = [] {
    std::vector<LineConfigKey> k;
    for (const Entry& e : table()) k.push_back(e.key);
    return k;
  }();
  return keys;
}

std::string lineConfigTableMarkdown() {
  auto cell = [](std::string_view text) {
    std::string out;
    for (const char ch : text) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
    return out;
  };
  const LineConfig defaults = withEveryBlock();
  std::string t;
  std::string_view block = "(none yet)";
  for (const Entry& e : table()) {
    if (e.key.block != block) {
      block = e.key.block;
      t += fmt::format("{}#### {}\n\n| key | default | accepts | meaning |\n|---|---|---|---|\n", t.empty() ? "" : "\n",
                       block.empty() ? "top level" : fmt::format("`{}`", block));
    }
    const PlanOptionSpec& s = e.key.spec;
    const bool any = !std::isfinite(s.range.min) && !std::isfinite(s.range.max);
    t += fmt::format("| `{}` | `{}` | {} | {} |\n", s.key, cell(e.get(defaults).dump()),
                     s.is_switch ? "true, false"
                     : any       ? "—"
                                 : cell(s.range.text()),
                     cell(s.help));
  }
  return t;
}

std::string lineConfigToJson(const LineConfig& c) {
  nlohmann::ordered_json j;
  j["plan"] = json::parse(planOptionsToJson(c.plan));
  for (const Entry& e : table()) {
    const std::string_view block = e.key.block;
    if ((block == "output.program" && !c.output.program) || (block == "conveyor" && !c.conveyor)) continue;
    const json v = e.get(c);
    if (v.is_null() && e.key.spec.key != "extrinsic") continue;  // a file read in (robot, brushes), or a default home
    if (v.is_string() && v.get<std::string>().empty() && (e.key.spec.key == "path" || e.key.spec.key == "events")) continue;
    if (block.empty())
      j[std::string(e.key.spec.key)] = v;
    else if (block == "output.program")
      j["output"]["program"][std::string(e.key.spec.key)] = v;
    else
      j[std::string(block)][std::string(e.key.spec.key)] = v;
  }
  return j.dump(2);
}

LineConfig parseLineConfig(std::string_view text, const fs::path& base_dir) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::usage, fmt::format("line config is not valid JSON: {}", e.what()));
  }
  LineConfig c;
  readBlock(j, "", "", c, base_dir);
  if (c.conveyor && !(c.conveyor->speed_mm_s > 0)) c.conveyor->speed_mm_s = c.line.scan.speed_mm_s;  // the scan's belt speed
  if (c.output.program) {  // the plan checks (and times) the moves the program makes
    c.plan.motion = c.output.program->motion();
    c.plan.cycle.zone_mm = c.output.program->zone_mm;
    c.output.program->robot = c.plan.robot;      // with a robot: its configurations in every target, its frames
    c.output.program->brushes = c.plan.brushes;  // the programs switch the brushes the film was figured with
  }
  c.validate();
  return c;
}

ConveyorOptions conveyorOptionsFromJson(std::string_view text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::usage, fmt::format("conveyor file is not valid JSON: {}", e.what()));
  }
  LineConfig c;
  (void)conveyor(c);
  readBlock(j, "conveyor", "line config: 'conveyor", c, {});
  c.conveyor->validate();
  return *c.conveyor;
}

}  // namespace spraypath
