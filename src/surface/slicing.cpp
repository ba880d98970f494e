#include "spraypath/slicing.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <cmath>

#include "spraypath/error.hpp"
#include "spraypath/kdtree.hpp"

namespace spraypath {

void SliceOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(interval_mm > 0) || !std::isfinite(interval_mm)) bad(fmt::format("path interval must be > 0 mm, got {}", interval_mm));
  if (!(band_factor >= 1 && band_factor <= 100)) bad(fmt::format("band factor must be in [1, 100], got {}", band_factor));
  if (!(gap_factor > 1) || !std::isfinite(gap_factor)) bad(fmt::format("gap factor must be > 1, got {}", gap_factor));
  if (min_segment_points < 2) bad("min_segment_points must be >= 2");
  for (const auto& [lo, hi] : admissible_intervals_mm)
    if (!(lo > 0 && hi >= lo) || !std::isfinite(hi))
      bad(fmt::format("admissible interval [{}, {}] mm is not a range > 0", lo, hi));
  if (!(pair_factor >= 1) || !std::isfinite(pair_factor)) bad(fmt::format("pair factor must be >= 1, got {}", pair_factor));
  if (plane_count > 1 && (!(plane_spacing_mm > 0) || !std::isfinite(plane_spacing_mm)))
    bad(fmt::format("{} planes need a plane spacing > 0 mm, got {}", plane_count, plane_spacing_mm));
  if (!(outer_plane_spacing_mm >= 0) || !std::isfinite(outer_plane_spacing_mm))
    bad(fmt::format("outer plane spacing must be >= 0 mm, got {}", outer_plane_spacing_mm));
  if (outer_plane_spacing_mm > 0 && plane_count < 3)
    bad(fmt::format("an outer plane spacing needs 3 planes or more, got {}", plane_count));
}

