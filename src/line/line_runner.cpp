#include "spraypath/line_runner.hpp"

#include <fmt/format.h>

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <latch>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "spraypath/delivery.hpp"
#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// ---- configuration ----------------------------------------------------------------------------

void LineConfig::validate() const {
  source.validate();
  line.validate();
  plan.validate();
  if (output.program) output.program->validate();
  if (conveyor) conveyor->validate();
  if (output.track_conveyor && !conveyor)
    throw Error(ErrorKind::usage,
                "line: output.program.tracking \"conveyor\" needs the \"conveyor\" block (README, \"Conveyor tracking\")");
  if (output.track_conveyor && plan.robot)
    throw Error(ErrorKind::usage,
                "line: conveyor-tracked programs with a robot model: the arm's reach along the moving belt is not checked; "
                "leave out \"robot\" (the start window then uses the path's time at its speeds) or use static programs");
  if (conveyor && !(conveyor->speed_mm_s > 0))
    throw Error(ErrorKind::usage,
                "line: the conveyor's start window needs the belt speed (conveyor.speed_mm_s or scan.speed_mm_s)");
  if (output.folder.empty()) throw Error(ErrorKind::usage, "line: output.folder must not be empty");
  if (!(stall_timeout_s > 0) || !std::isfinite(stall_timeout_s))
    throw Error(ErrorKind::usage, fmt::format("line: source.stall_timeout_s must be > 0, got {}", stall_timeout_s));
  if (workers < 1 || workers > 16)
    throw Error(ErrorKind::usage, fmt::format("line: workers must be in [1, 16], got {}", workers));
  if (source.kind == SourceOptions::Kind::file && realtime && !(line.scan.rate_hz > 0))
    throw Error(ErrorKind::usage, "line: replaying a file in real time needs scan.rate_hz > 0");
}

namespace {

// A JSON object read key by key: every key must be known, every value of the right type.
class Fields {
 public:
  Fields(const json& j, std::string where) : j_(j), where_(std::move(where)) {
    if (!j.is_object()) throw Error(ErrorKind::usage, fmt::format("line config: '{}' must be a JSON object", where_));
  }
  // Calls f(key, value) for every key; f returns false for a key it does not know.
  template <class F>
  void each(F&& f) const {
    for (const auto& [key, v] : j_.items())
      if (!f(key, v))
        throw Error(ErrorKind::usage,
                    fmt::format("line config: unknown key '{}.{}' (see the README, \"Line mode\")", where_, key));
  }
  [[nodiscard]] double number(const std::string& key, const json& v) const {
    if (!v.is_number()) throw Error(ErrorKind::usage, fmt::format("line config: '{}.{}' must be a number", where_, key));
    return v.get<double>();
  }
  [[nodiscard]] bool boolean(const std::string& key, const json& v) const {
    if (!v.is_boolean()) throw Error(ErrorKind::usage, fmt::format("line config: '{}.{}' must be true or false", where_, key));
    return v.get<bool>();
  }
  [[nodiscard]] std::string text(const std::string& key, const json& v) const {
    if (!v.is_string()) throw Error(ErrorKind::usage, fmt::format("line config: '{}.{}' must be a string", where_, key));
    return v.get<std::string>();
  }
  [[nodiscard]] std::int64_t integer(const std::string& key, const json& v) const {
    if (!v.is_number_integer())
      throw Error(ErrorKind::usage, fmt::format("line config: '{}.{}' must be an integer", where_, key));
    return v.get<std::int64_t>();
  }
  [[nodiscard]] std::vector<double> numbers(const std::string& key, const json& v, std::size_t n) const {
    if (!v.is_array() || v.size() != n || !std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number(); }))
      throw Error(ErrorKind::usage, fmt::format("line config: '{}.{}' must be an array of {} numbers", where_, key, n));
    return v.get<std::vector<double>>();
  }
  [[nodiscard]] Frame6 frame(const std::string& key, const json& v) const {
    const auto f = numbers(key, v, 6);
    return {f[0], f[1], f[2], f[3], f[4], f[5]};
  }

 private:
  const json& j_;
  std::string where_;
};

fs::path resolvePath(const std::string& p, const fs::path& base) {
  const fs::path path(p);
  return path.is_absolute() || base.empty() ? path : base / path;
}

