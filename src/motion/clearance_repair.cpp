// The clearance stage's repairs (clearance.hpp, secureToolPath): waypoints moved back or tilted,
// cut where neither helps, pass ends trimmed, edge passes left out, until every motion is clear.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "clearance_internal.hpp"
#include "spraypath/error.hpp"

namespace spraypath {

using detail::CheckCache;
using detail::checkMotionsWith;

namespace {

struct Repairs {
  std::size_t moved = 0, cut = 0, tilted = 0;
  double max_back = 0, max_tilt = 0;  // mm, rad
};

// A piece of `from` (its kind and part) as a pass of its own; the gun goes off at its end when the
// pass was cut there. The first piece is reached as `from` was (by home where it was).
Pass pieceOf(const Pass& from, std::vector<Waypoint>&& waypoints, bool closed, bool cut_after, bool first_piece) {
  Pass q;
  q.kind = from.kind, q.part = from.part, q.region = from.region, q.closed = closed, q.hole = from.hole;
  q.via_home = first_piece && from.via_home;
  q.waypoints = std::move(waypoints);
  if (cut_after) q.waypoints.back().spray = false;
  return q;
}

// `w` turned about its aim point (where its axis meets the part): `t` in the tool's x-y plane, its
// length the angle (rad), its direction the way the gun moves; the distance to the aim is kept.
Waypoint tilted(const Waypoint& w, const Eigen::Vector2d& t) {
  const double angle = t.norm();
  if (!(angle > 0)) return w;
  const Eigen::Vector3d z = w.sprayDirection();
  const Eigen::Vector3d u = w.orientation * Eigen::Vector3d(t.x() / angle, t.y() / angle, 0);
  const double reach = std::max((w.surface_point - w.position).dot(z), 1.0);
  const Eigen::Vector3d aim = w.position + reach * z;
  // About z × (−u): the axis leans towards −u, the gun (behind the aim) moves towards +u.
  const Eigen::AngleAxisd turn(angle, z.cross(-u).normalized());
  Waypoint out = w;
  out.orientation = (turn * w.orientation).normalized();
  out.position = aim - reach * out.sprayDirection();
  return out;
}

// The tilt that keeps `want` from the obstacles: the previous waypoint's direction if some tilt
// along it does (the wrist keeps turning one way along a pass), else the smallest one in 8
// directions across the axis; 5° steps up to max_tilt. None when no tilt does.
std::optional<Eigen::Vector2d> findTilt(const Waypoint& w, const Obstacles& obs, double want, double max_tilt,
                                        const Eigen::Vector2d& previous) {
  constexpr double kStep = 5 * std::numbers::pi / 180;
  auto clears = [&](const Eigen::Vector2d& t) { return obs.distance(tilted(w, t).position, want + 1); };
  if (previous.norm() > 0)
    for (double a = kStep; a <= max_tilt + 1e-9; a += kStep)
      if (const Eigen::Vector2d t = previous.normalized() * a; clears(t) >= want) return t;
  for (double a = kStep; a <= max_tilt + 1e-9; a += kStep) {
    std::optional<Eigen::Vector2d> best;
    double best_d = want;
    for (int k = 0; k < 8; ++k) {
      const double az = k * std::numbers::pi / 4;
      const Eigen::Vector2d t(a * std::cos(az), a * std::sin(az));
      const double d = clears(t);
      if (d >= best_d && (!best || d > best_d)) best = t, best_d = d;
    }
    if (best) return best;
  }
  return std::nullopt;
}

// The turns of the axis that the tilts ask for, bounded to the tilt rate per mm of the gun's
// travel along each stretch of uncut waypoints (limitAxisTurn about their aim points, each axis
// within max_tilt_deg of where it was); a waypoint turned so is kept only where it still clears.
void boundTiltTurns(std::vector<Waypoint>& ws, const std::vector<std::uint8_t>& cut, const Obstacles& obs, double want,
                    const ClearanceOptions& o) {
  for (std::size_t from = 0; from < ws.size();) {
    std::size_t to = from;
    while (to < ws.size() && !cut[to]) ++to;
    if (to - from > 1) {
      std::vector<Eigen::Vector3d> aim, axis;
      std::vector<double> reach;
      for (std::size_t i = from; i < to; ++i) {
        const Eigen::Vector3d z = ws[i].sprayDirection();
        reach.push_back(std::max((ws[i].surface_point - ws[i].position).dot(z), 1.0));
        aim.push_back(ws[i].position + reach.back() * z);
        axis.push_back(-z);
      }
      std::vector<double> sorted = reach;
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
      (void)limitAxisTurn(aim, axis, sorted[sorted.size() / 2], o.tilt_rate_deg_per_mm, o.max_tilt_deg);
      for (std::size_t k = 0; k < axis.size(); ++k) {
        Waypoint& w = ws[from + k];
        const Eigen::Vector3d z = -axis[k];
        if ((z - w.sprayDirection()).norm() < 1e-12) continue;
        Waypoint turned = w;
        turned.orientation = (Eigen::Quaterniond::FromTwoVectors(w.sprayDirection(), z) * w.orientation).normalized();
        turned.position = aim[k] - reach[k] * z;
        if (obs.distance(turned.position, want + 1) >= want) w = turned;
      }
    }
    from = to + 1;
  }
}

// One pass's waypoints closer than `want` move back along their gun axis (at most
// max_backoff_mm), else turn about their aim point (at most max_tilt_deg, ramped in and out along
// the pass), else are marked in `cut`.
Repairs repairPass(std::vector<Waypoint>& ws, std::vector<std::uint8_t>& cut, const Obstacles& obs, double want,
                   const ClearanceOptions& o) {
  const double max_tilt = o.max_tilt_deg * std::numbers::pi / 180;
  const double rate = o.tilt_rate_deg_per_mm * std::numbers::pi / 180;  // rad per mm
  const std::size_t n = ws.size();
  Repairs here;
  // 1. Back off along the axis; where that is not enough, find the least tilt.
  std::vector<std::uint8_t> ok(n, 1);  // safe as it stands (after backing off)
  std::vector<Eigen::Vector2d> tilt(n, Eigen::Vector2d::Zero());
  cut.assign(n, 0);
  Eigen::Vector2d last = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    Waypoint& w = ws[i];
    double d = obs.distance(w.position, want + 1);
    double back = 0;
    const Eigen::Vector3d axis = w.sprayDirection();
    for (int it = 0; it < 50 && d < want && back <= o.max_backoff_mm; ++it) {  // each step the shortfall
      back += want - d + 0.5;
      d = obs.distance(w.position - back * axis, want + 1);
    }
    if (d >= want && back <= o.max_backoff_mm) {
      if (back > 0) w.position -= back * axis, ++here.moved, here.max_back = std::max(here.max_back, back);
      continue;
    }
    ok[i] = 0;
    const auto t = max_tilt > 0 ? findTilt(w, obs, want, max_tilt, last) : std::nullopt;
    if (t)
      tilt[i] = last = *t;
    else
      cut[i] = 1, last = Eigen::Vector2d::Zero();
  }
  // 2. Ramp the tilts in and out along the pass: each waypoint takes the largest of its own tilt
  // and its neighbours' less the turn allowed over the distance to them (a sweep each way), and
  // keeps the direction of the one it took. The rate is per mm of the gun's travel: a tilt
  // turning back against the pass moves the gun (at standoff L) back by L per radian, so over a
  // surface step ds the gun may travel as little as ds − L·dθ, and dθ ≤ rate·ds / (1 + rate·L).
  std::vector<Eigen::Vector2d> ramp = tilt;
  auto sweep = [&](std::size_t from, std::size_t to, int dir) {
    for (std::size_t i = from; i != to; i += static_cast<std::size_t>(dir)) {
      const std::size_t j = i - static_cast<std::size_t>(dir);
      const double standoff = (ws[i].position - ws[i].surface_point).norm();
      const double carried = ramp[j].norm() - rate / (1 + rate * standoff) * (ws[i].surface_point - ws[j].surface_point).norm();
      if (carried > ramp[i].norm() && !cut[i]) ramp[i] = ramp[j].normalized() * carried;
    }
  };
  if (n > 1) sweep(1, n, 1), sweep(n - 2, std::size_t(0) - 1, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (cut[i] || ramp[i].norm() == 0) continue;
    const Waypoint turned = tilted(ws[i], ramp[i]);
    if (obs.distance(turned.position, want + 1) >= want) {
      ws[i] = turned, ++here.tilted, here.max_tilt = std::max(here.max_tilt, ramp[i].norm());
    } else if (!ok[i]) {  // its own tilt, when a neighbour's direction does not do
      const Waypoint own = tilted(ws[i], tilt[i]);
      if (tilt[i].norm() > 0 && obs.distance(own.position, want + 1) >= want)
        ws[i] = own, ++here.tilted, here.max_tilt = std::max(here.max_tilt, tilt[i].norm());
      else
        cut[i] = 1;
    }  // else: safe untilted, so it stays so
  }
  if (here.tilted > 0) boundTiltTurns(ws, cut, obs, want, o);
  return here;
}

// Every pass repaired (in parallel, each on its own), then split where waypoints were cut; pieces
// of fewer than 2 waypoints go too.
Repairs repairWaypoints(ToolPath& path, const Obstacles& obs, double min_mm, const ClearanceOptions& o,
                        Diagnostics& diagnostics) {
  const double want = min_mm + o.repair_margin_mm;
  const std::size_t np = path.passes.size();
  std::vector<Repairs> repairs(np);
  std::vector<std::vector<std::uint8_t>> cuts(np);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t p = 0; p < np; ++p) repairs[p] = repairPass(path.passes[p].waypoints, cuts[p], obs, want, o);
  Repairs total;
  std::vector<Pass> passes;
  for (std::size_t p = 0; p < np; ++p) {
    Pass& pass = path.passes[p];
    const auto& ws = pass.waypoints;
    const auto& cut = cuts[p];
    const std::size_t n = ws.size();
    Repairs& here = repairs[p];
    std::vector<std::vector<Waypoint>> pieces(1);
    for (std::size_t i = 0; i < n; ++i) {
      if (cut[i]) {
        ++here.cut;
        if (!pieces.back().empty()) pieces.emplace_back();
        continue;
      }
      pieces.back().push_back(ws[i]);
    }
    const double pass_number = static_cast<double>(p + 1), tilt_deg = here.max_tilt * 180 / std::numbers::pi;
    if (here.moved)
      diagnostics.push_back(
          {DiagnosticCode::waypoints_backed_off,
           fmt::format("clearance: pass {}: {} waypoint(s) moved back up to {:.1f} mm along the gun axis to keep "
                       "{:.0f} mm from the part (the film is thinner there)",
                       p + 1, here.moved, here.max_back, min_mm),
           {{"pass", pass_number},
            {"waypoints", static_cast<double>(here.moved)},
            {"max_backoff_mm", here.max_back},
            {"clearance_mm", min_mm}}});
    if (here.tilted)
      diagnostics.push_back(
          {DiagnosticCode::waypoints_tilted,
           fmt::format("clearance: pass {}: {} waypoint(s) turned up to {:.0f}° about their aim point, away from the "
                       "part, to keep {:.0f} mm from it (ramped at {:g}°/mm along the pass)",
                       p + 1, here.tilted, tilt_deg, min_mm, o.tilt_rate_deg_per_mm),
           {{"pass", pass_number},
            {"waypoints", static_cast<double>(here.tilted)},
            {"max_tilt_deg", tilt_deg},
            {"clearance_mm", min_mm}}});
    if (here.cut)
      diagnostics.push_back(
          {DiagnosticCode::waypoints_cut,
           fmt::format("clearance: pass {}: {} waypoint(s) cut: no pose within {:.0f} mm back along the gun axis or "
                       "{:.0f}° of tilt keeps {:.0f} mm from the part",
                       p + 1, here.cut, o.max_backoff_mm, o.max_tilt_deg, min_mm),
           {{"pass", pass_number}, {"waypoints", static_cast<double>(here.cut)}, {"clearance_mm", min_mm}}});
    const std::size_t pieces_before = passes.size();
    for (auto& piece : pieces) {
      if (piece.size() < 2) {
        here.cut += piece.size();
        continue;
      }
      passes.push_back(pieceOf(pass, std::move(piece), pass.closed && here.cut == 0, here.cut > 0,  // a cut piece ends gun off
                               passes.size() == pieces_before));
    }
    total.moved += here.moved, total.cut += here.cut, total.tilted += here.tilted;
    total.max_back = std::max(total.max_back, here.max_back), total.max_tilt = std::max(total.max_tilt, here.max_tilt);
  }
  path.passes = std::move(passes);
  return total;
}

