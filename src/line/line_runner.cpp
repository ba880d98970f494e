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
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "line_output.hpp"
#include "line_streams.hpp"
#include "spraypath/delivery.hpp"
#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/toolpath_io.hpp"

namespace spraypath {

using detail::EventLog;
using detail::PartFolder;
using detail::SensorStreams;
namespace fs = std::filesystem;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

namespace {

double msBetween(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
double round3(double v) { return std::round(v * 1000) / 1000; }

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
        sep_(separation(c)),
        log_(prepareOutput(c.output), echo),
        streams_(c, [this](const char* event, const ojson& fields) { log_.emit(event, fields); }),
        ring_(kRing, {std::numeric_limits<std::int64_t>::min(), Clock::time_point{}}) {
    if (c_.plan.auto_interval) search_ = optimiseInterval(c_.plan.spray, c_.plan.spacing);
  }

  LineSummary run() {
    ojson started = streams_.describe();
    started.update(ojson{{"realtime", streams_.replayed()},
                         {"folder", c_.output.folder.string()},
                         {"workers", c_.workers},
                         {"frame_pitch_mm", c_.line.scan.framePitch()},
                         {"gap_mm", c_.line.gap_mm},
                         {"plan", json::parse(planOptionsToJson(c_.plan))}});
    log_.emit("line_started", started);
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
      const bool pace = streams_.replayed();
      streams_.read(
          stop_, [&](const std::vector<ProfileFrame>& fs) { frames(fs, pace); },
          [&](const std::vector<RigFrame>& fs) { frames(fs, pace); });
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
    s_.garbled = streams_.garbled();
    s_.stalls = streams_.stalls(), s_.disconnects = streams_.disconnects();
    std::vector<double> sorted = s_.latency_ms;
    std::sort(sorted.begin(), sorted.end());
    auto pct = [&](double q) {
      return sorted.empty() ? 0.0 : round3(sorted[static_cast<std::size_t>(std::ceil(q * sorted.size())) - 1]);
    };
    debrisSummary();
    s_.events_lost = log_.lost();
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
               {"not_written", s_.not_written},
               {"events_lost", s_.events_lost},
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

  std::vector<LinePart> separate(const ProfileFrame& f) { return sep_.push(f.counter, f.samples, f.encoder_mm); }
  std::vector<LinePart> separate(const RigFrame& f) { return sep_.push(f); }

  // Frames (of the one sensor, or merged from a rig) into the separator, at the recorded rate
  // where a file is replayed in real time.
  template <typename FrameT>
  void frames(const std::vector<FrameT>& fs, bool pace) {
    for (const auto& f : fs) {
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
      auto parts = separate(f);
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
        case LineEvent::Kind::debris:  // counted, logged as one summary before the next part
          if (debris_.tracks++ == 0) debris_.first_frame = e.frame;
          debris_.last_frame = e.frame;
          debris_.points += e.points;
          debris_.largest = std::max(debris_.largest, e.points);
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

  // The tracks dropped as debris since the last summary, in one line (none: no line).
  void debrisSummary() {
    if (debris_.tracks == 0) return;
    log_.emit("debris", {{"tracks", debris_.tracks},
                         {"points", debris_.points},
                         {"largest", debris_.largest},
                         {"frames", ojson::array({debris_.first_frame, debris_.last_frame})}});
    debris_ = {};
  }

  void complete(LinePart p, Clock::time_point now) {
    debrisSummary();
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
    // The part's own options: the scan holes its dropouts left (one part across them), and with
    // the robot following it on the belt, its trigger.
    std::optional<PlanOptions> own;
    if (!p.scan_gaps.empty()) own.emplace(c_.plan).scan_gaps = p.scan_gaps;
    if (c_.output.track_conveyor && c_.plan.robot) {
      if (!own) own.emplace(c_.plan);
      own->tracking = ConveyorTracking{*c_.conveyor, PartTrigger{p.first_frame, p.first_belt_mm}};
    }
    PlanResult r = plan(
        p.cloud, own ? *own : c_.plan,
        {search_ ? &*search_ : nullptr, &tree, p.neighbours ? &*p.neighbours : nullptr, p.boundary ? &*p.boundary : nullptr});
    r.path.stages.insert(r.path.stages.begin(), first.begin(), first.end());
    r.diagnostics.insert(r.diagnostics.begin(), p.diagnostics.begin(), p.diagnostics.end());
    return r;
  }

  // The moves of the parts' programs.
  [[nodiscard]] MotionOptions programMotion() const { return c_.output.program ? c_.output.program->motion() : c_.plan.motion; }

  // The event of a part whose plan may not be run (its tool path written for diagnosis, no program).
  void refused(const LinePart& p, const PlanResult& r, const PartOnLine& on_line, double plan_ms, const PartFolder& out) {
    const std::lock_guard lock(m_);
    ojson e{{"part", p.sequence}, {"ms", round3(plan_ms)}};
    const char* event = "part_unsafe";
    if (r.verdict == Verdict::unsafe && r.links && !r.links->safe) {  // an arm link, not the gun
      const LinkClearanceResult& l = *r.links;
      ++s_.unsafe;
      e.update({{"points", p.cloud.size()},
                {"link", l.closest.link},
                {"required_clearance_mm", l.required_mm},
                {"closest_mm", round3(l.closest.clearance_mm)},
                {"violations", l.unsafe_motions.size()},
                {"problems", l.problems}});
    } else if (r.verdict == Verdict::unsafe) {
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
    e.update({{"folder", out.dir().string()}, {"files", out.files()}});
    log_.emit(event, e);
  }

  // A part's tool path delivered into its folder (the latency ends once it is written), then,
  // where its verdict lets it run, its program and the other files; the part's event.
  void deliverPart(const Job& job, PlanResult& r, double plan_ms, const Stopwatch& since_taken, PartFolder& out) {
    const LinePart& p = job.part;
    const PartTrigger trig{p.first_frame, p.first_belt_mm};
    const Delivery d = deliver(r, c_.plan,
                               {.source = {fmt::format("{} part {}", streams_.name(), p.sequence), p.cloud.size(), "mm"},
                                .trigger = trig,
                                .conveyor = c_.conveyor,
                                .motion = programMotion()});
    out.write("toolpath.json", d.toolpath_json);
    const auto written = Clock::now();  // the latency ends here: the robot can be given the path
    const double write_ms = since_taken.ms() - plan_ms;
    if (c_.output.csv) out.write("toolpath.csv", toolPathToCsv(r.path));
    if (!r.usable()) return refused(p, r, *d.line, plan_ms, out);
    if (c_.output.program) {
      ExportOptions e = *c_.output.program;
      e.name = "part_" + out.dir().filename().string();
      if (c_.output.track_conveyor) e.tracking = ConveyorTracking{*c_.conveyor, trig};
      const std::optional<ExportResult> program = deliverProgram(r, e);
      for (const auto& f : program->files) out.write(f.name, f.text);
    }
    if (c_.output.save_cloud) out.writeCloud("cloud.ply", p.cloud);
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
                               {"folder", out.dir().string()},
                               {"files", out.files()},
                               {"rss_mb", residentMb()}});
  }

  void work() {
    while (auto job = queue_.pop()) {
      take(*job);
      ++finished_;
    }
  }

  // One part planned and delivered. A part that cannot be planned or written never stops the
  // line: its event says why, and what was written of it is removed (a full disk, a folder in the way).
  void take(Job& job) {
    LinePart& p = job.part;
    const Stopwatch clock;
    std::optional<PlanResult> r;
    try {
      r = planPart(p);
    } catch (const std::exception& e) {
      count(s_.failed);
      log_.emit("part_failed", {{"part", p.sequence}, {"points", p.cloud.size()}, {"error", e.what()}});
      return;
    }
    const double plan_ms = clock.ms();
    PartFolder out(c_.output.folder / fmt::format("{:06d}", p.sequence));
    try {
      deliverPart(job, *r, plan_ms, clock, out);
    } catch (const std::exception& e) {
      const std::vector<std::string> removed = out.files();
      out.rollback();
      count(s_.not_written);
      log_.emit("part_not_written", {{"part", p.sequence},
                                     {"points", p.cloud.size()},
                                     {"ms", round3(plan_ms)},
                                     {"passes", r->path.passes.size()},
                                     {"error", e.what()},
                                     {"folder", out.dir().string()},
                                     {"removed", removed}});
    }
  }

  void count(std::uint64_t& counter) {
    const std::lock_guard lock(m_);
    ++counter;
  }

  const LineConfig& c_;
  std::stop_token stop_;
  struct {
    std::uint64_t tracks = 0;
    std::size_t points = 0, largest = 0;
    std::int64_t first_frame = 0, last_frame = 0;
  } debris_;  // the debris since the last summary (ingestion thread)
  LineSeparator sep_;
  EventLog log_;
  SensorStreams streams_;
  std::optional<SpacingResult> search_;
  JobQueue queue_;
  std::vector<std::pair<std::int64_t, Clock::time_point>> ring_;
  std::optional<std::int64_t> last_counter_, first_counter_;
  Clock::time_point replay_start_;
  std::uint64_t queued_ = 0;
  std::atomic<std::uint64_t> finished_{0};
  std::mutex m_;  // s_.planned, s_.failed, s_.not_written, latencies_ (workers)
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