void parseSource(const json& j, LineConfig& c, const fs::path& base) {
  Fields f(j, "source");
  f.each([&](const std::string& k, const json& v) {
    if (k == "type") {
      const std::string t = f.text(k, v);
      if (t == "file")
        c.source.kind = SourceOptions::Kind::file;
      else if (t == "stdin")
        c.source.kind = SourceOptions::Kind::stdin_stream;
      else if (t == "tcp")
        c.source.kind = SourceOptions::Kind::tcp;
      else
        throw Error(ErrorKind::usage, fmt::format("line config: source.type must be file, stdin or tcp, got '{}'", t));
    } else if (k == "format") {
      const std::string t = f.text(k, v);
      if (t == "csv")
        c.format = FrameDecoder::Format::csv;
      else if (t == "binary")
        c.format = FrameDecoder::Format::binary;
      else
        throw Error(ErrorKind::usage, fmt::format("line config: source.format must be csv or binary, got '{}'", t));
    } else if (k == "path")
      c.source.path = resolvePath(f.text(k, v), base);
    else if (k == "realtime")
      c.realtime = f.boolean(k, v);
    else if (k == "host")
      c.source.host = f.text(k, v);
    else if (k == "port")
      c.source.port = static_cast<int>(f.integer(k, v));
    else if (k == "listen")
      c.source.listen = f.boolean(k, v);
    else if (k == "reconnect")
      c.source.reconnect = f.boolean(k, v);
    else if (k == "reconnect_interval_s")
      c.source.reconnect_interval_s = f.number(k, v);
    else if (k == "stall_timeout_s")
      c.stall_timeout_s = f.number(k, v);
    else
      return false;
    return true;
  });
}

void parseScan(const json& j, ScanOptions& s) {
  Fields f(j, "scan");
  f.each([&](const std::string& k, const json& v) {
    if (k == "sensor_height_mm")
      s.sensor_height_mm = f.number(k, v);
    else if (k == "speed_mm_s")
      s.speed_mm_s = f.number(k, v);
    else if (k == "rate_hz")
      s.rate_hz = f.number(k, v);
    else if (k == "pitch_mm_per_frame")
      s.pitch_mm_per_frame = f.number(k, v);
    else if (k == "min_range_mm")
      s.min_range_mm = f.number(k, v);
    else if (k == "max_range_mm")
      s.max_range_mm = f.number(k, v);
    else if (k == "extrinsic" && v.is_null())
      s.extrinsic.reset();
    else if (k == "extrinsic") {
      const auto m = f.numbers(k, v, 16);
      Eigen::Matrix4d t;
      for (int i = 0; i < 16; ++i) t(i / 4, i % 4) = m[static_cast<std::size_t>(i)];
      s.extrinsic = t;
    } else
      return false;
    return true;
  });
}

void parseSeparation(const json& j, LineOptions& o) {
  Fields f(j, "separation");
  f.each([&](const std::string& k, const json& v) {
    if (k == "belt_height_mm")
      o.belt_height_mm = f.number(k, v);
    else if (k == "belt_tolerance_mm")
      o.belt_tolerance_mm = f.number(k, v);
    else if (k == "gap_mm")
      o.gap_mm = f.number(k, v);
    else if (k == "side_gap_mm")
      o.side_gap_mm = f.number(k, v);
    else if (k == "max_length_mm")
      o.max_length_mm = f.number(k, v);
    else if (k == "edge_margin_mm")
      o.edge_margin_mm = f.number(k, v);
    else if (k == "end_on_belt_mm")
      o.end_on_belt_mm = f.number(k, v);
    else if (k == "min_points") {
      const auto n = f.integer(k, v);
      if (n < 1) throw Error(ErrorKind::usage, "line config: 'separation.min_points' must be >= 1");
      o.min_points = static_cast<std::size_t>(n);
    } else if (k == "neighbours_while_scanning") {
      if (!f.boolean(k, v))
        o.neighbours.reset();
      else if (!o.neighbours)
        o.neighbours.emplace();
    } else if (k == "boundary_while_scanning") {
      if (!f.boolean(k, v))
        o.boundary.reset();
      else if (!o.boundary)
        o.boundary.emplace();
    } else if (k == "index_block_points") {
      const auto n = f.integer(k, v);
      if (n < 0) throw Error(ErrorKind::usage, "line config: 'separation.index_block_points' must be >= 0 (0: off)");
      o.index_block_points = static_cast<std::size_t>(n);
    } else
      return false;
    return true;
  });
}

ExportOptions parseProgram(const json& j, bool& track) {
  Fields f(j, "output.program");
  ExportOptions e;
  bool has_format = false;
  f.each([&](const std::string& k, const json& v) {
    if (k == "tracking") {
      const std::string t = f.text(k, v);
      if (t != "static" && t != "conveyor")
        throw Error(ErrorKind::usage,
                    fmt::format("line config: output.program.tracking must be static or conveyor, got '{}'", t));
      track = t == "conveyor";
    } else if (k == "format") {
      const std::string t = f.text(k, v);
      const auto p = parseProgramFormat(t);
      if (!p)
        throw Error(ErrorKind::usage, fmt::format("line config: output.program.format must be rapid, krl, urscript, fanuc-ls, "
                                                  "poses-yaml or csv, got '{}'",
                                                  t));
      e.format = *p;
      has_format = true;
    } else if (k == "work_frame")
      e.work_frame = f.frame(k, v);
    else if (k == "tool_frame")
      e.tool_frame = f.frame(k, v);
    else if (k == "home")
      e.home = f.frame(k, v);
    else if (k == "speed_mm_s")
      e.speed_mm_s = f.number(k, v);
    else if (k == "travel_speed_mm_s")
      e.travel_speed_mm_s = f.number(k, v);
    else if (k == "zone_mm")
      e.zone_mm = f.number(k, v);
    else if (k == "clearance_mm")
      e.clearance_mm = f.number(k, v);
    else if (k == "gun_output")
      e.gun_output = v.is_number_integer() ? std::to_string(v.get<int>()) : f.text(k, v);
    else if (k == "brush_output")
      e.brush_output = v.is_number_integer() ? std::to_string(v.get<int>()) : f.text(k, v);
    else if (k == "max_targets") {
      const auto n = f.integer(k, v);
      if (n < 0) throw Error(ErrorKind::usage, "line config: 'output.program.max_targets' must be >= 0");
      e.max_targets = static_cast<std::size_t>(n);
    } else
      return false;
    return true;
  });
  if (!has_format)
    throw Error(ErrorKind::usage,
                "line config: output.program needs a format (rapid, krl, urscript, fanuc-ls, poses-yaml or csv)");
  return e;
}

