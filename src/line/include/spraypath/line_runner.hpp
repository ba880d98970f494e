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

#include "spraypath/line_config.hpp"

namespace spraypath {

/// What a run did.
struct LineSummary {
  LineStats stats;                ///< the separator's counters
  std::size_t garbled = 0;        ///< lines or frames skipped as garbled
  std::uint64_t planned = 0;      ///< parts with a tool path written
  std::uint64_t failed = 0;       ///< parts the planner refused (part_failed, with the reason)
  std::uint64_t not_written = 0;  ///< parts planned whose files could not be written (part_not_written: a full disk, a folder in
                                  ///< the way; what was written of them removed)
  std::uint64_t events_lost = 0;  ///< event lines the log could not take (written to standard error instead)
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
