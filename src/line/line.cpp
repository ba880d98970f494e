#include "spraypath/line.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "spraypath/error.hpp"

namespace spraypath {

void LineOptions::validate() const {
  scan.validate();
  auto positive = [](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v)) throw Error(ErrorKind::usage, fmt::format("line: {} must be > 0 mm, got {}", what, v));
  };
  positive(belt_tolerance_mm, "belt tolerance");
  positive(gap_mm, "gap between parts");
  positive(side_gap_mm, "side gap between parts");
  positive(max_length_mm, "maximum part length");
  if (!std::isfinite(belt_height_mm)) throw Error(ErrorKind::usage, "line: belt height must be finite");
  if (min_points < 1) throw Error(ErrorKind::usage, "line: min_points must be >= 1");
  if (!(edge_margin_mm >= 0) || !std::isfinite(edge_margin_mm))
    throw Error(ErrorKind::usage, fmt::format("line: edge margin must be >= 0 mm, got {}", edge_margin_mm));
  if (!(end_on_belt_mm >= 0) || !std::isfinite(end_on_belt_mm))
    throw Error(ErrorKind::usage, fmt::format("line: end_on_belt_mm must be >= 0 mm (0: off), got {}", end_on_belt_mm));
  if (neighbours) neighbours->validate();
  if (boundary) boundary->validate();
  if (rig) rig->validate();
}

LineSeparator::LineSeparator(const LineOptions& options) : o_(options) {
  o_.validate();
  auto limit = [](double max) { return max > 0 ? max : std::numeric_limits<double>::infinity(); };
  if (!o_.rig) {
    sensors_.push_back({o_.scan.sensorToBase(), o_.scan.min_range_mm, limit(o_.scan.max_range_mm)});
    return;
  }
  for (const RigSensor& r : o_.rig->sensors) sensors_.push_back({r.extrinsic, r.min_range_mm, limit(r.max_range_mm)});
  o_.neighbours.reset(), o_.boundary.reset();  // a row of ScanNeighbours is one sensor's profile
}

// Where the frame lies on the belt, and how much belt passed since the last one; false for a
// repeated or late frame (positions would go back).
bool LineSeparator::place(Frame& f, std::optional<double> encoder_mm) {
  const std::int64_t counter = f.counter;
  ++stats_.frames;
  if (last_counter_ && counter <= *last_counter_) {
    ++stats_.stale_frames;
    return false;
  }
  const bool jump = last_counter_ && counter > *last_counter_ + 1;
  if (jump) {
    stats_.dropped_frames += static_cast<std::uint64_t>(counter - *last_counter_ - 1);
    ++stats_.frame_jumps;
  }
  f.y = encoder_mm ? *encoder_mm : static_cast<double>(counter) * o_.scan.framePitch();
  if (jump && !open_.empty()) gaps_.push_back({*last_counter_ + 1, counter - 1, last_y_, f.y});
  // Belt seen since the last frame: frames lost in a jump were not seen, so they count as one.
  f.step = last_counter_ && counter == *last_counter_ + 1 ? std::abs(f.y - last_y_) : o_.scan.framePitch();
  last_counter_ = counter;
  last_y_ = f.y;
  return true;
}

// Eq. 1–2 for every valid sample of one sensor; the belt goes, part points stay. The scan's side
// edges and sample count (for the belt-across test) are the first sensor's.
void LineSeparator::addSamples(Frame& f, const std::vector<Eigen::Vector2d>& samples, std::size_t sensor) {
  const Sensor& sn = sensors_[sensor];
  for (const auto& s : samples) {
    ++stats_.samples;
    if (!std::isfinite(s.x()) || !std::isfinite(s.y()) || !(s.y() > 0) || s.y() < sn.min_range || s.y() > sn.max_range) {
      ++stats_.no_return;
      continue;
    }
    const Eigen::Vector4d p = sn.to_base * Eigen::Vector4d(s.x(), 0, s.y(), 1);
    if (sensor == 0) {
      if (!fov_seen_) fov_lo_ = fov_hi_ = p.x(), fov_seen_ = true;
      fov_lo_ = std::min(fov_lo_, p.x()), fov_hi_ = std::max(fov_hi_, p.x());
      ++f.valid;
    }
    if (p.z() <= o_.belt_height_mm + o_.belt_tolerance_mm) {
      ++stats_.belt_points;
      if (o_.end_on_belt_mm > 0) f.belt_x.push_back(p.x());
      continue;
    }
    f.points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y() + f.y), static_cast<float>(p.z()));
    if (o_.rig) f.sensor.push_back(static_cast<float>(sensor));
  }
}

