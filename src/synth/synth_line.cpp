// A synthetic line stream: many mixed parts passing the sensor, frame by frame.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "raycast.hpp"
#include "spraypath/error.hpp"
#include "spraypath/synth.hpp"
#include "synth_internal.hpp"

namespace spraypath {

using detail::splitmix;
using detail::Vec2;

void LineStreamOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (parts < 1) bad("a line stream needs at least one part");
  if (!(belt_width_mm > 0) || !(pitch_mm > 0) || !(sensor_height_mm > 0))
    bad("belt width, pitch and sensor height must be > 0 mm");
  if (!(gap_min_mm > 0) || !(gap_max_mm >= gap_min_mm))
    bad(fmt::format("gaps must satisfy 0 < min ({}) <= max ({}) mm", gap_min_mm, gap_max_mm));
  if (!(side_by_side >= 0 && side_by_side <= 1)) bad("side_by_side must be a share in [0, 1]");
  if (!(noise_mm >= 0)) bad("noise must be >= 0 mm");
  if (!(outliers >= 0 && outliers < 1)) bad("outliers must be a share in [0, 1)");
  if (!(air_outliers >= 0 && air_outliers < 1)) bad("realistic outliers must be a share in [0, 1)");
  if (!(dropout_parts >= 0 && dropout_parts <= 1)) bad("the share of parts with a dropout must be in [0, 1]");
  if (rig) rig->validate();
  for (const auto& n : names) (void)makePart(n);  // throws for an unknown name
}

LineGenerator::LineGenerator(const LineStreamOptions& options) : o_(options), rng_(options.seed) {
  const LineStreamOptions& o = o_;
  o.validate();
  // The default mixture is the furniture panels (the dome came later; streams stay as recorded).
  const std::vector<std::string> names =
      o.names.empty() ? std::vector<std::string>{"door", "holes", "curved", "raised", "saddle", "lshape"} : o.names;
  for (const auto& n : names) models_.push_back(makePart(n));
  std::mt19937_64& rng = rng_;
  std::uniform_real_distribution<double> unit(0, 1);
  const double half = o.belt_width_mm / 2, edge = 30, side_gap = 60;
  double y_cursor = 50;  // belt before the first part
  for (std::size_t k = 0; k < o.parts; ++k) {
    const PartModel& m = models_[k % models_.size()];
    PlacedPart p;
    p.name = m.name;
    p.yaw_deg = 180 * unit(rng);
    const Eigen::Rotation2Dd r(p.yaw_deg * std::numbers::pi / 180);
    Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Vec2& c : {m.min_uv, Vec2(m.max_uv.x(), m.min_uv.y()), m.max_uv, Vec2(m.min_uv.x(), m.max_uv.y())})
      lo = lo.cwiseMin(r * c), hi = hi.cwiseMax(r * c);
    const Vec2 size = hi - lo;
    if (size.x() > o.belt_width_mm - 2 * edge)
      throw Error(ErrorKind::usage,
                  fmt::format("a {} at {:.0f}° needs {:.0f} mm of belt width", m.name, p.yaw_deg, size.x() + 2 * edge));
    Vec2 at;  // where the rotated box's low corner goes
    const bool want_beside = k > 0 && unit(rng) < o.side_by_side;
    const PlacedPart* prev = k > 0 ? &parts_.back() : nullptr;
    const bool right = prev && prev->max.x() + side_gap + size.x() < half - edge;
    const bool left = prev && prev->min.x() - side_gap - size.x() > -half + edge;
    const bool beside_prev = k > 1 && parts_[k - 2].min.y() == prev->min.y();  // no third part abreast
    if (want_beside && !beside_prev && (right || left)) {
      at = Vec2(right ? prev->max.x() + side_gap : prev->min.x() - side_gap - size.x(), prev->min.y() - 0.5 * o.pitch_mm);
    } else {
      const double gap = o.gap_min_mm + (o.gap_max_mm - o.gap_min_mm) * unit(rng);
      double y0 = y_cursor;
      for (const auto& q : parts_) y0 = std::max(y0, q.max.y() + gap);
      at = Vec2(-half + edge + (o.belt_width_mm - 2 * edge - size.x()) * unit(rng), y0);
    }
    // Half a pitch off the sample grid, as synthesize() places a single part.
    const Vec2 centre = at - lo + Vec2(0.5, 0.5) * o.pitch_mm;
    p.part_to_base = Eigen::Isometry3d::Identity();
    p.part_to_base.linear() = Eigen::AngleAxisd(p.yaw_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.part_to_base.translation() = Eigen::Vector3d(centre.x(), centre.y(), 0);
    p.min = centre + lo, p.max = centre + hi;
    parts_.push_back(p);
  }
  double y_end = 0;
  for (const auto& q : parts_) y_end = std::max(y_end, q.max.y());
  scan_.sensor_height_mm = o.sensor_height_mm;
  scan_.pitch_mm_per_frame = o.pitch_mm;
  frames_ = static_cast<std::int64_t>(std::ceil((y_end + 100) / o.pitch_mm));
  if (o.rig) placeSolids();
  if (o.air_outliers > 0 || o.dropout_parts > 0) placeOutliersAndDropouts();
}