void parseOutput(const json& j, LineOutputOptions& o, const fs::path& base) {
  Fields f(j, "output");
  f.each([&](const std::string& k, const json& v) {
    if (k == "folder")
      o.folder = resolvePath(f.text(k, v), base);
    else if (k == "events") {
      const std::string e = f.text(k, v);
      o.events = e == "-" ? fs::path("-") : resolvePath(e, base);
    } else if (k == "program") {
      if (v.is_null())
        o.program.reset();
      else
        o.program = parseProgram(v, o.track_conveyor);
    } else if (k == "save_cloud")
      o.save_cloud = f.boolean(k, v);
    else if (k == "csv")
      o.csv = f.boolean(k, v);
    else
      return false;
    return true;
  });
}

ConveyorOptions parseConveyor(const json& j) {
  Fields f(j, "conveyor");
  ConveyorOptions c;
  f.each([&](const std::string& k, const json& v) {
    if (k == "sync_distance_mm")
      c.sync_distance_mm = f.number(k, v);
    else if (k == "counts_per_mm")
      c.counts_per_mm = f.number(k, v);
    else if (k == "speed_mm_s")
      c.speed_mm_s = f.number(k, v);
    else if (k == "window_mm") {
      const auto w = f.numbers(k, v, 2);
      c.window_start_mm = w[0], c.window_end_mm = w[1];
    } else if (k == "frame")
      c.frame = f.frame(k, v).isometry();
    else if (k == "unit")
      c.unit = static_cast<int>(f.integer(k, v));
    else if (k == "part_input")
      c.part_input = static_cast<int>(f.integer(k, v));
    else
      return false;
    return true;
  });
  return c;
}

}  // namespace

LineConfig parseLineConfig(std::string_view text, const fs::path& base_dir) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::usage, fmt::format("line config is not valid JSON: {}", e.what()));
  }
  LineConfig c;
  Fields top(j, "(top level)");
  top.each([&](const std::string& k, const json& v) {
    if (k == "source")
      parseSource(v, c, base_dir);
    else if (k == "scan")
      parseScan(v, c.line.scan);
    else if (k == "separation")
      parseSeparation(v, c.line);
    else if (k == "plan")
      c.plan = planOptionsFromJson(v.dump(), c.plan);
    else if (k == "output")
      parseOutput(v, c.output, base_dir);
    else if (k == "conveyor")
      c.conveyor = parseConveyor(v);
    else if (k == "brushes")  // a table, or the file that holds one
      c.plan.brushes = brushTableFromJson(v.is_string() ? readAll(resolvePath(v.get<std::string>(), base_dir)) : v.dump());
    else if (k == "robot")  // the robot model file: every part checked on it and timed
      c.plan.robot = readRobotModel(resolvePath(top.text(k, v), base_dir));
    else if (k == "workers") {
      const auto n = top.integer(k, v);
      if (n < 1) throw Error(ErrorKind::usage, "line config: 'workers' must be >= 1");
      c.workers = static_cast<std::size_t>(n);
    } else if (k == "threads") {
      const auto n = top.integer(k, v);
      if (n < 0 || n > 1024) throw Error(ErrorKind::usage, "line config: 'threads' must be in [0, 1024] (0: all cores)");
      c.plan.threads = static_cast<int>(n);
    } else
      return false;
    return true;
  });
  if (c.conveyor && !(c.conveyor->speed_mm_s > 0)) c.conveyor->speed_mm_s = c.line.scan.speed_mm_s;  // the scan's belt speed
  if (c.output.program) {  // the plan checks (and times) the moves the program makes
    c.plan.motion = c.output.program->motion();
    c.plan.cycle.zone_mm = c.output.program->zone_mm;
    c.output.program->robot = c.plan.robot;      // with a robot: its configurations in every target, its frames
    c.output.program->brushes = c.plan.brushes;  // the programs switch the brushes the film was figured with
  }
  c.validate();
  return c;
}