// The part points sorted across the belt (with their sensors), in runs no wider apart than side_gap_mm.
void LineSeparator::makeRuns(Frame& f) {
  auto across = [&](std::size_t a, std::size_t b) { return f.points[a].x() < f.points[b].x(); };
  if (f.sensor.empty()) {
    std::sort(f.points.begin(), f.points.end(), [](const auto& a, const auto& b) { return a.x() < b.x(); });
  } else {
    std::vector<std::size_t> order(f.points.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), across);
    std::vector<Eigen::Vector3f> points(order.size());
    std::vector<float> sensor(order.size());
    for (std::size_t i = 0; i < order.size(); ++i) points[i] = f.points[order[i]], sensor[i] = f.sensor[order[i]];
    f.points = std::move(points), f.sensor = std::move(sensor);
  }
  std::sort(f.belt_x.begin(), f.belt_x.end());
  const auto& pts = f.points;
  for (std::size_t i = 0; i < pts.size();) {
    std::size_t j = i + 1;
    while (j < pts.size() && pts[j].x() - pts[j - 1].x() <= o_.side_gap_mm) ++j;
    f.runs.emplace_back(i, j);
    i = j;
  }
}

// Each run matched to the open parts it overlaps (as they were before this frame); a run that meets
// two parts joins them; a run that meets none starts a track.
void LineSeparator::matchRuns(Frame& f) {
  const std::size_t before = open_.size();
  f.owner.resize(before);
  for (std::size_t k = 0; k < before; ++k) f.owner[k] = k;
  f.run_part.resize(f.runs.size());
  for (std::size_t r = 0; r < f.runs.size(); ++r) {
    const double a = f.points[f.runs[r].first].x(), b = f.points[f.runs[r].second - 1].x();
    std::optional<std::size_t> hit;
    for (std::size_t k = 0; k < before; ++k) {
      if (a > open_[k].x_hi + o_.side_gap_mm || b < open_[k].x_lo - o_.side_gap_mm) continue;
      const std::size_t rk = f.root(k);
      if (!hit)
        hit = rk;
      else if (rk != *hit)
        f.owner[std::max(rk, *hit)] = std::min(rk, *hit), hit = std::min(rk, *hit);
    }
    if (!hit) {
      Open n;
      startScanWork(n);
      n.y_first = f.y;
      n.x_min = a, n.x_max = b;
      n.track = ++tracks_;
      open_.push_back(std::move(n));
      f.owner.push_back(open_.size() - 1);
      hit = open_.size() - 1;
    }
    f.run_part[r] = *hit;
  }
}

// Parts that turned out to be one: each joined into the one it was matched to.
void LineSeparator::joinParts(const Frame& f, std::size_t before) {
  for (std::size_t k = before; k-- > 0;) {
    const std::size_t rk = f.root(k);
    if (rk == k) continue;
    Open& into = open_[rk];
    Open& from = open_[k];
    if (from.started && !into.started) {  // the part goes on under the track it joined
      into.started = true;
      events_.push_back({LineEvent::Kind::started, into.track, 0, f.counter, f.y, into.x_min, into.x_max, into.cloud.size()});
    }
    if (from.started) events_.push_back({LineEvent::Kind::joined, from.track, into.track, f.counter, f.y, 0, 0, 0});
    merge(into, from);
    into.y_first = std::min(into.y_first, from.y_first), into.y_last = std::max(into.y_last, from.y_last);
    into.x_min = std::min(into.x_min, from.x_min), into.x_max = std::max(into.x_max, from.x_max);
    into.x_lo = std::min(into.x_lo, from.x_lo), into.x_hi = std::max(into.x_hi, from.x_hi);
    from = Open{};
  }
}

