#pragma once
/// \file plan.hpp
/// The planner: the composition of the stages (preprocess → pose → slice → order → curve fitting
/// → normals from the original cloud → gun pose → edge passes → optional film simulation), with a
/// stage table like the paper's Table I.

#include <optional>
#include <string>

#include "spraypath/belt_reach.hpp"
#include "spraypath/brush.hpp"
#include "spraypath/cell.hpp"
#include "spraypath/cell_split.hpp"
#include "spraypath/cell_zones.hpp"
#include "spraypath/clearance.hpp"
#include "spraypath/coating.hpp"
#include "spraypath/conveyor.hpp"
#include "spraypath/edges.hpp"
#include "spraypath/cycle_time.hpp"
#include "spraypath/feasibility.hpp"
#include "spraypath/film_optimisation.hpp"
#include "spraypath/frame.hpp"
#include "spraypath/io.hpp"
#include "spraypath/link_clearance.hpp"
#include "spraypath/mesh_sampling.hpp"
#include "spraypath/normals.hpp"
#include "spraypath/path.hpp"
#include "spraypath/placement.hpp"
#include "spraypath/preprocess.hpp"
#include "spraypath/regions.hpp"
#include "spraypath/scan_neighbours.hpp"
#include "spraypath/slicing.hpp"
#include "spraypath/spacing.hpp"
#include "spraypath/spline.hpp"
#include "spraypath/visibility.hpp"
#include "spraypath/zones.hpp"