ConveyorOptions conveyorOptionsFromJson(std::string_view text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(ErrorKind::usage, fmt::format("conveyor file is not valid JSON: {}", e.what()));
  }
  ConveyorOptions c = parseConveyor(j);
  c.validate();
  return c;
}

// ---- the run ----------------------------------------------------------------------------------

namespace {

double msBetween(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
double round3(double v) { return std::round(v * 1000) / 1000; }

// The JSON-lines log: one object per line, `t_ms` since the start and `event` first; written and
// flushed under a lock so that lines from the ingestion and the workers never interleave.
class EventLog {
 public:
  EventLog(const fs::path& path, const std::function<void(const std::string&)>& echo) : echo_(echo), t0_(Clock::now()) {
    if (path == "-") {
      file_ = stdout;
      return;
    }
    file_ = std::fopen(path.c_str(), "w");
    if (!file_) throw Error(ErrorKind::output, fmt::format("line: cannot write the event log {}", path.string()));
    own_ = true;
  }
  ~EventLog() {
    if (own_) std::fclose(file_);
  }
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  void emit(const char* event, const ojson& fields = ojson::object()) {
    ojson j;
    j["t_ms"] = round3(msBetween(t0_, Clock::now()));
    j["event"] = event;
    for (const auto& [k, v] : fields.items()) j[k] = v;
    const std::string line = j.dump();
    const std::lock_guard lock(m_);
    std::fputs(line.c_str(), file_);
    std::fputc('\n', file_);
    std::fflush(file_);
    if (echo_) echo_(line);
  }

 private:
  std::mutex m_;
  std::FILE* file_ = nullptr;
  bool own_ = false;
  const std::function<void(const std::string&)>& echo_;
  Clock::time_point t0_;
};

struct Job {
  LinePart part;
  Clock::time_point last_arrival;
};

// Completed parts waiting for a worker. Unbounded: ingestion never waits for planning.
class JobQueue {
 public:
  void push(Job j) {
    {
      const std::lock_guard lock(m_);
      q_.push_back(std::move(j));
    }
    cv_.notify_one();
  }
  void close() {
    {
      const std::lock_guard lock(m_);
      closed_ = true;
    }
    cv_.notify_all();
  }
  std::optional<Job> pop() {
    std::unique_lock lock(m_);
    cv_.wait(lock, [&] { return closed_ || !q_.empty(); });
    if (q_.empty()) return std::nullopt;
    Job j = std::move(q_.front());
    q_.pop_front();
    return j;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<Job> q_;
  bool closed_ = false;
};

ojson box(const LinePart& p) {
  return ojson::array({round3(p.min.x()), round3(p.min.y()), round3(p.max.x()), round3(p.max.y())});
}

// Resident memory now, MB (Linux /proc/self/statm), 0 where unknown.
double residentMb() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long size = 0, resident = 0;
  const int got = std::fscanf(f, "%lu %lu", &size, &resident);
  std::fclose(f);
  return got == 2 ? round3(static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0)) : 0;
}

// Creates the output folder; the event log's path.
fs::path prepareOutput(const LineOutputOptions& o) {
  std::error_code ec;
  fs::create_directories(o.folder, ec);
  if (ec)
    throw Error(ErrorKind::output, fmt::format("line: cannot create the output folder {}: {}", o.folder.string(), ec.message()));
  return o.events.empty() ? o.folder / "events.jsonl" : o.events;
}

// The separation the runner runs: neighbourhoods while scanning for its plan's outlier options
// (none where the plan preprocesses the cloud or keeps its isolated points: the work would not apply).
LineOptions separation(const LineConfig& c) {
  LineOptions o = c.line;
  if (o.neighbours && (c.plan.preprocess.enabled() || !(c.plan.outliers.radius_spacings > 0))) o.neighbours.reset();
  if (o.neighbours)
    o.neighbours->radius_spacings = c.plan.outliers.radius_spacings, o.neighbours->min_neighbors = c.plan.outliers.min_neighbors;
  // Boundary verdicts for the plan's edge stage (none where it finds no edges or its neighbours lie within a radius).
  if (!o.neighbours || c.plan.edges.mode == EdgeMode::off || c.plan.edges.boundary.radius_mm > 0) o.boundary.reset();
  if (o.boundary) o.boundary = c.plan.edges.boundary;
  return o;
}

// Peak resident memory of the process so far, MB (getrusage).
double peakMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return round3(static_cast<double>(u.ru_maxrss) / 1024.0);
}

class Runner {
 public:
  Runner(const LineConfig& c, std::stop_token stop, const std::function<void(const std::string&)>& echo)
      : c_(c),
        stop_(std::move(stop)),
        source_(c.source),
        sep_(separation(c)),
        decoder_(c.format),
        log_(prepareOutput(c.output), echo),
        ring_(kRing, {std::numeric_limits<std::int64_t>::min(), Clock::time_point{}}) {
    if (c_.plan.auto_interval) search_ = optimiseInterval(c_.plan.spray, c_.plan.spacing);
  }

