#include "spraypath/scan.hpp"

#include <fmt/format.h>

#include <cmath>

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

}  // namespace spraypath
