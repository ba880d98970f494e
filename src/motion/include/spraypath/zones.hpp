#pragma once
/// \file zones.hpp
/// Keep-out and paint-only zones: where the gun must not paint (a hinge face, a label, a fixture)
/// or the only place it may. A zone is a prism: an outline in the xy plane of its frame between
/// two heights (a box is one), in the base frame or in the part's aligned frame (frame.hpp). The
/// gun is off where its aim point comes within the margin of a keep-out or of leaving every
/// paint-only zone (the margin from the spray model: where the film beside a pass falls to 10 %
/// of its peak); such surface is left out of the film figures; a keep-out the robot must not enter
/// is an obstacle for the clearance stage. A mask cloud is a keep-out too: the surface within its
/// radius of the mask's points.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/diagnostic.hpp"
#include "spraypath/frame.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/path.hpp"

namespace spraypath {

/// One zone.
struct Zone {
  enum class Kind : std::uint8_t { keep_out, paint_only };
  enum class Frame : std::uint8_t {
    base,  ///< the scan's frame
    /// The part's aligned frame (the tool path's parts[]: centroid, slicing_axis, normal_axis):
    /// x along the slicing axis, z its normal. Its axes' signs are fixed by the base frame (PCA
    /// cannot tell a part from itself turned 180° about its normal), so such a zone suits parts
    /// that arrive one way round, or zones that look the same turned so.
    part,
  };
  Kind kind = Kind::keep_out;
  Frame frame = Frame::base;
  std::string name;                      ///< how diagnostics name it (empty: "keep-out 1", "paint-only 2", …)
  std::vector<Eigen::Vector2d> outline;  ///< xy outline in its frame, mm, >= 3 vertices, either turning (a box: its corners)
  double z_min_mm = -std::numeric_limits<double>::infinity();  ///< its bottom in its frame, mm
  double z_max_mm = std::numeric_limits<double>::infinity();   ///< its top, mm, > z_min
  /// A keep-out the robot must not enter (a fixture, a hook): an obstacle of the clearance stage
  /// up to its top. Base frame and a finite top only.
  bool obstacle = false;
  /// Distance in its xy plane from `p` (mm, in the zone's frame) to its outline: negative inside.
  /// O(outline). The margins apply in this plane: across the surface, not along its height.
  [[nodiscard]] double lateralDistance(const Eigen::Vector3d& p) const;
  /// `p`'s height (its z in the zone's frame) lies within [z_min, z_max].
  [[nodiscard]] bool spans(const Eigen::Vector3d& p) const { return p.z() >= z_min_mm && p.z() <= z_max_mm; }
  void validate() const;  ///< throws Error(usage) naming the zone
};

/// The zones of a plan (PlanOptions::zones; config keys keep_out, paint_only, keep_out_mask,
/// keep_out_mask_radius_mm, zone_margin_mm).
struct ZoneOptions {
  std::vector<Zone> zones;  ///< keep-outs and paint-only zones, in the order given
  std::string mask_file;    ///< the mask cloud's file, as given (for the printed config)
  /// A mask cloud (base frame, mm): surface within mask_radius_mm of its points is a keep-out.
  std::vector<Eigen::Vector3f> mask;
  double mask_radius_mm = 3;  ///< mm, > 0
  /// The gun is off while its aim point is this close to a keep-out (or to leaving the paint-only
  /// zones), mm; < 0: automatic, where the film beside a pass falls to 10 % of its peak (the
  /// spray model's cross profile (1 − y²/A²)^e, A its larger radius; the planner figures it).
  double margin_mm = -1;
  [[nodiscard]] bool any() const { return !zones.empty() || !mask.empty(); }
  void validate() const;  ///< throws Error(usage)
};

/// Zones from JSON: one zone or a list of them, each [xmin, ymin, zmin, xmax, ymax, zmax] (a box
/// in the base frame) or {"name", "box": [6 numbers] | "polygon": [[x, y], ...], "z_mm": [min,
/// max], "frame": "base" | "part", "obstacle"} — all of `kind`. Error(usage) naming `what` and the key.
[[nodiscard]] std::vector<Zone> zonesFromJson(std::string_view json, Zone::Kind kind, std::string_view what);

/// The zones of `kind` as zonesFromJson reads them back (objects), or "null" where there are none.
[[nodiscard]] std::string zonesToJson(const std::vector<Zone>& zones, Zone::Kind kind);

/// Where the gun must not paint, for queries. Holds a reference to the options.
class ZoneMap {
 public:
  ZoneMap(const ZoneOptions& options, double margin_mm);
  /// The zone that turns the gun off with its aim point at `p` (base frame; `part`: the frame of
  /// the part it paints, for zones in the part's frame, nullptr: none apply): its index in
  /// options.zones, zones.size() for the mask, the first paint-only zone where `p` lies outside
  /// them all; nullopt where the gun may paint.
  [[nodiscard]] std::optional<std::size_t> blocking(const Eigen::Vector3d& p, const PartFrame* part) const;
  /// The surface at `p` is not to be painted (inside a keep-out or the mask, or outside every
  /// paint-only zone; no margin): it is left out of the film figures.
  [[nodiscard]] bool keptOut(const Eigen::Vector3d& p, const PartFrame* part) const;
  [[nodiscard]] double margin() const noexcept { return margin_; }
  [[nodiscard]] std::string name(std::size_t zone) const;  ///< "keep-out 'hook'", "paint-only 2", "the mask"

 private:
  [[nodiscard]] std::optional<std::size_t> find(const Eigen::Vector3d& p, const PartFrame* part, double margin) const;
  const ZoneOptions& o_;
  double margin_ = 0;
  std::optional<KdTree> mask_;
};

/// Per point (base frame, mm): 1 where ZoneMap::keptOut, each against `frames[i]` (its part's
/// frame; empty: none for every point). Parallel over the points.
[[nodiscard]] std::vector<std::uint8_t> keptOutMask(const std::vector<Eigen::Vector3f>& points, const ZoneMap& map,
                                                    const std::vector<const PartFrame*>& frames);

/// What keepOutOfZones did.
struct ZoneResult {
  std::size_t waypoints_off = 0;   ///< waypoints whose segment it turned the gun off for
  std::size_t passes_dropped = 0;  ///< passes left with no spraying segment, taken out
  Diagnostics diagnostics;         ///< zone_gun_off, one per zone that turned the gun off
};

/// Turns the gun off on every segment with an end whose aim point a zone blocks (ZoneMap::blocking;
/// `part_frames[k]` the frame of part k + 1, or nullptr) and takes out the passes that no longer
/// spray. O(waypoints × zones).
ZoneResult keepOutOfZones(ToolPath& path, const ZoneMap& map, const std::vector<const PartFrame*>& part_frames);

/// Points (base frame, mm) on the tops of the obstacle zones, `cell_mm` apart inside their outlines:
/// what the clearance stage's height map adds to make them obstacles up to their tops.
[[nodiscard]] std::vector<Eigen::Vector3f> zoneObstaclePoints(const ZoneOptions& options, double cell_mm);

}  // namespace spraypath
