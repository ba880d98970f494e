// A synthetic line stream: many mixed parts passing the sensor, frame by frame.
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

void LineStreamOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (parts < 1) bad("a line stream needs at least one part");
  if (!(belt_width_mm > 0) || !(pitch_mm > 0) || !(sensor_height_mm > 0))
    bad("belt width, pitch and sensor height must be > 0 mm");
  if (!(gap_min_mm > 0) || !(gap_max_mm >= gap_min_mm))
    bad(fmt::format("gaps must satisfy 0 < min ({}) <= max ({}) mm", gap_min_mm, gap_max_mm));
  if (!(side_by_side >= 0 && side_by_side <= 1)) bad("side_by_side must be a share in [0, 1]");
  if (!(noise_mm >= 0)) bad("noise must be >= 0 mm");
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
}

bool LineGenerator::next(std::int64_t& counter, std::vector<Eigen::Vector2d>& samples) {
  const double half = o_.belt_width_mm / 2;
  const auto across = static_cast<int>(std::floor(o_.belt_width_mm / o_.pitch_mm));
  std::vector<std::size_t> here;
  for (; at_ < frames_; ++at_) {
    const std::int64_t c = at_;
    bool dropped = false;
    for (const auto& [from, to] : o_.dropped_frames) dropped |= c >= from && c < to;
    const double y = static_cast<double>(c) * o_.pitch_mm;
    here.clear();
    for (std::size_t k = 0; k < parts_.size(); ++k)
      if (y >= parts_[k].min.y() && y <= parts_[k].max.y()) here.push_back(k);
    samples.clear();
    for (int i = 0; i <= across; ++i) {
      const double x = -half + i * o_.pitch_mm;
      double h = 0;
      for (auto k : here) {
        const auto& q = parts_[k];
        if (x < q.min.x() || x > q.max.x()) continue;
        const auto hit = surfaceAt(models_[k % models_.size()], q.part_to_base, x, y);
        if (hit) h = std::max(h, hit->z);
      }
      const double n = o_.noise_mm > 0 ? o_.noise_mm * noise_(rng_) : 0;  // drawn for dropped frames too: same noise either way
      if (!dropped) samples.emplace_back(x, o_.sensor_height_mm - h + n);
    }
    if (dropped) continue;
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
  std::int64_t c = 0;
  std::vector<Eigen::Vector2d> samples;
  while (g.next(c, samples))
    for (const auto& s : samples) out.profiles.push_back({c, s.x(), s.y()});
  return out;
}

}  // namespace spraypath