namespace {

constexpr std::uint32_t kGone = ~std::uint32_t{0};  // a point matched away, or a nearest not yet searched

// The nearest of `pts` (sorted by y: a band across the slicing plane runs along y) to q: searched
// outwards from q's y while a nearer point can still lie that far along y. Every one of `pts` lies
// on the other side of the plane, at least `across` from q in x: a point dy from q along y is no
// nearer than dy² + across² (across taken 1e-4 mm short, below any rounding). Ties: the first.
std::uint32_t nearestInBand(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& q, double across) {
  const auto at = static_cast<std::size_t>(
      std::lower_bound(pts.begin(), pts.end(), q.y(), [](const Eigen::Vector3f& p, float y) { return p.y() < y; }) - pts.begin());
  const auto floor2 = static_cast<float>(std::pow(std::max(0.0, across - 1e-4), 2));
  float best = std::numeric_limits<float>::infinity();
  std::size_t who = 0;
  auto offer = [&](std::size_t t) {
    const float d2 = (pts[t] - q).squaredNorm();
    if (d2 < best || (d2 == best && t < who)) best = d2, who = t;
  };
  for (std::size_t t = at; t < pts.size(); ++t) {
    const float dy = pts[t].y() - q.y();
    if (dy * dy + floor2 > best) break;
    offer(t);
  }
  for (std::size_t t = at; t-- > 0;) {
    const float dy = q.y() - pts[t].y();
    if (dy * dy + floor2 > best) break;
    offer(t);
  }
  return static_cast<std::uint32_t>(who);
}

// Plane positions: evenly spaced by chord, or by arc length of the mean surface profile n(s).
// The extent is robust (see the ends below). The arc length is measured on
// the profile averaged over steps of a/8 (scan noise in fine bins would add length).
std::vector<double> planePositions(const std::vector<Eigen::Vector3f>& pts, double spacing, const SliceOptions& o,
                                   double& interval_used, double& length) {
  float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
  for (const auto& p : pts) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
  const double w = std::max(2.0 * spacing, (static_cast<double>(hi) - lo) / 4096.0);
  const auto bins = static_cast<std::size_t>(std::ceil((static_cast<double>(hi) - lo) / w)) + 1;
  struct Bin {
    std::size_t count = 0;
    double sum_s = 0, sum_n = 0;
  };
  std::vector<Bin> bin(bins);
  for (const auto& p : pts) {
    Bin& b = bin[std::min(bins - 1, static_cast<std::size_t>((p.x() - lo) / w))];
    ++b.count, b.sum_s += p.x(), b.sum_n += p.z();
  }
  // The ends: the m-th point from each end, m a quarter of the median bin's count (streaks of mixed
  // pixels and near outliers at a rim are fewer; a corner or a round end loses a few mm).
  std::vector<std::size_t> counts;
  for (const auto& b : bin)
    if (b.count) counts.push_back(b.count);
  std::nth_element(counts.begin(), counts.begin() + static_cast<std::ptrdiff_t>(counts.size() / 2), counts.end());
  const auto m =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(0.25 * static_cast<double>(counts[counts.size() / 2]))));
  auto endAt = [&](bool from_low) {
    std::size_t k = 0, seen = 0;  // bins from that end until they hold m points
    while (k + 1 < bins && seen + bin[from_low ? k : bins - 1 - k].count < m) seen += bin[from_low ? k : bins - 1 - k].count, ++k;
    const double edge = from_low ? lo + static_cast<double>(k + 1) * w : lo + static_cast<double>(bins - 1 - k) * w;
    std::vector<float> near;
    for (const auto& p : pts)
      if (from_low ? p.x() < edge : p.x() >= edge) near.push_back(from_low ? p.x() : -p.x());
    const std::size_t i = std::min(near.size() - 1, m - 1);
    std::nth_element(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(i), near.end());
    return from_low ? static_cast<double>(near[i]) : -static_cast<double>(near[i]);
  };
  const double smin = endAt(true), smax = std::max(smin, endAt(false));
  const auto first_bin = std::min(bins - 1, static_cast<std::size_t>((smin - lo) / w));
  const auto last_bin = std::max(first_bin, std::min(bins - 1, static_cast<std::size_t>((smax - lo) / w)));
  const double chord = smax - smin;
  std::vector<double> s_at, arc_at;  // monotone table s ↦ arc length
  if (o.arc_length_spacing && chord > 0) {
    const auto group = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(o.interval_mm / 8 / w)));
    std::vector<double> ps, pn;  // the profile: mean s and n of each step's points
    for (std::size_t g = first_bin; g <= last_bin; g += group) {
      std::size_t cnt = 0;
      double ss = 0, sn = 0;
      for (std::size_t b = g; b < std::min(g + group, last_bin + 1); ++b)
        cnt += bin[b].count, ss += bin[b].sum_s, sn += bin[b].sum_n;
      if (!cnt) continue;  // a hole across the whole width: bridged by a straight chord
      ps.push_back(ss / static_cast<double>(cnt)), pn.push_back(sn / static_cast<double>(cnt));
    }
    // From each end to the first step's centre along the slope of the first step (a flat end
    // would shorten a steep one).
    const std::size_t k = ps.size();
    auto slope = [&](std::size_t i, std::size_t j) { return k > 1 ? std::hypot(1.0, (pn[j] - pn[i]) / (ps[j] - ps[i])) : 1.0; };
    double arc = (ps.front() - smin) * slope(0, std::min<std::size_t>(1, k - 1));
    s_at.push_back(smin), arc_at.push_back(0);
    for (std::size_t i = 0; i < k; ++i) {
      if (i > 0) arc += std::hypot(ps[i] - ps[i - 1], pn[i] - pn[i - 1]);
      s_at.push_back(ps[i]), arc_at.push_back(arc);
    }
    arc += (smax - ps.back()) * slope(k > 1 ? k - 2 : 0, k - 1);
    s_at.push_back(smax);
    arc_at.push_back(arc);
    length = arc;
  } else {
    length = chord;
  }
  // A relative slack of 1e-4 keeps scan noise on a part whose length is a multiple of a from adding a pass.
  auto n = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(length / o.interval_mm - 1e-4)));
  interval_used = length / static_cast<double>(n);
  double first = interval_used / 2;  // arc length from the start to the first plane
  if (!o.admissible_intervals_mm.empty()) {
    const double smallest = o.admissible_intervals_mm.front().first;
    const auto cap = static_cast<std::size_t>(std::ceil(length / smallest)) + 1;
    for (std::size_t m = 1; m <= cap; ++m) {
      const double lo = length / static_cast<double>(m) * (1 - 1e-4);
      const double s = smallestAdmissible(o.admissible_intervals_mm, lo);
      if (s < 0) continue;
      if (m > 1 && s * static_cast<double>(m - 1) >= length) continue;  // m − 1 planes would do
      n = m, interval_used = s;
      first = std::max(0.0, (length - static_cast<double>(m - 1) * s) / 2);
      break;
    }
  }
  if (o.span_ends && o.admissible_intervals_mm.empty()) {
    const double inset = std::min(2 * spacing, length / 4);
    const double span = length - 2 * inset;
    if (span > o.interval_mm / 2) {
      n = 1 + std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(span / o.interval_mm - 1e-4)));
      interval_used = span / static_cast<double>(n - 1);
      first = inset;
    }
  }
  // Each plane's arc length from the first: j spacings, or with an outer spacing o the ends o from
  // their neighbours.
  const double outer = o.plane_count >= 3 ? o.outer_plane_spacing_mm : 0;
  auto along = [&](std::size_t j) {
    if (outer <= 0 || j == 0) return static_cast<double>(j) * interval_used;
    return outer + static_cast<double>(std::min(j, n - 2) - 1) * interval_used + (j == n - 1 ? outer : 0);
  };
  if (o.plane_count > 0) {
    n = o.plane_count;
    interval_used = n > 1 ? o.plane_spacing_mm : length;
    first = (length - (n > 1 ? along(n - 1) : 0)) / 2;
  }
  std::vector<double> planes;
  for (std::size_t j = 0; j < n; ++j) {
    const double target = first + along(j);
    if (s_at.empty()) {
      planes.push_back(smin + target);
      continue;
    }
    const auto it = std::lower_bound(arc_at.begin(), arc_at.end(), target);
    const std::size_t hi = std::clamp<std::size_t>(static_cast<std::size_t>(it - arc_at.begin()), 1, arc_at.size() - 1);
    const double f = (target - arc_at[hi - 1]) / std::max(1e-12, arc_at[hi] - arc_at[hi - 1]);
    planes.push_back(s_at[hi - 1] + f * (s_at[hi] - s_at[hi - 1]));
  }
  return planes;
}

}  // namespace

