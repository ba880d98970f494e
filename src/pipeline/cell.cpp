#include "spraypath/cell.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"

namespace spraypath {

namespace {

using json = nlohmann::json;

std::string text(const json& j, const char* key, std::string_view where, bool required) {
  if (!j.contains(key)) {
    if (required) throw Error(ErrorKind::bad_input, fmt::format("{}: '{}' is missing", where, key));
    return {};
  }
  if (!j.at(key).is_string()) throw Error(ErrorKind::bad_input, fmt::format("{}: '{}' must be a string", where, key));
  return j.at(key).get<std::string>();
}

// A robot of the cell: its file (relative to `dir`) with the cell's base in place of its own.
CellRobot robotOf(const json& j, const std::filesystem::path& dir, const std::string& where) {
  if (!j.is_object()) throw Error(ErrorKind::bad_input, fmt::format("{}: must be an object", where));
  CellRobot r;
  r.name = text(j, "name", where, true);
  const std::filesystem::path file = dir / text(j, "robot", where, true);
  json model;
  try {
    model = json::parse(readAll(file));
  } catch (const json::exception& e) {
    throw Error(ErrorKind::bad_input, fmt::format("{}: robot file {}: not JSON: {}", where, file.string(), e.what()));
  }
  if (j.contains("base")) {
    if (!j.at("base").is_object() || !model.is_object())
      throw Error(ErrorKind::bad_input, fmt::format("{}: 'base' must be an object (position_mm, quaternion_wxyz)", where));
    model["base"] = j.at("base");
  }
  r.robot = parseRobotModel(model.dump(), file.string());
  const std::string format = text(j, "format", where, false);
  if (!format.empty()) {
    const std::optional<ProgramFormat> f = parseProgramFormat(format);
    if (!f)
      throw Error(ErrorKind::bad_input,
                  fmt::format("{}: 'format' {} is none of rapid, krl, urscript, fanuc-ls, poses-yaml, csv", where, format));
    r.format = *f;
  }
  r.progress_output = text(j, "progress_output", where, false);
  r.progress_input = text(j, "progress_input", where, false);
  return r;
}

}  // namespace

void Cell::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(clearance_mm >= 0) || !std::isfinite(clearance_mm))
    bad(fmt::format("cell: clearance_mm must be >= 0, got {}", clearance_mm));
  for (const CellRobot& r : robots) {
    const std::string& n = r.name;
    if (!validProgramName(n))
      bad(fmt::format("cell: robot name '{}' must be 1-24 letters, digits or _ and start with a letter (its program's name)", n));
    for (const std::string* s : {&r.progress_output, &r.progress_input})
      if (!std::all_of(s->begin(), s->end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }))
        bad(fmt::format("cell: robot {}: progress signal '{}' must be a signal name or number", n, *s));
    r.robot.validate();
  }
  if (robots[0].name == robots[1].name) bad(fmt::format("cell: the two robots are both named '{}'", robots[0].name));
}

Cell parseCell(std::string_view document, const std::filesystem::path& dir, std::string_view name) {
  json j;
  try {
    j = json::parse(document);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::bad_input, fmt::format("{}: not JSON: {}", name, e.what()));
  }
  if (!j.is_object()) throw Error(ErrorKind::bad_input, fmt::format("{}: a cell file is a JSON object", name));
  const std::string where(name);
  if (text(j, "schema", where, true) != "spraypath.cell/1")
    throw Error(ErrorKind::bad_input, fmt::format("{}: 'schema' must be \"spraypath.cell/1\"", name));
  Cell c;
  c.name = text(j, "name", where, false);
  if (j.contains("clearance_mm")) {
    if (!j.at("clearance_mm").is_number())
      throw Error(ErrorKind::bad_input, fmt::format("{}: 'clearance_mm' must be a number", name));
    c.clearance_mm = j.at("clearance_mm").get<double>();
  }
  if (!j.contains("robots") || !j.at("robots").is_array() || j.at("robots").size() != 2)
    throw Error(ErrorKind::bad_input, fmt::format("{}: 'robots' must be an array of two robots (a cell of two)", name));
  for (std::size_t i = 0; i < 2; ++i) c.robots[i] = robotOf(j.at("robots")[i], dir, fmt::format("{}: robots[{}]", name, i));
  try {
    c.validate();
  } catch (const Error& e) {
    throw Error(ErrorKind::bad_input, fmt::format("{}: {}", name, e.what()));
  }
  return c;
}

Cell readCell(const std::filesystem::path& path) { return parseCell(readAll(path), path.parent_path(), path.string()); }

}  // namespace spraypath
