#pragma once
/// \file synth.hpp
/// Synthetic parts with known geometry and a line-laser scanner simulator, so tests and demos
/// need no hardware. A part is described in its local frame (u along its length, v across, z up,
/// resting on the belt at z = 0, centred on u = v = 0) and placed on the belt at a yaw and offset.
/// The simulated sensor looks straight down (eq. 1) and the belt moves along +y (eq. 2).

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/point_cloud.hpp"
#include "spraypath/scan.hpp"

namespace spraypath {

namespace detail {
class RayCaster;  // raycast.hpp, private to the synth module
}

/// Where a vertical ray at (u, v) meets the part's top surface.
struct SurfaceHit {
  double z = 0;                                      ///< height above the belt, mm
  Eigen::Vector3d normal{Eigen::Vector3d::UnitZ()};  ///< unit outward normal (towards the sensor)
};

/// A part with known geometry, in its local frame (mm).
struct PartModel {
  std::string name;          ///< "door", "holes", ... or the mesh file's name
  double length_mm = 0;      ///< extent along u of the bounding rectangle (centred on 0)
  double width_mm = 0;       ///< extent along v
  double thickness_mm = 20;  ///< slab thickness under the top surface (for the truth mesh)
  /// Top surface seen from above at (u, v): nullopt outside the part (or inside a hole).
  std::function<std::optional<SurfaceHit>(double u, double v)> surface;
  /// Height of the top surface's analytic continuation at (u, v), ignoring holes and the outline
  /// (used to lift rims onto the surface); unset for mesh parts.
  std::function<double(double u, double v)> height;
  /// Closed rim contours of the top surface in (u, v): [0] the outer one, then the holes.
  std::vector<std::vector<Eigen::Vector2d>> rims;
  /// Local xy extent: [min u, max u] × [min v, max v].
  Eigen::Vector2d min_uv{0, 0}, max_uv{0, 0};
  /// The part as a closed solid in its local frame, walls and all: what the sensors of a rig cast
  /// their rays at (ScannerOptions::rig). Unset: the tessellation of the top surface as a slab.
  std::shared_ptr<const Mesh> solid;
};

/// Names of the built-in parts: door, holes, curved, raised, saddle, lshape, dome, and the parts
/// with walls box, tray, drawer_front, cylinder_up.
[[nodiscard]] std::vector<std::string> partNames();

/// A built-in parametric part (see partNames(); dimensions in README). Throws Error(usage) for an
/// unknown name, listing the known ones.
///  - door: flat 600 × 500 × 20 mm (the paper's cabinet door)
///  - holes: the door with a Ø150 mm circular and a 140 × 120 mm rectangular through-hole
///  - curved: 600 × 500 panel bent about the v axis, radius 800 mm (58 mm rise)
///  - raised: frame-and-panel door: 80 mm flat frame at 20 mm, 40 mm bevels up to a 32 mm centre
///  - saddle: 500 × 450 chair back, z = 60 + u²/2000 − v²/1600
///  - lshape: 600 × 500 with the 300 × 250 quadrant (u > 0, v > 0) removed
///  - dome: a spherical cap Ø 470 mm rising 140 mm (sphere radius 267.3 mm) on a 10 mm base
///  - box: 400 × 300 × 120 mm, a top and four walls
///  - tray: 600 × 400 mm, 60 mm walls 15 mm thick round a floor 10 mm thick: outer and inner faces, the rim
///  - drawer_front: a 500 × 300 × 20 mm panel 40 mm above the belt, with 40 mm returns (20 mm
///    thick) on all four sides, hollow underneath
///  - cylinder_up: Ø 250 × 200 mm standing on its end
[[nodiscard]] PartModel makePart(std::string_view name);

/// A part from a user mesh: centred in x and y, lowest vertex on the belt; the top surface is
/// found by casting vertical rays (uniform-grid accelerated), and the mesh so placed is its solid.
/// Rims are not known (empty).
/// Throws Error(bad_input) for a mesh without faces.
[[nodiscard]] PartModel meshPart(const Mesh& mesh, std::string name);

/// A closed, watertight triangle mesh of the part (top surface sampled every `step_mm`, rims
/// followed by marching squares, side walls, bottom at top − thickness), in the local frame.
[[nodiscard]] Mesh tessellate(const PartModel& part, double step_mm = 5.0);

/// Scanner and placement settings for the simulator.
struct ScannerOptions {
  double yaw_deg = 0;                     ///< rotation of the part about z on the belt, degrees
  std::optional<Eigen::Vector2d> offset;  ///< part centre on the belt (x, y), mm; default: x = pitch/2
                                          ///< and the part's near edge at y = margin + pitch/2
  double sensor_height_mm = 600;          ///< sensor above the belt, mm, > part height
  double x_pitch_mm = 1.0;                ///< sample spacing along the laser line, mm, > 0
  double frame_pitch_mm = 1.0;            ///< belt travel per frame (v / f), mm, > 0
  double noise_mm = 0;                    ///< Gaussian range noise σ, mm, >= 0
  double dropouts = 0;                    ///< fraction of samples with no return, [0, 1)
  double outliers = 0;                    ///< fraction of samples displaced 3–150 mm in range, [0, 1)
  /// Realistic outliers as a fraction of the part's points, [0, 1): 60 % uniform in the part's box
  /// grown by 50 mm in x, y and z (reflections), 30 % short streaks of 3–8 mixed pixels falling off
  /// the rims, 10 % specular blobs of 5–30 points on the belt beside the part. Added to the cloud
  /// only (not to `profiles`), labelled outlier.
  double air_outliers = 0;
  bool background = false;  ///< return the belt (z = 0) around the part
  double margin_mm = 30;    ///< scanned belt margin around the part, mm, >= 0
  /// The sensors (scan.hpp): each casts its rays at the part's solid (walls and all, each sensor
  /// with its own occlusion) on the shared encoder; unset: the one top sensor of eq. 1 at
  /// sensor_height_mm, scanned on the part's analytic top surface.
  std::optional<ScanRig> rig;
  std::uint64_t seed = 1;  ///< random seed; same seed, same scan
  void validate() const;   ///< throws Error(usage)
};

/// A simulated scan with its ground truth, all in the base frame.
struct SynthScan {
  PointCloud cloud;                     ///< valid samples, labels set (PointLabel); with a rig a "sensor" scalar field
  std::vector<ProfileSample> profiles;  ///< what the sensor sent (no-return samples as NaN); with a rig the first sensor's
  /// With a rig: what each of its sensors sent (ScannerOptions::rig's order); assembleRig makes the cloud of them.
  std::vector<std::vector<ProfileSample>> rig_profiles;
  ScanOptions scan;                                               ///< settings that reassemble `profiles` into `cloud`
  Eigen::Isometry3d part_to_base{Eigen::Isometry3d::Identity()};  ///< local part frame → base
  std::vector<std::vector<Eigen::Vector3d>> rims;                 ///< true rims on the top surface, closed, base frame
  std::size_t part_points = 0, belt_points = 0, outlier_points = 0, dropped = 0;
};

/// Scans a part (paper II). Deterministic for a given seed; parallel over frames. O(samples).
[[nodiscard]] SynthScan synthesize(const PartModel& part, const ScannerOptions& options = {});

/// A stream of mixed synthetic parts passing the sensor one after another (line mode's test input).
struct LineStreamOptions {
  std::size_t parts = 10;          ///< parts on the belt, >= 1
  std::vector<std::string> names;  ///< part names cycled through (empty: the six panels, no dome)
  double belt_width_mm = 1800;     ///< scanned width, x in [−w/2, w/2], mm, > 0
  double pitch_mm = 1.0;           ///< sample spacing across and along the belt, mm, > 0
  double sensor_height_mm = 600;   ///< sensor above the belt, mm
  double gap_min_mm = 60;          ///< free belt between consecutive parts, mm, > 0
  double gap_max_mm = 250;         ///< mm, >= gap_min_mm
  double side_by_side = 0.2;       ///< share of parts placed beside the previous one (60 mm apart) when they fit, [0, 1]
  double noise_mm = 0.1;           ///< range noise σ, mm, >= 0
  std::vector<std::pair<std::int64_t, std::int64_t>> dropped_frames;  ///< counter ranges [from, to) never sent
  /// A rig's sensors (scan.hpp), each casting its rays at the parts' solids (walls and all, each
  /// with its own occlusion) on the one encoder, every sample of its line (fov, at pitch_mm)
  /// returning the belt where no part is; frames from LineGenerator::nextRig(). nullopt: the one
  /// top sensor on the parts' analytic top surfaces (next()).
  std::optional<ScanRig> rig;
  /// Share of samples displaced 3–150 mm in range (mixed pixels, reflections), as synth's
  /// ScannerOptions::outliers, [0, 1) (0 keeps the streams as recorded).
  double outliers = 0;
  /// Realistic outliers as a share of the parts' points, [0, 1), as synth's
  /// ScannerOptions::air_outliers: 60 % reflections in the air within each part's box grown by
  /// 50 mm (any sample whose ray passes there), 30 % streaks of 3–8 mixed pixels falling off the
  /// rims along the laser line, 10 % specular blobs of 5–30 points just above the belt beside the
  /// parts. Drawn per frame from the seed (a dropped frame shifts nothing); 0 keeps the streams as
  /// recorded.
  double air_outliers = 0;
  /// Share of the parts, [0, 1], whose scan loses 3–10 consecutive frames somewhere in their
  /// middle (a sensor dropout inside the part), added to dropped_frames.
  double dropout_parts = 0;
  std::uint64_t seed = 1;  ///< same seed, same stream
  void validate() const;   ///< throws Error(usage)
};

/// One part of a stream, where it lies (ground truth).
struct PlacedPart {
  std::string name;
  double yaw_deg = 0;
  Eigen::Isometry3d part_to_base{Eigen::Isometry3d::Identity()};
  Eigen::Vector2d min{0, 0}, max{0, 0};  ///< xy bounding box on the belt, mm
};

/// A synthesised stream: profiles in frame order (counter c at y = c · pitch) and the truth.
struct LineStream {
  std::vector<ProfileSample> profiles;
  ScanOptions scan;               ///< settings that assemble the profiles (pitch, sensor height)
  std::vector<PlacedPart> parts;  ///< in belt order
  std::int64_t frames = 0;        ///< counter of the last frame + 1 (dropped ones included)
  /// The counter ranges [from, to) never sent (LineGenerator::droppedFrames).
  std::vector<std::pair<std::int64_t, std::int64_t>> dropped_frames;
};

/// The same stream one frame at a time, for streams too long to hold (a 200-part soak is ~290 M
/// samples): the layout is made up front, each frame is scanned when asked for. Frame for frame
/// the same as synthesizeLine() with the same options.
class LineGenerator {
 public:
  explicit LineGenerator(const LineStreamOptions& options);
  /// The next frame that is sent (dropped counters are skipped); false after the last one.
  /// Without a rig only.
  bool next(std::int64_t& counter, std::vector<Eigen::Vector2d>& samples);
  /// With a rig: the next frame of every sensor (samples[k] the rig's sensor k's); false after the last.
  bool nextRig(std::int64_t& counter, std::vector<std::vector<Eigen::Vector2d>>& samples);
  [[nodiscard]] const std::vector<PlacedPart>& parts() const noexcept { return parts_; }
  [[nodiscard]] const ScanOptions& scan() const noexcept { return scan_; }
  [[nodiscard]] std::int64_t frames() const noexcept { return frames_; }  ///< last counter + 1
  /// The counter ranges [from, to) never sent: the options' and the dropouts inside parts.
  [[nodiscard]] const std::vector<std::pair<std::int64_t, std::int64_t>>& droppedFrames() const noexcept {
    return o_.dropped_frames;
  }

