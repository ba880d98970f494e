#include "spraypath/scan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "io_internal.hpp"
#include "spraypath/error.hpp"
#include "spraypath/io.hpp"

namespace spraypath {

ProfileLine parseProfileLine(std::string_view line, ProfileSample& s) {
  line = detail::trim(line);
  if (line.empty() || line.front() == '#') return ProfileLine::blank;
  const std::string_view seps = line.find(',') != std::string_view::npos   ? ","
                                : line.find(';') != std::string_view::npos ? ";"
                                                                           : " \t";
  thread_local std::vector<std::string_view> tok;
  detail::splitTokens(line, tok, seps);
  if (!(tok.size() >= 3 && detail::parseInt(tok[0], s.frame) && detail::parseDouble(tok[1], s.x) && std::isfinite(s.x)))
    return ProfileLine::garbled;
  if (tok[2].empty() || !detail::parseDouble(tok[2], s.z) || !std::isfinite(s.z)) {
    double probe;
    if (!tok[2].empty() && !detail::parseDouble(tok[2], probe)) return ProfileLine::garbled;  // not a number at all
    s.z = std::numeric_limits<double>::quiet_NaN();
  }
  return ProfileLine::sample;
}

ProfileData parseProfiles(std::string_view text) {
  ProfileData out;
  detail::LineReader lines(text);
  std::string_view line;
  bool first = true;
  out.samples.reserve(text.size() / 16);
  while (lines.next(line)) {
    ProfileSample s;
    const ProfileLine kind = parseProfileLine(line, s);
    if (kind == ProfileLine::blank) continue;
    if (kind == ProfileLine::sample) {
      out.samples.push_back(s);
    } else if (!first) {  // a non-numeric first line is the header
      ++out.garbled_lines;
      if (!out.first_garbled_line) out.first_garbled_line = lines.line();
    }
    first = false;
  }
  return out;
}

ProfileData readProfiles(const std::filesystem::path& path) { return parseProfiles(readAll(path)); }

std::string encodeProfiles(const std::vector<ProfileSample>& samples) {
  std::string out = "frame,x,z\n";
  out.reserve(samples.size() * 24);
  for (const auto& s : samples) {
    out += fmt::format("{},", s.frame);
    detail::appendNumber(out, s.x);
    out += ',';
    if (std::isfinite(s.z))
      detail::appendNumber(out, s.z);
    else
      out += "nan";
    out += '\n';
  }
  return out;
}

void ScanOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(sensor_height_mm > 0) && !extrinsic) bad(fmt::format("sensor height must be > 0 mm, got {}", sensor_height_mm));
  if (!(pitch_mm_per_frame >= 0)) bad(fmt::format("encoder pitch must be >= 0 mm/frame, got {}", pitch_mm_per_frame));
  if (pitch_mm_per_frame == 0) {
    if (!(speed_mm_s > 0)) bad(fmt::format("conveyor speed must be > 0 mm/s, got {}", speed_mm_s));
    if (!(rate_hz > 0)) bad(fmt::format("frame rate must be > 0 Hz, got {}", rate_hz));
  }
  if (!(min_range_mm >= 0)) bad(fmt::format("minimum range must be >= 0 mm, got {}", min_range_mm));
  if (!(max_range_mm >= 0)) bad(fmt::format("maximum range must be >= 0 mm, got {}", max_range_mm));
  if (max_range_mm > 0 && max_range_mm < min_range_mm) bad("maximum range is below the minimum range");
  if (extrinsic) {
    if (!extrinsic->allFinite()) bad("the sensor extrinsic has non-finite entries");
    const Eigen::Matrix3d R = extrinsic->topLeftCorner<3, 3>();
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || extrinsic->row(3) != Eigen::RowVector4d(0, 0, 0, 1))
      bad("the sensor extrinsic must be a rigid transform: orthonormal rotation and last row 0 0 0 1");
  }
}

Eigen::Matrix4d ScanOptions::sensorToBase() const {
  if (extrinsic) return *extrinsic;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(1, 1) = -1;
  T(2, 2) = -1;
  T(2, 3) = sensor_height_mm;
  return T;
}

