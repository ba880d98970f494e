#include "spraypath/robot_model.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "spraypath/error.hpp"
#include "spraypath/io.hpp"

namespace spraypath {

namespace {

using json = nlohmann::json;
constexpr double kDeg = std::numbers::pi / 180;

// A number at `key` of `j`, or the error naming where it is missing.
double number(const json& j, const char* key, std::string_view where) {
  if (!j.contains(key) || !j.at(key).is_number())
    throw Error(ErrorKind::bad_input, fmt::format("{}: '{}' must be a number", where, key));
  return j.at(key).get<double>();
}

template <std::size_t N>
std::array<double, N> numbers(const json& j, const char* key, std::string_view where) {
  if (!j.contains(key) || !j.at(key).is_array() || j.at(key).size() != N)
    throw Error(ErrorKind::bad_input, fmt::format("{}: '{}' must be an array of {} numbers", where, key, N));
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!j.at(key)[i].is_number()) throw Error(ErrorKind::bad_input, fmt::format("{}: '{}'[{}] must be a number", where, key, i));
    out[i] = j.at(key)[i].get<double>();
  }
  return out;
}

// A frame: "position_mm" [x, y, z] and "quaternion_wxyz" [w, x, y, z] (normalised), both optional.
Eigen::Isometry3d frame(const json& j, std::string_view where) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (j.contains("position_mm")) {
    const auto p = numbers<3>(j, "position_mm", where);
    t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  }
  if (j.contains("quaternion_wxyz")) {
    const auto q = numbers<4>(j, "quaternion_wxyz", where);
    Eigen::Quaterniond r(q[0], q[1], q[2], q[3]);
    if (!(r.norm() > 1e-9)) throw Error(ErrorKind::bad_input, fmt::format("{}: 'quaternion_wxyz' must not be zero", where));
    t.linear() = r.normalized().toRotationMatrix();
  }
  return t;
}

// The "links" block: {"clearance_mm": mm, "capsules": [{"name", "from", "to", "radius_mm"}]},
// points named as RobotModel::pointNames.
void readLinks(const json& j, RobotModel& m, std::string_view name) {
  const std::string where = fmt::format("{}: links", name);
  if (!j.is_object() || !j.contains("capsules") || !j.at("capsules").is_array())
    throw Error(ErrorKind::bad_input, fmt::format("{}: must be an object with a 'capsules' array", where));
  if (j.contains("clearance_mm")) m.link_clearance_mm = number(j, "clearance_mm", where);
  const std::vector<std::string_view> names = m.pointNames();
  auto pointOf = [&](const json& c, const char* key, const std::string& at) {
    const std::string v = c.contains(key) && c.at(key).is_string() ? c.at(key).get<std::string>() : std::string();
    const auto found = std::find(names.begin(), names.end(), v);
    if (found == names.end())
      throw Error(ErrorKind::bad_input, fmt::format("{}: '{}' must name a point of the {} arm's chain ({}), got \"{}\"", at, key,
                                                    toString(m.arm.kind), fmt::join(names, ", "), v));
    return static_cast<int>(found - names.begin());
  };
  for (std::size_t i = 0; i < j.at("capsules").size(); ++i) {
    const json& c = j.at("capsules")[i];
    const std::string at = fmt::format("{}: capsules[{}]", where, i);
    if (!c.is_object()) throw Error(ErrorKind::bad_input, fmt::format("{}: must be an object", at));
    m.links.push_back({c.value("name", fmt::format("link {}", i + 1)), pointOf(c, "from", at), pointOf(c, "to", at),
                       number(c, "radius_mm", at)});
  }
}

}  // namespace