// Each part's top height; its specular blobs on the belt beside it (10 % of its realistic
// outliers, 5–30 points each, 1–8 mm above the belt, 10–80 mm off its box); a dropout of 3–10
// frames in the middle half of the share of parts that get one. From the seed, apart from the
// layout's draws (the layout stays as it was).
void LineGenerator::placeOutliersAndDropouts() {
  std::mt19937_64 rng(splitmix(o_.seed ^ 0x0b10b5ULL));
  std::uniform_real_distribution<double> u(0, 1);
  const double pitch = o_.pitch_mm;
  for (std::size_t k = 0; k < parts_.size(); ++k) {
    const PlacedPart& p = parts_[k];
    const Vec2 size = p.max - p.min;
    double top = 0;
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; j <= 20; ++j)
        if (const auto hit = surfaceAt(models_[k % models_.size()], p.part_to_base, p.min.x() + size.x() * i / 20,
                                       p.min.y() + size.y() * j / 20))
          top = std::max(top, hit->z);
    tops_.push_back(std::max(top, models_[k % models_.size()].thickness_mm));
    const double expected = 0.1 * o_.air_outliers * 0.7 * size.x() * size.y() / (pitch * pitch) / 17.5;
    const int blobs = static_cast<int>(expected) + (u(rng) < expected - std::floor(expected) ? 1 : 0);
    for (int b = 0; b < blobs; ++b) {
      Vec2 at = p.min;
      for (int tries = 0; tries < 20; ++tries) {  // somewhere round the box, off it
        at = Vec2(p.min.x() - 80 + (size.x() + 160) * u(rng), p.min.y() - 80 + (size.y() + 160) * u(rng));
        const Vec2 off = (p.min - at).cwiseMax(at - p.max);
        if (off.maxCoeff() > 10) break;
      }
      blobs_.push_back({at, pitch * std::sqrt((5 + 25 * u(rng)) / std::numbers::pi), 1 + 7 * u(rng)});
    }
    if (u(rng) < o_.dropout_parts) {
      const auto from = static_cast<std::int64_t>(std::floor((p.min.y() + (0.25 + 0.5 * u(rng)) * size.y()) / pitch));
      o_.dropped_frames.emplace_back(from, from + 3 + static_cast<std::int64_t>(8 * u(rng)));
    }
  }
  std::sort(blobs_.begin(), blobs_.end(), [](const Blob& a, const Blob& b) { return a.centre.y() < b.centre.y(); });
  for (const Blob& b : blobs_) blob_reach_mm_ = std::max(blob_reach_mm_, b.radius_mm);
}

