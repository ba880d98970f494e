#pragma once
/// \file normals.hpp
/// Surface normals by PCA of nearest neighbours in the ORIGINAL (preprocessed) cloud, at any query
/// point (paper III.E: slice points are too sparse to fit planes to each other).

#include <Eigen/Core>
#include <vector>

#include "spraypath/kdtree.hpp"

namespace spraypath {

/// Options of normal estimation.
struct NormalOptions {
  int k = 150;                 ///< neighbours in the original cloud, [3, 512]
  double radius_factor = 7.0;  ///< neighbours farther than this × point spacing are ignored (6 or more are always kept), > 0
  /// Robust refit: neighbours farther from the first plane than this many robust sigmas (1.4826 ×
  /// the median distance, at least a quarter of the spacing) are left out of a second fit, so mixed
  /// pixels hanging below a rim or a wall's foot do not tilt the normal; 0 fits once, [0, 20].
  double inlier_sigmas = 3.0;
  /// Then, where the plane still fits poorly, planes through three of the 8 nearest neighbours
  /// compete by consensus (fitLocalPlaneRobust), one winning with more than this times the fitted
  /// plane's agreeing neighbours: for small neighbourhoods in which a few mixed pixels tilt every
  /// fitted plane. ~56 extra plane tests per such query. 0: no contest; [0, 4].
  double consensus = 0;
  void validate() const;  ///< throws Error(usage)
};

/// The local surface at a query point.
struct SurfaceEstimate {
  Eigen::Vector3d point{Eigen::Vector3d::Zero()};    ///< the query projected on the fitted plane, mm
  Eigen::Vector3d normal{Eigen::Vector3d::UnitZ()};  ///< unit, smallest-eigenvalue eigenvector, outward
  double rms_mm = 0;                                 ///< RMS distance of the neighbours to the plane
};

/// A plane fitted to a neighbourhood by PCA.
struct LocalPlane {
  Eigen::Vector3d centroid{Eigen::Vector3d::Zero()};
  Eigen::Vector3d normal{Eigen::Vector3d::UnitZ()};  ///< smallest-eigenvalue eigenvector, sign arbitrary
  double smallest_eigenvalue = 0;                    ///< of the (unnormalised) scatter matrix, mm²
};

/// PCA plane through points[indices[0..count)]. O(count).
[[nodiscard]] LocalPlane fitLocalPlane(const std::vector<Eigen::Vector3f>& points, const std::uint32_t* indices,
                                       std::size_t count);

/// PCA plane through points[indices[0..count)], fitted again to those of them no farther from the
/// last plane than `sigmas` robust sigmas (1.4826 × the median distance, at least `floor_mm`), up
/// to three rounds, while 6 or more are left: those indices are moved to the front (in their order)
/// and `count` set to their number. With `consensus` > 0, where that plane still fits them worse
/// than floor_mm (RMS), the plane through three of the first 8 indices (the nearest, when sorted
/// so) with the most indices within floor_mm of it, if 6 or more and more than `consensus` × the
/// fitted plane's, is fitted to those instead. sigmas <= 0, count <= 6 or count > 512: one fit.
/// O(count).
[[nodiscard]] LocalPlane fitLocalPlaneRobust(const std::vector<Eigen::Vector3f>& points, std::uint32_t* indices,
                                             std::size_t& count, double sigmas, double floor_mm, double consensus = 0);

/// fitLocalPlaneRobust for a floor known only to lie in [floor_lo_mm, floor_hi_mm] (line mode: the
/// spacing is measured at the part's end). Computes with floor_lo_mm; `stable` is set false where
/// a floor elsewhere in the range would take another path (a neighbour's distance between the two
/// limits of a round, or the consensus contest run at some floor in the range). Where it stays
/// true, fitLocalPlaneRobust with any floor in the range gives this result to the last bit.
[[nodiscard]] LocalPlane fitLocalPlaneRobust(const std::vector<Eigen::Vector3f>& points, std::uint32_t* indices,
                                             std::size_t& count, double sigmas, double floor_lo_mm, double floor_hi_mm,
                                             double consensus, bool& stable);

/// For each query (mm, in the frame of the tree's points): PCA of its k nearest neighbours (ties by
/// index) within radius_factor × spacing_mm (spacing 0: no radius limit), the
/// normal oriented so that normal · outward > 0, and the query projected on the plane through the
/// neighbours' centroid (keeps smoothed paths on the surface); refitted without the neighbours far
/// off the first plane (NormalOptions::inlier_sigmas). Parallel; O(q (log n + k)).
[[nodiscard]] std::vector<SurfaceEstimate> estimateSurface(const KdTree& tree, const std::vector<Eigen::Vector3d>& queries,
                                                           const Eigen::Vector3d& outward, double spacing_mm,
                                                           const NormalOptions& options = {});

}  // namespace spraypath
