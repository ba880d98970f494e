#pragma once
/// \file stage.hpp
/// The stage log (the paper's Table I): one row per stage that ran, naming the stage by its id,
/// with its wall time, the items in and out and a note; `StageTimer` times a stage and adds its
/// row; `stageTable` is the table the commands print. Stages that ran side by side (on other
/// cores at the same time) are marked so: their times overlap and are never summed as if they
/// ran one after another.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace spraypath {

/// Every stage a row can report, in pipeline order. stageName() gives the name the table and the
/// tool path's `stages` show.
enum class StageId : std::uint8_t {
  other,  ///< a row read from a file whose stage name this version does not know
  read,
  assemble,          ///< "assemble": line-laser profiles to a cloud (spraypath assemble)
  synthetic_scan,    ///< "scan": the synthetic scanner (spraypath synth)
  synthetic_stream,  ///< "synth-line": a synthetic line stream (spraypath synth-line)
  mesh_sampling,
  background,
  crop,
  voxel,
  preprocess_index,  ///< "kdtree": the index preprocessing builds for its outlier filters
  sor,
  radius,
  index,             ///< "k-d index": the planner's index over the cloud
  sensor_agreement,  ///< where two sensors of a rig see the same surface, how far apart they see it
  isolated_points,
  parts_and_debris,
  planned_index,  ///< "k-d index (planned points)": the index viewed on the points planned
  interval_search,
  spray_regions,  ///< "spray regions": a part's top and walls, each painted from its own side
  visibility,
  pose,
  slice,
  sorting,
  surface_fitting,
  slice_normals,
  surface_gun_path,
  boundary,
  clustering,
  edge_sorting,
  edge_fitting,
  edge_normals,
  edge_gun_path,
  pass_placement,
  gun_speed,
  zones,
  obstacle_map,
  clearance,
  robot_feasibility,
  cycle_time,
  belt_reach,      ///< "belt reach": the robot follows the part on the moving belt (conveyor tracking with the robot model)
  link_clearance,  ///< "link clearance": the arm's links (capsules) keep clear of the part and the belt along the program
  cell_split,      ///< "cell split": a two-robot cell's passes shared between its robots (cell_split.hpp)
  cell_zones,  ///< "cell zones": where the two robots' arms could meet, and the interlocks that keep them apart (cell_zones.hpp)
  coverage,
  film_optimisation,
  film_cloud,
  coating_normals,
  coating_rim,
  film_thickness,
  coating_figures,
  options_used,
  neighbours_rest,
  index_blocks_rest,
  write,
  write_film,
  robot_program,
  report,
};

/// The stage's name in tables and files ("point cloud slice", "k-d index", ...). Never empty.
[[nodiscard]] std::string_view stageName(StageId id);

/// The id of the stage named `name` (stageName's inverse); nullopt for a name no stage has.
[[nodiscard]] std::optional<StageId> parseStageName(std::string_view name);

/// One row of the stage log.
struct StageReport {
  StageId id = StageId::other;
  double ms = 0.0;      ///< wall time, milliseconds
  std::size_t in = 0;   ///< items in (points, motions, ...)
  std::size_t out = 0;  ///< items out
  std::string note;     ///< extra detail for people (may be empty)
  /// Ran side by side with other rows (on other cores, at the same time): its time overlaps theirs.
  bool beside = false;
  [[nodiscard]] std::string_view name() const { return stageName(id); }
};

/// The rows of `log` with `id`, in order.
[[nodiscard]] std::vector<const StageReport*> findStages(const std::vector<StageReport>& log, StageId id);

/// The first row of `log` with `id`, or nullptr. O(|log|).
[[nodiscard]] const StageReport* findStage(const std::vector<StageReport>& log, StageId id);

/// Milliseconds since it was made (a steady clock). Cheap to copy; thread-compatible.
class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  [[nodiscard]] double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
  }
  [[nodiscard]] std::chrono::steady_clock::time_point start() const { return t0_; }

 private:
  std::chrono::steady_clock::time_point t0_;
};

/// Times one stage from its construction; done() adds its row (the time so far) to the log it
/// was made for. A stage that throws adds no row.
class StageTimer {
 public:
  StageTimer(std::vector<StageReport>& log, StageId id) : log_(&log), id_(id) {}
  /// Adds the row to the log and returns it (valid until the log grows).
  StageReport& done(std::size_t in, std::size_t out, std::string note = {});
  [[nodiscard]] double ms() const { return clock_.ms(); }

 private:
  std::vector<StageReport>* log_;
  StageId id_;
  Stopwatch clock_;
};

/// The stage table as the commands print it: a header, one row per stage (name, ms, in, out,
/// note), each column as wide as its widest entry; a row that ran side by side with others is
/// marked "||" after its time. Then the total: `wall_ms` when given (the run's wall time, which
/// side-by-side rows do not add up to), else a "sum" row of every row's time (more than the wall
/// time where rows ran side by side, and it says so). Lines end in '\n'. O(rows).
[[nodiscard]] std::string stageTable(const std::vector<StageReport>& stages, std::optional<double> wall_ms = std::nullopt);

}  // namespace spraypath