// LineStreamOptions::air_outliers on one frame of one sensor (`line` in the order of its laser
// line, rays along `dir`): streaks off the rims first (from the geometry as scanned), then
// reflections in the air round the parts, then the blobs on the belt.
void LineGenerator::addRealisticOutliers(std::int64_t c, std::uint64_t sensor, const Eigen::Vector3d& dir,
                                         std::vector<RaySample>& line) const {
  if (line.empty() || !(dir.z() < -1e-9)) return;
  std::mt19937_64 rng(splitmix(o_.seed ^ splitmix(static_cast<std::uint64_t>(c)) ^ splitmix(0x0a1e0000ULL + sensor)));
  std::uniform_real_distribution<double> u(0, 1);
  const double air = o_.air_outliers, grow = 50, down = -dir.z();
  // Streaks: at a rim (a part's sample beside one more than 10 mm farther along its ray), the next
  // 3–8 samples past it fall from the part's range to their own.
  std::vector<std::size_t> rims;
  std::size_t on_part = 0;
  for (std::size_t i = 0; i < line.size(); ++i) on_part += line[i].part >= 0 && std::isfinite(line[i].t);
  for (std::size_t i = 0; i + 1 < line.size(); ++i)
    if (std::isfinite(line[i].t) && std::isfinite(line[i + 1].t) && line[i].part != line[i + 1].part &&
        std::abs(line[i].t - line[i + 1].t) > 10)
      rims.push_back(i);
  const double streak = rims.empty() ? 0 : std::min(1.0, 0.3 * air * static_cast<double>(on_part) / (5.5 * rims.size()));
  const std::vector<RaySample> scanned = line;
  for (std::size_t i : rims) {
    if (u(rng) >= streak) continue;
    const bool part_first = scanned[i].t < scanned[i + 1].t;  // the nearer side is the part's top
    const double from = part_first ? scanned[i].t : scanned[i + 1].t;
    const auto length = static_cast<std::ptrdiff_t>(3 + 6 * u(rng));
    for (std::ptrdiff_t m = 0; m < length; ++m) {
      const std::ptrdiff_t j = part_first ? static_cast<std::ptrdiff_t>(i) + 1 + m : static_cast<std::ptrdiff_t>(i) - m;
      if (j < 0 || j >= static_cast<std::ptrdiff_t>(line.size()) || !std::isfinite(scanned[j].t)) break;
      const double fall = static_cast<double>(m + 1) / static_cast<double>(length + 1);
      line[j].t = from + fall * (scanned[j].t - from);
    }
  }
  // Reflections: a sample whose ray meets the belt or a part within a part's box grown by 50 mm
  // returns from a point of its ray in the air inside that box.
  const double y = line.front().origin.y();
  std::vector<std::size_t> near;  // the parts this frame passes, found once for all its samples
  for (std::size_t k = 0; k < parts_.size(); ++k)
    if (y >= parts_[k].min.y() - grow - 200 && y <= parts_[k].max.y() + grow + 200) near.push_back(k);
  for (RaySample& s : line) {
    if (!std::isfinite(s.t)) continue;
    const Eigen::Vector3d at = s.origin + s.t * dir;
    for (std::size_t k : near) {
      const PlacedPart& p = parts_[k];
      if (at.x() < p.min.x() - grow || at.x() > p.max.x() + grow || at.y() < p.min.y() - grow || at.y() > p.max.y() + grow)
        continue;
      if (u(rng) < 0.6 * air) {
        const double lo = std::max(0.0, (s.origin.z() - (tops_[k] + grow)) / down);
        if (s.t > lo) s.t = lo + u(rng) * (s.t - lo);
      }
      break;
    }
  }
  // Blobs: the belt's samples within a blob return from just above the belt.
  const double reach = blob_reach_mm_;
  const auto first =
      std::lower_bound(blobs_.begin(), blobs_.end(), y - reach - 200, [](const Blob& b, double v) { return b.centre.y() < v; });
  for (RaySample& s : line) {
    if (s.part >= 0 || !std::isfinite(s.t)) continue;
    const Eigen::Vector3d at = s.origin + s.t * dir;
    for (auto b = first; b != blobs_.end() && b->centre.y() < y + reach + 200; ++b)
      if ((at.head<2>() - b->centre).norm() < b->radius_mm) {
        s.t -= b->lift_mm / down;
        break;
      }
  }
}

// A rig's rays meet each part's solid (its own, or the slab under its top surface), cast in the
// part's frame (each caster tests its own bounding box first).
void LineGenerator::placeSolids() {
  for (const PartModel& m : models_)
    solids_.push_back(std::make_shared<const detail::RayCaster>(m.solid ? *m.solid : tessellate(m, 2.0)));
  for (const PlacedPart& p : parts_) to_part_.push_back(p.part_to_base.inverse());
}

bool LineGenerator::dropped(std::int64_t c) const {
  return std::any_of(o_.dropped_frames.begin(), o_.dropped_frames.end(),
                     [c](const auto& r) { return c >= r.first && c < r.second; });
}

// One frame of one sensor of the rig: a sample every pitch along its line, the first solid its
// ray meets, else the belt (within its width), with noise and outliers.
void LineGenerator::rigSamples(std::int64_t c, std::size_t k, std::vector<Eigen::Vector2d>& samples) const {
  const RigSensor& s = o_.rig->sensors[k];
  const Eigen::Vector3d x_axis = s.extrinsic.block<3, 1>(0, 0), dir = s.extrinsic.block<3, 1>(0, 2);
  const Eigen::Vector3d origin = s.extrinsic.block<3, 1>(0, 3) + Eigen::Vector3d(0, static_cast<double>(c) * o_.pitch_mm, 0);
  const double max_range = s.max_range_mm > 0 ? s.max_range_mm : 1e6, half = o_.belt_width_mm / 2;
  std::mt19937_64 rng(splitmix(o_.seed ^ splitmix(static_cast<std::uint64_t>(c)) ^ splitmix(0x5e45 + k)));
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  samples.clear();
  std::vector<RaySample> line;
  const auto i0 = static_cast<std::int64_t>(std::ceil(s.fov_min_mm / o_.pitch_mm));
  const auto i1 = static_cast<std::int64_t>(std::floor(s.fov_max_mm / o_.pitch_mm));
  for (std::int64_t i = i0; i <= i1; ++i) {
    const double x = static_cast<double>(i) * o_.pitch_mm;
    const Eigen::Vector3d o = origin + x * x_axis;
    const double t_belt = dir.z() < -1e-12 ? -o.z() / dir.z() : std::numeric_limits<double>::infinity();
    double t = t_belt;
    bool part = false;
    int which = -1;
    for (std::size_t p = 0; p < parts_.size(); ++p) {
      const Eigen::Isometry3d& to_part = to_part_[p];
      if (const auto hit = solids_[p % solids_.size()]->cast(to_part * o, to_part.linear() * dir, t))
        t = hit->t, part = true, which = static_cast<int>(p);
    }
    const double r_out = uni(rng), r_mag = uni(rng), r_sign = uni(rng), r_noise = noise(rng);
    const Eigen::Vector3d at = o + t * dir;
    double range = std::numeric_limits<double>::quiet_NaN();
    if (part || (std::isfinite(t) && std::abs(at.x()) <= half)) {  // else off the belt: no return
      range = t + o_.noise_mm * r_noise;
      if (r_out < o_.outliers) range += (r_sign < 0.5 ? -1 : 1) * (3 + 147 * r_mag);
    }
    samples.emplace_back(x, range);
    if (o_.air_outliers > 0) line.push_back({o, range, which});
  }
  if (o_.air_outliers > 0) {
    addRealisticOutliers(c, k + 1, dir, line);
    for (std::size_t i = 0; i < samples.size(); ++i) samples[i].y() = line[i].t;
  }
  for (auto& sample : samples)  // the sensor's range limits
    if (!(sample.y() > s.min_range_mm) || sample.y() > max_range) sample.y() = std::numeric_limits<double>::quiet_NaN();
}

