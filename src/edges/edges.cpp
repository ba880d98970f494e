#include "spraypath/edges.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "spraypath/error.hpp"

namespace spraypath {

namespace {
constexpr std::string_view kEdgeModes[] = {"after", "before", "off", "only"};
}

std::string_view toString(EdgeMode mode) { return kEdgeModes[static_cast<int>(mode)]; }

std::optional<EdgeMode> parseEdgeMode(std::string_view text) {
  for (int m = 0; m < 4; ++m)
    if (text == kEdgeModes[m]) return static_cast<EdgeMode>(m);
  return std::nullopt;
}

void EdgeOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  boundary.validate();
  contour.validate();
  if (!(cluster_factor > 0) || !std::isfinite(cluster_factor))
    bad(fmt::format("edge cluster factor must be > 0, got {}", cluster_factor));
  if (!(height_weight > 0 && height_weight <= 1)) bad(fmt::format("edge height weight must be in (0, 1], got {}", height_weight));
  if (min_cluster_points < 1) bad("edge min cluster points must be >= 1");
  if (!(min_length_mm >= 0) || !std::isfinite(min_length_mm))
    bad(fmt::format("edge min length must be >= 0 mm, got {}", min_length_mm));
  if (!(open_min_length_mm >= 0) || !std::isfinite(open_min_length_mm))
    bad(fmt::format("open edge min length must be >= 0 mm, got {}", open_min_length_mm));
  if (!(max_turn_deg_per_10mm > 0 && max_turn_deg_per_10mm <= 180))
    bad(fmt::format("edge turning must be in (0, 180] degrees per 10 mm, got {}", max_turn_deg_per_10mm));
  if (!(tilt_deg >= 0 && tilt_deg <= 80)) bad(fmt::format("edge tilt must be in [0, 80] degrees, got {}", tilt_deg));
  if ((offset_mm && !std::isfinite(*offset_mm)) || !std::isfinite(hole_offset_mm)) bad("edge offsets must be finite");
  if (!(knot_spacing_mm > 0) || !std::isfinite(knot_spacing_mm))
    bad(fmt::format("edge knot spacing must be > 0 mm, got {}", knot_spacing_mm));
}

namespace {

// Why an open contour (resampled, base frame) is not a plausible rim, or empty when it is: too
// short, turning more than the limit within 10 mm of arc (zig-zag, back-and-forth), or crossing
// itself, all in the part plane. O(n²) in its samples for the crossing test (a few hundred).
// The turn in the part plane, degrees, over each window of ~10 mm of arc of a resampled curve:
// entry i is the angle between the tangents at samples i and i + window.
struct WindowTurns {
  std::size_t window = 1;
  std::vector<double> deg;
};
WindowTurns windowTurns(const ResampledCurve& c, const PartFrame& frame) {
  const Eigen::Vector3d e1 = frame.axes.col(0), e2 = frame.axes.col(1);
  const std::size_t n = c.points.size();
  const double step = c.length_mm / static_cast<double>(std::max<std::size_t>(1, n - 1));
  WindowTurns r;
  r.window = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(10.0 / std::max(1e-9, step))));
  for (std::size_t i = 0; i + r.window < n; ++i) {
    const Eigen::Vector2d a(e1.dot(c.tangents[i]), e2.dot(c.tangents[i]));
    const Eigen::Vector2d b(e1.dot(c.tangents[i + r.window]), e2.dot(c.tangents[i + r.window]));
    const bool flat = a.norm() < 1e-9 || b.norm() < 1e-9;
    r.deg.push_back(flat ? 0.0 : std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b)) * 180 / std::numbers::pi);
  }
  return r;
}