  LineSummary run() {
    log_.emit("line_started", {{"source", source_.describe()},
                               {"format", c_.format == FrameDecoder::Format::csv ? "csv" : "binary"},
                               {"realtime", c_.source.kind == SourceOptions::Kind::file && c_.realtime},
                               {"folder", c_.output.folder.string()},
                               {"workers", c_.workers},
                               {"frame_pitch_mm", c_.line.scan.framePitch()},
                               {"gap_mm", c_.line.gap_mm},
                               {"plan", json::parse(planOptionsToJson(c_.plan))}});
    // Every worker plans with the plan's threads (PlanOptions::threads, applied by plan() on the
    // worker's own thread). Two workers on two cores are more OpenMP threads than cores, so
    // libgomp's barriers wait without spinning: a part alone plans ~4 ms slower, but a part that
    // ends while another is planning no longer waits for it (measured, BENCHMARKS.md "Two workers").
    std::latch warmed(static_cast<std::ptrdiff_t>(c_.workers));
    std::vector<std::jthread> workers;
    for (std::size_t i = 0; i < c_.workers; ++i)
      workers.emplace_back([this, &warmed] {
        warmUp();
        warmed.count_down();
        work();
      });
    warmed.wait();  // the stream is read once every worker is warm
    try {
      ingest();
    } catch (const std::exception& e) {  // not a fault of the stream: log it and shut down cleanly
      log_.emit("line_error", {{"error", e.what()}});
      s_.stopped = true;
    }
    if (stop_.stop_requested() || s_.stopped) {
      s_.stopped = true;
      const auto open = sep_.openTracks();
      log_.emit("stop_requested", {{"queued_or_planning", queued_ - finished_.load()}, {"unfinished", open.size()}});
      for (const auto& [track, points] : open) log_.emit("part_unfinished", {{"track", track}, {"points", points}});
      s_.unfinished = open.size();
    } else {
      auto rest = sep_.finish();
      trackEvents();
      for (auto& p : rest) complete(std::move(p), Clock::now());
    }
    queue_.close();
    workers.clear();  // joins: every queued part is planned
    std::sort(latencies_.begin(), latencies_.end());
    for (const auto& l : latencies_) s_.latency_ms.push_back(l.second);
    s_.stats = sep_.stats();
    s_.garbled = decoder_.garbled() + garbled_before_;
    std::vector<double> sorted = s_.latency_ms;
    std::sort(sorted.begin(), sorted.end());
    auto pct = [&](double q) {
      return sorted.empty() ? 0.0 : round3(sorted[static_cast<std::size_t>(std::ceil(q * sorted.size())) - 1]);
    };
    const auto& st = s_.stats;
    log_.emit("line_finished",
              {{"stopped", s_.stopped},
               {"frames", st.frames},
               {"dropped_frames", st.dropped_frames},
               {"frame_jumps", st.frame_jumps},
               {"out_of_order_frames", st.stale_frames},
               {"garbled", s_.garbled},
               {"parts", st.parts},
               {"planned", s_.planned},
               {"failed", s_.failed},
               {"unsafe", s_.unsafe},
               {"unreachable", s_.unreachable},
               {"too_long_for_window", s_.too_long},
               {"unfinished", s_.unfinished},
               {"debris", st.debris},
               {"splits", st.splits},
               {"disconnects", s_.disconnects},
               {"stalls", s_.stalls},
               {"latency_ms", {{"p50", pct(0.5)}, {"p99", pct(0.99)}, {"max", sorted.empty() ? 0.0 : round3(sorted.back())}}},
               {"rss_mb", residentMb()},
               {"peak_rss_mb", peakMb()}});
    return s_;
  }

 private:
  static constexpr std::size_t kRing = 1 << 16;  // arrival times of the last 65,536 frames

  // One plan of a flat 600 × 500 mm plate (a 2 mm grid) in each worker before the first part, so
  // that the first part's latency does not include starting that worker's OpenMP threads (each
  // thread that starts a team has its own) and first use of the planner's code and memory
  // (measured: the first part of a run took 96 ms to plan, the next ones 37-41 ms).
  void warmUp() {
    try {
      PointCloud plate;
      for (int i = 0; i <= 300; ++i)
        for (int j = 0; j <= 250; ++j) plate.points.emplace_back(2.f * static_cast<float>(i), 2.f * static_cast<float>(j), 20.f);
      const KdTree tree(plate.points);
      (void)plan(plate, c_.plan, {search_ ? &*search_ : nullptr, &tree});
    } catch (const std::exception&) {  // options a plate cannot be planned with: the first part shows them
    }
  }

