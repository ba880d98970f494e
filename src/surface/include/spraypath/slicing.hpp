#pragma once
/// \file slicing.hpp
/// Surface slicing (paper III.B, eq. 9–10) and ordering: planes s = s_j across the aligned cloud,
/// mutual nearest point pairs across each plane, the pairs' segments intersected with the plane,
/// the slice points sorted along the pass, split at gaps, and joined boustrophedon (DIR).

#include <Eigen/Core>
#include <cstddef>
#include <utility>
#include <vector>

namespace spraypath {

/// Thickness of the point band searched around each plane.
enum class BandMode {
  paper,     ///< half-thickness d = a′/2 (the paper's choice)
  adaptive,  ///< d = band_factor × point spacing (same slice points, far fewer band points)
};

/// Options of slicing.
struct SliceOptions {
  double interval_mm = 133.125;  ///< a: the largest allowed distance between passes, mm, > 0 (Table I)
  BandMode band = BandMode::adaptive;
  double band_factor = 4.0;            ///< adaptive band half-thickness in point spacings, [1, 100]
  double gap_factor = 3.0;             ///< a slice is split where points are farther apart than this × spacing, > 1
  double pair_factor = 3.0;            ///< pairs farther apart than this × spacing are not joined across the plane, >= 1
  bool arc_length_spacing = true;      ///< space planes by arc length along the surface (else along the chord)
  std::size_t min_segment_points = 5;  ///< shorter segments are noise and dropped, >= 2
  /// When not empty: the ranges [lo, hi] of intervals (mm, increasing) that keep the film uniform
  /// (spacing.hpp). The plane count n is the smallest for which an admissible spacing s with
  /// L/n <= s < L/(n−1) exists, s the smallest such (the ends as even as the windows allow), and the
  /// planes sit (L − (n−1)s)/2 from each end. Empty: s = L/n with n = ⌈L/a⌉ (the paper's a′).
  std::vector<std::pair<double, double>> admissible_intervals_mm;
  /// > 0: exactly this many planes, `plane_spacing_mm` apart (along the surface when
  /// arc_length_spacing), centred on the part: the first (L − (n−1)s)/2 from the start (a choice
  /// made elsewhere, e.g. by simulating the film: placement.hpp). Overrides interval_mm and the windows.
  std::size_t plane_count = 0;
  double plane_spacing_mm = 0;  ///< with plane_count > 1: the spacing, mm, > 0
  /// With plane_count >= 3 and > 0: the spacing between each end plane and its neighbour, mm (the
  /// planes between plane_spacing_mm apart, the whole still centred): an outer pass nearer its
  /// neighbour (smaller) or nearer the part's end (larger). 0: even.
  double outer_plane_spacing_mm = 0;
  /// Planes from end to end instead of a′/2 in from each (a wall painted from its side, whose
  /// ends no other pass covers: a band at each end of its height keeps the film flat over it). The
  /// end planes sit two point spacings in from the ends (where the intersection still finds
  /// pairs), n = ⌈span/a⌉ + 1 planes evenly between; a span of a/2 or less gets one plane in the
  /// middle. Ignored with plane_count > 0 or admissible intervals.
  bool span_ends = false;
  void validate() const;  ///< throws Error(usage)
};

/// The slice points of one plane, unordered (aligned coordinates, mm).
struct PlaneCut {
  double s = 0;                         ///< plane position along the slicing axis, mm
  std::vector<Eigen::Vector3d> points;  ///< intersections of mutual pairs with the plane
};

/// One slice: its plane position and its ordered segments (aligned coordinates, mm).
struct Slice {
  double s = 0;                                        ///< plane position along the slicing axis, mm
  std::vector<std::vector<Eigen::Vector3d>> segments;  ///< in execution order, each ordered along the pass
  bool reversed = false;                               ///< runs towards −t (boustrophedon)
};

/// Result of slicing.
struct SliceResult {
  std::vector<PlaneCut> cuts;    ///< one per plane, in increasing s
  double interval_used_mm = 0;   ///< a′: the even spacing used (along the surface when arc_length_spacing)
  double band_half_mm = 0;       ///< d used
  double surface_length_mm = 0;  ///< part length along the slicing axis (arc or chord)
  std::size_t planes = 0;        ///< planes cut
  std::size_t band_points = 0;   ///< points examined in all bands
  std::size_t pairs = 0;         ///< mutual nearest pairs (= slice points)
};

/// Result of ordering.
struct OrderResult {
  std::vector<Slice> slices;         ///< planes with at least one segment, in execution order
  std::size_t points = 0;            ///< slice points kept
  std::size_t dropped_segments = 0;  ///< segments shorter than min_segment_points
  std::size_t empty_planes = 0;      ///< planes that met no surface
};

/// The smallest interval of `windows` (admissible ranges, increasing) that is >= `at_least`; -1 when
/// none is.
[[nodiscard]] double smallestAdmissible(const std::vector<std::pair<double, double>>& windows, double at_least);

/// Slices an aligned cloud (see frame.hpp) whose median point spacing is `spacing_mm`.
/// Planes at s_j = s_min + (0.5 + j)·a′, j = 0..n−1, n = ⌈L / a⌉, a′ = L / n, L the extent along s
/// (by arc length when arc_length_spacing); or, with admissible intervals, as documented there. In each band: a k-d tree per
/// half, mutual nearest pairs, intersection with the plane (eq. 9–10); matched points leave the band and the rest are matched
/// again (up to 4 rounds, as the paper removes queried points). Parallel over planes. Throws Error(usage).
[[nodiscard]] SliceResult sliceCloud(const std::vector<Eigen::Vector3f>& aligned, double spacing_mm,
                                     const SliceOptions& options = {});

/// Orders the slice points: sorted along the pass (t), split where neighbours are farther apart
/// than gap_factor × spacing (holes, non-convex outlines), exact duplicates removed, short segments
/// dropped, and every second slice reversed (the paper's DIR). O(p log p).
[[nodiscard]] OrderResult orderSlices(const SliceResult& slices, double spacing_mm, const SliceOptions& options = {});

}  // namespace spraypath