void RobotModel::validate() const {
  auto bad = [&](const std::string& m) { throw Error(ErrorKind::usage, fmt::format("robot {}: {}", name, m)); };
  arm.validate();
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const JointLimits& l = joints[i];
    if (!(l.min_rad < l.max_rad) || !std::isfinite(l.min_rad) || !std::isfinite(l.max_rad))
      bad(fmt::format("joint {} limits must be finite with min < max, got [{}, {}] deg", i + 1, l.min_rad / kDeg,
                      l.max_rad / kDeg));
    if (!(l.max_speed_rad_s > 0) || !std::isfinite(l.max_speed_rad_s))
      bad(fmt::format("joint {} speed limit must be > 0 deg/s", i + 1));
    if (!(l.max_accel_rad_s2 > 0) || !std::isfinite(l.max_accel_rad_s2))
      bad(fmt::format("joint {} acceleration limit must be > 0 deg/s²", i + 1));
  }
  if (!(max_tcp_speed_mm_s > 0) || !std::isfinite(max_tcp_speed_mm_s)) bad("TCP speed limit must be > 0 mm/s");
  if (!(max_tcp_accel_mm_s2 > 0) || !std::isfinite(max_tcp_accel_mm_s2)) bad("TCP acceleration limit must be > 0 mm/s²");
  if (!base.matrix().allFinite() || !tool.matrix().allFinite()) bad("base and tool frames must be finite");
  const int points = static_cast<int>(pointNames().size());
  for (const LinkCapsule& l : links) {
    if (l.from < 0 || l.from >= points || l.to < 0 || l.to >= points || l.from == l.to)
      bad(fmt::format("link '{}' must run between two different points of the chain", l.name));
    if (!(l.radius_mm > 0) || !std::isfinite(l.radius_mm)) bad(fmt::format("link '{}' radius must be > 0 mm", l.name));
  }
  if (!(link_clearance_mm > 0) || !std::isfinite(link_clearance_mm)) bad("link clearance must be > 0 mm");
}

std::vector<std::string_view> RobotModel::pointNames() const {
  std::vector<std::string_view> names = chainPointNames(arm.kind);
  names.push_back("tcp");
  return names;
}

std::vector<Eigen::Vector3d> RobotModel::pointsAt(const Joints& q) const {
  std::vector<Eigen::Vector3d> points = chainPoints(arm, q);
  for (Eigen::Vector3d& p : points) p = base * p;
  points.push_back(tcpAt(q).translation());
  return points;
}

bool RobotModel::withinLimits(const Joints& q) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (!(q[i] >= joints[i].min_rad && q[i] <= joints[i].max_rad)) return false;
  return true;
}

double RobotModel::turnNear(int joint, double q, double near) const {
  const JointLimits& l = joints[static_cast<std::size_t>(joint)];
  double best = std::numeric_limits<double>::quiet_NaN(), gap = std::numeric_limits<double>::infinity();
  for (int k = -3; k <= 3; ++k) {
    const double c = q + 2 * std::numbers::pi * k;
    if (c < l.min_rad || c > l.max_rad) continue;
    if (std::abs(c - near) < gap) gap = std::abs(c - near), best = c;
  }
  return best;
}

