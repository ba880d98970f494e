#pragma once
// The planner's named steps (private to the pipeline module). plan() (plan.cpp) is their
// composition over one context:
//   prepare the cloud (plan_prepare.cpp): preprocessing, the index, isolated points, parts and
//     debris, the planned points' view of the index, the interval search;
//   plan each part (plan_part.cpp): pose and visibility, the raster (plan_raster.cpp) beside the
//     edge geometry and the obstacle map, pass placement, pass assembly, the gun speed;
//   finish (plan_finish.cpp): the clearance stage, the robot, coverage, the film, the options used.

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "spraypath/kdtree.hpp"
#include "spraypath/plan.hpp"

namespace spraypath::detail {

// The raster of one part for one plane layout: slices → ordering → curves → normals → gun poses,
// with its own stage rows and diagnostics (only the chosen raster's reach the log).
struct Raster {
  std::vector<std::vector<SurfaceCurve>> curves;  // per pass, its segments on the surface
  std::vector<Pass> passes;
  double interval_used_mm = 0, length_mm = 0;
  std::size_t planes = 0, slices = 0, slice_points = 0;
  std::vector<StageReport> stages;
  Diagnostics diagnostics;
};

// The raster of `aligned` (the part posed by its frame, indexed by `tree`) with `slice` planes, its
// gun poses by `pose` at `margin_mm` past the rims. Throws what the stages throw.
Raster rasterPasses(const FrameResult& aligned, const KdTree& tree, double spacing_mm, const PlanOptions& options,
                    const SliceOptions& slice, const PoseOptions& pose, double margin_mm);

// The raster's gun poses again, by `pose` at `margin_mm` past the rims (its stage row replaced).
void gunPoses(Raster& raster, const PoseOptions& pose, double margin_mm);

// The belt: the background plane (its normal turned towards `e3`, the gun's side), else z = 0 when
// the cloud lies on it (the base frame of a scan from the line) and is not in its sensor's frame;
// and how it was found.
struct Belt {
  std::optional<Plane> plane;
  const char* note;
};
Belt findBelt(const PointCloud& cloud, const std::optional<Plane>& background, const Eigen::Vector3d& e3, bool facing_sensor);

// What the gun must clear, for a part posed as `frame`: the cloud and the belt (the background
// plane, else z = 0 when the cloud lies on it, as in the base frame of a scan from the line), and
// how the belt was found.
struct Clearing {
  Obstacles obstacles;
  const char* belt_note;
  double build_ms = 0;  // building the obstacle map took
};
Clearing clearing(const PointCloud& cloud, const std::optional<Plane>& background, const PartFrame& frame, double spacing_mm,
                  const PlanOptions& options);

// The simulation's options for a plan at `speed_mm_s`: the plan's standoff and target thickness.
CoatingOptions coatingOptionsFor(const PlanOptions& options, double speed_mm_s);

// Boundary verdicts found while the scan was made, and where the planned cloud's points lie in it.
struct ScanVerdicts {
  const ScanBoundary* boundary = nullptr;
  const std::vector<Eigen::Vector3f>* scan = nullptr;
  std::optional<std::vector<std::uint32_t>> from;  // planned point t is scan point from[t]; none: the very points
};

// When a part's obstacle map is built.
enum class ObstacleMapBuild {
  beside_the_raster,  // by the part's planner, beside its raster and edge geometry (a single part)
  at_clearance,       // by the clearance stage (several parts: it needs the first part's frame)
};

// One part to plan, and what the whole plan shares with it.
struct PartInput {
  const PointCloud& cloud;  // the part's points
  const KdTree& tree;       // their index
  double spacing_mm = 0;
  const PlanOptions& options;
  const std::optional<SpacingResult>& interval_search;  // auto interval
  const PointCloud& obstacle_cloud;                     // what the gun must clear
  const std::optional<Plane>& background;               // the belt, when preprocessing found it
  ScanVerdicts scanned;
  ObstacleMapBuild obstacle_map = ObstacleMapBuild::at_clearance;
};

// What one part's planning made (of a part split into spray regions: one region's).
struct PartPlan {
  const PointCloud* cloud = nullptr;  // the points it was planned on
  std::vector<Pass> passes;
  std::optional<PointCloud> visible;  // the part less what the gun cannot see, when that was anything
  PartSummary summary;
  std::size_t slice_points = 0, boundary_points = 0;
  std::vector<EdgeContour> contours;
  std::optional<CoatingGeometry> geometry;  // of the visible part, when placement by simulation figured it
  std::optional<Clearing> clearing;         // the obstacles for its frame, when built beside the raster
  bool side_by_side = false;                // its raster, edge geometry and obstacle map ran side by side
};

// A part's stage rows and diagnostics.
struct PartLog {
  std::vector<StageReport> stages;
  Diagnostics diagnostics;
};

// Pose → raster ∥ edge geometry ∥ obstacle map → edge passes → pass placement → assembly → gun
// speed, for one part. Stage rows and diagnostics go to `log`. Throws Error(bad_input) where the
// part has nothing to plan.
PartPlan planPart(const PartInput& part, PartLog& log);

// One planning unit of a part: the whole part, or one of its spray regions (the top, a wall), its
// points, their index and the options it is planned with.
struct PlanUnit {
  const PointCloud* cloud = nullptr;
  const KdTree* tree = nullptr;
  const PlanOptions* options = nullptr;
  double spacing_mm = 0;   // its point spacing (0: the plan's)
  std::size_t region = 0;  // 0 the top or the whole part, k >= 1 the k-th wall
  Eigen::Vector3d direction{Eigen::Vector3d::UnitZ()};
  double area_mm2 = 0;
  double unreachable_area_mm2 = 0;  // the top's: the part's surface facing down
};

// A part's planning units and what they are made of (deques: the units point into them).
struct PartUnits {
  std::vector<PlanUnit> units;
  bool split = false;                            // into regions: the top and walls (else one unit, the part as given)
  Eigen::Vector3d up{Eigen::Vector3d::UnitZ()};  // the part's up, when split
  std::deque<PointCloud> clouds;
  std::deque<KdTree> trees;
  std::deque<PlanOptions> options;
};

struct PlanContext;

// plan_regions.cpp: the part (its points and index) as one unit, or split into its top and the
// walls the scan shows (PlanOptions::regions all), each wall with its own pose and options, into
// `units` (which must outlive them). Stage row and diagnostics (small walls, surface facing down)
// go to `log`.
void splitIntoUnits(const PlanContext& c, const PointCloud& part, const KdTree& tree, PartUnits& units, PartLog& log);

// plan_regions.cpp: the belt's height along `up` (the part's, unit), where the belt is known and
// square to it (findBelt over the cloud the gun must clear).
std::optional<double> beltHeight(const PlanContext& c, const Eigen::Vector3d& up);

// wall_bands.cpp: the bands of a part's walls laid by the film model on a probe up each wall:
// one to a few equally spaced bands (copies of the sliced ones moved up or down the wall), the
// lowest down to half a footprint below its foot, the highest up to half a footprint above its top
// edge, each at its own speed (within SpeedOptions), together with the film the top and the other
// walls lay there as flat as they lay it, at the top raster's Q / (v·a) or the target thickness
// (twice round the walls: first with the others as sliced, then as laid). A band whose gun would
// run lower than the minimum clearance (plus the repair margin) above `belt_height` or above the
// part's own surface under it (`part`: a tray's floor) is tilted about its aim point up to the
// clearance stage's largest tilt; with no belt known none aims below a wall's foot. `options`: each
// wall's. The top's plan is null when it was not planned (the configured speed and interval then).
// A stage row per wall to `log`.
void layTheWallsBands(const std::vector<PartPlan*>& walls, const std::vector<const PlanOptions*>& options, const PartPlan* top,
                      const PointCloud& part, const Eigen::Vector3d& up, std::optional<double> belt_height, PartLog& log);

// Everything plan() builds up, step by step.
struct PlanContext {
  const PointCloud& input;
  const PlanOptions& options;
  const PlanCache& cache;
  PlanResult result{};