bool LineGenerator::nextRig(std::int64_t& counter, std::vector<std::vector<Eigen::Vector2d>>& samples) {
  if (!o_.rig) throw Error(ErrorKind::usage, "synth-line: nextRig() needs a rig (LineStreamOptions::rig)");
  for (; at_ < frames_; ++at_) {
    if (dropped(at_)) continue;
    samples.resize(o_.rig->sensors.size());
    for (std::size_t k = 0; k < samples.size(); ++k) rigSamples(at_, k, samples[k]);
    counter = at_++;
    return true;
  }
  return false;
}

bool LineGenerator::next(std::int64_t& counter, std::vector<Eigen::Vector2d>& samples) {
  if (o_.rig) throw Error(ErrorKind::usage, "synth-line: a rig's frames come from nextRig()");
  const double half = o_.belt_width_mm / 2;
  const auto across = static_cast<int>(std::floor(o_.belt_width_mm / o_.pitch_mm));
  std::vector<std::size_t> here;
  std::vector<RaySample> line;
  for (; at_ < frames_; ++at_) {
    const std::int64_t c = at_;
    const bool skip = dropped(c);
    const double y = static_cast<double>(c) * o_.pitch_mm;
    here.clear();
    for (std::size_t k = 0; k < parts_.size(); ++k)
      if (y >= parts_[k].min.y() && y <= parts_[k].max.y()) here.push_back(k);
    samples.clear();
    line.clear();
    for (int i = 0; i <= across; ++i) {
      const double x = -half + i * o_.pitch_mm;
      double h = 0;
      int which = -1;
      for (auto k : here) {
        const auto& q = parts_[k];
        if (x < q.min.x() || x > q.max.x()) continue;
        const auto hit = surfaceAt(models_[k % models_.size()], q.part_to_base, x, y);
        if (hit && hit->z >= h) h = hit->z, which = static_cast<int>(k);
      }
      double n = o_.noise_mm > 0 ? o_.noise_mm * noise_(rng_) : 0;  // drawn for dropped frames too: same noise either way
      if (o_.outliers > 0 && unit_(rng_) < o_.outliers) n += (unit_(rng_) < 0.5 ? -1 : 1) * (3 + 147 * unit_(rng_));
      if (!skip) samples.emplace_back(x, o_.sensor_height_mm - h + n);
      if (!skip && o_.air_outliers > 0) line.push_back({Eigen::Vector3d(x, y, o_.sensor_height_mm), samples.back().y(), which});
    }
    if (skip) continue;
    if (o_.air_outliers > 0) {
      addRealisticOutliers(c, 0, -Eigen::Vector3d::UnitZ(), line);
      for (std::size_t i = 0; i < samples.size(); ++i) samples[i].y() = line[i].t;
    }
    counter = c;
    ++at_;
    return true;
  }
  return false;
}

LineStream synthesizeLine(const LineStreamOptions& o) {
  LineGenerator g(o);
  LineStream out;
  out.parts = g.parts();
  out.scan = g.scan();
  out.frames = g.frames();
  out.dropped_frames = g.droppedFrames();
  std::int64_t c = 0;
  std::vector<Eigen::Vector2d> samples;
  while (g.next(c, samples))
    for (const auto& s : samples) out.profiles.push_back({c, s.x(), s.y()});
  return out;
}

}  // namespace spraypath