 private:
  LineStreamOptions o_;
  std::vector<PartModel> models_;
  std::vector<PlacedPart> parts_;
  ScanOptions scan_;
  std::int64_t frames_ = 0, at_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0, 1};
  std::uniform_real_distribution<double> unit_{0, 1};
  // A rig: each model's solid for its rays, each placed part's base-to-part transform.
  std::vector<std::shared_ptr<const detail::RayCaster>> solids_;
  std::vector<Eigen::Isometry3d> to_part_;
  // Realistic outliers: each part's top height, and the specular blobs on the belt (centre, radius, lift), mm.
  struct Blob {
    Eigen::Vector2d centre{0, 0};
    double radius_mm = 0, lift_mm = 0;
  };
  std::vector<double> tops_;
  std::vector<Blob> blobs_;   // by centre y
  double blob_reach_mm_ = 0;  // the largest blob's radius
  // One sample of a frame for the realistic outliers: its ray's origin, the range along it
  // (NaN: no return) and what it hit (a part's index, -1 the belt).
  struct RaySample {
    Eigen::Vector3d origin;
    double t;
    int part;
  };
  void placeSolids();
  void placeOutliersAndDropouts();
  void addRealisticOutliers(std::int64_t counter, std::uint64_t sensor, const Eigen::Vector3d& dir,
                            std::vector<RaySample>& line) const;
  [[nodiscard]] bool dropped(std::int64_t counter) const;
  void rigSamples(std::int64_t counter, std::size_t sensor, std::vector<Eigen::Vector2d>& samples) const;
};

/// Places parts at random yaw, gap and across-belt position (some side by side) and scans them
/// all in one pass of the sensor. Deterministic for a seed. O(frames × samples).
[[nodiscard]] LineStream synthesizeLine(const LineStreamOptions& options = {});

/// True surface at base-frame (x, y) of a placed part (nullopt off the part), normal in base frame.
[[nodiscard]] std::optional<SurfaceHit> surfaceAt(const PartModel& part, const Eigen::Isometry3d& part_to_base, double x,
                                                  double y);

}  // namespace spraypath
