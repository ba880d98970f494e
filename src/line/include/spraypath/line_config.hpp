#pragma once
/// \file line_config.hpp
/// The `spraypath line --config` file: where the profiles come from, the sensor, part separation,
/// the planner, what is written for each part, the conveyor. Every key is declared once in a
/// table (key, default, range, meaning), read through the options schema's ConfigValue checks
/// (options_schema.hpp: unknown keys and values of the wrong kind or range are refused, naming
/// the key), and documented from the same table (docs/line.md, `spraypath docs line`).

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/conveyor.hpp"
#include "spraypath/export.hpp"
#include "spraypath/line.hpp"
#include "spraypath/line_source.hpp"
#include "spraypath/options_schema.hpp"
#include "spraypath/plan.hpp"

namespace spraypath {

/// What is written for each part.
struct LineOutputOptions {
  std::filesystem::path folder = "line_out";  ///< parts go to folder/000001/, folder/000002/, …
  std::filesystem::path events;               ///< JSON-lines event log; empty: folder/events.jsonl; "-": standard output
  std::optional<ExportOptions> program;       ///< a robot program per part (its name: part_000001)
  bool track_conveyor = false;  ///< output.program.tracking "conveyor": programs follow the part (LineConfig::conveyor)
  bool save_cloud = false;      ///< also each part's cloud (cloud.ply), e.g. to re-plan it with `spraypath plan`
  bool csv = false;             ///< also toolpath.csv (one row per waypoint)
};

/// Where one sensor of a rig sends from (line config scan.sensors[].source).
struct SensorSource {
  SourceOptions source;
  FrameDecoder::Format format = FrameDecoder::Format::csv;
};

/// The `spraypath line --config` file (docs/line.md).
struct LineConfig {
  SourceOptions source;  ///< the one sensor's (unused with sensor_sources)
  FrameDecoder::Format format = FrameDecoder::Format::csv;
  /// A rig (config scan.sensors; line.rig holds their geometry): each sensor's source, in the
  /// rig's order, merged by frame counter (FrameMerger). Empty: the one sensor of `source`.
  std::vector<SensorSource> sensor_sources;
  bool realtime =
      true;  ///< file: frames released at the recorded rate (line.scan.rate_hz, by frame counter); false: as fast as read
  double stall_timeout_s = 2;  ///< no bytes for this long is logged as a stall (once per stall), s, > 0
  LineOptions line;            ///< sensor geometry and part separation
  PlanOptions plan;            ///< the planner, as `spraypath plan --config`; plan.threads: each worker's threads
  LineOutputOptions output;
  /// The moving belt (config "conveyor"): every part's trigger in encoder counts, its start window
  /// (a part whose program cannot finish inside it is refused: part_too_long_for_window) and,
  /// with output.program.tracking "conveyor", the tracked programs (conveyor.hpp).
  std::optional<ConveyorOptions> conveyor;
  /// Planning threads, 1–16, each planning with plan.threads threads (config "threads", `--threads`;
  /// 0: all cores). Two: a part that ends while another is planning is planned beside it instead
  /// of waiting (BENCHMARKS.md, "Two workers").
  std::size_t workers = 2;
  void validate() const;  ///< throws Error(usage)
};

/// One key of the line config (a table declares them all).
struct LineConfigKey {
  std::string_view block;  ///< "" (the top level), "source", "scan", "separation", "output", "output.program", "conveyor"
  PlanOptionSpec spec;     ///< its key, what it is and the numbers it accepts (spec.flag unused)
};

/// Every key, block by block, in the order the docs list them (the `plan` block is the options
/// schema's, planOptionSpecs()).
[[nodiscard]] const std::vector<LineConfigKey>& lineConfigKeys();

/// The keys as Markdown, a table per block (key, default, accepts, meaning), as docs/line.md holds them.
[[nodiscard]] std::string lineConfigTableMarkdown();

/// The config as a config file's JSON (every key of every block it has, the plan block's options
/// too; a robot and brushes given as files are left out): what `spraypath line --print-config`
/// prints. parseLineConfig reads it back to the same config.
[[nodiscard]] std::string lineConfigToJson(const LineConfig& config);

/// Parses a config file's JSON; relative paths are taken from `base_dir` (the file's folder).
/// Throws Error(usage) naming an unknown key or a bad value.
[[nodiscard]] LineConfig parseLineConfig(std::string_view json, const std::filesystem::path& base_dir = {});

/// Parses the config's "conveyor" block (the same keys in `plan --conveyor FILE`): a JSON object
/// of sync_distance_mm, counts_per_mm, speed_mm_s, window_mm [start, end], frame [X,Y,Z,RX,RY,RZ],
/// unit, part_input. Throws Error(usage) naming an unknown key or a bad value.
[[nodiscard]] ConveyorOptions conveyorOptionsFromJson(std::string_view json);

}  // namespace spraypath