  // Preparing the cloud.
  PreprocessResult pre{};                                 // when preprocessing ran
  bool preprocessed = false;                              // it did
  const PointCloud* kept = nullptr;                       // the cloud planned from: after preprocessing, less isolated points
  std::optional<KdTree> own_index{};                      // the index, where the cache held none
  const KdTree* indexed = nullptr;                        // the index over the cloud before isolated points were dropped
  const ScanNeighbours* neighbours = nullptr;             // found while scanning, where they apply
  PointCloud cleaned{};                                   // *kept, when isolated points were dropped
  std::optional<std::vector<std::uint32_t>> kept_from{};  // then: the kept points in the indexed cloud
  bool isolated_while_scanning = false;
  std::vector<std::vector<std::uint32_t>> parts{};  // the pieces that are parts (indices into *kept), largest first
  std::vector<std::size_t> chosen{};      // those planned (indices into parts; [0] for the whole cloud); a part skipped goes
  bool separately = false;                // several parts chosen: each is planned on its own cloud and index view
  bool whole = true;                      // the planned cloud is *kept
  PointCloud planned_storage{};           // the chosen parts' points, when not the whole
  std::optional<KdTree> planned_index{};  // the index viewed on them (one part)
  const PointCloud* cloud = nullptr;      // the planned cloud
  const KdTree* tree = nullptr;           // its index where one part is planned (null with several)
  ScanVerdicts scan_verdicts{};