// Two tracks' points and the work done on them while scanning as one track's, in `into`. The
// larger one's work goes on: the smaller's points are appended as one late row where they lie
// ahead of every point whose work is finished (the usual join: a few returns in the air or mixed
// pixels beside a part, seen a frame or two before the part reached them). Otherwise both tracks'
// rows are merged in belt order (a frame that holds points of both is one row: into's, then
// from's) into a new cloud, and the work done again on it row by row as addPoints does it.
void LineSeparator::merge(Open& into, Open& from) const {
  if (from.cloud.size() > into.cloud.size()) {  // the track id stays into's; the points and their work are from's
    std::swap(into.cloud, from.cloud), std::swap(into.frames, from.frames), std::swap(into.sensor, from.sensor);
    std::swap(into.rows, from.rows), std::swap(into.blocks, from.blocks), std::swap(into.indexed, from.indexed);
    std::swap(into.neighbours, from.neighbours), std::swap(into.boundary, from.boundary);
  }
  if (appendLate(into, from)) return;
  Open m;
  startScanWork(m);
  const std::size_t n = into.cloud.size() + from.cloud.size();
  m.cloud.points.reserve(n), m.frames.reserve(n), m.sensor.reserve(into.sensor.size() + from.sensor.size());
  m.rows.reserve(into.rows.size() + from.rows.size());
  auto append = [&m](const Open& p, const Open::Row& r) { appendPoints(m, p, r.begin, r.end); };
  std::size_t i = 0, j = 0;
  while (i < into.rows.size() || j < from.rows.size()) {
    const bool a = i < into.rows.size() && (j == from.rows.size() || into.rows[i].frame <= from.rows[j].frame);
    const bool b = j < from.rows.size() && (i == into.rows.size() || from.rows[j].frame <= into.rows[i].frame);
    const Open::Row& r = a ? into.rows[i] : from.rows[j];
    const std::size_t begin = m.cloud.size();
    if (a) append(into, into.rows[i++]);
    if (b) append(from, from.rows[j++]);
    scanRow(m, begin, r.frame, r.y);
  }
  into.cloud.points = std::move(m.cloud.points), into.frames = std::move(m.frames), into.sensor = std::move(m.sensor);
  into.rows = std::move(m.rows), into.blocks = std::move(m.blocks), into.indexed = m.indexed;
  into.neighbours = std::move(m.neighbours), into.boundary = std::move(m.boundary);
}

// `from`'s points appended to `into` as one row at the later of their last belt positions, where
// into's work takes them (they reach back to no point whose work is finished) and `from` holds no
// k-d block (its points go into into's next one); false, and nothing changed, otherwise.
bool LineSeparator::appendLate(Open& into, Open& from) const {
  if (!from.blocks.empty() || into.rows.empty() || from.rows.empty()) return false;
  float y_lo = std::numeric_limits<float>::infinity();
  for (const auto& p : from.cloud.points) y_lo = std::min(y_lo, p.y());
  if ((into.neighbours && !into.neighbours->takes(y_lo)) || (into.boundary && !into.boundary->takes(y_lo))) return false;
  const Open::Row last =
      into.rows.back().y >= from.rows.back().y ? into.rows.back() : from.rows.back();  // a copy: scanRow adds a row
  const std::size_t begin = into.cloud.size();
  appendPoints(into, from, 0, from.cloud.size());
  scanRow(into, begin, last.frame, last.y);
  return true;
}

// Points [b, e) of `from` (with their frames and sensors) appended to `to`.
void LineSeparator::appendPoints(Open& to, const Open& from, std::size_t b, std::size_t e) {
  const auto bi = static_cast<std::ptrdiff_t>(b), ei = static_cast<std::ptrdiff_t>(e);
  to.cloud.points.insert(to.cloud.points.end(), from.cloud.points.begin() + bi, from.cloud.points.begin() + ei);
  to.frames.insert(to.frames.end(), from.frames.begin() + bi, from.frames.begin() + ei);
  if (!from.sensor.empty()) to.sensor.insert(to.sensor.end(), from.sensor.begin() + bi, from.sensor.begin() + ei);
}