std::string implausibleRim(const ResampledCurve& c, const PartFrame& frame, const EdgeOptions& o) {
  if (c.length_mm < o.open_min_length_mm) return fmt::format("open and shorter than {:.0f} mm", o.open_min_length_mm);
  const Eigen::Vector3d e1 = frame.axes.col(0), e2 = frame.axes.col(1);
  const std::size_t n = c.points.size();
  std::vector<Eigen::Vector2d> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = {e1.dot(c.points[i]), e2.dot(c.points[i])};
  const std::vector<double> turns = windowTurns(c, frame).deg;
  const double worst = turns.empty() ? 0.0 : *std::max_element(turns.begin(), turns.end());
  if (worst > o.max_turn_deg_per_10mm)
    return fmt::format("it turns {:.0f}° within 10 mm (at most {:.0f}°: a zig-zag or a back-and-forth, not a rim)", worst,
                       o.max_turn_deg_per_10mm);
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
  for (std::size_t i = 0; i + 1 < n; ++i)
    for (std::size_t j = i + 2; j + 1 < n; ++j) {
      const Eigen::Vector2d r = p[i + 1] - p[i], s = p[j + 1] - p[j], q = p[j] - p[i];
      const double d = cross(r, s);
      if (std::abs(d) < 1e-12) continue;
      const double a = cross(q, s) / d, b = cross(q, r) / d;
      if (a > 0 && a < 1 && b > 0 && b < 1) return "it crosses itself";
    }
  return {};
}

// The samples of an open contour inside a window of 10 mm of arc that turns more than the limit in
// the part plane (the zig-zags and back-and-forths implausibleRim() rejects). O(n).
std::vector<char> sharpTurns(const ResampledCurve& c, const PartFrame& frame, const EdgeOptions& o) {
  std::vector<char> sharp(c.points.size(), 0);
  const WindowTurns t = windowTurns(c, frame);
  for (std::size_t i = 0; i < t.deg.size(); ++i)
    if (t.deg[i] > o.max_turn_deg_per_10mm) std::fill(sharp.begin() + i, sharp.begin() + i + t.window + 1, 1);
  return sharp;
}

// Signed area of a closed polyline in the aligned (s, t) plane.
double signedArea(const std::vector<Eigen::Vector3d>& p, const PartFrame& f) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d u = f.toAligned(p[i]), v = f.toAligned(p[(i + 1) % p.size()]);
    a += u.x() * v.y() - v.x() * u.y();
  }
  return a / 2;
}
}  // namespace