// The passes at either end of motion k (a travel or home move also belongs to the pass it leaves);
// indices past the last pass are left out.
std::vector<std::size_t> owningPasses(const std::vector<Motion>& m, std::size_t k, std::size_t passes) {
  std::vector<std::size_t> owners{m[k].pass};
  if (k > 0) owners.push_back(m[k - 1].pass);
  if (m[k].role == Motion::Role::travel || m[k].role == Motion::Role::home) {
    std::size_t j = k;
    while (j > 0 && m[j - 1].role == Motion::Role::travel) --j;
    if (j > 0 && m[j - 1].role != Motion::Role::home) owners.push_back(m[j - 1].pass);
  }
  std::erase_if(owners, [&](std::size_t p) { return p >= passes; });
  return owners;
}

// The edge passes to leave out so that the unsafe moves of `r` go: empty when one of those moves
// belongs to a surface pass or to no pass (then nothing can be left out).
std::vector<bool> droppableEdgePasses(const ToolPath& path, const std::vector<Motion>& m, const ClearanceResult& r) {
  std::vector<bool> drop(path.passes.size(), false);
  for (std::size_t k : r.unsafe_motions) {
    const auto owners = owningPasses(m, k, path.passes.size());
    if (owners.empty()) return {};
    for (std::size_t p : owners) {
      if (path.passes[p].kind != PassKind::edge) return {};
      drop[p] = true;
    }
  }
  return drop;
}