AssembleResult assemble(const std::vector<ProfileSample>& samples, const ScanOptions& options) {
  options.validate();
  AssembleResult r;
  r.samples = samples.size();
  const Eigen::Matrix4d T = options.sensorToBase();
  const double pitch = options.framePitch();
  const double max_range = options.max_range_mm > 0 ? options.max_range_mm : std::numeric_limits<double>::infinity();
  r.cloud.points.reserve(samples.size());
  bool any = false;
  for (const auto& s : samples) {
    if (!std::isfinite(s.z) || s.z <= 0 || !std::isfinite(s.x)) {
      ++r.no_return;
      continue;
    }
    if (s.z < options.min_range_mm || s.z > max_range) {
      ++r.out_of_range;
      continue;
    }
    Eigen::Vector3d p = T.topLeftCorner<3, 3>() * Eigen::Vector3d(s.x, 0.0, s.z) + T.topRightCorner<3, 1>();
    p.y() += static_cast<double>(s.frame) * pitch;
    r.cloud.points.emplace_back(p.cast<float>());
    if (!any) r.first_frame = r.last_frame = s.frame;
    r.first_frame = std::min(r.first_frame, s.frame);
    r.last_frame = std::max(r.last_frame, s.frame);
    any = true;
  }
  return r;
}

void RigSensor::validate() const {
  auto bad = [&](const std::string& m) { throw Error(ErrorKind::usage, fmt::format("sensor '{}': {}", name, m)); };
  if (name.empty()) throw Error(ErrorKind::usage, "a rig's sensor needs a name");
  if (!extrinsic.allFinite()) bad("the extrinsic has non-finite entries");
  const Eigen::Matrix3d R = extrinsic.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || extrinsic.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
    bad("the extrinsic must be a rigid transform: orthonormal rotation and last row 0 0 0 1");
  if (!(min_range_mm >= 0)) bad(fmt::format("min_range_mm must be >= 0, got {}", min_range_mm));
  if (!(max_range_mm >= 0)) bad(fmt::format("max_range_mm must be >= 0, got {}", max_range_mm));
  if (max_range_mm > 0 && max_range_mm < min_range_mm) bad("max_range_mm is below min_range_mm");
  if (!(fov_min_mm < fov_max_mm) || !std::isfinite(fov_min_mm) || !std::isfinite(fov_max_mm))
    bad(fmt::format("fov_mm must be [min, max] with min < max, got [{}, {}]", fov_min_mm, fov_max_mm));
}

void ScanRig::validate() const {
  if (sensors.empty()) throw Error(ErrorKind::usage, "a rig needs at least one sensor");
  for (std::size_t k = 0; k < sensors.size(); ++k) {
    sensors[k].validate();
    for (std::size_t j = 0; j < k; ++j)
      if (sensors[j].name == sensors[k].name)
        throw Error(ErrorKind::usage, fmt::format("two sensors of the rig are named '{}'", sensors[k].name));
  }
}