namespace spraypath {

/// Isolated points (outliers in the air round the part) dropped before the pose is taken.
struct OutlierOptions {
  double radius_spacings = 4;  ///< neighbourhood radius in median point spacings, >= 0 (0: off)
  int min_neighbors = 4;       ///< fewer other points than this within the radius: an outlier, [1, 64]
  /// Debris: connected pieces (points within 2.5 spacings of each other) with fewer points than
  /// this share of the largest piece are not planned (they stay obstacles for the clearance
  /// stage), [0, 1) (0: off).
  double debris_share = 0.02;
  /// Pieces at least debris_share of the largest are parts: each gets its own pose, passes and
  /// edge passes (false: the cloud is one part, its pieces planned together as before).
  bool separate_parts = true;
  void validate() const;  ///< throws Error(usage)
};

/// What plan() optimises from the simulated film.
enum class FilmOptimisation {
  off,   ///< the speeds as planned (one per part)
  film,  ///< gun speed along every pass (film_optimisation.hpp)
};

/// "off" or "film".
[[nodiscard]] std::string_view toString(FilmOptimisation mode);

/// Everything that shapes a path. Defaults are the paper's Table I where it gives one.
struct PlanOptions {
  /// Preprocessing inside `plan` (background none, no outlier removal by default: a cloud from
  /// `spraypath preprocess` or a clean scan is planned as it is).
  PreprocessOptions preprocess = [] {
    PreprocessOptions p;
    p.sor = false;
    return p;
  }();
  /// How a mesh input is turned into the cloud planned (its faces sampled every 2 mm); applied by
  /// the caller that read the mesh (the command line, export's re-check), plan() takes a cloud.
  MeshSamplingOptions mesh;
  OutlierOptions outliers;  ///< isolated points dropped (on by default: real scans have them), debris, parts
  /// Which part to plan: 0 every part of the cloud, each on its own, one tool path (passes carry
  /// their part, parts ordered for short travel); N >= 1 only the N-th largest (1: the largest).
  /// The others stay obstacles for the clearance check.
  std::size_t part = 0;
  FrameOptions frame;            ///< pass direction (paper by default)
  VisibilityOptions visibility;  ///< surface under another surface (an underside) is not planned (on by default)
  /// Which surface is planned: `all` the top and, where the scan shows walls, each wall region
  /// from its own side (regions.hpp); `top` the top only, from one side, as the paper; `automatic`
  /// (the default) all for a scan with side views (a rig of several sensors), else top.
  RegionMode regions = RegionMode::automatic;
  RegionOptions region;   ///< the split into spray regions (walls steeper than 75° to the top)
  SliceOptions slice;     ///< path interval 133.125 mm
  SplineOptions spline;   ///< knots every 25 mm, resampled every 5 mm
  NormalOptions normals;  ///< k = 150 within 7 spacings
  PoseOptions pose;       ///< standoff 110 mm; its margin_mm is replaced by `margin_mm` below
  EdgeOptions edges;      ///< edge patch passes after the surface passes by default
  /// Overspray margin of the surface passes past the edge, mm; < 0: the spray footprint's extent
  /// along the pass when there are no edge passes, a quarter of it when there are (the edge passes
  /// paint the rim band; README, "Edge passes").
  double margin_mm = -1;
  double gun_speed_mm_s = 300;  ///< gun speed along the passes, mm/s, > 0 (replaced when target_thickness_um > 0)
  SprayModel spray;             ///< deposition footprint at the standoff (beta, R = 125 mm, β = 2.5) and rate
  /// Choose the plane layout by simulating its film on the part (placement.hpp): the default, the
  /// fewest passes with raster CV <= spacing.tolerance, and the least-CV spacings, the most even kept.
  bool auto_interval = false;
  SpacingOptions spacing;          ///< the interval search (tolerance 3 %) for auto_interval
  double target_thickness_um = 0;  ///< > 0: gun speed for this mean dry film, v = Q / (T·a′), µm
  bool simulate = false;           ///< simulate the film on the planned cloud and report its figures
  /// Film-driven planning (film_optimisation.hpp): with `film` the gun speed of every spraying
  /// segment is solved against the target film (the target thickness, or the mean the path lays at
  /// the plan's speed) over the whole facing surface, within `speeds`; implies simulate (the
  /// figures are the optimised film's, `PlanResult::optimisation` has those before).
  FilmOptimisation optimise = FilmOptimisation::off;
  SpeedOptions speeds;          ///< gun speed range and acceleration along a pass for optimise film
  FilmModelOptions film_model;  ///< the film model's surface samples
  PlacementOptions placement;   ///< pass placement by simulation (with auto_interval or optimise film)
  CoatingOptions coating;       ///< simulation options (gun speed, standoff and target are the plan's)
  double film_cv_tolerance =
      0.10;  ///< with simulate: warn when the interior film CV is above this (or there is no interior), (0, 1]
  /// The least share of the part a plan must reach (points within 0.7 × the footprint's across
  /// radius of a spraying waypoint's surface point), [0, 1] (0: no check; not checked with
  /// edges only). Below it plan() refuses: Error(bad_input) saying how much it reached.
  double min_coverage = 0.9;
  /// Least distance from the gun tip to the part and the belt on every motion, mm, > 0; unset: half the standoff.
  std::optional<double> min_clearance_mm;
  ClearanceOptions clearance;  ///< repairs and the travel plane (clearance.hpp)
  /// Keep-out and paint-only zones and a keep-out mask (zones.hpp): the gun off near them, their
  /// surface out of the film figures, obstacle zones in the clearance check. None by default.
  ZoneOptions zones;
  MotionOptions motion;  ///< the program's approach, travel and home moves that the clearance stage checks
  /// The robot that runs the program (`--robot`): when given, every pass is checked for reach,
  /// joint limits, one configuration and the wrist singularity after the clearance stage
  /// (PlanResult::robot). The tool turns about its spray axis only for a round spray.
  std::optional<RobotModel> robot;
  /// Brushes (brush.hpp): the film of edge and hole-edge passes at their brush's fluid flow over
  /// the surface brush's (the spray model's deposition rate is the surface brush's); the tool
  /// path's `brushes` block. Not in the flat options (line config "brushes", `--brushes FILE`).
  std::optional<BrushTable> brushes;
  /// Bands across the belt the scan holds no frames for (line mode: each part's
  /// frames_missing_in_part): pieces facing each other across one are one piece (joinAcrossGaps),
  /// and no rim opens along it (BoundaryOptions::scan_gaps). Flat option `scan_gaps` (`--scan-gap
  /// FROM,TO`), so a part's tool path records them and re-planning its cloud gets them. None by default.
  std::vector<ScanGap> scan_gaps;
  FeasibilityOptions feasibility;
  /// With a robot: conveyor tracking (`plan --robot --tracking conveyor`, line mode with `robot`
  /// and output.program.tracking "conveyor"): the robot follows the part on the moving belt, and
  /// reach, configurations and cycle time are checked along the program in time at every pickup
  /// the conveyor's window allows (belt_reach.hpp; PlanResult::belt). The robot file's base is then
  /// its pose relative to the part when the part reaches the sync point. Not in the flat options.
  std::optional<ConveyorTracking> tracking;
  /// With a robot: the program's cycle time (PlanResult::cycle); its zone is the program's.
  CycleTimeOptions cycle;
  /// Two robots sharing the part (`plan --cell FILE`; cell.hpp): the path is split between them
  /// (cell_split.hpp), each side checked and timed on its robot as `robot` is, the shared zone
  /// found and the cell's cycle timed with its interlocks (cell_zones.hpp; PlanResult::cell). Not
  /// with `robot` or `tracking`. Not in the flat options.
  std::optional<Cell> cell;
  /// Threads the plan's parallel stages use, [0, 1024] (0: all the calling thread's OpenMP
  /// threads, omp_get_max_threads()). Applied for the calling thread while it plans, so each line
  /// worker plans with it. Never changes the path (the tool path is the same on any count).
  /// Not in the configuration: it shapes no path (`--threads` on the command line).
  int threads = 0;
  void validate() const;  ///< throws Error(usage)
  /// The minimum clearance actually used, mm.
  [[nodiscard]] double minClearance() const { return min_clearance_mm ? *min_clearance_mm : pose.standoff_mm / 2; }
  /// The margin actually used, mm.
  [[nodiscard]] double effectiveMargin() const {
    if (margin_mm >= 0) return margin_mm;
    return edges.mode == EdgeMode::off ? spray.alongRadius() : spray.alongRadius() / 4;
  }
};

/// One planned part of the cloud (PlanResult::parts; Pass::part numbers them).
struct PartSummary {
  std::size_t number = 1;                             ///< 1: the largest piece of the cloud
  std::size_t points = 0;                             ///< its points
  Eigen::Vector3d centroid{Eigen::Vector3d::Zero()};  ///< mm, base frame
  PartFrame frame;                                    ///< its own pose
  double interval_used_mm = 0;                        ///< its a′ (0: no surface passes)
  double gun_speed_mm_s = 0;                          ///< its gun speed
  std::size_t passes = 0;                             ///< its passes in the tool path
  double coverage = 0;                                ///< share of it within reach of its spraying passes
  EdgeMode edges = EdgeMode::after;  ///< the edge mode it was planned with (off for a part smaller than the spray)
  double margin_used_mm = 0;         ///< its surface passes' overspray margin
  /// Which spray region of the part this is (regions.hpp): 0 the top (or the whole part where no
  /// wall was planned), k >= 1 its k-th wall region (Pass::region).
  std::size_t region = 0;
  Eigen::Vector3d direction{Eigen::Vector3d::UnitZ()};  ///< the way the region faces: the gun sprays against it
  double area_mm2 = 0;                                  ///< the region's surface (0: not figured, the whole part)
  /// On the top of a part split into regions: the part's surface no allowed direction sees (it
  /// faces down: an underside, a closed mesh's bottom), left out, mm² (surface_unreachable).
  double unreachable_area_mm2 = 0;
  /// The simulated film over this one's own points (a region of a part split into them, or a part
  /// of several), when the plan simulated it (PlanOptions::simulate, optimise film): the whole
  /// path's film on its points, its shares against the target or else the whole surface's mean;
  /// none for a plan of one unit (the coating's surface figures are its).
  std::optional<CoatingFigures> film;
  /// A wall region the robot cannot spray (PlanOptions::robot): its passes were left out.
  bool unreachable_by_robot = false;
  /// Pass placement by simulation (auto interval or optimise film; placement.hpp): the layouts
  /// tried on this part, the first as configured, their films at the screening samples, the one kept.
  std::optional<PlacementChoice> placement;
};

/// Whether a plan may be run, the way Ceres's Summary says whether a solution is usable. Only an
/// ok plan gets a robot program; every other verdict comes with its tool path (for diagnosis),
/// a message and exit code 5 on the command line.
enum class Verdict {
  ok,                   ///< every motion clear, and the robot (when given) runs the program
  unsafe,               ///< some motion comes closer than the minimum clearance (path.safe false), or an arm link does (links)
  unreachable,          ///< the robot cannot reach some waypoints (reach, joint limits, one configuration, wrist)
  moves_unreachable,    ///< the robot reaches every waypoint but cannot run the moves between them
  too_long_for_window,  ///< on the conveyor, the program cannot finish inside the start window (delivery.hpp)
};

/// "ok", "unsafe", "unreachable", "moves_unreachable", "too_long_for_window".
[[nodiscard]] std::string_view toString(Verdict verdict);

/// The verdict of toString's name; nullopt for another name.
[[nodiscard]] std::optional<Verdict> parseVerdict(std::string_view name);

/// A plan and what the stages saw.
struct PlanResult {
  /// The plan's verdict (unsafe before unreachable before moves_unreachable; the start window's
  /// is delivery's) and, when it is not ok, one line saying why.
  Verdict verdict = Verdict::ok;
  std::string verdict_message;
  /// The path may be run: a robot program may be written for it.
  [[nodiscard]] bool usable() const { return verdict == Verdict::ok; }
  ToolPath path;
  PartFrame frame;                       ///< the pose of the first planned part (the largest unless options.part chose another)
  std::vector<PartSummary> parts;        ///< the planned parts, in execution order
  std::size_t pieces = 0;                ///< parts found in the cloud (planned or not), debris not counted
  std::size_t input_points = 0;          ///< points given to the planner
  std::size_t planned_points = 0;        ///< points after preprocessing
  double point_spacing_mm = 0;           ///< median nearest-neighbour distance
  double interval_used_mm = 0;           ///< a′ of the first part
  double gun_speed_mm_s = 0;             ///< gun speed of the first part, mm/s (each waypoint carries its part's)
  std::optional<SpacingResult> spacing;  ///< the interval search, when auto_interval
  std::optional<CoatingResult> coating;  ///< the simulated film, when simulate (the optimised one with optimise film)
  /// optimise film: the solve and the film's figures before it.
  struct Optimisation {
    SpeedResult speeds;
    /// Of the film at the planned speeds, at the film model's samples (each standing for its
    /// cube's facing area); the `coating` figures after are the full simulation's.
    CoatingFigures surface_before, interior_before;
    std::size_t samples = 0, segments = 0, nonzeros = 0;  ///< the film model's size
  };
  std::optional<Optimisation> optimisation;
  ClearanceResult clearance;  ///< the clearance stage: path.safe is its verdict
  /// The robot feasibility stage, when PlanOptions::robot is given (feasibility.hpp); where it
  /// holds, the path's waypoints carry the orientations it chose about the spray axis.
  std::optional<FeasibilityResult> robot;
  /// With a robot: the area of the wall regions it cannot spray, left out of the path
  /// (region_unreachable; PartSummary::unreachable_by_robot), mm²; 0 where it sprays them all.
  double unpainted_area_mm2 = 0;
  /// With a robot whose passes are all feasible: the time of the whole program (motion list of
  /// PlanOptions::motion) on it, home to home (cycle_time.hpp).
  std::optional<CycleTimeResult> cycle;
  /// With it: the joint values of every motion of that program and the robot they were checked
  /// on (what the exports carry; the tool path's `robot.program`).
  std::optional<CheckedJoints> program_joints;
  /// With them: the arm's links along that program (link_clearance.hpp); not safe: verdict unsafe.
  std::optional<LinkClearanceResult> links;
  /// With a robot: where the program's moves (between the waypoints, and approach, retract,
  /// travel, home) leave its reach or joint limits; empty when they do not (verdict
  /// moves_unreachable).
  std::string robot_moves_problem;
  /// With a robot and PlanOptions::tracking: the pickups on the moving belt (belt_reach.hpp).
  struct OnTheBelt {
    bool reached = false;           ///< some pickup inside the window reaches the whole program
    double pickup_mm = 0;           ///< the pickup chosen (conveyor position where the program starts), mm
    double from_mm = 0, to_mm = 0;  ///< the run of pickups around it that serve, mm
    double latest_pickup_mm = 0;    ///< the last pickup from which the program ends inside the window, mm
    std::size_t pickups_tried = 0, pickups_reached = 0;
    std::string problem;  ///< where none reaches: why
  };
  std::optional<OnTheBelt> belt;
  /// One robot of a cell (PlanOptions::cell): its side of the path and its program as checked.
  struct CellRobotPlan {
    std::string name;  ///< CellRobot::name
    ToolPath path;     ///< its passes as it runs them (its travel plane, via_home, orientations)
    /// The order its side is run in, the one of the cell's shortest cycle: "as split" (the path's
    /// order), "backwards", "by the plane first" or "by the plane last" (orderedFromThePlane).
    std::string order;
    /// Its program's home (PlanOptions::motion's, else above its side with the flange on its side
    /// of the gun: homeFacingTheRobot); its program must be written with it.
    Eigen::Isometry3d home = Eigen::Isometry3d::Identity();
    Verdict verdict = Verdict::ok;
    std::string verdict_message;
    std::optional<FeasibilityResult> robot;       ///< as PlanResult::robot, for its side
    std::optional<CycleTimeResult> cycle;         ///< as PlanResult::cycle
    std::optional<CheckedJoints> program_joints;  ///< as PlanResult::program_joints: what its program carries
    std::optional<LinkClearanceResult> links;     ///< as PlanResult::links
  };
  /// With a cell: the split, each robot's program and the shared zone. `path` holds both robots'
  /// passes (the first robot's, then the second's) for the coverage and the film.
  struct CellPlan {
    std::string name;                                ///< Cell::name
    Eigen::Vector3d axis{Eigen::Vector3d::UnitX()};  ///< CellSplit::axis
    double split_mm = 0;                             ///< CellSplit::split_mm
    double loop_split_mm = 0;                        ///< CellSplit::loop_split_mm
    std::size_t cut_passes = 0;                      ///< CellSplit::cut_passes
    std::array<CellRobotPlan, 2> robots;
    std::optional<CellZonesResult> zones;  ///< where both robots run their sides
    Verdict verdict = Verdict::ok;         ///< the cell's: not ok where a side cannot be run (or no split was found)
    std::string verdict_message;
  };
  std::optional<CellPlan> cell;
  double coverage = 0;  ///< the least share of a part within reach of a spraying pass (see PlanOptions::min_coverage)
  /// The cloud the path was planned on (and the film lies on): the input after preprocessing, when
  /// preprocessing ran or simulate is on; empty otherwise (then it is the input).
  PointCloud planned_cloud;
  std::size_t slice_points = 0;       ///< ordered slice points (the paper's "points 850")
  std::size_t boundary_points = 0;    ///< edge points found
  std::vector<EdgeContour> contours;  ///< the contours the edge passes follow
  /// What every stage had to say, in pipeline order (preprocessing, outliers, parts, each part's
  /// stages, clearance, film), apart from the path; a part's carry its number and a "part N: "
  /// prefix when several parts are planned. The README lists the codes.
  Diagnostics diagnostics;
};

/// An option the planner chose a value for or replaced, as a solver summary reports it.
struct ResolvedOption {
  std::string key;    ///< the configuration key (toolpath_io.hpp), e.g. "path_interval_mm"
  std::string given;  ///< as given: "auto", a number, or a mode
  std::string used;   ///< what the plan used (the first part's, when parts differ)
  std::string why;    ///< how the planner came to it
};

/// Every option of `options` that `result` was planned with another value of, or derived
/// (auto interval, auto margin and edge offset, the clearance from the standoff, the gun speed for
/// a target thickness, edges off for a part smaller than the spray). Pure; O(parts).
[[nodiscard]] std::vector<ResolvedOption> resolvedOptions(const PlanResult& result, const PlanOptions& options);

/// Plans the surface raster passes and the edge patch passes (per `edges.mode`) for a cloud (mm,
/// base frame), then checks and repairs the clearance of every motion (result.clearance;
/// path.safe false when it cannot be made safe, and exportProgram then refuses the path). Throws
/// Error(bad_input) with a reason when nothing can be planned (empty cloud, no slice meets the
/// surface); every pass it could not make is a warning in the result, never silent.
/// Deterministic; parallel inside stages.
[[nodiscard]] PlanResult plan(const PointCloud& cloud, const PlanOptions& options = {});

/// Work a caller has done already (line mode: one interval search for the gun, each part's index
/// built while it was scanned). Each is used only where it applies.
struct PlanCache {
  const SpacingResult* interval_search = nullptr;  ///< optimiseInterval(options.spray, options.spacing), for auto_interval
  const KdTree* tree = nullptr;  ///< an index over exactly cloud.points (unused when preprocessing changes the cloud)
  /// Neighbourhoods found while cloud.points was scanned, finished on that very vector
  /// (ScanNeighbours::usableFor): the spacing, isolated points and pieces where they apply
  /// (scan_neighbours.hpp; unused with preprocessing or for any other vector).
  const ScanNeighbours* neighbours = nullptr;
  /// Boundary verdicts found while cloud.points was scanned, finished on that very vector
  /// (ScanBoundary::usableFor): the edge stage's where they apply (a single planned part, and
  /// only points whose neighbours are all planned; unused with preprocessing).
  const ScanBoundary* boundary = nullptr;
};

/// The cloud plan() lays its simulated film on for `scan` and `options` (after preprocessing,
/// isolated points, debris, other parts and what is hidden under another surface), and the point
/// spacing it measured: found by planning the scan again without simulation or coverage check. For
/// simulating a tool path later (spraypath simulate) on exactly the cloud its plan's figures were
/// taken on. Throws what plan() throws. O(plan).
struct FilmCloud {
  PointCloud cloud;
  double spacing_mm = 0;
};
[[nodiscard]] FilmCloud filmCloud(const PointCloud& scan, const PlanOptions& options);

/// What plan()'s clearance stage keeps the gun from, for `scan` planned with `options`: the scan
/// after the plan's preprocessing, less its isolated points (debris stays). For checking a
/// program's motions later (spraypath export). O(n log n).
[[nodiscard]] PointCloud clearanceObstacles(const PointCloud& scan, const PlanOptions& options);

/// The check of a gun-off move the robot runs as a joint move (programJoints): its gun path as
/// straight pieces between its samples, as the clearance stage checks every motion, at least
/// `min_clearance_mm` from `obstacles` (kept by reference: it must outlive the check).
[[nodiscard]] JointMoveCheck jointMoveClearance(const Obstacles& obstacles, double min_clearance_mm);

/// The cloud planned for what a reader read: a mesh's faces sampled (mesh_sampling.hpp) unless its
/// spacing is 0, else its points. The sampling's stage row goes to `stages` when given.
[[nodiscard]] PointCloud surfaceToPlan(const ReadResult& in, const MeshSamplingOptions& mesh,
                                       std::vector<StageReport>* stages = nullptr);

/// plan() with what `cache` holds; the same result as without it.
[[nodiscard]] PlanResult plan(const PointCloud& cloud, const PlanOptions& options, const PlanCache& cache);

}  // namespace spraypath