// Passes shortened where the moves at a pass's ends (approach, retract, the move onto its first
// waypoint) come too close, and split where a move along it (between two waypoints that each keep
// the clearance) does: the pieces keep their own approach and retract, checked again. Returns the
// waypoints dropped and the moves cut.
// `edge_step` > 0: only edge passes are trimmed, that many waypoints at an unsafe end; one that
// would keep fewer than two is taken out whole and added to `left_out` (its number and length).
std::pair<std::size_t, std::size_t> trimAtUnsafeMoves(ToolPath& path, const std::vector<Motion>& m, const ClearanceResult& r,
                                                      std::size_t edge_step = 0,
                                                      std::vector<std::pair<std::size_t, double>>* left_out = nullptr) {
  const std::size_t n = path.passes.size();
  std::vector<std::vector<std::size_t>> cut_before(n);
  std::vector<bool> front(n, false), back(n, false);
  for (std::size_t k : r.unsafe_motions) {
    const Motion& mk = m[k];
    if (mk.pass >= n) continue;
    if (mk.role == Motion::Role::approach || (mk.role == Motion::Role::path && mk.waypoint == 0))
      front[mk.pass] = true;
    else if (mk.role == Motion::Role::retract)
      back[mk.pass] = true;
    else if (mk.role == Motion::Role::path)
      cut_before[mk.pass].push_back(mk.waypoint);
  }
  std::size_t dropped = 0, cuts = 0;
  std::vector<Pass> out;
  for (std::size_t p = 0; p < n; ++p) {
    Pass& pass = path.passes[p];
    if ((cut_before[p].empty() && !front[p] && !back[p]) || (edge_step > 0 && pass.kind != PassKind::edge)) {
      out.push_back(std::move(pass));
      continue;
    }
    std::vector<Waypoint>& ws = pass.waypoints;
    const std::size_t step = std::max<std::size_t>(1, edge_step);
    const std::size_t first = front[p] ? std::min(step, ws.size()) : 0;
    const std::size_t last = back[p] ? std::max(first, ws.size() - std::min(step, ws.size())) : ws.size();
    if (edge_step > 0 && last - first < 2) {  // nothing would be left: it is left out whole, and said so
      double len = 0;
      for (std::size_t i = 1; i < ws.size(); ++i) len += (ws[i].surface_point - ws[i - 1].surface_point).norm();
      if (left_out) left_out->emplace_back(p, len);
      continue;
    }
    dropped += first + (ws.size() - last);
    std::sort(cut_before[p].begin(), cut_before[p].end());
    std::vector<Waypoint> piece;
    const std::size_t pieces_before = out.size();
    auto flush = [&](bool cut) {
      if (piece.size() >= 2) {
        out.push_back(pieceOf(pass, std::move(piece), false, cut, out.size() == pieces_before));  // the gun is off over the cut
      } else {
        dropped += piece.size();
      }
      piece.clear();
    };
    std::size_t next = 0;
    for (std::size_t i = first; i < last; ++i) {
      while (next < cut_before[p].size() && cut_before[p][next] < i) ++next;
      if (next < cut_before[p].size() && cut_before[p][next] == i && i > first) flush(true), ++cuts;
      piece.push_back(ws[i]);
    }
    if (last < ws.size() && !piece.empty()) piece.back().spray = false;  // its last segment is gone
    flush(false);
  }
  path.passes = std::move(out);
  return {dropped, cuts};
}