EdgeGeometry edgeGeometry(const PointCloud& cloud, const KdTree& tree, const PartFrame& frame, double spacing,
                          const SplineOptions& spline, const NormalOptions& normals, const EdgeOptions& o,
                          const std::vector<BoundaryVerdict>* known) {
  o.validate();
  EdgeGeometry r;
  r.frame = frame, r.spacing_mm = spacing;
  const Eigen::Vector3d up = frame.axes.col(2);
  Stopwatch t0;
  const BoundaryResult b = detectBoundary(cloud, tree, up, spacing, o.boundary, known);
  r.boundary_points = b.indices.size();
  r.stages.push_back({StageId::boundary, t0.ms(), b.tested, b.indices.size(),
                      fmt::format("k = {}, gap > {:.1f}°{}", o.boundary.k, o.boundary.angle_threshold_deg,
                                  known ? fmt::format(" ({} of {} verdicts found while scanning)", b.known, b.tested) : "")});

  t0 = Stopwatch();
  // Clustered with their height along `up` scaled by height_weight, ordered as they are.
  const Eigen::Vector3f upf = up.cast<float>();
  const auto squash = static_cast<float>(o.height_weight - 1);
  std::vector<Eigen::Vector3f> edge_pts(b.indices.size());
  for (std::size_t i = 0; i < b.indices.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[b.indices[i]];
    edge_pts[i] = p + upf * (squash * upf.dot(p));
  }
  // A scan gap cuts a rim that runs across it: its pieces face each other over the gap.
  const auto& gaps = o.boundary.scan_gaps;
  ClusterResult cl = euclideanClusters(edge_pts, o.cluster_factor * spacing, gaps.empty() ? o.min_cluster_points : 1);
  if (!gaps.empty()) cl = joinAcrossGaps(edge_pts, cl, gaps, o.cluster_factor * spacing, o.min_cluster_points);
  r.stages.push_back({StageId::clustering, t0.ms(), edge_pts.size(), edge_pts.size() - cl.dropped_points,
                      fmt::format("{} clusters, {} noise clusters dropped", cl.clusters.size(), cl.dropped_clusters)});

  t0 = Stopwatch();
  ContourOptions contour = o.contour;  // a rim a scan gap cut links across it, even where it crosses the gap aslant
  for (const ScanGap& g : gaps)
    contour.bridge_mm = std::max(contour.bridge_mm, 2 * (g.to_mm - g.from_mm) + contour.thin_factor * spacing);
  std::vector<EdgeContour> contours;
  for (const auto& c : cl.clusters) {
    std::vector<Eigen::Vector3f> pts(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) pts[i] = cloud.points[b.indices[c[i]]];
    EdgeContour ec{orderContour(pts, spacing, contour), false, c.size()};
    if (ec.contour.length_mm < o.min_length_mm || ec.contour.points.size() < 3) continue;
    contours.push_back(std::move(ec));
  }
  std::size_t outer = 0;
  double best = -1;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    const double a = contours[i].contour.closed ? std::abs(signedArea(contours[i].contour.points, frame)) : 0.0;
    if (a > best) best = a, outer = i;
  }
  if (!contours.empty()) contours[outer].outer = true;
  std::size_t ordered = 0;
  for (const auto& c : contours) ordered += c.contour.points.size();
  r.stages.push_back({StageId::edge_sorting, t0.ms(), edge_pts.size(), ordered,
                      fmt::format("{} contours ({} closed)", contours.size(),
                                  std::count_if(contours.begin(), contours.end(), [](auto& c) { return c.contour.closed; }))});

  // Curve fitting, then material-on-the-left orientation (outer counter-clockwise seen from above).
  t0 = Stopwatch();
  std::vector<ResampledCurve> curves;
  std::size_t resampled = 0;
  SplineOptions fit = spline;
  fit.knot_spacing_mm = o.knot_spacing_mm;
  for (auto& c : contours) {
    auto& p = c.contour.points;
    if (c.contour.closed) {
      const double a = signedArea(p, frame);
      if ((c.outer && a < 0) || (!c.outer && a > 0)) std::reverse(p.begin(), p.end());
    }
    curves.push_back(c.contour.closed ? fitAndResampleClosed(p, fit) : fitAndResample(p, fit));
    resampled += curves.back().points.size();
  }
  r.stages.push_back(
      {StageId::edge_fitting, t0.ms(), ordered, resampled,
       fmt::format("cubic B-spline (closed for loops), knots {} mm, step {} mm", o.knot_spacing_mm, spline.step_mm)});

  t0 = Stopwatch();
  std::vector<Eigen::Vector3d> queries;
  for (const auto& c : curves) queries.insert(queries.end(), c.points.begin(), c.points.end());
  r.surface = estimateSurface(tree, queries, up, spacing, normals);
  r.stages.push_back({StageId::edge_normals, t0.ms(), queries.size(), r.surface.size(), "PCA on the original cloud"});
  r.contours = std::move(contours), r.curves = std::move(curves);
  r.resampled = resampled;
  return r;
}