  void ingest() {
    std::string buf;
    auto last_data = Clock::now();
    bool stalled = false;
    const bool pace = c_.source.kind == SourceOptions::Kind::file && c_.realtime;
    while (!stop_.stop_requested()) {
      buf.clear();
      const ReadStatus st = source_.read(buf, std::chrono::milliseconds(50));
      const auto now = Clock::now();
      switch (st) {
        case ReadStatus::data:
          if (stalled) log_.emit("source_resumed", {{"stalled_s", round3(msBetween(last_data, now) / 1000)}});
          stalled = false;
          last_data = now;
          frames(decoder_.feed(buf), pace);
          break;
        case ReadStatus::timeout:
          if (!stalled && msBetween(last_data, now) > 1000 * c_.stall_timeout_s) {
            stalled = true;
            ++s_.stalls;
            log_.emit("source_stalled",
                      {{"source", source_.describe()}, {"no_data_s", round3(msBetween(last_data, now) / 1000)}});
          }
          break;
        case ReadStatus::connected:
          log_.emit("source_connected", {{"source", source_.describe()}});
          last_data = now, stalled = false;
          break;
        case ReadStatus::disconnected:
          ++s_.disconnects;
          frames(decoder_.finish(), pace);  // what the peer sent before it went
          garbled_before_ += decoder_.garbled();
          decoder_ = FrameDecoder(c_.format);
          log_.emit("source_disconnected", {{"source", source_.describe()}, {"reconnect", c_.source.reconnect}});
          last_data = now;
          break;
        case ReadStatus::end:
          frames(decoder_.finish(), pace);
          log_.emit("source_ended", {{"source", source_.describe()}});
          return;
      }
    }
  }

