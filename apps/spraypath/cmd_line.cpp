// spraypath line: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>
#include <csignal>
#include <thread>
#include <pthread.h>

#include <nlohmann/json.hpp>

#include "spraypath/error.hpp"
#include "spraypath/line_runner.hpp"

namespace spraypath::cli {

namespace {

struct LineArgs {
  std::string config;
  bool quiet = false;
  int threads = 0;  // --threads: each worker's planning threads (over the config's "threads")
  bool print_config = false;
};

// SIGINT and SIGTERM are blocked in every thread and taken by one waiting thread, which asks the
// run to stop: the part in hand is finished, the log closed, and the exit code is 0.
void runLineCommand(const LineArgs& a) {
  sp::LineConfig c = sp::parseLineConfig(sp::readAll(a.config), fs::path(a.config).parent_path());
  if (a.threads > 0) c.plan.threads = a.threads;
  if (a.print_config) {
    fmt::print("{}\n", sp::lineConfigToJson(c));
    return;
  }
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::stop_source stop;
  std::jthread signals([&](const std::stop_token& done) {
    const timespec wait{0, 200'000'000};
    while (!done.stop_requested()) {
      siginfo_t info;
      const int sig = sigtimedwait(&set, &info, &wait);
      if (sig == SIGINT || sig == SIGTERM) {
        fmt::print(stderr, "spraypath: {}: finishing the parts in hand, then stopping\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
        stop.request_stop();
      }
    }
  });
  std::function<void(const std::string&)> echo;
  if (!a.quiet && c.output.events != "-")
    echo = [](const std::string& line) {
      const auto j = nlohmann::json::parse(line);
      const std::string ev = j["event"];
      if (ev == "part_planned")
        fmt::print("part {:>6}: {} passes, {} waypoints, plan {:.1f} ms, latency {:.1f} ms -> {}\n",
                   j["part"].get<std::uint64_t>(), j["passes"].get<std::size_t>(), j["waypoints"].get<std::size_t>(),
                   j["ms"].get<double>(), j["latency_ms"].get<double>(), j["folder"].get<std::string>());
      else if (ev == "part_failed")
        fmt::print(stderr, "spraypath: warning: part {} not planned: {}\n", j["part"].get<std::uint64_t>(),
                   j["error"].get<std::string>());
      else if (ev == "part_not_written")
        fmt::print(stderr, "spraypath: warning: part {} planned but not written (nothing of it is left in {}): {}\n",
                   j["part"].get<std::uint64_t>(), j["folder"].get<std::string>(), j["error"].get<std::string>());
      else if (ev == "line_started")
        fmt::print("line: {} ({}), parts into {}\n", j["source"].get<std::string>(), j["format"].get<std::string>(),
                   j["folder"].get<std::string>());
      else if (ev != "part_started" && ev != "part_completed" && ev != "parts_joined" && ev != "line_finished" &&
               ev != "source_ended" && ev != "debris")
        fmt::print("{}\n", line);  // faults and stops, as logged
      std::fflush(stdout);
    };
  const sp::LineSummary s = sp::runLine(c, stop.get_token(), echo);
  signals.request_stop();
  if (!a.quiet)
    fmt::print(
        "{} parts planned, {} unsafe and {} out of the robot's reach (no program), {} failed, {} not written, {} unfinished; {} "
        "frames ({} dropped), {} garbled; log: {}{}\n",
        s.planned, s.unsafe, s.unreachable, s.failed, s.not_written, s.unfinished, s.stats.frames, s.stats.dropped_frames,
        s.garbled, (c.output.events.empty() ? c.output.folder / "events.jsonl" : c.output.events).string(),
        s.events_lost ? fmt::format(" ({} lines of it on standard error only)", s.events_lost) : "");
}

}  // namespace

Command addLineCommand(CLI::App& app) {
  const auto holder = std::make_shared<LineArgs>();
  LineArgs& ln = *holder;
  auto* c_line = app.add_subcommand(
      "line", "line mode: plan every part on the conveyor as it is scanned (profiles from a file, stdin or TCP)");
  c_line->add_option("--config", ln.config, "line config JSON: source, scan, separation, plan, output (README, Line mode)")
      ->required();
  c_line->add_flag("--print-config", ln.print_config,
                   "print the effective config (every key, defaults filled in; docs/line.md) and exit");
  return {c_line, [holder](const Globals& g) {
            holder->quiet = g.quiet, holder->threads = g.threads;
            runLineCommand(*holder);
          }};
}

}  // namespace spraypath::cli
