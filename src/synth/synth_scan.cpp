// The synthetic line-laser scanner: a part on the belt scanned profile by profile, with the
// noise, dropouts and outliers real sensors give.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "spraypath/error.hpp"
#include "spraypath/synth.hpp"
#include "synth_internal.hpp"

namespace spraypath {

using detail::splitmix;
using detail::Vec2;

void ScannerOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!std::isfinite(yaw_deg)) bad("yaw must be a finite number of degrees");
  if (offset && !offset->allFinite()) bad("offset must be finite");
  if (!(sensor_height_mm > 0)) bad(fmt::format("sensor height must be > 0 mm, got {}", sensor_height_mm));
  if (!(x_pitch_mm > 0) || x_pitch_mm > 1000) bad(fmt::format("x pitch must be in (0, 1000] mm, got {}", x_pitch_mm));
  if (!(frame_pitch_mm > 0) || frame_pitch_mm > 1000)
    bad(fmt::format("travel per frame must be in (0, 1000] mm, got {}", frame_pitch_mm));
  if (!(noise_mm >= 0) || noise_mm > 100) bad(fmt::format("noise must be in [0, 100] mm, got {}", noise_mm));
  if (!(dropouts >= 0 && dropouts < 1)) bad(fmt::format("dropout fraction must be in [0, 1), got {}", dropouts));
  if (!(outliers >= 0 && outliers < 1)) bad(fmt::format("outlier fraction must be in [0, 1), got {}", outliers));
  if (!(air_outliers >= 0 && air_outliers < 1)) bad(fmt::format("air outlier fraction must be in [0, 1), got {}", air_outliers));
  if (!(margin_mm >= 0) || margin_mm > 1e5) bad(fmt::format("margin must be in [0, 1e5] mm, got {}", margin_mm));
}

std::optional<SurfaceHit> surfaceAt(const PartModel& part, const Eigen::Isometry3d& part_to_base, double x, double y) {
  const Eigen::Vector3d local = part_to_base.inverse() * Eigen::Vector3d(x, y, 0);
  auto h = part.surface(local.x(), local.y());
  if (h) h->normal = part_to_base.linear() * h->normal;
  return h;
}

namespace detail {

// The part placed on the belt (its yaw, the offset: by default half a pitch off the sample grid,
// so that no rim lies exactly on a row of samples, as rounding would then keep some of that row and
// drop the rest, an artefact no real scan has), the scan's geometry, and the sample grid over the
// part's rotated box and the margin.
Grid placeOnBelt(const PartModel& part, const ScannerOptions& o, SynthScan& s) {
  const double yaw = o.yaw_deg * std::numbers::pi / 180;
  const Eigen::Rotation2Dd R(yaw);
  // Bounding box of the rotated part outline.
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const Vec2& c :
       {part.min_uv, Vec2(part.max_uv.x(), part.min_uv.y()), part.max_uv, Vec2(part.min_uv.x(), part.max_uv.y())}) {
    lo = lo.cwiseMin(R * c);
    hi = hi.cwiseMax(R * c);
  }
  const Vec2 offset = o.offset.value_or(Vec2(o.x_pitch_mm / 2, o.margin_mm + o.frame_pitch_mm / 2 - lo.y()));
  s.part_to_base = Eigen::Translation3d(offset.x(), offset.y(), 0) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  lo += offset;
  hi += offset;
  s.scan.sensor_height_mm = o.sensor_height_mm;
  s.scan.pitch_mm_per_frame = o.frame_pitch_mm;
  s.scan.speed_mm_s = 100;
  s.scan.rate_hz = 100 / o.frame_pitch_mm;

  const double xp = o.x_pitch_mm, fp = o.frame_pitch_mm;
  const auto i0 = static_cast<std::int64_t>(std::floor((lo.x() - o.margin_mm) / xp));
  const auto i1 = static_cast<std::int64_t>(std::ceil((hi.x() + o.margin_mm) / xp));
  const auto c0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor((lo.y() - o.margin_mm) / fp)));
  const auto c1 = static_cast<std::int64_t>(std::ceil((hi.y() + o.margin_mm) / fp));
  if (c1 < c0 || (i1 - i0 + 1) * (c1 - c0 + 1) > 400'000'000)
    throw Error(ErrorKind::usage, "the scan would be empty or larger than 4e8 samples: check pitch, offset and margin");
  return {i0, i1, c0, c1};
}

}  // namespace detail