Eigen::Matrix4d poseMatrix(double x, double y, double z, double rx_deg, double ry_deg, double rz_deg) {
  const double k = std::numbers::pi / 180;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(rz_deg * k, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry_deg * k, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(rx_deg * k, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, z);
  return T;
}

ScanRig namedRig(std::string_view name, double h) {
  if (!(h > 0) || !std::isfinite(h)) throw Error(ErrorKind::usage, fmt::format("rig height must be > 0 mm, got {}", h));
  ScanOptions top;
  top.sensor_height_mm = h;
  ScanRig rig{{RigSensor{.name = "top", .extrinsic = top.sensorToBase()}}};
  if (name == "top") return rig;
  if (name != "top+sides")
    throw Error(ErrorKind::usage, fmt::format("unknown rig '{}': top, top+sides or a rig file (JSON)", name));
  // A side sensor at (∓h, 0, h) looking down at 45° towards the belt's centre line: its z (the
  // range) along (±1, 0, −1)/√2, its laser line along x = (±1, 0, 1)/√2 in the plane across the belt.
  for (const int side : {-1, 1}) {
    const double c = std::sqrt(0.5);
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    const Eigen::Vector3d z(-side * c, 0, -c), x(-side * c, 0, c);
    T.block<3, 1>(0, 0) = x, T.block<3, 1>(0, 2) = z, T.block<3, 1>(0, 1) = z.cross(x);
    T.topRightCorner<3, 1>() = Eigen::Vector3d(side * h, 0, h);
    rig.sensors.push_back({.name = side < 0 ? "left" : "right", .extrinsic = T});
  }
  return rig;
}

ScanRig scanRigFromJson(std::string_view text) {
  using nlohmann::json;
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::usage, fmt::format("rig file is not valid JSON: {}", e.what()));
  }
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, "rig file: " + m); };
  if (!j.is_object() || !j.contains("sensors") || !j["sensors"].is_array()) bad("expected {\"sensors\": [...]}");
  for (const auto& [k, v] : j.items())
    if (k != "sensors") bad(fmt::format("unknown key '{}'", k));
  auto numbers = [&](const json& v, std::size_t n, const std::string& key) {
    if (!v.is_array() || v.size() != n || !std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); }))
      bad(fmt::format("'{}' must be an array of {} numbers", key, n));
    return v.get<std::vector<double>>();
  };
  ScanRig rig;
  for (const json& s : j["sensors"]) {
    if (!s.is_object()) bad("each sensor must be an object");
    RigSensor r;
    r.name = fmt::format("sensor{}", rig.sensors.size() + 1);
    for (const auto& [k, v] : s.items()) {
      if (k == "name") {
        if (!v.is_string()) bad("'name' must be a string");
        r.name = v.get<std::string>();
      } else if (k == "extrinsic") {
        const auto m = numbers(v, 16, k);
        for (int i = 0; i < 16; ++i) r.extrinsic(i / 4, i % 4) = m[static_cast<std::size_t>(i)];
      } else if (k == "pose") {
        const auto p = numbers(v, 6, k);
        r.extrinsic = poseMatrix(p[0], p[1], p[2], p[3], p[4], p[5]);
      } else if (k == "min_range_mm" || k == "max_range_mm") {
        if (!v.is_number()) bad(fmt::format("'{}' must be a number", k));
        (k == "min_range_mm" ? r.min_range_mm : r.max_range_mm) = v.get<double>();
      } else if (k == "fov_mm") {
        const auto f = numbers(v, 2, k);
        r.fov_min_mm = f[0], r.fov_max_mm = f[1];
      } else {
        bad(fmt::format("unknown sensor key '{}'", k));
      }
    }
    rig.sensors.push_back(std::move(r));
  }
  rig.validate();
  return rig;
}

std::string scanRigToJson(const ScanRig& rig) {
  using nlohmann::ordered_json;
  ordered_json sensors = ordered_json::array();
  for (const RigSensor& s : rig.sensors) {
    ordered_json m = ordered_json::array();
    for (int i = 0; i < 16; ++i) m.push_back(s.extrinsic(i / 4, i % 4));
    sensors.push_back({{"name", s.name},
                       {"extrinsic", m},
                       {"min_range_mm", s.min_range_mm},
                       {"max_range_mm", s.max_range_mm},
                       {"fov_mm", {s.fov_min_mm, s.fov_max_mm}}});
  }
  return ordered_json{{"sensors", sensors}}.dump(2);
}

AssembleResult assembleRig(const std::vector<std::vector<ProfileSample>>& profiles, const ScanRig& rig,
                           const ScanOptions& options) {
  rig.validate();
  if (profiles.size() != rig.sensors.size())
    throw Error(ErrorKind::usage,
                fmt::format("the rig has {} sensors but {} profile sets were given", rig.sensors.size(), profiles.size()));
  AssembleResult out;
  ScalarField sensor{"sensor", {}};
  for (std::size_t k = 0; k < profiles.size(); ++k) {
    ScanOptions o = options;
    o.extrinsic = rig.sensors[k].extrinsic;
    o.min_range_mm = rig.sensors[k].min_range_mm, o.max_range_mm = rig.sensors[k].max_range_mm;
    const AssembleResult a = assemble(profiles[k], o);
    if (a.cloud.empty()) continue;
    if (out.cloud.empty()) out.first_frame = a.first_frame, out.last_frame = a.last_frame;
    out.first_frame = std::min(out.first_frame, a.first_frame), out.last_frame = std::max(out.last_frame, a.last_frame);
    out.cloud.points.insert(out.cloud.points.end(), a.cloud.points.begin(), a.cloud.points.end());
    sensor.values.insert(sensor.values.end(), a.cloud.size(), static_cast<float>(k));
    out.no_return += a.no_return, out.out_of_range += a.out_of_range;
  }
  for (const auto& p : profiles) out.samples += p.size();
  out.cloud.scalars.push_back(std::move(sensor));
  return out;
}

}  // namespace spraypath