  void frames(std::vector<ProfileFrame> fs, bool pace) {
    const std::size_t garbled = decoder_.garbled() + garbled_before_;
    if (garbled > garbled_logged_) {
      log_.emit("garbled", {{"skipped", garbled - garbled_logged_},
                            {"total", garbled},
                            {"what", c_.format == FrameDecoder::Format::csv ? "lines" : "frames"}});
      garbled_logged_ = garbled;
    }
    for (auto& f : fs) {
      if (stop_.stop_requested()) return;
      if (pace) {
        if (!first_counter_) first_counter_ = f.counter, replay_start_ = Clock::now();
        const auto due = replay_start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                             static_cast<double>(f.counter - *first_counter_) / c_.line.scan.rate_hz));
        while (Clock::now() < due && !stop_.stop_requested())
          std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
      }
      const auto arrived = Clock::now();
      ring_[static_cast<std::size_t>(f.counter) % kRing] = {f.counter, arrived};
      if (last_counter_ && f.counter > *last_counter_ + 1)
        log_.emit("frames_dropped",
                  {{"after", *last_counter_}, {"next", f.counter}, {"missing", f.counter - *last_counter_ - 1}});
      if (last_counter_ && f.counter <= *last_counter_)
        log_.emit("frame_out_of_order", {{"frame", f.counter}, {"after", *last_counter_}});
      else
        last_counter_ = f.counter;
      auto parts = sep_.push(f.counter, f.samples, f.encoder_mm);
      trackEvents();
      for (auto& p : parts) complete(std::move(p), arrived);
    }
  }

  void trackEvents() {
    for (const auto& e : sep_.events()) {
      switch (e.kind) {
        case LineEvent::Kind::started:
          log_.emit("part_started", {{"track", e.track},
                                     {"frame", e.frame},
                                     {"y_mm", round3(e.y_mm)},
                                     {"x_mm", ojson::array({round3(e.x_lo_mm), round3(e.x_hi_mm)})}});
          break;
        case LineEvent::Kind::joined:
          log_.emit("parts_joined", {{"track", e.track}, {"into", e.into}, {"frame", e.frame}});
          break;
        case LineEvent::Kind::debris:
          log_.emit("debris", {{"track", e.track}, {"frame", e.frame}, {"points", e.points}});
          break;
      }
    }
  }

  // Which brush ran where, for the event log: name, passes, gun-on seconds (null without brushes).
  ojson brushes(const PlanResult& r, const std::vector<Motion>& motions) const {
    if (!c_.plan.brushes) return nullptr;
    ojson out = ojson::array();
    for (const BrushRun& b : brushRuns(motions, r.path, *c_.plan.brushes))
      out.push_back(
          {{"brush", b.brush->name}, {"number", b.brush->number}, {"passes", b.passes}, {"gun_on_s", round3(b.gun_on_s)}});
    return out;
  }

  // The start window for the event log (null without a conveyor).
  ojson window(const PartOnLine& l) const {
    if (!l.window) return nullptr;
    const StartWindow& w = *l.window;
    const double k = c_.conveyor->counts_per_mm;
    return {{"pickup_counts", round3(w.pickup_belt_mm * k)},
            {"finish_counts", round3(w.finish_belt_mm * k)},
            {"program_s", round3(w.program_s)},
            {"slack_mm", round3(w.slack_mm)}};
  }

  // A part's trigger for the event log: its first frame and belt position, with the conveyor the
  // encoder counts there and where it reaches the sync point.
  ojson trigger(const LinePart& p) const {
    ojson t{{"frame", p.first_frame}, {"belt_mm", round3(p.first_belt_mm)}};
    if (c_.conveyor) {
      t["counts"] = round3(p.first_belt_mm * c_.conveyor->counts_per_mm);
      t["sync_counts"] = round3((p.first_belt_mm + c_.conveyor->sync_distance_mm) * c_.conveyor->counts_per_mm);
    }
    return t;
  }

  // The arrival time of frame `counter`, when it is still in the ring; else `fallback`.
  Clock::time_point arrival(std::int64_t counter, Clock::time_point fallback) const {
    const auto& r = ring_[static_cast<std::size_t>(counter) % kRing];
    return r.first == counter ? r.second : fallback;
  }

  void complete(LinePart p, Clock::time_point now) {
    log_.emit("part_completed", {{"part", p.sequence},
                                 {"track", p.track},
                                 {"frames", ojson::array({p.first_frame, p.last_frame})},
                                 {"points", p.cloud.size()},
                                 {"box_mm", box(p)},
                                 {"touches_side", p.touches_side},
                                 {"trigger", trigger(p)},
                                 {"split", p.split},
                                 {"continued", p.continued},
                                 {"diagnostics", ojson::parse(diagnosticsToJson(p.diagnostics))}});
    const auto last = arrival(p.last_frame, now);
    ++queued_;
    queue_.push({std::move(p), last});
  }

  // A completed part planned with the work done while it was scanned: the index blocks built then
  // and the rest, the neighbourhoods and boundary verdicts finished on its points. Their rows
  // come first.
  PlanResult planPart(LinePart& p) const {
    const Stopwatch clock;
    const std::size_t blocks = p.index_blocks.size();
    const KdTree tree(p.cloud.points, std::move(p.index_blocks));  // the blocks built while scanning, and the rest
    std::vector<StageReport> first{{StageId::index_blocks_rest, clock.ms(), p.cloud.size(), blocks,
                                    fmt::format("{} block(s) built while scanning", blocks)}};
    if (p.neighbours) {  // the neighbourhoods left at the part's end
      StageTimer timer(first, StageId::neighbours_rest);
      const std::size_t left = p.neighbours->pendingPoints();
      p.neighbours->finish(p.cloud.points);
      timer.done(p.cloud.size(), left,
                 p.neighbours->usable() ? fmt::format("{} of {} point(s) left at the part's end", left, p.cloud.size())
                                        : fmt::format("not used: {}", p.neighbours->abandoned()));
    }
    if (p.boundary) p.boundary->finish(p.cloud.points);
    PlanResult r = plan(
        p.cloud, c_.plan,
        {search_ ? &*search_ : nullptr, &tree, p.neighbours ? &*p.neighbours : nullptr, p.boundary ? &*p.boundary : nullptr});
    r.path.stages.insert(r.path.stages.begin(), first.begin(), first.end());
    r.diagnostics.insert(r.diagnostics.begin(), p.diagnostics.begin(), p.diagnostics.end());
    return r;
  }

  // The moves of the parts' programs.
  [[nodiscard]] MotionOptions programMotion() const { return c_.output.program ? c_.output.program->motion() : c_.plan.motion; }

  // The event of a part whose plan may not be run (its tool path written for diagnosis, no program).
  void refused(const LinePart& p, const PlanResult& r, const PartOnLine& on_line, double plan_ms, const fs::path& dir,
               const std::vector<std::string>& files) {
    const std::lock_guard lock(m_);
    ojson e{{"part", p.sequence}, {"ms", round3(plan_ms)}};
    const char* event = "part_unsafe";
    if (r.verdict == Verdict::unsafe) {
      const ClearanceResult& c = r.clearance;
      ++s_.unsafe;
      e.update({{"points", p.cloud.size()},
                {"required_clearance_mm", c.required_mm},
                {"closest_mm", round3(c.closest.clearance_mm)},
                {"violations", c.violations()},
                {"problems", c.problems}});
    } else if (r.verdict == Verdict::unreachable || r.verdict == Verdict::moves_unreachable) {
      event = "part_unreachable";
      ++s_.unreachable;
      std::vector<std::size_t> passes;
      for (const PassJoints& pj : r.robot->passes)
        if (!pj.feasible) passes.push_back(pj.pass + 1);
      e.update({{"points", p.cloud.size()},
                {"robot", c_.plan.robot->name},
                {"infeasible_passes", passes},
                {"infeasible_waypoints", r.robot->infeasible_waypoints},
                {"moves_problem", r.robot_moves_problem}});
    } else {  // too long for the window: the part would leave the robot's reach
      event = "part_too_long_for_window";
      ++s_.too_long;
      const StartWindow& w = *on_line.window;
      e.update({{"program_s", round3(w.program_s)},
                {"program_time_from", on_line.program_time_from},
                {"pickup_counts", round3(w.pickup_belt_mm * c_.conveyor->counts_per_mm)},
                {"finish_belt_mm", round3(w.finish_belt_mm)},
                {"window_end_belt_mm", round3(w.end_belt_mm)},
                {"short_by_mm", round3(-w.slack_mm)}});
    }
    e.update({{"folder", dir.string()}, {"files", files}});
    log_.emit(event, e);
  }

  // A part's tool path delivered into its folder (the latency ends once it is written), then,
  // where its verdict lets it run, its program and the other files; the part's event.
  void deliverPart(const Job& job, PlanResult& r, double plan_ms, const Stopwatch& since_taken) {
    const LinePart& p = job.part;
    const std::string name = fmt::format("{:06d}", p.sequence);
    const fs::path dir = c_.output.folder / name;
    fs::create_directories(dir);
    const PartTrigger trig{p.first_frame, p.first_belt_mm};
    const Delivery d = deliver(r, c_.plan,
                               {.source = {fmt::format("{} part {}", source_.describe(), p.sequence), p.cloud.size(), "mm"},
                                .trigger = trig,
                                .conveyor = c_.conveyor,
                                .motion = programMotion()});
    writeFileAtomic(dir / "toolpath.json", d.toolpath_json);
    const auto written = Clock::now();  // the latency ends here: the robot can be given the path
    const double write_ms = since_taken.ms() - plan_ms;
    if (c_.output.csv) writeFileAtomic(dir / "toolpath.csv", toolPathToCsv(r.path));
    std::vector<std::string> files{"toolpath.json"};
    if (!r.usable()) return refused(p, r, *d.line, plan_ms, dir, files);
    if (c_.output.program) {
      ExportOptions e = *c_.output.program;
      e.name = "part_" + name;
      if (c_.output.track_conveyor) e.tracking = ConveyorTracking{*c_.conveyor, trig};
      const std::optional<ExportResult> program = deliverProgram(r, e);
      for (const auto& f : program->files) writeFileAtomic(dir / f.name, f.text), files.push_back(f.name);
    }
    if (c_.output.save_cloud) writeCloud(dir / "cloud.ply", p.cloud), files.push_back("cloud.ply");
    const double latency = msBetween(job.last_arrival, written);
    std::size_t edge = 0;
    for (const auto& pass : r.path.passes) edge += pass.kind == PassKind::edge;
    {
      const std::lock_guard lock(m_);
      ++s_.planned;
      latencies_.emplace_back(p.sequence, latency);
    }
    const std::vector<Motion> motions =
        c_.plan.brushes ? motionList(r.path, r.gun_speed_mm_s, programMotion()) : std::vector<Motion>{};
    log_.emit("part_planned", {{"part", p.sequence},
                               {"ms", round3(plan_ms)},
                               {"latency_ms", round3(latency)},
                               {"write_ms", round3(write_ms)},
                               {"other_files_ms", round3(msBetween(written, Clock::now()))},
                               {"points", p.cloud.size()},
                               {"passes", r.path.passes.size()},
                               {"surface_passes", r.path.passes.size() - edge},
                               {"edge_passes", edge},
                               {"waypoints", r.path.waypointCount()},
                               {"interval_mm", round3(r.interval_used_mm)},
                               {"touches_side", p.touches_side},
                               {"cycle_time_s", r.cycle ? ojson(round3(r.cycle->total_s)) : ojson(nullptr)},
                               {"gun_on_s", r.cycle ? ojson(round3(r.cycle->gun_on_s)) : ojson(nullptr)},
                               {"start_window", window(*d.line)},
                               {"brushes", brushes(r, motions)},
                               {"diagnostics", ojson::parse(diagnosticsToJson(r.diagnostics))},
                               {"folder", dir.string()},
                               {"files", files},
                               {"rss_mb", residentMb()}});
  }

  void work() {
    while (auto job = queue_.pop()) {
      LinePart& p = job->part;
      try {
        const Stopwatch clock;
        PlanResult r = planPart(p);
        deliverPart(*job, r, clock.ms(), clock);
      } catch (const std::exception& e) {  // a part that cannot be planned or written never stops the line
        {
          const std::lock_guard lock(m_);
          ++s_.failed;
        }
        log_.emit("part_failed", {{"part", p.sequence}, {"points", p.cloud.size()}, {"error", e.what()}});
      }
      ++finished_;
    }
  }

  const LineConfig& c_;
  std::stop_token stop_;
  ByteSource source_;
  LineSeparator sep_;
  FrameDecoder decoder_;
  EventLog log_;
  std::optional<SpacingResult> search_;
  JobQueue queue_;
  std::vector<std::pair<std::int64_t, Clock::time_point>> ring_;
  std::optional<std::int64_t> last_counter_, first_counter_;
  Clock::time_point replay_start_;
  std::size_t garbled_before_ = 0, garbled_logged_ = 0;
  std::uint64_t queued_ = 0;
  std::atomic<std::uint64_t> finished_{0};
  std::mutex m_;  // s_.planned, s_.failed, latencies_ (workers)
  std::vector<std::pair<std::uint64_t, double>> latencies_;
  LineSummary s_;
};

}  // namespace

LineSummary runLine(const LineConfig& config, std::stop_token stop, const std::function<void(const std::string&)>& on_event) {
  config.validate();
  Runner r(config, std::move(stop), on_event);
  return r.run();
}

}  // namespace spraypath