namespace {

// The model of a parsed spraypath.robot/1 document; json's own exceptions (a key of the wrong
// type) are left to the caller.
RobotModel modelOf(const json& j, std::string_view name) {
  if (!j.is_object() || j.value("schema", "") != "spraypath.robot/1")
    throw Error(ErrorKind::bad_input, fmt::format("{}: not a robot model (\"schema\": \"spraypath.robot/1\" expected)", name));
  RobotModel m;
  m.name = j.value("name", std::string(name));
  m.source = j.value("source", "");
  if (!j.contains("kinematics") || !j.at("kinematics").is_object())
    throw Error(ErrorKind::bad_input, fmt::format("{}: 'kinematics' must be an object", name));
  const json& k = j.at("kinematics");
  const std::string where = fmt::format("{}: kinematics", name);
  const std::string family = k.value("family", "");
  if (family == "opw") {
    m.arm.kind = KinematicsKind::opw;
    OpwParameters& p = m.arm.opw;
    p.a1 = number(k, "a1_mm", where), p.a2 = number(k, "a2_mm", where), p.b = number(k, "b_mm", where);
    p.c1 = number(k, "c1_mm", where), p.c2 = number(k, "c2_mm", where), p.c3 = number(k, "c3_mm", where);
    p.c4 = number(k, "c4_mm", where);
    if (k.contains("offsets_deg")) {
      const auto o = numbers<6>(k, "offsets_deg", where);
      for (int i = 0; i < 6; ++i) p.offsets[i] = o[i] * kDeg;
    }
    if (k.contains("signs")) {
      const auto s = numbers<6>(k, "signs", where);
      for (int i = 0; i < 6; ++i) {  // checked before the cast: 7.8e58 is no int (found by fuzz_robot)
        if (s[i] != 1 && s[i] != -1)
          throw Error(ErrorKind::bad_input, fmt::format("{}: signs[{}] must be 1 or -1, got {}", where, i, s[i]));
        p.signs[i] = s[i] > 0 ? 1 : -1;
      }
    }
  } else if (family == "ur") {
    m.arm.kind = KinematicsKind::ur;
    UrParameters& p = m.arm.ur;
    p.d1 = number(k, "d1_mm", where), p.a2 = number(k, "a2_mm", where), p.a3 = number(k, "a3_mm", where);
    p.d4 = number(k, "d4_mm", where), p.d5 = number(k, "d5_mm", where), p.d6 = number(k, "d6_mm", where);
  } else {
    throw Error(ErrorKind::bad_input, fmt::format("{}: 'family' must be \"opw\" or \"ur\", got \"{}\"", where, family));
  }
  if (!j.contains("joints") || !j.at("joints").is_array() || j.at("joints").size() != 6)
    throw Error(ErrorKind::bad_input, fmt::format("{}: 'joints' must list 6 joints", name));
  for (std::size_t i = 0; i < 6; ++i) {
    const std::string w = fmt::format("{}: joints[{}]", name, i);
    const json& jl = j.at("joints")[i];
    m.joints[i] = {number(jl, "min_deg", w) * kDeg, number(jl, "max_deg", w) * kDeg, number(jl, "max_speed_deg_s", w) * kDeg,
                   number(jl, "max_accel_deg_s2", w) * kDeg};
  }
  if (j.contains("base")) m.base = frame(j.at("base"), fmt::format("{}: base", name));
  if (j.contains("tool")) m.tool = frame(j.at("tool"), fmt::format("{}: tool", name));
  if (!j.contains("tcp") || !j.at("tcp").is_object())
    throw Error(ErrorKind::bad_input, fmt::format("{}: 'tcp' must give max_speed_mm_s and max_accel_mm_s2", name));
  m.max_tcp_speed_mm_s = number(j.at("tcp"), "max_speed_mm_s", fmt::format("{}: tcp", name));
  m.max_tcp_accel_mm_s2 = number(j.at("tcp"), "max_accel_mm_s2", fmt::format("{}: tcp", name));
  if (j.contains("links")) readLinks(j.at("links"), m, name);
  try {
    m.validate();
  } catch (const Error& e) {
    throw Error(ErrorKind::bad_input, fmt::format("{}: {}", name, e.what()));
  }
  return m;
}

}  // namespace

RobotModel parseRobotModel(std::string_view text, std::string_view name) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // a syntax error, or a number no double holds (found by fuzz_robot)
    throw Error(ErrorKind::bad_input, fmt::format("{}: not JSON: {}", name, e.what()));
  }
  try {
    return modelOf(j, name);
  } catch (const json::exception& e) {  // a key of the wrong type (found by fuzz_robot: "schema" an array)
    throw Error(ErrorKind::bad_input, fmt::format("{}: malformed robot model ({})", name, e.what()));
  }
}

std::string robotFingerprint(const RobotModel& r) {
  std::string text = r.name;
  auto add = [&text](double v) { text += fmt::format(" {:.17g}", v); };
  add(static_cast<double>(r.arm.kind));
  for (double v : {r.arm.opw.a1, r.arm.opw.a2, r.arm.opw.b, r.arm.opw.c1, r.arm.opw.c2, r.arm.opw.c3, r.arm.opw.c4}) add(v);
  for (int k = 0; k < 6; ++k) add(r.arm.opw.offsets[k]), add(r.arm.opw.signs[k]);
  for (double v : {r.arm.ur.d1, r.arm.ur.a2, r.arm.ur.a3, r.arm.ur.d4, r.arm.ur.d5, r.arm.ur.d6}) add(v);
  for (const JointLimits& j : r.joints) add(j.min_rad), add(j.max_rad), add(j.max_speed_rad_s), add(j.max_accel_rad_s2);
  for (const Eigen::Isometry3d* t : {&r.base, &r.tool})
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 4; ++k) add(t->matrix()(i, k));
  add(r.max_tcp_speed_mm_s), add(r.max_tcp_accel_mm_s2);
  if (!r.links.empty()) add(r.link_clearance_mm);  // a file without links keeps the identity it had before they existed
  for (const LinkCapsule& l : r.links) text += " " + l.name, add(l.from), add(l.to), add(l.radius_mm);
  std::uint64_t h = 14695981039346656037ULL;  // FNV-1a, 64 bits
  for (const char c : text) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  return fmt::format("fnv1a64:{:016x}", h);
}

RobotModel readRobotModel(const std::filesystem::path& path) { return parseRobotModel(readAll(path), path.string()); }

}  // namespace spraypath