namespace {

// A contour's curve on the surface moved `off` outward (along tangent × normal); `outward` gets the
// outward direction at each sample. `at` is the curve's first sample in the geometry's surface.
SurfaceCurve offsetCurve(const ResampledCurve& c, const std::vector<SurfaceEstimate>& est, std::size_t at, double off,
                         std::vector<Eigen::Vector3d>& outward) {
  SurfaceCurve sc;
  for (std::size_t k = 0; k < c.points.size(); ++k, ++at) {
    const Eigen::Vector3d n = est[at].normal;
    Eigen::Vector3d m = c.tangents[k].cross(n);
    m = m.norm() > 1e-9 ? Eigen::Vector3d(m.normalized()) : Eigen::Vector3d::Zero();
    sc.points.push_back(est[at].point + off * m);
    sc.normals.push_back(n);
    outward.push_back(m);
  }
  return sc;
}

// The curve as the gun would follow it (offset outward): its points, tangents and length.
ResampledCurve followedCurve(const SurfaceCurve& sc) {
  ResampledCurve followed;
  followed.points = sc.points;
  for (std::size_t k = 0; k < sc.points.size(); ++k) {
    const Eigen::Vector3d d = sc.points[std::min(k + 1, sc.points.size() - 1)] - sc.points[k > 0 ? k - 1 : 0];
    followed.tangents.push_back(d.norm() > 1e-12 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::Zero());
    if (k > 0) followed.length_mm += (sc.points[k] - sc.points[k - 1]).norm();
  }
  return followed;
}

// An open pass's ends without a hook: a sparse rim's last few samples can turn back within a few
// millimetres (under the turn window's reach at an end). Within 10 mm of each end, the samples
// before the last step that turns more than 135° from the step after next are dropped.
void trimHooks(SurfaceCurve& sc) {
  auto turnsBack = [&](std::size_t k) {  // step k → k+1 against step k+2 → k+3
    const Eigen::Vector3d a = sc.points[k + 1] - sc.points[k], b = sc.points[k + 3] - sc.points[k + 2];
    return a.norm() > 1e-9 && b.norm() > 1e-9 && a.normalized().dot(b.normalized()) < std::cos(135 * std::numbers::pi / 180);
  };
  for (int end = 0; end < 2; ++end) {
    std::size_t cut = 0;  // samples to drop at this end
    double along = 0;
    for (std::size_t k = 0; k + 3 < sc.points.size() && along < 10; ++k) {
      if (turnsBack(k)) cut = k + 2;
      along += (sc.points[k + 1] - sc.points[k]).norm();
    }
    if (cut > 0 && cut + 2 <= sc.points.size()) {
      sc.points.erase(sc.points.begin(), sc.points.begin() + static_cast<std::ptrdiff_t>(cut));
      sc.normals.erase(sc.normals.begin(), sc.normals.begin() + static_cast<std::ptrdiff_t>(cut));
    }
    std::reverse(sc.points.begin(), sc.points.end());
    std::reverse(sc.normals.begin(), sc.normals.end());
  }
}

// A ragged rim (a sparse or noisy scan) turns sharply here and there: its smooth stretches between
// are still rim. Each long enough, simple, and not running back along a stretch already kept (a
// back-and-forth paints one rim once) becomes an open pass: its piece of `sc`, longest first;
// `kept_mm` gets their lengths.
std::vector<SurfaceCurve> smoothStretches(const ResampledCurve& followed, const SurfaceCurve& sc, const PartFrame& frame,
                                          double spacing, const EdgeOptions& o, std::vector<double>& kept_mm) {
  const std::vector<char> sharp = sharpTurns(followed, frame, o);
  std::vector<std::pair<std::size_t, std::size_t>> runs;  // [begin, end) of smooth samples
  for (std::size_t k = 0; k < sharp.size();) {
    if (sharp[k]) {
      ++k;
      continue;
    }
    std::size_t e = k;
    while (e < sharp.size() && !sharp[e]) ++e;
    runs.emplace_back(k, e), k = e;
  }
  std::sort(runs.begin(), runs.end(), [](auto& a, auto& b) { return a.second - a.first > b.second - b.first; });
  std::vector<Eigen::Vector3d> kept_pts;
  std::vector<SurfaceCurve> out;
  const double near2 = std::pow(3 * spacing, 2);
  for (const auto& [b0, e0] : runs) {
    ResampledCurve piece;
    piece.points.assign(followed.points.begin() + static_cast<std::ptrdiff_t>(b0),
                        followed.points.begin() + static_cast<std::ptrdiff_t>(e0));
    piece.tangents.assign(followed.tangents.begin() + static_cast<std::ptrdiff_t>(b0),
                          followed.tangents.begin() + static_cast<std::ptrdiff_t>(e0));
    for (std::size_t k = 1; k < piece.points.size(); ++k) piece.length_mm += (piece.points[k] - piece.points[k - 1]).norm();
    if (!implausibleRim(piece, frame, o).empty()) continue;
    std::size_t doubled = 0;
    for (const auto& q : piece.points)
      doubled +=
          std::any_of(kept_pts.begin(), kept_pts.end(), [&](const Eigen::Vector3d& k) { return (k - q).squaredNorm() < near2; });
    if (2 * doubled > piece.points.size()) continue;
    kept_pts.insert(kept_pts.end(), piece.points.begin(), piece.points.end());
    kept_mm.push_back(piece.length_mm);
    SurfaceCurve part;
    part.points.assign(sc.points.begin() + static_cast<std::ptrdiff_t>(b0), sc.points.begin() + static_cast<std::ptrdiff_t>(e0));
    part.normals.assign(sc.normals.begin() + static_cast<std::ptrdiff_t>(b0),
                        sc.normals.begin() + static_cast<std::ptrdiff_t>(e0));
    out.push_back(std::move(part));
  }
  return out;
}

// The passes in greedy order from `start`, each loop beginning at its point nearest to where the
// gun is; into r.passes and r.hole.
void orderFrom(const Eigen::Vector3d& start, std::vector<Pass>& passes, const std::vector<std::uint8_t>& hole, EdgeResult& r) {
  Eigen::Vector3d here = start;
  std::vector<char> done(passes.size(), 0);
  for (std::size_t step = 0; step < passes.size(); ++step) {
    std::size_t pick = 0, pick_wp = 0;
    double bd = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < passes.size(); ++i) {
      if (done[i] || passes[i].waypoints.empty()) continue;
      const std::size_t last = passes[i].closed ? passes[i].waypoints.size() - 1 : passes[i].waypoints.size();
      for (std::size_t k = 0; k < last; k += passes[i].closed ? 1 : std::max<std::size_t>(1, last - 1)) {
        const double d = (passes[i].waypoints[k].position - here).squaredNorm();
        if (d < bd) bd = d, pick = i, pick_wp = k;
      }
    }
    if (bd == std::numeric_limits<double>::max()) break;
    done[pick] = 1;
    Pass p = std::move(passes[pick]);
    if (p.closed && pick_wp > 0) {
      std::vector<Waypoint> w(p.waypoints.begin(), p.waypoints.end() - 1);
      std::rotate(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(pick_wp), w.end());
      w.push_back(w.front());
      w.back().spray = false;
      for (std::size_t k = 0; k + 1 < w.size(); ++k) w[k].spray = true;
      p.waypoints = std::move(w);
    }
    here = p.waypoints.back().position;
    p.hole = hole[pick] != 0;
    r.passes.push_back(std::move(p));
    r.hole.push_back(hole[pick]);
  }
}

}  // namespace