// This frame's points into their parts, and the work done while scanning on each part's row.
void LineSeparator::addPoints(Frame& f) {
  f.touched.assign(open_.size(), false);
  std::vector<std::size_t> size_before(open_.size());
  for (std::size_t k = 0; k < open_.size(); ++k) size_before[k] = open_[k].cloud.size();
  for (std::size_t r = 0; r < f.runs.size(); ++r) {
    const std::size_t k = f.root(f.run_part[r]);
    Open& p = open_[k];
    const double a = f.points[f.runs[r].first].x(), b = f.points[f.runs[r].second - 1].x();
    if (!f.touched[k]) p.x_lo = a, p.x_hi = b, f.touched[k] = true;
    p.x_lo = std::min(p.x_lo, a), p.x_hi = std::max(p.x_hi, b);
    p.x_min = std::min(p.x_min, a), p.x_max = std::max(p.x_max, b);
    p.y_last = f.y;
    p.quiet_mm = 0;
    for (std::size_t i = f.runs[r].first; i < f.runs[r].second; ++i)
      p.cloud.points.push_back(f.points[i]), p.frames.push_back(f.counter);
    if (!f.sensor.empty())
      p.sensor.insert(p.sensor.end(), f.sensor.begin() + f.runs[r].first, f.sensor.begin() + f.runs[r].second);
  }
  for (std::size_t k = 0; k < open_.size(); ++k) {  // this frame's points of each part: one row
    Open& p = open_[k];
    if (!f.touched[k]) continue;
    if (!p.started && p.cloud.size() >= o_.min_points) {
      p.started = true;
      events_.push_back({LineEvent::Kind::started, p.track, 0, f.counter, f.y, p.x_min, p.x_max, p.cloud.size()});
    }
    scanRow(p, size_before[k], f.counter, f.y);
  }
}

// The row of frame `frame` at belt position y, points [begin, end) of the part just appended: its
// neighbourhoods and boundary verdicts, and the next k-d block where enough points wait for one.
void LineSeparator::scanRow(Open& p, std::size_t begin, std::int64_t frame, double y) const {
  const std::size_t end = p.cloud.size();
  p.rows.push_back({frame, y, begin, end});
  if (p.neighbours) p.neighbours->addRow(p.cloud.points, begin, end, y);
  if (p.boundary) p.boundary->addRow(p.cloud.points, begin, end, y);
  if (o_.index_block_points == 0 || end - p.indexed < o_.index_block_points) return;
  p.blocks.emplace_back(p.cloud.points, p.indexed, end);
  p.indexed = end;
  if (p.boundary) p.boundary->advance(p.cloud.points, p.blocks, p.neighbours ? p.neighbours->estimateMm() : 0);
}

// The parts this frame completes (gap_mm of belt without their points, or end_on_belt_mm of belt
// seen right across them) or cuts at max_length_mm (the rest goes on as a new track).
std::vector<LinePart> LineSeparator::closeParts(const Frame& f) {
  // The belt right across a part's width: returns from x_min to x_max with no wider gap than
  // 4 sample pitches (at least 1 mm).
  const auto& belt_x = f.belt_x;
  const double pitch = f.valid > 1 ? (fov_hi_ - fov_lo_) / static_cast<double>(f.valid - 1) : 1;
  const double tol = std::max(1.0, 4 * pitch);
  auto beltAcross = [&](double lo, double hi) {
    auto it = std::lower_bound(belt_x.begin(), belt_x.end(), lo - tol);
    if (it == belt_x.end() || *it > lo + tol) return false;
    for (double at = *it; ++it != belt_x.end() && *it <= hi + tol; at = *it)
      if (*it - at > tol) return false;
    return *std::prev(it) >= hi - tol;
  };
  std::vector<Open> keep;
  std::vector<LinePart> done;
  for (std::size_t k = 0; k < open_.size(); ++k) {
    if (f.root(k) != k) continue;  // joined into another
    Open& p = open_[k];
    if (!f.touched[k]) {
      p.quiet_mm += f.step;
      p.clear_mm = o_.end_on_belt_mm > 0 && beltAcross(p.x_min, p.x_max) ? p.clear_mm + f.step : 0;
    } else {
      p.clear_mm = 0;
    }
    if (p.quiet_mm > o_.gap_mm || (o_.end_on_belt_mm > 0 && p.clear_mm >= o_.end_on_belt_mm)) {
      done.push_back(close(p, false));
    } else if (p.y_last - p.y_first > o_.max_length_mm) {
      done.push_back(close(p, true));
      Open rest;
      rest.continued = true;
      startScanWork(rest);
      rest.track = ++tracks_;
      rest.x_lo = p.x_lo, rest.x_hi = p.x_hi, rest.x_min = p.x_lo, rest.x_max = p.x_hi;
      rest.y_first = rest.y_last = f.y;
      keep.push_back(std::move(rest));
    } else {
      keep.push_back(std::move(p));
    }
  }
  open_ = std::move(keep);
  return done;
}

