// Reading a spraypath.toolpath/1 file back (toolpath_io.hpp).
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath {

using json = nlohmann::json;

namespace {

// A tool path document being read: its JSON, and the file's name for every message.
class DocumentReader {
 public:
  DocumentReader(const json& j, std::string_view name) : j_(j), name_(name) {}

  [[noreturn]] void bad(const std::string& m) const { throw Error(ErrorKind::bad_input, fmt::format("{}: {}", name_, m)); }

  // A count: a whole number >= 0 (a float such as 5e89 or a negative one is a malformed file, not a cast).
  [[nodiscard]] std::size_t count(const json& o, const char* key, std::size_t fallback) const {
    const auto it = o.find(key);
    if (it == o.end()) return fallback;
    if (!it->is_number_unsigned()) bad(fmt::format("\"{}\" must be a whole number >= 0, got {}", key, it->dump()));
    return it->get<std::size_t>();
  }

  void read(ToolPathDocument& d) const {
    if (j_.contains("source")) {
      d.source.file = j_["source"].value("file", "");
      d.source.points = count(j_["source"], "points", 0);
      d.source.units = j_["source"].value("units", "mm");
    }
    const std::optional<BrushTable> brushes = brushTable();
    if (j_.contains("trigger")) {
      const json& t = j_["trigger"];
      if (!t.is_object() || !t.contains("belt_mm") || !t["belt_mm"].is_number())
        bad("\"trigger\" must be an object with a number \"belt_mm\"");
      d.trigger = PartTrigger{t.value("frame", std::int64_t{0}), t["belt_mm"].get<double>()};
    }
    if (j_.contains("parameters")) {  // the keys this version knows
      const json known = json::parse(planOptionsToJson(PlanOptions{}));
      json given = json::object();
      for (const auto& [k, v] : j_["parameters"].items())  // a keep-out mask whose file is gone: the path is read without it
        if (known.contains(k) && !(k == "keep_out_mask" && v.is_string() && !std::filesystem::exists(v.get<std::string>())))
          given[k] = v;
      d.options = planOptionsFromJson(given.dump());
      d.point_spacing_mm = j_["parameters"].value("point_spacing_mm", 0.0);
    }
    if (j_.contains("parts") && j_["parts"].is_array()) partFrames(d);
    d.options.brushes = brushes;
    for (const auto& p : j_.at("passes")) d.path.passes.push_back(pass(p));
    verdict(d);
    if (j_.contains("travel")) d.path.travel = TravelPlane{v3(j_["travel"].at("up")), j_["travel"].at("height_mm").get<double>()};
    if (j_.contains("safety") && j_["safety"].contains("belt_plane") && !j_["safety"]["belt_plane"].is_null())
      d.belt = Plane{v3(j_["safety"]["belt_plane"].at("normal")), j_["safety"]["belt_plane"].at("offset_mm").get<double>()};
    if (j_.contains("stages"))
      for (const auto& st : j_["stages"]) d.path.stages.push_back(stage(st));
    diagnostics(d);
    if (j_.contains("robot") && j_["robot"].is_object() && j_["robot"].contains("program") && !j_["robot"]["program"].is_null())
      d.checked_joints = checkedJoints(j_["robot"]["program"]);
  }

 private:
  static Eigen::Vector3d v3(const json& a) { return {a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()}; }

  // The table and its uses, as brushTableFromJson reads them.
  [[nodiscard]] std::optional<BrushTable> brushTable() const {
    if (!j_.contains("brushes")) return std::nullopt;
    const json& b = j_["brushes"];
    if (!b.is_object() || !b.contains("table") || !b.contains("uses") || !b["uses"].is_object())
      bad("\"brushes\" must be an object with \"table\" and \"uses\"");
    json t{{"brushes", b["table"]}};
    for (const auto& [use, name] : b["uses"].items())
      if (name.is_string()) t[use] = name;
    try {
      return brushTableFromJson(t.dump());
    } catch (const Error& e) {
      bad(e.what());
    }
  }

  [[nodiscard]] Pass pass(const json& p) const {
    Pass pass;
    pass.kind = p.value("kind", "surface") == "edge" ? PassKind::edge : PassKind::surface;
    pass.closed = p.value("closed", false);
    pass.hole = p.value("hole", false);
    pass.part = count(p, "part", 1);
    if (pass.part < 1) bad("a pass's \"part\" must be >= 1");
    pass.region = count(p, "region", 0);
    pass.via_home = p.value("via_home", false);
    for (const auto& w : p.at("waypoints")) {
      Waypoint wp;
      wp.position = v3(w.at("position"));
      wp.surface_point = v3(w.at("surface_point"));
      wp.normal = v3(w.at("normal"));
      const auto& q = w.at("orientation");
      wp.orientation =
          Eigen::Quaterniond(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(), q.at(3).get<double>());
      wp.spray = w.value("spray", true);
      wp.on_part = w.value("on_part", true);
      wp.speed_mm_s = w.value("speed_mm_s", 0.0);
      pass.waypoints.push_back(wp);
    }
    return pass;
  }

  // `robot.program`: one row of six joint values (degrees) and a configuration per motion.
  [[nodiscard]] CheckedJoints checkedJoints(const json& p) const {
    CheckedJoints c{p.at("robot").get<std::string>(), p.at("fingerprint").get<std::string>(), {}, std::nullopt};
    const std::size_t n = count(p, "motions", 0);
    const json &q = p.at("joints_deg"), &conf = p.at("configuration");
    if (!q.is_array() || !conf.is_array() || q.size() != n || conf.size() != n)
      bad(fmt::format("\"robot.program\" must hold {} rows of \"joints_deg\" and of \"configuration\"", n));
    for (const json& row : q) {
      Joints& j = c.joints.joints.emplace_back();
      if (!row.is_array() || row.size() != 6) bad("a \"robot.program.joints_deg\" row must hold 6 joint values");
      for (std::size_t k = 0; k < 6; ++k) {
        j[k] = row[k].get<double>() * std::numbers::pi / 180;
        if (!std::isfinite(j[k])) bad("\"robot.program.joints_deg\" holds a value that is not a finite number");
      }
    }
    for (const json& b : conf) {
      if (!b.is_number_unsigned() || b.get<std::size_t>() > 7) bad("a \"robot.program.configuration\" must be 0 to 7");
      c.joints.branch.push_back(b.get<std::uint8_t>());
    }
    for (const json& k : p.at("joint_moves")) {
      c.joints.joint_moves.push_back(k.get<std::size_t>());
      if (c.joints.joint_moves.back() >= n) bad("\"robot.program.joint_moves\" names a motion past its last");
    }
    c.joints.via.assign(n, {});
    c.joints.complete = true;
    if (p.contains("belt") && !p["belt"].is_null()) {  // checked on the moving belt
      const json& b = p["belt"];
      BeltTiming& t = c.belt.emplace();
      t.speed_mm_s = b.at("speed_mm_s").get<double>();
      t.trigger_mm = b.at("trigger_mm").get<double>();
      t.pickup_mm = b.at("pickup_mm").get<double>();
      t.arrival_s = b.at("arrival_s").get<std::vector<double>>();
      if (t.arrival_s.size() != n || !(t.speed_mm_s > 0) || !std::isfinite(t.trigger_mm) || !std::isfinite(t.pickup_mm) ||
          !std::all_of(t.arrival_s.begin(), t.arrival_s.end(), [](double v) { return std::isfinite(v); }))
        bad(fmt::format("\"robot.program.belt\" must hold a belt speed > 0, finite trigger and pickup, and {} arrivals", n));
    }
    return c;
  }

  // Each part's top frame from `parts[]` (a wall region's entry has its own pose: not the part's).
  void partFrames(ToolPathDocument& d) const {
    for (const json& p : j_["parts"]) {
      if (!p.contains("number") || !p.contains("centroid") || !p.contains("slicing_axis") || !p.contains("normal_axis")) continue;
      if (p.contains("region") && p["region"].value("kind", "top") != "top") continue;
      const auto n = p["number"].get<std::size_t>();
      if (n < 1 || n > 100000) bad(fmt::format("part number {} out of range", n));
      PartFrame f;
      f.centroid = v3(p["centroid"]);
      const Eigen::Vector3d e1 = v3(p["slicing_axis"]).normalized(), e3 = v3(p["normal_axis"]).normalized();
      f.axes.col(0) = e1, f.axes.col(2) = e3, f.axes.col(1) = e3.cross(e1).normalized();
      if (d.part_frames.size() < n) d.part_frames.resize(n);
      d.part_frames[n - 1] = f;
    }
  }

  // "safe" and the verdict (a file of an earlier version: an unsafe path's verdict is its "safe").
  void verdict(ToolPathDocument& d) const {
    if (j_.contains("safe")) d.path.safe = j_["safe"].get<bool>();
    if (j_.contains("verdict")) {
      const std::string status = j_["verdict"].at("status").get<std::string>();
      const std::optional<Verdict> v = parseVerdict(status);
      if (!v) bad(fmt::format("unknown verdict '{}'", status));
      d.verdict = *v;
      if (j_["verdict"].contains("message") && j_["verdict"]["message"].is_string())
        d.verdict_message = j_["verdict"]["message"].get<std::string>();
    } else if (d.path.safe && !*d.path.safe) {
      d.verdict = Verdict::unsafe, d.verdict_message = "the tool path failed its clearance check";
    }
  }

  // A stage this version does not know keeps its name in the note.
  [[nodiscard]] StageReport stage(const json& s) const {
    const std::string name = s.value("name", ""), note = s.value("note", "");
    const std::optional<StageId> id = parseStageName(name);
    return {.id = id.value_or(StageId::other),
            .ms = s.value("ms", 0.0),
            .in = count(s, "in", 0),
            .out = count(s, "out", 0),
            .note = id             ? note
                    : note.empty() ? name
                                   : name + ": " + note,
            .beside = s.value("beside", false)};
  }

  // Another version's code: a warning that names it. A file of an earlier version: its warnings.
  void diagnostics(ToolPathDocument& d) const {
    if (j_.contains("diagnostics")) {
      for (const auto& w : j_["diagnostics"]) {
        Diagnostic& x = d.diagnostics.emplace_back();
        const std::string code = w.at("code").get<std::string>();
        const std::optional<DiagnosticCode> known = parseDiagnosticCode(code);
        x.code = known.value_or(DiagnosticCode::warning);
        x.message = known ? w.value("message", "") : fmt::format("[{}] {}", code, w.value("message", ""));
        x.part = count(w, "part", 0);
        if (w.contains("figures"))
          for (const auto& [k, v] : w["figures"].items()) x.figures[k] = v.is_null() ? std::nan("") : v.get<double>();
      }
    } else if (j_.contains("warnings")) {
      for (const auto& w : j_["warnings"]) d.diagnostics.push_back({DiagnosticCode::warning, w.get<std::string>()});
    }
  }

  const json& j_;
  std::string_view name_;
};

}  // namespace

ToolPathDocument parseToolPath(std::string_view text, std::string_view name) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    DocumentReader(j, name).bad(fmt::format("not valid JSON ({})", e.what()));
  }
  const DocumentReader reader(j, name);
  const auto schema = j.is_object() ? j.find("schema") : j.end();
  if (!j.is_object() || schema == j.end() || !schema->is_string() || *schema != "spraypath.toolpath/1")
    reader.bad("not a spraypath.toolpath/1 file (schema key)");
  ToolPathDocument d;
  try {
    reader.read(d);
  } catch (const json::exception& e) {
    reader.bad(fmt::format("malformed tool path ({})", e.what()));
  } catch (const Error& e) {
    reader.bad(fmt::format("invalid parameters ({})", e.what()));
  }
  for (std::size_t p = 0; p < d.path.passes.size(); ++p)
    for (std::size_t i = 0; i < d.path.passes[p].waypoints.size(); ++i) {
      const double v = d.path.passes[p].waypoints[i].speed_mm_s;
      if (!(v >= 0) || !std::isfinite(v))
        reader.bad(fmt::format("pass {} waypoint {}: speed_mm_s {} is not a speed >= 0", p, i, v));
    }
  return d;
}

ToolPathDocument readToolPath(const std::filesystem::path& file) { return parseToolPath(readAll(file), file.string()); }

}  // namespace spraypath
