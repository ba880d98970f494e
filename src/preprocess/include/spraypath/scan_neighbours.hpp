#pragma once
/// \file scan_neighbours.hpp
/// Neighbourhoods while scanning (line mode): the work of plan()'s point spacing, "isolated
/// points" and "parts and debris" stages done profile by profile while a part is still on the
/// sensor, so that little of it is left when the part's last profile arrives.
///
/// plan() measures the median spacing s on the whole part, drops the points with fewer than k
/// others within radius_spacings·s, and cuts the rest into pieces (points closer than
/// piece_spacings·s, directly or through others). s is known only at the end, so the work is done
/// for every s in a band round an estimate s0 taken on the part's first points:
/// - each point's k nearest others within the band's largest radius, found once every point that
///   close has arrived (rows of points arrive in belt order);
/// - then the pairs closer than the band's largest piece distance: joined at once where they are
///   closer than its smallest and both points are kept at any s in the band, else kept as
///   candidates unless they already lie in one piece.
/// At the end, for the s measured, the answers are exactly what plan() computes without them, or
/// none when s lies outside the band (plan() then does the work itself). Not thread-safe; the
/// points are the caller's, passed in again with every call (append-only).

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/clusters.hpp"

namespace spraypath {

/// Points within this many point spacings belong to one piece in plan()'s "parts and debris" stage.
inline constexpr double kPieceSpacings = 2.5;

/// Options of the work done while scanning; the first two must be plan()'s OutlierOptions.
struct ScanNeighbourOptions {
  double radius_spacings = 4;              ///< OutlierOptions::radius_spacings, point spacings, > 0
  int min_neighbors = 4;                   ///< OutlierOptions::min_neighbors, [1, 64]
  double piece_spacings = kPieceSpacings;  ///< plan()'s piece distance, point spacings, > 0
  /// The spacing measured on the whole part may lie this factor below or above the estimate, > 1.
  /// Wider costs more work per point (more neighbours within the largest radius).
  double band = 1.25;
  std::size_t estimate_points = 4096;  ///< the estimate s0 is taken once the part has this many points, >= 2
  void validate() const;               ///< throws Error(usage)
};

class ScanNeighbours {
 public:
  explicit ScanNeighbours(const ScanNeighbourOptions& options = {});

  /// The points [begin, end) of `points`, just appended (begin is the number added before), all of
  /// one profile at belt position `belt_mm` (nondecreasing from row to row). Finishes the
  /// neighbourhoods that are now complete. Gives up (abandoned()) when a row breaks the order the
  /// work relies on: the belt going back, a point reaching back to points already finished.
  void addRow(const std::vector<Eigen::Vector3f>& points, std::size_t begin, std::size_t end, double belt_mm);
  /// Whether a row whose lowest y is `y_lo` would be taken now rather than abandon the work (it
  /// would not reach back to points already finished): true once abandoned or finished, as a row
  /// then changes nothing.
  [[nodiscard]] bool takes(float y_lo) const noexcept;
  /// No more rows: finishes every point. O(points left).
  void finish(const std::vector<Eigen::Vector3f>& points);
  /// Gives up (another part's points were appended to this one, …); the answers are then none.
  void abandon(std::string why);

  [[nodiscard]] bool usable() const noexcept { return finished_ && abandoned_.empty(); }
  /// usable(), finished on exactly `points` (the same vector, not a copy: plan() checks it).
  [[nodiscard]] bool usableFor(const std::vector<Eigen::Vector3f>& points) const noexcept {
    return usable() && points.data() == finished_on_ && points.size() == size();
  }
  [[nodiscard]] const std::string& abandoned() const noexcept { return abandoned_; }  ///< why, empty while in use
  [[nodiscard]] std::size_t size() const noexcept { return row_of_.size(); }          ///< points added
  [[nodiscard]] std::size_t pendingPoints() const noexcept;                           ///< points whose work is not done yet
  [[nodiscard]] double estimateMm() const noexcept { return s0_; }                    ///< s0, mm (0 before it is taken)

  /// medianSpacing(KdTree(points), samples); none unless usable() or when the median is farther
  /// than the band's largest radius.
  [[nodiscard]] std::optional<double> medianSpacing(std::size_t samples = 2000) const;
  /// radiusInliers with radius_mm and min_neighbors (at least min_neighbors others strictly
  /// within radius_mm); none unless usable(), min_neighbors is the options', and radius_mm lies in
  /// the band.
  [[nodiscard]] std::optional<std::vector<bool>> inliers(double radius_mm, int min_neighbors) const;
  /// euclideanClusters(inliers(radius_mm) of the points, distance_mm, 1): indices among the
  /// inliers; none where inliers() is none or distance_mm lies outside the band.
  [[nodiscard]] std::optional<ClusterResult> pieces(double radius_mm, double distance_mm) const;

 private:
  struct Row {
    double belt = 0;
    float y_lo = 0, y_hi = 0;
    std::vector<std::uint32_t> idx;  // its points, by x
    std::vector<float> xs;           // their x
  };
  enum Kind : std::uint8_t { kept_always, undecided, isolated_always };
  void estimate(const std::vector<Eigen::Vector3f>& points);
  void advance(const std::vector<Eigen::Vector3f>& points, bool all);
  void nearest(const std::vector<Eigen::Vector3f>& points, std::uint32_t i);
  void pairsOf(const std::vector<Eigen::Vector3f>& points, std::uint32_t i);
  std::uint32_t find(std::uint32_t x);
  void startCursors();
  std::size_t cursor(const Row& r, float x);  // the first of r's points at x or beyond (x only grows within one row's work)

  ScanNeighbourOptions o_;
  double s0_ = 0;
  float iso_lo_ = 0, iso_hi_ = 0;        // the band's radii of isolated points
  float piece_lo2_ = 0, piece_hi2_ = 0;  // the band's squared piece distances
  float reach_ = 0;                      // the farthest any pair matters
  std::vector<Row> rows_;
  std::size_t done1_ = 0, done2_ = 0;  // rows whose nearest others / pairs are done
  std::size_t freed_ = 0;              // rows whose points no search visits again (dropped)
  double off_lo_ = 0, off_hi_ = 0;     // point y − belt over every row
  double done1_y_ = -1e300;            // the highest y of a point whose nearest others are done
  std::vector<std::uint32_t> row_of_;
  std::vector<float> nearest2_, kth2_;  // per point the squared distance to its nearest and its k-th nearest other
  std::vector<Kind> kind_;
  std::vector<std::uint8_t> paired_;  // its pairs done
  std::vector<std::uint32_t> parent_;
  struct Pair {
    std::uint32_t a, b;
    float d2;
  };
  static constexpr std::size_t kUnset = ~std::size_t{0};
  std::vector<std::size_t> cursors_;  // per row from cursors_first_: cursor()'s position
  std::size_t cursors_first_ = 0;
  std::vector<Pair> candidates_;  // pairs that may join pieces at some spacing in the band
  std::vector<Pair> waiting_;     // pairs in the band, until the pairs round them are done
  std::size_t waiting_from_ = 0;
  bool finished_ = false;
  const Eigen::Vector3f* finished_on_ = nullptr;  // the points finish() was given
  std::string abandoned_;
};

}  // namespace spraypath