std::vector<LinePart> LineSeparator::push(std::int64_t counter, const std::vector<Eigen::Vector2d>& samples,
                                          std::optional<double> encoder_mm) {
  events_.clear();
  Frame f;
  f.counter = counter;
  if (!place(f, encoder_mm)) return {};
  addSamples(f, samples, 0);
  return separate(f);
}

std::vector<LinePart> LineSeparator::push(const RigFrame& frame) {
  events_.clear();
  if (frame.samples.size() != sensors_.size())
    throw Error(ErrorKind::usage,
                fmt::format("line: a rig frame of {} sensors for a rig of {}", frame.samples.size(), sensors_.size()));
  Frame f;
  f.counter = frame.counter;
  if (!place(f, frame.encoder_mm)) return {};
  absent_.resize(sensors_.size());
  for (std::size_t k = 0; k < sensors_.size(); ++k) {
    if (frame.samples[k])
      addSamples(f, *frame.samples[k], k);
    else
      absent_[k].push_back(f.counter);
  }
  return separate(f);
}

// A placed frame's points into the parts on the belt; the parts it completes, debris counted.
std::vector<LinePart> LineSeparator::separate(Frame& f) {
  makeRuns(f);
  const std::size_t before = open_.size();
  matchRuns(f);
  joinParts(f, before);
  addPoints(f);
  std::vector<LinePart> out;
  for (auto& d : closeParts(f))
    if (d.cloud.size() >= o_.min_points) {  // too few points: debris, counted
      d.sequence = ++sequence_;
      ++stats_.parts;
      out.push_back(std::move(d));
    } else {
      ++stats_.debris;
      events_.push_back({LineEvent::Kind::debris, d.track, 0, f.counter, f.y, 0, 0, d.cloud.size()});
    }
  if (open_.empty()) forgetTheBelt();
  return out;
}

// With no part on the belt, the frames sensors missed so far are no part's.
void LineSeparator::forgetTheBelt() {
  for (auto& a : absent_) a.clear();
  gaps_.clear();
}

std::vector<LinePart> LineSeparator::finish() {
  events_.clear();
  std::vector<LinePart> out;
  std::sort(open_.begin(), open_.end(),
            [](const Open& a, const Open& b) { return a.y_first != b.y_first ? a.y_first < b.y_first : a.x_min < b.x_min; });
  for (auto& p : open_) {
    LinePart d = close(p, false);
    if (d.cloud.size() < o_.min_points) {
      ++stats_.debris;
      events_.push_back({LineEvent::Kind::debris, d.track, 0, d.last_frame, p.y_last, 0, 0, d.cloud.size()});
      continue;
    }
    d.sequence = ++sequence_;
    ++stats_.parts;
    out.push_back(std::move(d));
  }
  open_.clear();
  forgetTheBelt();
  return out;
}

std::vector<std::pair<std::uint64_t, std::size_t>> LineSeparator::openTracks() const {
  std::vector<std::pair<std::uint64_t, std::size_t>> out;
  for (const auto& p : open_) out.emplace_back(p.track, p.cloud.size());
  std::sort(out.begin(), out.end());
  return out;
}

void LineSeparator::startScanWork(Open& part) const {
  if (!o_.neighbours) return;
  part.neighbours.emplace(*o_.neighbours);
  if (o_.boundary && o_.index_block_points > 0) part.boundary.emplace(*o_.boundary, o_.neighbours->band);
}

