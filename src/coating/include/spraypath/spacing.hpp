#pragma once
/// \file spacing.hpp
/// Spray-parameter choice from the deposition model (the optimisation behind Table I's 133.125 mm
/// interval, cited by the paper's introduction): the widest path interval whose endless raster over
/// a flat strip stays uniform within a tolerance, and the gun speed for a target film thickness.

#include <utility>
#include <vector>

#include "spraypath/spray_model.hpp"

namespace spraypath {

/// Options of the interval search.
struct SpacingOptions {
  double tolerance = 0.03;    ///< largest allowed CV = std/mean of the raster's thickness, (0, 1)
  double min_ratio = 0.1;     ///< search from this × the footprint's across radius, (0, max_ratio)
  double max_ratio = 2.0;     ///< to this × the across radius (beyond 2 the passes do not overlap), (min_ratio, 4]
  double step_ratio = 0.002;  ///< scan step as a share of the across radius, (0, 0.1]
  std::size_t samples = 256;  ///< points across one period at which the thickness is evaluated, [16, 100000]
  void validate() const;      ///< throws Error(usage)
};

/// One point of the CV curve.
struct CvSample {
  double interval_mm = 0;
  double cv = 0;
};

/// The outcome of the search.
struct SpacingResult {
  double interval_mm = 0;  ///< the widest admissible interval (fewest passes), mm
  double cv = 0;           ///< CV at that interval
  double tolerance = 0;    ///< the tolerance used
  /// Every admissible range [lo, hi] of intervals (mm), increasing; CV is not monotone in the
  /// interval (sweet spots between humps), so there can be several.
  std::vector<std::pair<double, double>> windows;
  std::vector<CvSample> curve;  ///< CV over the scanned range, every step (for reports)
};

/// CV of the thickness of an endless raster of straight passes `interval_mm` apart over a plane at
/// the standoff (independent of speed and of the footprint's extent along the pass): the
/// cross-profile (spray_model.hpp) summed over every pass that reaches each of `samples` points
/// evenly spread over one period. O(samples · 2A / a).
[[nodiscard]] double rasterCv(const SprayModel& model, double interval_mm, std::size_t samples = 256);

/// Scans intervals from min_ratio·A to max_ratio·A (A the across radius) every step_ratio·A, then
/// refines each edge of every admissible window by bisection to 1e-6·A. Throws Error(bad_input)
/// when no interval in the range meets the tolerance. Deterministic; O((range/step + 60) · samples · 2A/a).
[[nodiscard]] SpacingResult optimiseInterval(const SprayModel& model, const SpacingOptions& options = {});

/// Gun speed (mm/s) that gives a mean dry-film thickness `thickness_um` (µm) with passes
/// `interval_mm` apart: v = Q / (T·a). Throws Error(usage) for non-positive arguments.
[[nodiscard]] double gunSpeedForThickness(const SprayModel& model, double interval_mm, double thickness_um);

}  // namespace spraypath