double smallestAdmissible(const std::vector<std::pair<double, double>>& windows, double at_least) {
  for (const auto& [lo, hi] : windows)
    if (hi >= at_least) return std::max(lo, at_least);
  return -1;
}

SliceResult sliceCloud(const std::vector<Eigen::Vector3f>& pts, double spacing, const SliceOptions& o) {
  o.validate();
  if (!(spacing > 0)) throw Error(ErrorKind::bad_input, "point spacing is zero: the cloud has no distinct neighbours");
  SliceResult r;
  const std::vector<double> planes = planePositions(pts, spacing, o, r.interval_used_mm, r.surface_length_mm);
  r.planes = planes.size();
  r.band_half_mm = o.band == BandMode::paper ? r.interval_used_mm / 2 : std::min(r.interval_used_mm / 2, o.band_factor * spacing);
  const double d = r.band_half_mm;
  r.cuts.resize(planes.size());
  std::vector<std::size_t> band_count(planes.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t j = 0; j < planes.size(); ++j) {
    const double sj = planes[j];
    std::vector<Eigen::Vector3f> left, right;
    for (const auto& p : pts) {
      const double ds = p.x() - sj;
      if (std::abs(ds) > d) continue;
      (ds < 0 ? left : right).push_back(p);  // a point exactly on the plane counts as right
    }
    band_count[j] = left.size() + right.size();
    r.cuts[j].s = sj;
    if (left.empty() || right.empty()) continue;
    auto byY = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return a.y() < b.y(); };
    std::stable_sort(left.begin(), left.end(), byY);  // for nearestInBand (compacting keeps the order)
    std::stable_sort(right.begin(), right.end(), byY);
    // Mutual nearest pairs; matched points leave the band and the rest are matched again (the
    // paper removes queried points from the band), a few rounds, pairs no longer than max_pair.
    auto& cut = r.cuts[j].points;
    const double max_pair2 = std::pow(o.pair_factor * spacing, 2);
    // A point's nearest on the other side stays its nearest while that one is left: only the
    // points whose nearest was matched away are searched again. A right point can be in a mutual
    // pair only if it is some left point's nearest: only those right points are searched.
    std::vector<std::uint32_t> nr(left.size(), kGone), nl(right.size(), kGone);  // kGone: not known
    for (int round = 0; round < 4 && !left.empty() && !right.empty(); ++round) {
      for (std::size_t i = 0; i < left.size(); ++i)
        if (nr[i] == kGone) nr[i] = nearestInBand(right, left[i], sj - left[i].x());
      for (std::size_t i = 0; i < left.size(); ++i)
        if (const std::uint32_t t = nr[i]; nl[t] == kGone) nl[t] = nearestInBand(left, right[t], right[t].x() - sj);
      std::vector<char> used_l(left.size(), 0), used_r(right.size(), 0);
      std::size_t found = 0;
      for (std::size_t i = 0; i < left.size(); ++i) {
        if (nl[nr[i]] != i) continue;  // not mutual
        const Eigen::Vector3d l = left[i].cast<double>(), rr = right[nr[i]].cast<double>();
        if ((l - rr).squaredNorm() > max_pair2) continue;   // would bridge a gap in the surface
        const double t = (sj - rr.x()) / (l.x() - rr.x());  // eq. 9: the segment r → l meets s = s_j
        Eigen::Vector3d p = rr + t * (l - rr);
        p.x() = sj;  // eq. 10
        cut.push_back(p);
        used_l[i] = used_r[nr[i]] = 1;
        ++found;
      }
      if (found == 0) break;
      // The points left, and their nearest on the other side renumbered (kGone: matched away).
      auto compact = [](std::vector<Eigen::Vector3f>& v, std::vector<std::uint32_t>& nearest, const std::vector<char>& used,
                        const std::vector<char>& used_other) {
        std::vector<std::uint32_t> renumber(used_other.size(), kGone);
        std::uint32_t at = 0;
        for (std::size_t i = 0; i < used_other.size(); ++i)
          if (!used_other[i]) renumber[i] = at++;
        std::size_t k = 0;
        for (std::size_t i = 0; i < v.size(); ++i)
          if (!used[i]) v[k] = v[i], nearest[k++] = nearest[i] == kGone ? kGone : renumber[nearest[i]];
        v.resize(k), nearest.resize(k);
      };
      compact(left, nr, used_l, used_r);
      compact(right, nl, used_r, used_l);
    }
  }
  for (std::size_t j = 0; j < planes.size(); ++j) r.band_points += band_count[j], r.pairs += r.cuts[j].points.size();
  return r;
}