// A rig's part: its points' sensors as the "sensor" field, and a diagnostic for every sensor
// that sent nothing for some of its frames.
void LineSeparator::rigSensors(Open& p, LinePart& d) const {
  d.cloud.scalars.push_back({"sensor", std::move(p.sensor)});
  const std::int64_t frames = d.last_frame - d.first_frame + 1;
  for (std::size_t k = 0; k < absent_.size(); ++k) {
    const auto& a = absent_[k];
    const auto missing = std::upper_bound(a.begin(), a.end(), d.last_frame) - std::lower_bound(a.begin(), a.end(), d.first_frame);
    if (missing == 0) continue;
    const std::string& name = o_.rig->sensors[k].name;
    d.diagnostics.push_back(
        {DiagnosticCode::sensor_lost,
         fmt::format("sensor '{}' sent nothing for {} of the part's {} frames: the part is planned from what the other "
                     "sensors saw there",
                     name, missing, frames),
         {{"sensor", static_cast<double>(k + 1)},
          {"frames_missing", static_cast<double>(missing)},
          {"frames", static_cast<double>(frames)}}});
  }
}

LinePart LineSeparator::close(Open& p, bool split) {
  LinePart d;
  d.track = p.track;
  d.cloud = std::move(p.cloud);
  d.index_blocks = std::move(p.blocks);
  d.neighbours = std::move(p.neighbours);
  d.boundary = std::move(p.boundary);
  d.split = split;
  d.continued = p.continued;
  d.first_belt_mm = p.y_first;
  if (!p.frames.empty()) {
    const auto [lo, hi] = std::minmax_element(p.frames.begin(), p.frames.end());
    d.first_frame = *lo, d.last_frame = *hi;
  }
  if (!d.cloud.empty()) {
    const Aabb box = boundingBox(d.cloud.points);
    d.min = Eigen::Vector2d(box.min.x(), box.min.y());
    d.max = Eigen::Vector2d(box.max.x(), box.max.y());
  }
  d.touches_side = fov_seen_ && (d.min.x() <= fov_lo_ + o_.edge_margin_mm || d.max.x() >= fov_hi_ - o_.edge_margin_mm);
  if (d.touches_side)
    d.diagnostics.push_back(
        {DiagnosticCode::part_at_scan_side,
         fmt::format("the part reaches the scan's side edge (x {:.1f} to {:.1f} mm, scan {:.1f} to "
                     "{:.1f} mm): it may be cut off",
                     d.min.x(), d.max.x(), fov_lo_, fov_hi_),
         {{"min_x_mm", d.min.x()}, {"max_x_mm", d.max.x()}, {"scan_min_x_mm", fov_lo_}, {"scan_max_x_mm", fov_hi_}}});
  if (split) {
    ++stats_.splits;
    d.diagnostics.push_back(
        {DiagnosticCode::part_cut_at_max_length,
         fmt::format("the part is longer than {} mm along the belt: cut here, the rest follows as the next part",
                     o_.max_length_mm),
         {{"max_length_mm", o_.max_length_mm}}});
  }
  if (d.continued) d.diagnostics.push_back({DiagnosticCode::part_continued, "the rest of a part cut at the maximum length", {}});
  if (o_.rig) rigSensors(p, d);
  sayGaps(d);
  return d;
}

// A diagnostic for every run of frames never sent inside the part's span: one part, with a hole in
// its scan there.
void LineSeparator::sayGaps(LinePart& d) const {
  for (const Gap& g : gaps_) {
    if (g.from <= d.first_frame || g.to >= d.last_frame) continue;
    const auto frames = static_cast<double>(g.to - g.from + 1);
    d.diagnostics.push_back(
        {DiagnosticCode::frames_missing_in_part,
         fmt::format("frames {} to {} ({}) never came while the part passed (belt {:.1f} to {:.1f} mm): it is planned as "
                     "one part with a hole in its scan there",
                     g.from, g.to, frames, g.from_mm, g.to_mm),
         {{"frames", frames}, {"from_mm", g.from_mm}, {"to_mm", g.to_mm}}});
    d.scan_gaps.push_back({g.from_mm, g.to_mm});
  }
}

}  // namespace spraypath
