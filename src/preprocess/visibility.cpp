#include "spraypath/visibility.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "spraypath/error.hpp"

namespace spraypath {

void VisibilityOptions::validate() const {
  if (!(gap_spacings >= 0) || !std::isfinite(gap_spacings))
    throw Error(ErrorKind::usage, fmt::format("visibility gap must be >= 0 point spacings (0: off), got {}", gap_spacings));
  if (min_layer_points < 1) throw Error(ErrorKind::usage, "visibility needs min_layer_points >= 1");
  if (!(min_gap_mm > 0) || !std::isfinite(min_gap_mm))
    throw Error(ErrorKind::usage, fmt::format("visibility minimum gap must be > 0 mm, got {}", min_gap_mm));
}

VisibilityResult visibleFromAbove(const std::vector<Eigen::Vector3f>& aligned, double spacing_mm, const VisibilityOptions& o) {
  o.validate();
  if (!(spacing_mm > 0) || !std::isfinite(spacing_mm))
    throw Error(ErrorKind::usage, fmt::format("visibility needs a point spacing > 0 mm, got {}", spacing_mm));
  VisibilityResult r;
  r.visible.assign(aligned.size(), true);
  if (o.gap_spacings == 0 || aligned.empty()) return r;
  r.gap_mm = std::max(o.min_gap_mm, o.gap_spacings * spacing_mm);
  Eigen::Vector2f lo = aligned.front().head<2>(), hi = lo;
  for (const auto& p : aligned) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  // Columns 3 spacings wide (about 9 points of a layer in each), coarser beyond 4 M of them.
  const double area = std::max(1e-9, static_cast<double>(hi.x() - lo.x()) * (hi.y() - lo.y()));
  r.cell_mm = std::max(3 * spacing_mm, std::sqrt(area / 4e6));
  const auto nx = static_cast<std::size_t>((hi.x() - lo.x()) / r.cell_mm) + 1,
             ny = static_cast<std::size_t>((hi.y() - lo.y()) / r.cell_mm) + 1;
  auto column = [&](const Eigen::Vector3f& p) {
    return std::min(nx - 1, static_cast<std::size_t>((p.x() - lo.x()) / r.cell_mm)) * ny +
           std::min(ny - 1, static_cast<std::size_t>((p.y() - lo.y()) / r.cell_mm));
  };
  std::vector<float> zmin(nx * ny, std::numeric_limits<float>::max()), zmax(nx * ny, std::numeric_limits<float>::lowest());
  std::vector<std::uint32_t> col(aligned.size());
  // Each thread's column extremes of its share of the points, then the extremes of those.
  const auto n = static_cast<std::ptrdiff_t>(aligned.size());
#pragma omp parallel
  {
    std::vector<float> lo_z(zmin.size(), std::numeric_limits<float>::max()),
        hi_z(zmax.size(), std::numeric_limits<float>::lowest());
#pragma omp for schedule(static) nowait
    for (std::ptrdiff_t k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const std::size_t c = col[i] = static_cast<std::uint32_t>(column(aligned[i]));
      lo_z[c] = std::min(lo_z[c], aligned[i].z()), hi_z[c] = std::max(hi_z[c], aligned[i].z());
    }
#pragma omp critical(visibility_columns)
    for (std::size_t c = 0; c < zmin.size(); ++c) zmin[c] = std::min(zmin[c], lo_z[c]), zmax[c] = std::max(zmax[c], hi_z[c]);
  }
  // Only the columns taller than the gap can hold two layers: their points, by column then height.
  std::vector<std::uint32_t> tall;
  for (std::size_t i = 0; i < aligned.size(); ++i)
    if (static_cast<double>(zmax[col[i]]) - zmin[col[i]] > r.gap_mm) tall.push_back(static_cast<std::uint32_t>(i));
  std::sort(tall.begin(), tall.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (col[a] != col[b]) return col[a] < col[b];
    if (aligned[a].z() != aligned[b].z()) return aligned[a].z() > aligned[b].z();
    return a < b;
  });
  // Per layered column, the height at and below which the layer above hides everything: the top
  // of the layer under the gap plus half a gap.
  std::vector<float> hide(nx * ny, std::numeric_limits<float>::lowest());
  for (std::size_t k = 0; k < tall.size();) {
    std::size_t end = k;
    while (end < tall.size() && col[tall[end]] == col[tall[k]]) ++end;
    // From the top down: below the first gap wider than gap_mm everything is under the layer
    // above it, if that layer is a surface (at least min_layer_points, and half as many as lie
    // below): a few stray points above a surface hide nothing.
    std::size_t layer = k;  // where the current top layer starts
    for (std::size_t m = k + 1; m < end; ++m) {
      if (static_cast<double>(aligned[tall[m - 1]].z()) - aligned[tall[m]].z() <= r.gap_mm) continue;
      const std::size_t above = m - layer, below = end - m;
      if (above < std::max<std::size_t>(o.min_layer_points, (below + 1) / 2)) {
        layer = m;  // strays: the surface starts below them
        continue;
      }
      ++r.layered_columns;
      hide[col[tall[k]]] = aligned[tall[m]].z() + static_cast<float>(r.gap_mm / 2);
      break;
    }
    k = end;
  }
  if (r.layered_columns == 0) return r;
  // A point is hidden at or below the hiding height of its column or a neighbouring one: the
  // underside under a rim column, where the wall joins top and bottom without a gap, too.
  for (std::size_t i = 0; i < aligned.size(); ++i) {
    const std::size_t c = col[i], cx = c / ny, cy = c % ny;
    float h = std::numeric_limits<float>::lowest();
    for (std::size_t x = cx > 0 ? cx - 1 : 0; x <= std::min(nx - 1, cx + 1); ++x)
      for (std::size_t y = cy > 0 ? cy - 1 : 0; y <= std::min(ny - 1, cy + 1); ++y) h = std::max(h, hide[x * ny + y]);
    if (aligned[i].z() <= h) r.visible[i] = false, ++r.hidden;
  }
  return r;
}

}  // namespace spraypath
