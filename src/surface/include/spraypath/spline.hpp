#pragma once
/// \file spline.hpp
/// Least-squares cubic B-spline smoothing of an ordered polyline (the paper's "Cubic B-spline"
/// curve fitting, Table I) and resampling at uniform arc length.

#include <Eigen/Core>
#include <vector>

namespace spraypath {

/// Options of curve fitting.
struct SplineOptions {
  double knot_spacing_mm = 25.0;  ///< distance between interior knots along the chord, mm, > 0
  double step_mm = 5.0;           ///< resampling step along the arc, mm, > 0
  void validate() const;          ///< throws Error(usage)
};

/// A smoothed, uniformly resampled curve.
struct ResampledCurve {
  std::vector<Eigen::Vector3d> points;    ///< first and last at the curve's ends, equal spacing between
  std::vector<Eigen::Vector3d> tangents;  ///< unit, along the direction of the input order
  double length_mm = 0;                   ///< arc length of the fitted curve
  std::size_t control_points = 0;         ///< 0 when too few distinct points were given (then linear)
};

/// Fits a clamped cubic B-spline (chord-length parameter, uniform interior knots every
/// knot_spacing_mm) to `points` by least squares and resamples it every ~step_mm of arc length
/// (the step is shrunk so the samples are equally spaced end to end). Duplicate and near-duplicate
/// points are harmless; fewer than 4 distinct points fall back to the polyline itself. An input
/// shorter than 1e-6 mm gives an empty curve. O(N + n³) with n control points.
[[nodiscard]] ResampledCurve fitAndResample(const std::vector<Eigen::Vector3d>& points, const SplineOptions& options = {});

/// The same for a closed loop (the last point joins the first): a periodic uniform cubic B-spline
/// fitted by least squares, resampled at equal arc-length steps; the first sample is not repeated
/// at the end. Fewer than 8 distinct points fall back to the closed polyline itself.
[[nodiscard]] ResampledCurve fitAndResampleClosed(const std::vector<Eigen::Vector3d>& points, const SplineOptions& options = {});

}  // namespace spraypath