OrderResult orderSlices(const SliceResult& in, double spacing, const SliceOptions& o) {
  o.validate();
  OrderResult r;
  const double gap = o.gap_factor * spacing;
  bool reverse = false;
  for (const PlaneCut& c : in.cuts) {
    std::vector<Eigen::Vector3d> cut = c.points;
    std::sort(cut.begin(), cut.end(), [](const auto& a, const auto& b) { return a.y() < b.y(); });
    Slice slice;
    slice.s = c.s;
    std::vector<Eigen::Vector3d> seg;
    auto flush = [&] {
      if (seg.size() >= o.min_segment_points) {
        r.points += seg.size();
        slice.segments.push_back(std::move(seg));
      } else if (!seg.empty()) {
        ++r.dropped_segments;
      }
      seg.clear();
    };
    for (const auto& p : cut) {
      if (!seg.empty() && (p - seg.back()).norm() > gap) flush();
      if (seg.empty() || (p - seg.back()).squaredNorm() > 1e-12) seg.push_back(p);  // drop exact duplicates
    }
    flush();
    if (slice.segments.empty()) {
      ++r.empty_planes;
      continue;
    }
    if (reverse) {  // DIR alternation: every second pass runs backwards
      std::reverse(slice.segments.begin(), slice.segments.end());
      for (auto& s : slice.segments) std::reverse(s.begin(), s.end());
      slice.reversed = true;
    }
    reverse = !reverse;
    r.slices.push_back(std::move(slice));
  }
  return r;
}

}  // namespace spraypath
