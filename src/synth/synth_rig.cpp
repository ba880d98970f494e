// A synthetic scan by a rig of line sensors on one encoder: each sensor casts its parallel rays
// at the part's solid (walls and all) frame by frame, so every sensor has its own occlusion: a
// side sensor sees the wall facing it and the top, never the wall beyond.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "raycast.hpp"
#include "spraypath/error.hpp"
#include "spraypath/synth.hpp"
#include "synth_internal.hpp"

namespace spraypath::detail {

namespace {

// One frame of one sensor: its samples, and the points and labels of those with a return.
struct RigRow {
  std::vector<ProfileSample> samples;
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> labels;
  std::size_t dropped = 0;
};

// The sensor's samples along its line that can meet the part (its box grown by the margin),
// within its field of view: [first, last] in units of the pitch.
std::pair<std::int64_t, std::int64_t> samplesOverPart(const RigSensor& s, const Eigen::AlignedBox3d& box, double margin,
                                                      double pitch) {
  const Eigen::Vector3d x_axis = s.extrinsic.block<3, 1>(0, 0), origin = s.extrinsic.block<3, 1>(0, 3);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner = box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k));
    const double along = x_axis.dot(corner - origin);
    lo = std::min(lo, along), hi = std::max(hi, along);
  }
  lo = std::max(lo - margin, s.fov_min_mm), hi = std::min(hi + margin, s.fov_max_mm);
  return {static_cast<std::int64_t>(std::ceil(lo / pitch)), static_cast<std::int64_t>(std::floor(hi / pitch))};
}

// Every frame of one sensor, in parallel, each with its own seeded random stream; `k` the
// sensor's index (its streams differ from the other sensors').
std::vector<RigRow> sensorRows(const RigSensor& s, std::size_t k, const RayCaster& solid, const Eigen::Isometry3d& part_to_base,
                               const ScannerOptions& o, const Grid& g, const std::pair<std::int64_t, std::int64_t>& span) {
  const Eigen::Matrix3d R = s.extrinsic.topLeftCorner<3, 3>();
  const Eigen::Vector3d origin = s.extrinsic.topRightCorner<3, 1>(), dir = R.col(2), x_axis = R.col(0);
  const Eigen::Isometry3d base_to_part = part_to_base.inverse();
  const Eigen::Vector3d dir_local = base_to_part.linear() * dir;
  const double max_range = s.max_range_mm > 0 ? s.max_range_mm : 1e6;
  const double xp = o.x_pitch_mm, fp = o.frame_pitch_mm;
  const std::int64_t c0 = g.c0, c1 = g.c1, i0 = span.first, i1 = span.second;
  std::vector<RigRow> rows(static_cast<std::size_t>(c1 - c0 + 1));
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t c = c0; c <= c1; ++c) {
    RigRow& row = rows[static_cast<std::size_t>(c - c0)];
    std::mt19937_64 rng(splitmix(o.seed ^ splitmix(static_cast<std::uint64_t>(c)) ^ splitmix(0x5e45 + k)));
    std::normal_distribution<double> noise(0.0, 1.0);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const Eigen::Vector3d travel(0, static_cast<double>(c) * fp, 0);
    for (std::int64_t i = i0; i <= i1; ++i) {
      const double x = static_cast<double>(i) * xp;
      const Eigen::Vector3d o_base = origin + x * x_axis + travel;
      // The belt (z = 0) ends every ray that reaches it; the part's solid may come first.
      const double t_belt = dir.z() < -1e-12 ? -o_base.z() / dir.z() : std::numeric_limits<double>::infinity();
      const auto hit = solid.cast(base_to_part * o_base, dir_local, std::min(t_belt, max_range));
      double range;
      PointLabel label;
      if (hit)
        range = hit->t, label = PointLabel::part;
      else if (o.background && t_belt <= max_range)
        range = t_belt, label = PointLabel::belt;
      else
        continue;  // nothing, or the calibrated-out belt
      // Every random number for every sample, so the stream does not depend on the options.
      const double r_drop = uni(rng), r_out = uni(rng), r_mag = uni(rng), r_sign = uni(rng), r_noise = noise(rng);
      if (r_drop < o.dropouts) {
        row.samples.push_back({c, x, std::numeric_limits<double>::quiet_NaN()});
        ++row.dropped;
        continue;
      }
      if (r_out < o.outliers) range += (r_sign < 0.5 ? -1 : 1) * (3 + 147 * r_mag), label = PointLabel::outlier;
      range += o.noise_mm * r_noise;
      if (!(range > s.min_range_mm) || range > max_range) {
        row.samples.push_back({c, x, std::numeric_limits<double>::quiet_NaN()});
        ++row.dropped;
        continue;
      }
      row.samples.push_back({c, x, range});
      row.points.push_back((o_base + range * dir).cast<float>());
      row.labels.push_back(static_cast<std::uint8_t>(label));
    }
  }
  return rows;
}

}  // namespace

SynthScan synthesizeRig(const PartModel& part, const ScannerOptions& o) {
  const ScanRig& rig = *o.rig;
  rig.validate();
  SynthScan s;
  const Grid grid = placeOnBelt(part, o, s);
  const Mesh solid_mesh = part.solid ? *part.solid : tessellate(part, 2.0);
  const RayCaster solid(solid_mesh);
  Eigen::AlignedBox3d box;  // the part's solid on the belt
  for (const auto& v : solid_mesh.vertices) box.extend(s.part_to_base * v.cast<double>());
  ScalarField sensor{"sensor", {}};
  for (std::size_t k = 0; k < rig.sensors.size(); ++k) {
    const RigSensor& sensor_k = rig.sensors[k];
    const auto span = samplesOverPart(sensor_k, box, o.margin_mm, o.x_pitch_mm);
    std::vector<RigRow> rows = sensorRows(sensor_k, k, solid, s.part_to_base, o, grid, span);
    std::vector<ProfileSample>& profiles = s.rig_profiles.emplace_back();
    for (RigRow& r : rows) {
      s.cloud.points.insert(s.cloud.points.end(), r.points.begin(), r.points.end());
      s.cloud.labels.insert(s.cloud.labels.end(), r.labels.begin(), r.labels.end());
      sensor.values.insert(sensor.values.end(), r.points.size(), static_cast<float>(k));
      profiles.insert(profiles.end(), r.samples.begin(), r.samples.end());
      s.dropped += r.dropped;
    }
  }
  s.profiles = s.rig_profiles.front();
  for (auto l : s.cloud.labels)
    (l == static_cast<std::uint8_t>(PointLabel::part)   ? s.part_points
     : l == static_cast<std::uint8_t>(PointLabel::belt) ? s.belt_points
                                                        : s.outlier_points)++;
  if (o.air_outliers > 0 && s.part_points > 0) addAirOutliers(o, s);
  sensor.values.resize(s.cloud.size(), 0.f);  // the outliers round the part: as if the first sensor's
  s.cloud.scalars.push_back(std::move(sensor));
  if (part.height) addRims(part, s);
  return s;
}

}  // namespace spraypath::detail