EdgeResult edgePasses(const EdgeGeometry& g, const Eigen::Vector3d& start, const PoseOptions& pose, const EdgeOptions& o) {
  o.validate();
  EdgeResult r;
  r.boundary_points = g.boundary_points;
  r.stages = g.stages;
  const Stopwatch t0;
  std::vector<EdgeContour> contours = g.contours;
  std::vector<Pass> passes;
  std::vector<std::uint8_t> hole;  // per pass
  std::vector<bool> left_out(g.curves.size(), false);
  std::size_t at = 0;
  PoseOptions open = pose;  // open passes run without margin
  open.margin_mm = 0;
  for (std::size_t i = 0; i < g.curves.size(); ++i) {
    const EdgeContour& ci = contours[i];
    const double off = ci.outer ? o.offset_mm.value_or(0) : o.hole_offset_mm;
    std::vector<Eigen::Vector3d> outward;
    const SurfaceCurve sc = offsetCurve(g.curves[i], g.surface, at, off, outward);
    at += g.curves[i].points.size();
    if (ci.contour.closed) {
      passes.push_back(gunLoop(sc, outward, o.tilt_deg * std::numbers::pi / 180, off <= 0, pose));
      hole.push_back(ci.outer ? 0 : 1);
      continue;
    }
    // Only a plausible rim becomes a pass: long, smooth and simple as the gun would follow it
    // (offset outward, a tight concave bend folds back on itself).
    const ResampledCurve followed = followedCurve(sc);
    const std::string why = implausibleRim(followed, g.frame, o);
    if (why.empty()) {
      SurfaceCurve trimmed = sc;
      trimHooks(trimmed);
      passes.push_back(gunPass({trimmed}, PassKind::edge, open));
      hole.push_back(ci.outer ? 0 : 1);
      r.diagnostics.push_back({DiagnosticCode::edge_contour_open,
                               fmt::format("an edge contour of {:.0f} mm is not closed (part cut by the scan's edge, or a "
                                           "gap in the rim): planned as an open pass without tilt",
                                           ci.contour.length_mm),
                               {{"length_mm", ci.contour.length_mm}}});
      continue;
    }
    std::vector<double> kept_mm;
    for (SurfaceCurve& part : smoothStretches(followed, sc, g.frame, g.spacing_mm, o, kept_mm)) {
      trimHooks(part);
      passes.push_back(gunPass({part}, PassKind::edge, open));
      hole.push_back(ci.outer ? 0 : 1);
    }
    if (kept_mm.empty()) {
      r.diagnostics.push_back({DiagnosticCode::edge_contour_left_out,
                               fmt::format("an edge contour of {:.0f} mm was left out: {}", ci.contour.length_mm, why),
                               {{"length_mm", ci.contour.length_mm}}});
      left_out[i] = true;
    } else {
      double total = 0;
      for (double l : kept_mm) total += l;
      r.diagnostics.push_back(
          {DiagnosticCode::edge_contour_partly_planned,
           fmt::format("an edge contour of {:.0f} mm {}; its {} smooth stretch(es) of {:.0f} mm in all are "
                       "planned as open passes, the rest is left out",
                       ci.contour.length_mm, why.substr(3), kept_mm.size(), total),
           {{"length_mm", ci.contour.length_mm}, {"stretches", static_cast<double>(kept_mm.size())}, {"planned_mm", total}}});
    }
  }
  orderFrom(start, passes, hole, r);
  std::size_t wps = 0;
  for (const auto& p : r.passes) wps += p.waypoints.size();
  r.stages.push_back(
      {StageId::edge_gun_path, t0.ms(), g.resampled, wps,
       fmt::format("tilt {}°, offset {} mm (holes {} mm)", o.tilt_deg, o.offset_mm.value_or(0), o.hole_offset_mm)});
  for (std::size_t i = contours.size(); i-- > 0;)
    if (left_out[i]) contours.erase(contours.begin() + static_cast<std::ptrdiff_t>(i));
  r.contours = std::move(contours);
  if (r.passes.empty())
    r.diagnostics.push_back({DiagnosticCode::no_edge_contour, "no edge contour found: no edge passes planned", {}});
  return r;
}

EdgeResult planEdges(const PointCloud& cloud, const KdTree& tree, const PartFrame& frame, double spacing,
                     const Eigen::Vector3d& start, const SplineOptions& spline, const NormalOptions& normals,
                     const PoseOptions& pose, const EdgeOptions& o) {
  return edgePasses(edgeGeometry(cloud, tree, frame, spacing, spline, normals, o), start, pose, o);
}

}  // namespace spraypath