  // Planning the parts.
  std::vector<PartPlan> planned{};       // each planned unit: the parts in the order of `chosen`, each its regions
  std::deque<PointCloud> part_clouds{};  // with several parts, each one's points
  std::deque<PartUnits> units{};         // each part's units (the clouds its plans refer to)
  std::vector<std::size_t> order{};      // execution order: result.parts[i] is planned[order[i]]

  // Finishing.
  std::optional<ZoneMap> zones{};                       // with zones: where the gun must not paint
  std::vector<std::optional<PartFrame>> part_frames{};  // each part's frame (by number - 1), for zones in the part's frame
  std::optional<Clearing> clearing{};  // the obstacle map of the first part's frame: the clearance stage's and the robot's
  std::optional<std::size_t>
      moves_problem_pass{};          // with a robot: the pass of the first move it cannot run (robot_moves_problem)
  PointCloud visible_storage{};      // the visible points of several parts together
  const PointCloud* seen = nullptr;  // what the film lies on: the planned cloud less what is hidden

  // More than one unit planned (parts, regions): the film lies on their clouds together.
  [[nodiscard]] bool several() const { return separately || planned.size() > 1; }
  [[nodiscard]] const PointCloud& obstacleCloud() const { return *kept; }  // debris and unplanned parts included
  [[nodiscard]] const PartFrame* partFrame(std::size_t number) const {     // part `number`'s (its top's) frame, if known
    return number >= 1 && number <= part_frames.size() && part_frames[number - 1] ? &*part_frames[number - 1] : nullptr;
  }
};

// plan_prepare.cpp: the cloud's "sensor" field where it holds more than one sensor (a rig's scan).
const std::vector<float>* sensorOf(const PointCloud& cloud);
// The median point spacing of `cloud` (indexed by `tree`): within each sensor's own points where
// several sensors saw it (interleaved lattices look denser than any one is).
double cloudSpacing(const PointCloud& cloud, const KdTree& tree);

// plan_prepare.cpp: preparing the cloud, in this order.
void preprocessCloud(PlanContext& c);       // preprocessing (the stages switched on)
void indexCloud(PlanContext& c);            // the k-d index and the point spacing
void checkSensorAgreement(PlanContext& c);  // a cloud from several sensors: how far apart they see one surface
void dropIsolatedPoints(PlanContext& c);    // outliers in the air round the part
void findParts(PlanContext& c);             // parts and debris; which parts are planned
void viewPlannedPoints(PlanContext& c);     // the planned cloud, its index view, the scan's boundary verdicts
void searchInterval(PlanContext& c);        // auto interval: the admissible intervals

// plan_finish.cpp: finishing, in this order.
void keepOutOfTheZones(PlanContext& c);              // with zones: the gun off near keep-outs and outside paint-only zones
void checkClearance(PlanContext& c);                 // every motion against the scan and the belt (PlanResult::clearance)
void secureThePath(PlanContext& c);                  // its second half: the path secured against the obstacle map built
void sayFastAxisTurns(PlanResult& r, double bound);  // axis_turn_fast: passes whose final axes turn faster than the bound
void runOnRobot(PlanContext& c);                     // with a robot: feasibility, the program's moves and its cycle time
void runOnCell(PlanContext& c);      // with a cell: the split, each side on its robot, the shared zone (plan_cell.cpp)
void checkCoverage(PlanContext& c);  // a path that leaves most of a part unpainted is refused
void predictFilm(PlanContext& c);    // simulate, optimise film
void reportOptionsUsed(PlanContext& c);
void judge(PlanContext& c);  // the verdict: unsafe, unreachable, moves unreachable, or ok

}  // namespace spraypath::detail