namespace {

using detail::Grid;

// One frame's samples, and the points and labels of those with a return.
struct Row {
  std::vector<ProfileSample> samples;
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> labels;
  std::size_t dropped = 0;
};

// Every frame of the grid, in parallel, each with its own seeded random stream.
std::vector<Row> scanRows(const PartModel& part, const ScannerOptions& o, const Grid& g, const Eigen::Isometry3d& part_to_base) {
  const std::int64_t i0 = g.i0, i1 = g.i1, c0 = g.c0, c1 = g.c1;
  const double h = o.sensor_height_mm;
  const double xp = o.x_pitch_mm, fp = o.frame_pitch_mm;
  const Eigen::Isometry3d base_to_part = part_to_base.inverse();
  const auto frames = static_cast<std::size_t>(c1 - c0 + 1);
  std::vector<Row> rows(frames);
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t c = c0; c <= c1; ++c) {
    Row& row = rows[static_cast<std::size_t>(c - c0)];
    std::mt19937_64 rng(splitmix(o.seed ^ splitmix(static_cast<std::uint64_t>(c))));
    std::normal_distribution<double> noise(0.0, 1.0);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const double y = static_cast<double>(c) * fp;
    for (std::int64_t i = i0; i <= i1; ++i) {
      const double x = static_cast<double>(i) * xp;
      const Eigen::Vector3d local = base_to_part * Eigen::Vector3d(x, y, 0);
      const auto hit = part.surface(local.x(), local.y());
      double height;
      PointLabel label;
      if (hit)
        height = hit->z, label = PointLabel::part;
      else if (o.background)
        height = 0, label = PointLabel::belt;
      else
        continue;  // no return from the calibrated-out belt
      // Draw every random number for every sample so the stream does not depend on the options.
      const double r_drop = uni(rng), r_out = uni(rng), r_mag = uni(rng), r_sign = uni(rng), r_noise = noise(rng);
      if (r_drop < o.dropouts) {
        row.samples.push_back({c, x, std::numeric_limits<double>::quiet_NaN()});
        ++row.dropped;
        continue;
      }
      if (r_out < o.outliers) {
        height += (r_sign < 0.5 ? -1 : 1) * (3 + 147 * r_mag);
        label = PointLabel::outlier;
      }
      const double range = h - height + o.noise_mm * r_noise;
      if (!(range > 0)) {
        row.samples.push_back({c, x, std::numeric_limits<double>::quiet_NaN()});
        ++row.dropped;
        continue;
      }
      row.samples.push_back({c, x, range});
      row.points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(h - range));
      row.labels.push_back(static_cast<std::uint8_t>(label));
    }
  }
  return rows;
}

// The rows one after another: the cloud, its labels, the profiles, the counts.
void gather(std::vector<Row>& rows, SynthScan& s) {
  std::size_t n = 0, m = 0;
  for (const auto& r : rows) n += r.points.size(), m += r.samples.size();
  s.cloud.points.reserve(n);
  s.cloud.labels.reserve(n);
  s.profiles.reserve(m);
  for (auto& r : rows) {
    s.cloud.points.insert(s.cloud.points.end(), r.points.begin(), r.points.end());
    s.cloud.labels.insert(s.cloud.labels.end(), r.labels.begin(), r.labels.end());
    s.profiles.insert(s.profiles.end(), r.samples.begin(), r.samples.end());
    s.dropped += r.dropped;
  }
  for (auto l : s.cloud.labels) {
    if (l == static_cast<std::uint8_t>(PointLabel::part))
      ++s.part_points;
    else if (l == static_cast<std::uint8_t>(PointLabel::belt))
      ++s.belt_points;
    else
      ++s.outlier_points;
  }
}

}  // namespace

