#pragma once
/// \file scan.hpp
/// Line-laser scan assembly (paper II, eq. 1–2): profiles of (x, z) samples, one profile per
/// frame, become a cloud in the base frame. z is the range measured downward from the sensor.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// One sample of one profile: frame counter, position along the laser line, measured range.
struct ProfileSample {
  std::int64_t frame = 0;  ///< frame counter c (>= 0 on real sensors; any integer accepted)
  double x = 0;            ///< mm, across the belt in the sensor frame
  double z = 0;            ///< mm, range downward from the sensor; NaN or <= 0 means no return
};

/// Profiles read from a CSV file.
struct ProfileData {
  std::vector<ProfileSample> samples;  ///< in file order
  std::size_t garbled_lines = 0;       ///< lines that were not `frame,x,z` numbers (skipped)
  std::size_t first_garbled_line = 0;  ///< 1-based line number of the first garbled line, 0 if none
};

/// Parses profile CSV text: rows `frame,x,z` (comma, semicolon, tab or space separated), an
/// optional header line, '#' comments, extra columns ignored. A z of "nan", empty or non-finite is
/// a no-return sample (kept, counted later). Lines that cannot be parsed are skipped and counted.
[[nodiscard]] ProfileData parseProfiles(std::string_view text);

/// What one profile CSV line holds.
enum class ProfileLine { sample, blank, garbled };  ///< blank: empty or a '#' comment

/// Parses one line `frame,x,z` (separators as parseProfiles); a missing or non-finite z is a
/// no-return sample (NaN). Thread-safe.
[[nodiscard]] ProfileLine parseProfileLine(std::string_view line, ProfileSample& sample);

/// Reads and parses a profile CSV file. Throws Error(bad_input) if it cannot be read.
[[nodiscard]] ProfileData readProfiles(const std::filesystem::path& path);

/// Serialises samples as profile CSV (`frame,x,z`, shortest round-trip numbers, "nan" for no return).
[[nodiscard]] std::string encodeProfiles(const std::vector<ProfileSample>& samples);

/// Sensor geometry and conveyor motion for assembly.
struct ScanOptions {
  double sensor_height_mm = 600.0;           ///< h in eq. 1: sensor origin above the belt, mm, > 0
  double speed_mm_s = 100.0;                 ///< v in eq. 2: conveyor speed, mm/s, > 0
  double rate_hz = 100.0;                    ///< f in eq. 2: frame rate, Hz, > 0
  double pitch_mm_per_frame = 0.0;           ///< encoder pitch, mm per frame; > 0 replaces v/f
  std::optional<Eigen::Matrix4d> extrinsic;  ///< sensor-to-base transform replacing eq. 1; row-major 4×4
  double min_range_mm = 0.0;                 ///< samples with z < this are out of range, mm, >= 0
  double max_range_mm = 0.0;                 ///< samples with z > this are out of range; 0 = no upper limit
  /// Throws Error(usage) naming the first invalid field.
  void validate() const;
  /// Travel per frame, mm: pitch if set, else v/f.
  [[nodiscard]] double framePitch() const { return pitch_mm_per_frame > 0 ? pitch_mm_per_frame : speed_mm_s / rate_hz; }
  /// The sensor-to-base transform: the extrinsic, or eq. 1 (x kept, y negated, z = h − range).
  [[nodiscard]] Eigen::Matrix4d sensorToBase() const;
};

/// What assembly produced.
struct AssembleResult {
  PointCloud cloud;                              ///< valid samples in the base frame, mm, in input order
  std::size_t samples = 0;                       ///< samples seen
  std::size_t no_return = 0;                     ///< NaN/Inf/<= 0 ranges dropped
  std::size_t out_of_range = 0;                  ///< ranges outside [min_range, max_range] dropped
  std::int64_t first_frame = 0, last_frame = 0;  ///< frame counter span of valid samples
};

/// Assembles profiles into a cloud (eq. 1–2): a sample (x, z) of frame c maps to
/// T · (x, 0, z, 1) + (0, c · pitch, 0), with T = sensorToBase(). O(n), thread-safe.
[[nodiscard]] AssembleResult assemble(const std::vector<ProfileSample>& samples, const ScanOptions& options = {});

/// One line sensor of a rig: where it is, what it measures.
struct RigSensor {
  std::string name = "top";
  /// Sensor to base (eq. 1's transform): a sample (x, z) lies at T · (x, 0, z, 1), before the belt's
  /// travel; the sensor looks along its +z, its laser line along +x.
  Eigen::Matrix4d extrinsic = Eigen::Matrix4d::Identity();
  double min_range_mm = 0;  ///< nearer samples are out of range, mm, >= 0
  double max_range_mm = 0;  ///< farther ones too, mm (0: no limit)
  /// The laser line's extent along the sensor's x, mm (what a synthetic scan samples), min < max.
  double fov_min_mm = -1000, fov_max_mm = 1000;
  void validate() const;  ///< throws Error(usage) naming the sensor
};

/// Several line sensors on one encoder: frame c of every sensor lies at belt position c · pitch
/// (ScanOptions's pitch, or speed / rate).
struct ScanRig {
  std::vector<RigSensor> sensors;
  void validate() const;  ///< at least one sensor, names unique; throws Error(usage)
};

/// A named rig: "top" (one sensor `height_mm` above the belt looking straight down, eq. 1) or
/// "top+sides" (that one and one looking down at 45° from each side of the belt, across it at
/// `height_mm` from the belt's centre line, their lines crossing there). Error(usage) otherwise.
[[nodiscard]] ScanRig namedRig(std::string_view name, double height_mm = 600);

/// A rig file: {"sensors": [{"name", "extrinsic": 16 numbers row-major | "pose": [X, Y, Z, RX, RY,
/// RZ] (mm, degrees, R = Rz·Ry·Rx), "min_range_mm", "max_range_mm", "fov_mm": [min, max]}, ...]}.
/// Throws Error(usage) naming the key.
[[nodiscard]] ScanRig scanRigFromJson(std::string_view json);

/// The rig as a rig file's JSON (extrinsics as 16 numbers).
[[nodiscard]] std::string scanRigToJson(const ScanRig& rig);

/// The rigid transform of X, Y, Z (mm) and RX, RY, RZ (degrees), R = Rz(RZ)·Ry(RY)·Rx(RX).
[[nodiscard]] Eigen::Matrix4d poseMatrix(double x, double y, double z, double rx_deg, double ry_deg, double rz_deg);

/// Assembles each sensor's profiles (profiles[k] is rig.sensors[k]'s) with its extrinsic and range
/// limits, on the encoder of `options` (its pitch, or speed / rate), into one cloud: every point's
/// sensor in a scalar field "sensor" (its index in the rig). O(n).
[[nodiscard]] AssembleResult assembleRig(const std::vector<std::vector<ProfileSample>>& profiles, const ScanRig& rig,
                                         const ScanOptions& options);

}  // namespace spraypath
