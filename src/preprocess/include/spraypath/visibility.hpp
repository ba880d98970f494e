#pragma once
/// \file visibility.hpp
/// What the gun can see: a multi-view mesh or a fused scan holds surface the gun cannot reach
/// from its side (the underside of a part, a fold under a flange). Rims found there are not rims
/// to spray, and a pass along them runs through the part, so such points are removed before
/// slicing and boundary detection (DESIGN.md, traps seen in spraypath).

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace spraypath {

struct VisibilityOptions {
  /// A point is hidden when, in its column (a square of 3 point spacings, along the spray
  /// direction) or a neighbouring one, an empty gap of more than this many spacings separates it
  /// from the points above it: another surface lies over it. >= 0 (0: off).
  double gap_spacings = 3;
  double min_gap_mm = 3;  ///< the gap is at least this, mm, > 0 (scan noise on a steep wall is not a gap)
  /// The layer above the gap hides what is below only when it holds at least this many points
  /// (and half as many as lie below), >= 1: stray points over a surface are not a surface.
  std::size_t min_layer_points = 3;
  void validate() const;  ///< throws Error(usage)
};

struct VisibilityResult {
  std::vector<bool> visible;        ///< per point
  std::size_t hidden = 0;           ///< points under another surface
  std::size_t layered_columns = 0;  ///< columns that hold more than one layer
  double cell_mm = 0;               ///< column width used
  double gap_mm = 0;                ///< gap used
};

/// Marks the points of `aligned` (the part's aligned frame, frame.hpp: +z towards the gun) that
/// lie under another surface. Columns whose height range is within the gap are skipped after one
/// pass (a single-view scan costs O(n)); the others are sorted, O(m log m) in their m points.
/// Deterministic. Throws Error(usage) for a spacing <= 0 or bad options.
[[nodiscard]] VisibilityResult visibleFromAbove(const std::vector<Eigen::Vector3f>& aligned, double spacing_mm,
                                                const VisibilityOptions& options = {});

}  // namespace spraypath