Diagnostic leftOut(std::size_t pass, double length_mm, double min_mm) {
  return Diagnostic{DiagnosticCode::edge_pass_left_out,
                    fmt::format("clearance: edge pass {} ({:.0f} mm) left out: its approach, retract or path comes closer than "
                                "{:.0f} mm to the part (its rim is not painted)",
                                pass + 1, length_mm, min_mm),
                    {{"pass", static_cast<double>(pass + 1)}, {"length_mm", length_mm}, {"clearance_mm", min_mm}}};
}

}  // namespace

ClearanceResult secureToolPath(ToolPath& path, const Obstacles& obs, double min_mm, double default_speed,
                               const MotionOptions& motion, const ClearanceOptions& o) {
  o.validate();
  Diagnostics diagnostics;
  const Repairs repairs = repairWaypoints(path, obs, min_mm, o, diagnostics);
  const double height = obs.top() + min_mm + o.travel_margin_mm;
  path.travel = TravelPlane{obs.up(), height};
  ClearanceResult r;
  CheckCache cache;
  std::size_t queries = 0;  // over every round
  std::size_t dropped = 0, rounds = 0, trimmed = 0, split = 0;
  while (true) {
    if (path.waypointCount() == 0) {
      r = ClearanceResult{};
      r.required_mm = min_mm;
      r.belt = obs.belt();
      r.problems.push_back("no waypoint keeps the minimum clearance");
      break;
    }
    const std::vector<Motion> m = motionList(path, default_speed, motion);
    r = checkMotionsWith(obs, m, min_mm, &cache);
    queries += r.queries;
    if (r.safe) break;
    if (rounds < 4) {  // shorten or split what can be: a new end may dip too, so a few rounds (at most 4 waypoints per end)
      ++rounds;
      const auto [gone, cut] = trimAtUnsafeMoves(path, m, r);
      trimmed += gone, split += cut;
      if (gone + cut > 0) continue;
    }
    // An edge pass that still dips at an end (its approach over a box beside the rim) is shortened
    // further, 2, 4, ... 64 waypoints a round, before it is left out whole: the rest of its rim
    // is still painted.
    if (rounds >= 4 && rounds < 10) {
      const std::size_t step = std::size_t{1} << (rounds - 3);
      ++rounds;
      std::vector<std::pair<std::size_t, double>> left_out;
      const auto [gone, cut] = trimAtUnsafeMoves(path, m, r, step, &left_out);
      trimmed += gone, split += cut;
      for (const auto& [p, len] : left_out) diagnostics.push_back(leftOut(p, len, min_mm));
      dropped += left_out.size();
      if (gone + cut + left_out.size() > 0) continue;
    }
    // Edge passes only patch the rim, so an unsafe one may go (and the rest is checked again); a
    // surface pass may not.
    const std::vector<bool> drop = droppableEdgePasses(path, m, r);
    if (drop.empty()) break;
    std::vector<Pass> kept;
    for (std::size_t p = 0; p < path.passes.size(); ++p) {
      if (!drop[p]) {
        kept.push_back(std::move(path.passes[p]));
        continue;
      }
      double len = 0;
      const auto& ws = path.passes[p].waypoints;
      for (std::size_t i = 1; i < ws.size(); ++i) len += (ws[i].surface_point - ws[i - 1].surface_point).norm();
      diagnostics.push_back(leftOut(p, len, min_mm));
      ++dropped;
    }
    path.passes = std::move(kept);
  }
  if (trimmed + split > 0)
    diagnostics.push_back(
        {DiagnosticCode::pass_ends_trimmed,
         fmt::format("clearance: {} waypoint(s) at pass ends dropped and {} pass(es) split where the moves to, "
                     "from or along them came closer than {:.0f} mm to the part (the film is missing there)",
                     trimmed, split, min_mm),
         {{"waypoints", static_cast<double>(trimmed)}, {"passes_split", static_cast<double>(split)}, {"clearance_mm", min_mm}}});
  r.dropped_passes = dropped;
  r.queries = queries;
  r.moved_waypoints = repairs.moved, r.cut_waypoints = repairs.cut, r.max_backoff_used_mm = repairs.max_back;
  r.tilted_waypoints = repairs.tilted, r.max_tilt_used_deg = repairs.max_tilt * 180 / std::numbers::pi;
  r.travel_height_mm = height;
  r.diagnostics = std::move(diagnostics);
  return r;
}

}  // namespace spraypath
