#pragma once
/// \file boundary.hpp
/// Edge extraction (paper III.C, eq. 11–13): a point is on the part's edge when the largest
/// angular gap between its neighbours, projected on its tangent plane, exceeds a threshold.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/kdtree.hpp"
#include "spraypath/point_cloud.hpp"

namespace spraypath {

/// Options of boundary detection.
struct BoundaryOptions {
  int k = 20;                       ///< neighbours per point (the paper's k), [4, 256]
  double radius_mm = 0;             ///< > 0: neighbours within this radius instead of the k nearest, mm
  double angle_threshold_deg = 90;  ///< largest gap that still counts as interior, deg, (0, 360)
  /// Test only points near an empty cell of a 2-D occupancy grid (same result, faster); an empty
  /// cell between occupied ones all round (a missing sample: an outlier's pixel) counts as occupied.
  bool prefilter = true;
  /// The tangent plane is fitted again without neighbours this many robust sigmas off it (as
  /// NormalOptions::inlier_sigmas); those (mixed pixels hanging below a rim) get no angle, and a
  /// point that is one of them is no boundary point. 0: one fit, every neighbour counts; [0, 20].
  double inlier_sigmas = 3.0;
  /// Then planes through neighbour triples compete by consensus (NormalOptions::consensus): a
  /// streak of mixed pixels below a rim, which tilts every fitted plane, is no rim. Stricter than
  /// the coating's 1 so that noise near the floor does not pick a triple's plane; 0: off, [0, 4].
  double consensus = 1.5;
  /// Bands the scan holds no frames for (PlanOptions::scan_gaps): a point near one also counts the
  /// surface across it, in every direction where the surface goes on at both sides of the gap (at
  /// its x, one spacing either side), so the gap opens no rim and the part's own rim stays.
  std::vector<ScanGap> scan_gaps;
  void validate() const;  ///< throws Error(usage)
};

/// Result of boundary detection.
struct BoundaryResult {
  std::vector<std::uint32_t> indices;  ///< boundary points (indices into the cloud), increasing
  std::size_t tested = 0;              ///< points whose neighbourhood was examined
  std::size_t known = 0;               ///< of which with a verdict given (found while scanning)
};

/// One point's verdict.
enum class BoundaryVerdict : std::uint8_t { unknown, interior, edge };

/// Detects boundary points (eq. 11–13): for each point its k nearest neighbours are projected on
/// the tangent plane of their PCA normal, their angles atan2(v·d, u·d) sorted, and the gaps between
/// consecutive angles, the wrap-around gap included, compared with the threshold. `tree` is the
/// index over cloud.points; `up` the part's normal axis and `spacing_mm` its median point spacing
/// (used by the prefilter grid). `known`, when given (one per point of the cloud), holds verdicts
/// found already (ScanBoundary::known): those points are not examined again. Parallel over points,
/// thread-safe. O(m k log n) for m tested points.
[[nodiscard]] BoundaryResult detectBoundary(const PointCloud& cloud, const KdTree& tree, const Eigen::Vector3d& up,
                                            double spacing_mm, const BoundaryOptions& options = {},
                                            const std::vector<BoundaryVerdict>* known = nullptr);

/// Boundary detection while scanning (line mode): the verdicts of detectBoundary found profile by
/// profile on a part still under the sensor, so that few are left at its end.
///
/// A point's verdict depends on its k nearest neighbours and, through the robust fit's floor
/// (a quarter of the spacing), on the spacing s measured at the part's end. So the points are
/// examined once every point within kScanBoundaryReach·s0 of them is indexed (the part's k-d
/// blocks, LineOptions::index_block_points), for any s in [s0/band, s0·band] (s0: the estimate of
/// ScanNeighbours); a verdict that would change somewhere in that band, or whose k-th neighbour
/// lies farther, is left to the end. Only points near an empty cell of a grid across the belt
/// (cells of 1.5·s0, within 3 cells) are examined: those the plan's prefilter tests on a part
/// lying flat. Not thread-safe; the points are the caller's, passed in again with every call
/// (append-only).
class ScanBoundary {
 public:
  ScanBoundary(const BoundaryOptions& options, double band);
  /// The points [begin, end) of `points`, just appended, all of one profile at belt position
  /// `belt_mm` (nondecreasing). Gives up where a profile reaches back to points already examined.
  void addRow(const std::vector<Eigen::Vector3f>& points, std::size_t begin, std::size_t end, double belt_mm);
  /// Whether a row whose lowest y is `y_lo` would be taken now (ScanNeighbours::takes).
  [[nodiscard]] bool takes(float y_lo) const noexcept {
    return !abandoned_.empty() || finished_on_ || static_cast<double>(y_lo) > done_y_ + reach_ + 1e-3;
  }
  /// Examines the points whose neighbourhoods are now complete: `blocks` index points [0, e) of
  /// `points` in order, contiguous; `s0_mm` is the spacing estimate (0: not yet; then fixed).
  void advance(const std::vector<Eigen::Vector3f>& points, const std::vector<KdBlock>& blocks, double s0_mm);
  /// No more rows (the part's cloud is final: `points`).
  void finish(const std::vector<Eigen::Vector3f>& points);
  void abandon(std::string why);  ///< the answers are then none

  [[nodiscard]] bool usableFor(const std::vector<Eigen::Vector3f>& points) const noexcept {
    return finished_on_ == points.data() && abandoned_.empty() && points.size() == size_;
  }
  [[nodiscard]] const std::string& abandoned() const noexcept { return abandoned_; }
  /// The verdicts for a plan of these points with `options` and spacing `spacing_mm`, one per
  /// point of the planned cloud: `planned_from[t]` is the index among these points of its point t
  /// (increasing; null: the very points). A verdict holds where all its neighbours are planned
  /// (so they are its neighbours in the planned cloud too), else unknown. None unless
  /// usableFor(points), the options are those it was made with and the spacing lies in the band.
  [[nodiscard]] std::optional<std::vector<BoundaryVerdict>> known(const std::vector<Eigen::Vector3f>& points, double spacing_mm,
                                                                  const BoundaryOptions& options,
                                                                  const std::vector<std::uint32_t>* planned_from) const;

 private:
  struct Row {
    std::size_t begin = 0, end = 0;
    double belt = 0;
    float y_lo = 0, y_hi = 0;
  };
  void examine(const std::vector<Eigen::Vector3f>& points, const std::vector<KdBlock>& blocks, std::size_t r0, std::size_t r1);

  BoundaryOptions o_;
  double band_ = 1.25, s0_ = 0, reach_ = 0;
  std::vector<Row> rows_;
  std::size_t done_ = 0, size_ = 0;  // rows examined; points added
  double off_lo_ = 0, off_hi_ = 0;   // least and greatest point y − belt over every row
  double done_y_ = -1e300;           // the highest y of a point examined
  std::vector<std::uint32_t> at_;    // the points with a verdict, increasing
  std::vector<BoundaryVerdict> verdict_;
  std::vector<std::uint32_t> neighbours_;  // (k + 1) per verdict: the neighbours it was found from
  const Eigen::Vector3f* finished_on_ = nullptr;
  std::string abandoned_;
};

/// Points within this many spacing estimates of a point are waited for before it is examined
/// while scanning (ScanBoundary); a point whose k-th neighbour is farther is left to the end.
inline constexpr double kScanBoundaryReach = 6;

}  // namespace spraypath
