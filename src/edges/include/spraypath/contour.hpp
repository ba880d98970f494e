#pragma once
/// \file contour.hpp
/// Ordering the unordered points of one edge cluster into a polyline (paper III.D). Two methods:
/// the paper's head/tail nearest-point growth, and a robust one (thinning, minimum spanning tree,
/// its longest path, loop closing) that survives a boundary band 2–3 points wide and scan noise.

#include <Eigen/Core>
#include <vector>

namespace spraypath {

/// An ordered contour.
struct Contour {
  std::vector<Eigen::Vector3d> points;  ///< in order, mm; for a closed contour the last joins the first
  bool closed = false;
  double length_mm = 0;  ///< polyline length (the closing segment included when closed)
};

/// Options of robust ordering.
struct ContourOptions {
  double thin_factor = 4.0;   ///< points are merged on a grid of this × spacing before ordering (wider than the band), [1, 20]
  double link_factor = 3.0;   ///< graph edges up to this × the thinning cell, [1.5, 20]
  double close_factor = 4.0;  ///< ends closer than this × the cell make a closed loop, [1, 50]
  /// Links and a closing up to this long besides, mm, >= 0: where a scan gap cut the rim (the edge
  /// stage sets it from PlanOptions::scan_gaps: twice the longest gap and a cell; 0 without).
  double bridge_mm = 0;
  void validate() const;  ///< throws Error(usage)
};

/// The paper's ordering (III.D): start at the first point, repeatedly take the unvisited point
/// nearest to the head; it becomes the new head if it is nearer the head than the tail, else the
/// new tail. O(n²); kept as the reference the robust method is compared with.
[[nodiscard]] Contour orderByGrowth(const std::vector<Eigen::Vector3f>& points);

/// Robust ordering: grid thinning (centroids), a neighbour graph, its minimum spanning tree and
/// the tree's longest path, lightly smoothed (two 1-2-1 passes); a closed loop when its ends meet. Side branches (band width,
/// noise) are left out, so the contour neither zig-zags across the band nor cuts across the part.
/// O(n log n).
[[nodiscard]] Contour orderContour(const std::vector<Eigen::Vector3f>& points, double spacing_mm,
                                   const ContourOptions& options = {});

}  // namespace spraypath