namespace detail {

// Realistic outliers round the part, a share of its points: returns in the air in its box grown by
// 50 mm (60 %), streaks of mixed pixels below its rims (30 %), specular blobs on the belt beside it.
void addAirOutliers(const ScannerOptions& o, SynthScan& s) {
  Aabb box;
  std::vector<Eigen::Vector3f> part_pts;
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    if (s.cloud.labels[i] == static_cast<std::uint8_t>(PointLabel::part)) {
      const auto& p = s.cloud.points[i];
      box.min = box.min.cwiseMin(p), box.max = box.max.cwiseMax(p);
      part_pts.push_back(p);
    }
  const Eigen::Vector3f centre = (box.min + box.max) / 2;
  std::mt19937_64 rng(splitmix(o.seed ^ 0x6f75746c69657273ULL));
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const auto total = static_cast<std::size_t>(std::llround(o.air_outliers * static_cast<double>(s.part_points)));
  auto add = [&](float x, float y, float z) {
    s.cloud.points.emplace_back(x, y, std::max(0.0f, z));
    s.cloud.labels.push_back(static_cast<std::uint8_t>(PointLabel::outlier));
    ++s.outlier_points;
  };
  const float g = 50;
  const std::size_t air = total * 6 / 10, streaks = total * 3 / 10;
  for (std::size_t k = 0; k < air; ++k)
    add(static_cast<float>(box.min.x() - g + uni(rng) * (box.max.x() - box.min.x() + 2 * g)),
        static_cast<float>(box.min.y() - g + uni(rng) * (box.max.y() - box.min.y() + 2 * g)),
        static_cast<float>(box.min.z() - g + uni(rng) * (box.max.z() - box.min.z() + 2 * g)));
  // Streaks: mixed pixels along the line of sight at a rim point (the part point farthest out
  // on a ray from the centre in a random direction, so rims get them all along, not only at
  // corners): between the rim's height and the belt, drifting at most one sample pitch outward.
  for (std::size_t made = 0; made < streaks;) {
    const double a = 2 * std::numbers::pi * uni(rng);
    const Eigen::Vector3f d(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0);
    const Eigen::Vector3f* rim = &part_pts.front();
    float out = -1;
    for (const auto& p : part_pts) {
      const Eigen::Vector3f q = p - centre;
      const float along = q.x() * d.x() + q.y() * d.y();
      if (along > out && std::abs(q.x() * d.y() - q.y() * d.x()) < 2.0f) out = along, rim = &p;
    }
    const int len = 3 + static_cast<int>(uni(rng) * 6);
    for (int t = 1; t <= len && made < streaks; ++t, ++made) {
      const float f = static_cast<float>(t) / static_cast<float>(len + 1);
      const float step = static_cast<float>(std::min(o.x_pitch_mm, o.frame_pitch_mm)) * f;
      add(rim->x() + step * d.x(), rim->y() + step * d.y(), rim->z() * (1 - f));
    }
  }
  // Specular blobs on the belt 20-50 mm beside the part's box.
  for (std::size_t made = air + streaks; made < total;) {
    const double a = 2 * std::numbers::pi * uni(rng), out = 20 + 30 * uni(rng);
    const float cx = static_cast<float>(std::clamp<double>(centre.x() + std::cos(a) * 1e4, box.min.x() - out, box.max.x() + out));
    const float cy = static_cast<float>(std::clamp<double>(centre.y() + std::sin(a) * 1e4, box.min.y() - out, box.max.y() + out));
    const int n = 5 + static_cast<int>(uni(rng) * 26);
    for (int t = 0; t < n && made < total; ++t, ++made)
      add(cx + static_cast<float>(6 * uni(rng) - 3), cy + static_cast<float>(6 * uni(rng) - 3), static_cast<float>(2 * uni(rng)));
  }
}

// Rims on the top surface, densified to <= 2 mm between points.
void addRims(const PartModel& part, SynthScan& s) {
  for (const auto& rim : part.rims) {
    std::vector<Eigen::Vector3d> out;
    for (std::size_t k = 0; k < rim.size(); ++k) {
      const Vec2 &a = rim[k], &b = rim[(k + 1) % rim.size()];
      const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 2.0)));
      for (int t = 0; t < steps; ++t) {
        const Vec2 p = a + (b - a) * (static_cast<double>(t) / steps);
        out.push_back(s.part_to_base * Eigen::Vector3d(p.x(), p.y(), part.height(p.x(), p.y())));
      }
    }
    s.rims.push_back(std::move(out));
  }
}

}  // namespace detail

SynthScan synthesize(const PartModel& part, const ScannerOptions& o) {
  o.validate();
  if (!part.surface) throw Error(ErrorKind::usage, "the part has no surface function");
  if (o.rig) return detail::synthesizeRig(part, o);
  SynthScan s;
  const Grid grid = detail::placeOnBelt(part, o, s);
  std::vector<Row> rows = scanRows(part, o, grid, s.part_to_base);
  gather(rows, s);
  if (o.air_outliers > 0 && s.part_points > 0) detail::addAirOutliers(o, s);
  if (part.height) detail::addRims(part, s);
  return s;
}

}  // namespace spraypath
