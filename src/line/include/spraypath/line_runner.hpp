#pragma once
/// \file line_runner.hpp
/// Line mode, the whole line (paper I and V): profiles from a source (line_source.hpp) are
/// decoded, assembled and separated into parts as they arrive (line.hpp); every completed part is
/// planned on a worker thread beside the ingestion (plan.hpp) and its tool path, and robot program
/// when configured, written into a folder named by its sequence number. Everything that happens
/// goes to a JSON-lines event log. Faults are logged and never stop the line.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/export.hpp"
#include "spraypath/line.hpp"
#include "spraypath/line_source.hpp"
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

/// The `spraypath line --config` file (README, "Line mode").
struct LineConfig {
  SourceOptions source;
  FrameDecoder::Format format = FrameDecoder::Format::csv;
  bool realtime =
      true;  ///< file: frames released at the recorded rate (line.scan.rate_hz, by frame counter); false: as fast as read
  double stall_timeout_s = 2;  ///< no bytes for this long is logged as a stall (once per stall), s, > 0
  LineOptions line;            ///< sensor geometry and part separation
  PlanOptions plan;            ///< the planner, as `spraypath plan --config`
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

/// Parses a config file's JSON; relative paths are taken from `base_dir` (the file's folder).
/// Throws Error(usage) naming an unknown key or a bad value.
[[nodiscard]] LineConfig parseLineConfig(std::string_view json, const std::filesystem::path& base_dir = {});

/// Parses the config's "conveyor" block (the same keys in `plan --conveyor FILE`): a JSON object
/// of sync_distance_mm, counts_per_mm, speed_mm_s, window_mm [start, end], frame [X,Y,Z,RX,RY,RZ],
/// unit, part_input. Throws Error(usage) naming an unknown key or a bad value.
[[nodiscard]] ConveyorOptions conveyorOptionsFromJson(std::string_view json);

/// What a run did.
struct LineSummary {
  LineStats stats;                ///< the separator's counters
  std::size_t garbled = 0;        ///< lines or frames skipped as garbled
  std::uint64_t planned = 0;      ///< parts with a tool path written
  std::uint64_t failed = 0;       ///< parts the planner or the writer refused (logged with the reason)
  std::uint64_t unsafe = 0;       ///< parts whose path failed the clearance check (part_unsafe: no program)
  std::uint64_t unreachable = 0;  ///< parts the configured robot cannot run (part_unreachable: no program)
  std::uint64_t too_long = 0;     ///< parts whose program cannot finish inside the start window (part_too_long_for_window)
  std::uint64_t unfinished = 0;   ///< parts still on the belt when a stop came (logged, not planned)
  std::uint64_t disconnects = 0, stalls = 0;
  std::vector<double> latency_ms;  ///< per planned part, in sequence order: its last profile's arrival to its files written
  bool stopped = false;            ///< ended by the stop token, not by the end of the stream
};

/// Runs the line until the stream ends (end of file, end of standard input, a disconnect without
/// reconnect) or `stop` is requested; then finishes the parts in hand (completed and queued) and
/// returns. `on_event`, when given, also receives every event line (from the ingestion and the
/// worker threads, one at a time). Throws Error only for what stops it from starting (a source
/// or output folder that cannot be opened); everything later is an event.
LineSummary runLine(const LineConfig& config, std::stop_token stop = {},
                    const std::function<void(const std::string&)>& on_event = {});

}  // namespace spraypath
