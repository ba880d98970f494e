#pragma once
/// \file edges.hpp
/// Edge patch passes (paper III.C–III.E): boundary points → Euclidean clusters → ordered contours
/// (outer rim and holes) → closed cubic B-splines → normals from the original cloud → gun poses.

#include <optional>
#include <string>
#include <string_view>
#include <cstdint>
#include <vector>

#include "spraypath/boundary.hpp"
#include "spraypath/clusters.hpp"
#include "spraypath/contour.hpp"
#include "spraypath/diagnostic.hpp"
#include "spraypath/frame.hpp"
#include "spraypath/normals.hpp"
#include "spraypath/path.hpp"
#include "spraypath/spline.hpp"
#include "spraypath/stage.hpp"

namespace spraypath {

/// Where the edge passes go relative to the surface passes.
enum class EdgeMode { after, before, off, only };

/// "after", "before", "off" or "only".
[[nodiscard]] std::string_view toString(EdgeMode mode);
/// Parses toString()'s names; nullopt for anything else.
[[nodiscard]] std::optional<EdgeMode> parseEdgeMode(std::string_view text);

/// Options of edge planning.
struct EdgeOptions {
  EdgeMode mode = EdgeMode::after;
  BoundaryOptions boundary;     ///< k = 20, threshold π/2
  double cluster_factor = 3.0;  ///< clustering distance in point spacings, > 0
  /// In clustering the height along the part's normal counts this much, (0, 1]: rims of a part
  /// seen from the spray side are curves in its plane, so mixed pixels hanging below a rim join it
  /// (and bridge the gaps they leave in it) instead of splitting it.
  double height_weight = 0.1;
  std::size_t min_cluster_points = 20;  ///< smaller clusters are noise, >= 1
  double min_length_mm = 30;            ///< shorter contours are noise, mm, >= 0
  /// An open contour is a rim only if it is at least this long, mm, >= 0, ...
  double open_min_length_mm = 60;
  /// ... turns at most this much within any 10 mm (a square corner passes; a zig-zag or a
  /// back-and-forth does not), degrees,
  /// (0, 180], and does not cross itself; else it is dropped with a warning saying why.
  double max_turn_deg_per_10mm = 100;
  ContourOptions contour;
  double knot_spacing_mm = 10;  ///< B-spline knots along the contour, mm, > 0 (finer than the
                                ///< surface passes' so corners are followed)
  double tilt_deg = 0;          ///< gun leans outward over the rim by this, degrees, [0, 80]
  /// Outer rim: path moved outward (+) or inward (−) from the rim, mm. nullopt: 0 in planEdges;
  /// plan() uses half the spray footprint's across radius, where the film simulation shows the
  /// edge pass tops up the rim band without over-coating the interior (README, "Edge passes").
  std::optional<double> offset_mm;
  double hole_offset_mm = 0;  ///< the same for holes (+ into the hole), mm
  void validate() const;      ///< throws Error(usage)
};

/// One contour found on the part.
struct EdgeContour {
  Contour contour;         ///< ordered, base frame
  bool outer = false;      ///< the outer rim (largest enclosed area); others are holes
  std::size_t points = 0;  ///< boundary points in its cluster
};

/// Result of edge planning.
struct EdgeResult {
  std::vector<Pass> passes;        ///< one per contour, kind edge, closed when the contour is
  std::vector<std::uint8_t> hole;  ///< per pass, 1 when it follows a hole (not the outer rim)
  std::vector<EdgeContour> contours;
  std::size_t boundary_points = 0;
  std::vector<StageReport> stages;  ///< boundary detection, clustering, edge point sorting, ...
  Diagnostics diagnostics;          ///< contours left out or planned open (codes edge_contour_*, no_edge_contour)
};

/// What the edge passes are built on: the part's contours, their fitted curves and the surface
/// under every curve sample (the stages boundary detection to edge point normal). The gun's
/// offset and tilt come after (edgePasses), so plans that try several share it.
struct EdgeGeometry {
  std::vector<EdgeContour> contours;     ///< outer rim marked, curves oriented material-on-the-left
  std::vector<ResampledCurve> curves;    ///< per contour
  std::vector<SurfaceEstimate> surface;  ///< per curve sample, the curves one after another
  std::size_t resampled = 0;             ///< curve samples in all
  PartFrame frame;
  double spacing_mm = 0;
  std::size_t boundary_points = 0;
  std::vector<StageReport> stages;  ///< boundary detection, clustering, edge point sorting, fitting, normals
};

/// The first stages of planEdges (below), up to the edge point normals; `known`: boundary
/// verdicts found already, one per point (detectBoundary).
[[nodiscard]] EdgeGeometry edgeGeometry(const PointCloud& cloud, const KdTree& tree, const PartFrame& frame, double spacing_mm,
                                        const SplineOptions& spline, const NormalOptions& normals,
                                        const EdgeOptions& options = {}, const std::vector<BoundaryVerdict>* known = nullptr);

/// The last stage of planEdges: the gun passes on `geometry` at the options' offsets and tilt,
/// open contours checked and ordered from `start`. `options` are the geometry's, but for
/// offset_mm, hole_offset_mm and tilt_deg. The result's stages are the geometry's and this one's.
[[nodiscard]] EdgeResult edgePasses(const EdgeGeometry& geometry, const Eigen::Vector3d& start, const PoseOptions& pose,
                                    const EdgeOptions& options = {});

/// Plans the edge passes of a cloud (mm, base frame) whose k-d index, aligned frame and median
/// spacing are given. Passes are ordered greedily from `start` (each loop starts at its point
/// nearest to the previous pass's end) to keep travel short.
[[nodiscard]] EdgeResult planEdges(const PointCloud& cloud, const KdTree& tree, const PartFrame& frame, double spacing_mm,
                                   const Eigen::Vector3d& start, const SplineOptions& spline, const NormalOptions& normals,
                                   const PoseOptions& pose, const EdgeOptions& options = {});

}  // namespace spraypath
