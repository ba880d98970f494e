#pragma once
/// \file film_optimisation.hpp
/// Film-driven gun speeds: the film on decimated surface samples as a
/// linear function of the dwell time of every spraying segment (the same footprint, projection and
/// incidence as simulateCoating: one source of truth, coating.cpp's detail::depositRate), and the
/// dwell times solved by bounded least squares against a target film over the whole facing
/// surface, within the gun's speed range and a limit on how fast the speed may change along a pass.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/SparseCore>

#include "spraypath/coating.hpp"
#include "spraypath/path.hpp"
#include "spraypath/point_cloud.hpp"
#include "spraypath/spray_model.hpp"

namespace spraypath {

/// Options of the film model.
struct FilmModelOptions {
  double sample_spacing_mm = 8;  ///< the surface is decimated to one sample per cube of this side, mm, > 0
  /// One more sample per such cube of the rim, its rim point with the least surface round it (a
  /// corner before a straight rim), of no area: the film is thinnest there, yet a cube's centroid
  /// lies a few mm inside. It counts in the thinnest sample and the speed solve's floor, not in the
  /// area-weighted figures.
  bool rim_samples = true;
  void validate() const;  ///< throws Error(usage)
};

/// The film at the samples as a linear map of the segments' dwell times: film = rate · dwell.
struct FilmModel {
  std::vector<std::uint32_t> samples;  ///< cloud index of each row (a facing surface point, walls and strays left out)
  std::vector<double> area_mm2;        ///< surface area each row stands for (its cube's facing points)
  std::vector<std::uint8_t> interior;  ///< per row, 1 when its point is interior (CoatingGeometry::interior)
  /// One column per spraying segment (waypoint → next waypoint, gun on), in path order.
  struct Segment {
    std::size_t pass = 0;      ///< index into ToolPath::passes
    std::size_t waypoint = 0;  ///< the segment starts at this waypoint
    double length_mm = 0;      ///< gun travel along it
    double speed_mm_s = 0;     ///< the speed the path gives it
  };
  std::vector<Segment> segments;
  /// rate(i, j): µm of film at sample i per second the gun spends on segment j. Rows sum the gun
  /// samples of simulateCoating's step along each segment, so rate · (length / speed) is
  /// simulateCoating's thickness at the samples.
  Eigen::SparseMatrix<double, Eigen::RowMajor> rate;
  /// The film at the samples for dwell times `dwell_s` (one per segment), µm.
  [[nodiscard]] Eigen::VectorXd film(const Eigen::VectorXd& dwell_s) const { return rate * dwell_s; }
  /// The dwell times of the path as planned: length / speed per segment, s.
  [[nodiscard]] Eigen::VectorXd dwell() const;
};

/// The model's rows on `cloud` with its coating geometry: one facing sample per cube of
/// sample_spacing_mm (walls and strays left out), the point nearest the cube's area-weighted
/// centroid (the first in cloud order on a tie), with its cube's area and its interior flag; then
/// with rim_samples the rim's rows of area 0 (FilmModelOptions). The same for every path on this
/// cloud (pass placement builds them once). O(n log cubes).
struct FilmSamples {
  std::vector<std::uint32_t> samples;
  std::vector<double> area_mm2;
  std::vector<std::uint8_t> interior;
};
[[nodiscard]] FilmSamples filmSamples(const PointCloud& cloud, const CoatingGeometry& film, const FilmModelOptions& options = {});

/// The film model of `path` on those rows (the call below, less the decimation).
[[nodiscard]] FilmModel filmModel(const PointCloud& cloud, const CoatingGeometry& film, const FilmSamples& rows,
                                  const ToolPath& path, const SprayModel& model, const CoatingOptions& coating);

/// Builds the film model of `path` on `cloud` (mm, base frame) from the coating geometry `film` of
/// that path on that cloud (coatingGeometry: its normals, areas, interior and masks), with the same
/// model and options the simulation takes.
/// Occlusion is not modelled (rows see every gun sample in reach). Deterministic; parallel over
/// rows; O(samples × gun samples in reach).
[[nodiscard]] FilmModel filmModel(const PointCloud& cloud, const CoatingGeometry& film, const ToolPath& path,
                                  const SprayModel& model, const CoatingOptions& coating, const FilmModelOptions& options = {});

/// Options of the speed solve.
struct SpeedOptions {
  double min_speed_mm_s = 100;   ///< slowest gun speed on a spraying segment, mm/s, > 0
  double max_speed_mm_s = 1000;  ///< fastest, mm/s, >= min_speed_mm_s
  double max_accel_mm_s2 = 3000;  ///< along a pass |v₂² − v₁²| <= 2 · this · (L₁ + L₂) / 2 between segments, mm/s², > 0
  double target_um = 0;           ///< film to aim for, µm, >= 0 (0: the area-weighted mean the path lays now)
  /// The floor: a sample thinner than this share of the target adds floor_weight × the mean
  /// sample area × its shortfall² to the objective, whatever its own area (a corner's rim sample
  /// has none), so that the thinnest spots are lifted, not only the RMS; [0, 1].
  double floor = 0.95;
  double floor_weight = 25;  ///< >= 0; 0: plain area-weighted least squares
  int max_sweeps = 50;       ///< coordinate-descent sweeps at most, [1, 100000]
  void validate() const;     ///< throws Error(usage)
};

/// The solved speeds and what they do at the samples.
struct SpeedResult {
  std::vector<double> speed_mm_s;  ///< per model segment
  double target_um = 0;            ///< the target used
  double rms_before_um = 0;        ///< area-weighted RMS deviation from the target at the samples, as planned
  double rms_after_um = 0;         ///< the same with the solved speeds
  double min_speed_used_mm_s = 0, max_speed_used_mm_s = 0;
  int sweeps = 0;  ///< sweeps run
};

/// Solves the dwell times by projected coordinate descent on the area-weighted squared deviation
/// from the target over every sample plus the floor's term (Gauss-Seidel with bounds; Newton steps
/// on the floor's piecewise quadratic). Each step keeps every constraint
/// (speed range and acceleration against the neighbouring segments of its pass, a gun-off segment
/// keeping its speed), starting from the path's own speeds clamped into the range; stops when a
/// sweep gains less than 1e-4 of the objective. Deterministic; O(sweeps × non-zeros).
[[nodiscard]] SpeedResult optimiseSpeeds(const FilmModel& model, const ToolPath& path, double default_speed_mm_s,
                                         const SpeedOptions& options = {});

/// Writes the solved speeds into the waypoints that start the model's segments.
void applySpeeds(ToolPath& path, const FilmModel& model, const SpeedResult& speeds);

}  // namespace spraypath
