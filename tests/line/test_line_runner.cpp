// Line mode end to end: a stream of mixed synthetic parts (two side by side, dropped frames) is
// run through the line, and every part's tool path is checked against `spraypath plan` on that
// part's own cloud, cut out of the assembled stream with the ground-truth box. Then the faults of
// a TCP sensor (garbage, a counter jump, a disconnect mid-part, a stall), a stop with parts in
// hand, stdin and SIGTERM through the command line, and the config file's errors.
#include <fmt/format.h>

#include <set>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "support/test_files.hpp"
#include "spraypath/error.hpp"
#include "spraypath/io.hpp"
#include "spraypath/line_runner.hpp"
#include "spraypath/synth.hpp"
#include "spraypath/toolpath_io.hpp"

namespace sp = spraypath;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
fs::path scratch() { return spraypath::testing::scratchDir("spraypath_line", true); }

std::vector<json> events(const fs::path& log) {
  std::vector<json> out;
  std::ifstream f(log);
  for (std::string line; std::getline(f, line);) out.push_back(json::parse(line));
  return out;
}
std::vector<json> named(const std::vector<json>& ev, const std::string& name) {
  std::vector<json> out;
  for (const auto& e : ev)
    if (e["event"] == name) out.push_back(e);
  return out;
}

// The stream of Line.RecoversEveryPartOfAMixedSyntheticStream: 10 parts, a side-by-side pair, 6
// frames dropped.
sp::LineStreamOptions mixedStream() {
  sp::LineStreamOptions so;
  so.parts = 10;
  so.pitch_mm = 2;  // keeps CI quick: clouds of ~75 k points
  so.side_by_side = 0.35;
  so.seed = 4;
  so.dropped_frames = {{300, 306}};
  return so;
}

// Writes the stream as binary frames; returns the generator's truth.
std::vector<sp::PlacedPart> writeStream(const sp::LineStreamOptions& so, const fs::path& file, sp::ScanOptions& scan) {
  sp::LineGenerator g(so);
  std::ofstream out(file, std::ios::binary);
  sp::ProfileFrame f;
  while (g.next(f.counter, f.samples)) out << sp::encodeFrame(f);
  scan = g.scan();
  return g.parts();
}

sp::LineConfig configFor(const fs::path& dir, const sp::ScanOptions& scan) {
  sp::LineConfig c;
  c.source.kind = sp::SourceOptions::Kind::file;
  c.source.path = dir / "line.spf";
  c.format = sp::FrameDecoder::Format::binary;
  c.realtime = false;
  c.line.scan = scan;
  c.output.folder = dir / "out";
  return c;
}

// The part of `truth` whose box holds `box_mm` (xmin, ymin, xmax, ymax), or -1; counts hits.
int owner(const json& box, const std::vector<sp::PlacedPart>& truth, int& hits) {
  int k = -1;
  hits = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const auto& t = truth[i];
    if (box[0] >= t.min.x() - 2 && box[2] <= t.max.x() + 2 && box[1] >= t.min.y() - 2 && box[3] <= t.max.y() + 2)
      k = static_cast<int>(i), ++hits;
  }
  return k;
}

int sh(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST(LineRunner, TenMixedPartsMatchPlanOfEachPartsOwnCloud) {
  const fs::path dir = scratch();
  const sp::LineStreamOptions so = mixedStream();
  sp::ScanOptions scan;
  const auto truth = writeStream(so, dir / "line.spf", scan);
  std::size_t beside = 0;
  for (std::size_t k = 1; k < truth.size(); ++k) beside += std::abs(truth[k].min.y() - truth[k - 1].min.y()) < 1e-6;
  ASSERT_GE(beside, 1u) << "the seed must place two parts side by side";
  const sp::LineConfig c = configFor(dir, scan);
  const sp::LineSummary s = sp::runLine(c);
  EXPECT_EQ(s.stats.dropped_frames, 6u);
  EXPECT_EQ(s.planned, 10u);
  EXPECT_EQ(s.failed, 0u);
  EXPECT_EQ(s.latency_ms.size(), 10u);
  const auto ev = events(dir / "out" / "events.jsonl");
  ASSERT_EQ(named(ev, "frames_dropped").size(), 1u);
  EXPECT_EQ(named(ev, "frames_dropped")[0]["missing"], 6);
  const auto completed = named(ev, "part_completed");
  ASSERT_EQ(completed.size(), 10u) << "parts lost or merged";
  EXPECT_EQ(named(ev, "part_planned").size(), 10u);
  // Only tracks that become parts are started; each ends completed or joined. Debris is one
  // summary line before a part at most, counting what it dropped.
  EXPECT_EQ(named(ev, "part_started").size(), named(ev, "part_completed").size() + named(ev, "parts_joined").size());
  EXPECT_LE(named(ev, "debris").size(), completed.size() + 1);
  std::uint64_t debris_tracks = 0;
  for (const auto& d : named(ev, "debris")) debris_tracks += d["tracks"].get<std::uint64_t>();
  EXPECT_EQ(debris_tracks, s.stats.debris);

  // Each part's own cloud, independently of the separator: the whole stream assembled (eq. 1-2),
  // the belt dropped, cut with the true box.
  sp::LineGenerator g(so);
  std::vector<sp::ProfileSample> all;
  sp::ProfileFrame f;
  while (g.next(f.counter, f.samples))
    for (const auto& x : f.samples) all.push_back({f.counter, x.x(), x.y()});
  const sp::PointCloud stream = sp::assemble(all, scan).cloud;
  std::ofstream(dir / "plan.json") << sp::planOptionsToJson(c.plan);
  std::vector<int> found(truth.size(), 0);
  for (const auto& p : completed) {
    int hits = 0;
    const int k = owner(p["box_mm"], truth, hits);
    ASSERT_EQ(hits, 1) << p.dump();
    ++found[static_cast<std::size_t>(k)];
    const auto& t = truth[static_cast<std::size_t>(k)];
    sp::PointCloud own;
    for (const auto& q : stream.points)
      if (q.z() > c.line.belt_height_mm + c.line.belt_tolerance_mm && q.x() >= t.min.x() - 2 && q.x() <= t.max.x() + 2 &&
          q.y() >= t.min.y() - 2 && q.y() <= t.max.y() + 2)
        own.points.push_back(q);
    EXPECT_EQ(own.size(), p["points"].get<std::size_t>()) << t.name;
    const std::string seq = fmt::format("{:06d}", p["part"].get<int>());
    const fs::path own_file = dir / (seq + "_own.ply"), ref = dir / (seq + "_ref.json");
    sp::writeCloud(own_file, own);
    ASSERT_EQ(sh(fmt::format("{} plan {} -o {} --config {} -q", SPRAYPATH_CLI, own_file.string(), ref.string(),
                             (dir / "plan.json").string())),
              0);
    sp::ToolPathDocument want = sp::readToolPath(ref);
    for (const auto& d : p["diagnostics"])  // frames dropped inside the part: one part with a hole in its scan there
      if (d["code"] == "frames_missing_in_part") {
        sp::PlanOptions po = c.plan;
        po.scan_gaps.push_back({d["figures"]["from_mm"].get<double>(), d["figures"]["to_mm"].get<double>()});
        want.path = sp::plan(own, po).path;
        EXPECT_EQ(sp::plan(own, c.plan).pieces, 2u) << t.name << ": cut at the gap without it";
      }
    const sp::ToolPathDocument got = sp::readToolPath(dir / "out" / seq / "toolpath.json");
    ASSERT_EQ(got.path.passes.size(), want.path.passes.size()) << t.name;
    for (std::size_t i = 0; i < want.path.passes.size(); ++i) {
      const auto& a = got.path.passes[i];
      const auto& b = want.path.passes[i];
      EXPECT_EQ(a.kind, b.kind);
      ASSERT_EQ(a.waypoints.size(), b.waypoints.size()) << t.name << " pass " << i;
      double worst = 0;
      for (std::size_t j = 0; j < a.waypoints.size(); ++j)
        worst = std::max(worst, (a.waypoints[j].position - b.waypoints[j].position).norm());
      EXPECT_LE(worst, 0.5) << t.name << " pass " << i;
    }
  }
  for (std::size_t k = 0; k < found.size(); ++k) EXPECT_EQ(found[k], 1) << truth[k].name;
}

// A sensor on TCP that misbehaves: garbage between frames, a counter jump, a disconnect in the
// middle of a part, a pause longer than the stall timeout. Nothing is lost, every fault is logged.
TEST(LineRunner, TcpSensorFaultsAreLoggedAndNoPartIsLost) {
  const fs::path dir = scratch();
  sp::LineStreamOptions so;
  so.parts = 3;
  so.names = {"door", "holes", "lshape"};
  so.pitch_mm = 2;
  so.side_by_side = 0;
  so.seed = 2;
  so.dropped_frames = {{150, 153}};
  sp::LineGenerator g(so);
  std::vector<sp::ProfileFrame> frames;
  for (sp::ProfileFrame f; g.next(f.counter, f.samples);) frames.push_back(f);
  std::size_t cut = 0;  // the middle of the first part
  while (static_cast<double>(frames[cut].counter) * so.pitch_mm < (g.parts()[0].min.y() + g.parts()[0].max.y()) / 2) ++cut;

  const int server = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(server, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(listen(server, 2), 0);
  socklen_t len = sizeof a;
  getsockname(server, reinterpret_cast<sockaddr*>(&a), &len);

  sp::LineConfig c;
  c.source.kind = sp::SourceOptions::Kind::tcp;
  c.source.port = ntohs(a.sin_port);
  c.source.reconnect_interval_s = 0.05;
  c.format = sp::FrameDecoder::Format::binary;
  c.stall_timeout_s = 0.3;
  c.line.scan = g.scan();
  c.output.folder = dir / "out";
  std::stop_source stop;
  std::atomic<int> planned{0};
  int last_fd = -1;
  std::thread sensor([&] {
    auto sendAll = [](int fd, const std::string& b) {
      return send(fd, b.data(), b.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(b.size());
    };
    int fd = accept(server, nullptr, nullptr);
    for (std::size_t i = 0; i < cut; ++i) {
      sendAll(fd, sp::encodeFrame(frames[i]));
      if (i == 40) sendAll(fd, "garbage between frames");
    }
    close(fd);  // the sensor drops the connection in the middle of the first part
    fd = accept(server, nullptr, nullptr);
    for (std::size_t i = cut; i < frames.size(); ++i) {
      sendAll(fd, sp::encodeFrame(frames[i]));
      if (i == cut + 200) std::this_thread::sleep_for(std::chrono::milliseconds(600));  // a stall
    }
    for (int w = 0; w < 1000 && planned.load() < 3; ++w) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    stop.request_stop();  // the line runs until it is stopped (reconnect is on)
    last_fd = fd;         // closed once the line has stopped: no second disconnect
  });
  const sp::LineSummary s = sp::runLine(c, stop.get_token(), [&](const std::string& line) {
    if (json::parse(line)["event"] == "part_planned") ++planned;
  });
  sensor.join();
  close(last_fd);
  close(server);
  const auto ev = events(dir / "out" / "events.jsonl");
  EXPECT_EQ(s.planned, 3u);
  EXPECT_EQ(named(ev, "part_completed").size(), 3u);
  EXPECT_EQ(named(ev, "source_connected").size(), 2u);
  EXPECT_EQ(named(ev, "source_disconnected").size(), 1u);
  EXPECT_GE(named(ev, "source_stalled").size(), 1u);
  EXPECT_GE(named(ev, "source_resumed").size(), 1u);
  ASSERT_EQ(named(ev, "garbled").size(), 1u);
  EXPECT_EQ(named(ev, "garbled")[0]["total"], 1);
  ASSERT_EQ(named(ev, "frames_dropped").size(), 1u);
  EXPECT_EQ(named(ev, "frames_dropped")[0]["missing"], 3);
  EXPECT_TRUE(s.stopped);
  EXPECT_EQ(named(ev, "line_finished").size(), 1u);
  // The part cut by the disconnect is whole: every one of its samples above the belt is there.
  std::size_t truth_points = 0;
  for (const auto& f : frames)
    for (const auto& x : f.samples)
      if (600 - x.y() > 3 && x.x() >= g.parts()[0].min.x() - 2 && x.x() <= g.parts()[0].max.x() + 2 &&
          f.counter * so.pitch_mm <= g.parts()[0].max.y() + 2)
        ++truth_points;
  int hits = 0;
  const auto first = named(ev, "part_completed")[0];
  EXPECT_EQ(owner(first["box_mm"], g.parts(), hits), 0);
  EXPECT_EQ(first["points"].get<std::size_t>(), truth_points);
}

// A stop while parts are on the belt: the completed ones are planned, the rest logged unfinished.
TEST(LineRunner, StopFinishesThePartsInHand) {
  const fs::path dir = scratch();
  sp::LineStreamOptions so;
  so.parts = 4;
  so.pitch_mm = 2;
  so.side_by_side = 0;
  sp::ScanOptions scan;
  writeStream(so, dir / "line.spf", scan);
  sp::LineConfig c = configFor(dir, scan);
  c.realtime = true;
  c.line.scan.rate_hz = 1000;
  std::stop_source stop;
  int started = 0;
  const sp::LineSummary s = sp::runLine(c, stop.get_token(), [&](const std::string& line) {
    const json e = json::parse(line);  // the second part comes under the sensor: the first is complete
    if (e["event"] == "part_started" && ++started == 2) stop.request_stop();
  });
  EXPECT_TRUE(s.stopped);
  EXPECT_EQ(s.planned, 1u);  // the one completed part, planned after the stop
  EXPECT_GE(s.unfinished, 1u);
  const auto ev = events(dir / "out" / "events.jsonl");
  EXPECT_EQ(named(ev, "stop_requested").size(), 1u);
  EXPECT_EQ(named(ev, "part_unfinished").size(), s.unfinished);
  EXPECT_TRUE(fs::exists(dir / "out" / "000001" / "toolpath.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "000002"));
}

// The output going bad mid-run (a file where a part's folder goes, a folder where its program
// goes: what a full or failing disk does to a write) costs only those parts: each is logged
// part_not_written with the reason, nothing of it is left half written, and the line goes on.
TEST(LineRunner, APartThatCannotBeWrittenIsLoggedRemovedAndTheLineGoesOn) {
  const fs::path dir = scratch();
  sp::LineStreamOptions so;
  so.parts = 3;
  so.names = {"door", "holes", "lshape"};
  so.pitch_mm = 2;
  so.side_by_side = 0;
  sp::ScanOptions scan;
  writeStream(so, dir / "line.spf", scan);
  sp::LineConfig c = configFor(dir, scan);
  c.output.program = sp::ExportOptions{};
  c.output.program->format = sp::ProgramFormat::krl;
  fs::create_directories(dir / "out" / "000003" / "part_000003.src");  // the third part's program cannot be written
  std::ofstream(dir / "out" / "000002") << "a file where the second part's folder goes\n";
  const sp::LineSummary s = sp::runLine(c);
  EXPECT_EQ(s.planned, 1u);
  EXPECT_EQ(s.not_written, 2u);
  EXPECT_EQ(s.failed, 0u);
  const auto ev = events(dir / "out" / "events.jsonl");
  const auto lost = named(ev, "part_not_written");
  ASSERT_EQ(lost.size(), 2u);
  EXPECT_EQ(lost[0]["part"], 2);
  EXPECT_NE(lost[0]["error"].get<std::string>().find("000002"), std::string::npos) << lost[0]["error"];
  EXPECT_TRUE(lost[0]["removed"].empty());
  EXPECT_EQ(lost[1]["part"], 3);
  EXPECT_NE(lost[1]["error"].get<std::string>().find("part_000003.src"), std::string::npos) << lost[1]["error"];
  EXPECT_EQ(lost[1]["removed"], json::array({"toolpath.json"}));
  EXPECT_FALSE(fs::exists(dir / "out" / "000003" / "toolpath.json"));  // no tool path without its program
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "000002"));            // what was in the way stays
  EXPECT_TRUE(fs::exists(dir / "out" / "000001" / "part_000001.src"));
  EXPECT_EQ(named(ev, "part_planned").size(), 1u);
  EXPECT_EQ(ev.back()["not_written"], 2);

  // The event log on a full disk (/dev/full: every write fails with ENOSPC): the parts are
  // planned and written all the same, and every line of the log goes to standard error instead.
  c.output.folder = dir / "full";
  c.output.events = "/dev/full";
  c.output.program.reset();
  std::vector<std::string> echoed;
  ::testing::internal::CaptureStderr();
  const sp::LineSummary f = sp::runLine(c, {}, [&](const std::string& line) { echoed.push_back(line); });
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(f.planned, 3u);
  EXPECT_TRUE(fs::exists(dir / "full" / "000003" / "toolpath.json"));
  EXPECT_EQ(f.events_lost, echoed.size() - 1);  // line_finished is echoed after the count is taken
  EXPECT_NE(err.find("cannot write the event log /dev/full (No space left on device)"), std::string::npos) << err;
  for (const std::string& line : echoed) EXPECT_NE(err.find(line), std::string::npos) << line;

  // The event log full for a while, then writable again (the process's file size limit lowered to
  // the log's size as part 1 is planned, raised two lines later): those two lines go to standard
  // error, the next line written is event_log_resumed with their count, and the log stays one
  // object per line. (A part whose files fall in that while is not written, and says so.)
  c.output.folder = dir / "resumed";
  c.output.events.clear();
  const fs::path log = dir / "resumed" / "events.jsonl";
  rlimit before{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &before), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails with EFBIG instead
  std::vector<std::string> dropped;
  int limited = -1;  // lines echoed since the limit was lowered; -1: not yet
  ::testing::internal::CaptureStderr();
  const sp::LineSummary rs = sp::runLine(c, {}, [&](const std::string& line) {
    if (limited >= 0 && limited < 2 && ++limited > 0) dropped.push_back(line);
    if (limited == 2) {
      ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &before), 0);
      limited = 3;
    }
    if (limited < 0 && line.find("\"part_planned\"") != std::string::npos) {
      rlimit full = before;
      full.rlim_cur = static_cast<rlim_t>(fs::file_size(log));
      ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &full), 0);
      limited = 0;
    }
  });
  const std::string resumed_err = ::testing::internal::GetCapturedStderr();
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &before), 0);
  std::signal(SIGXFSZ, old_handler);
  ASSERT_EQ(dropped.size(), 2u);
  EXPECT_EQ(rs.events_lost, 2u);
  EXPECT_EQ(rs.planned + rs.not_written, 3u);
  const auto rev = events(log);  // every line one whole object
  const auto back = named(rev, "event_log_resumed");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0]["lost"], 2);
  const std::string text = sp::readAll(log);
  for (const std::string& line : dropped) {
    EXPECT_EQ(text.find(line), std::string::npos) << line;
    EXPECT_NE(resumed_err.find(line), std::string::npos) << line;
  }
  EXPECT_NE(resumed_err.find("(File too large)"), std::string::npos) << resumed_err;
  EXPECT_EQ(rev.back()["event"], "line_finished");
}

// The line config's keys: every one documented with its block, read back from what the config
// prints (--print-config), its range checked naming the key.
TEST(LineRunner, ConfigKeysRoundTripThroughThePrintedConfig) {
  std::set<std::string> seen;
  for (const sp::LineConfigKey& k : sp::lineConfigKeys()) {
    EXPECT_FALSE(k.spec.help.empty()) << k.spec.key;
    EXPECT_TRUE(seen.insert(std::string(k.block) + "." + std::string(k.spec.key)).second) << k.spec.key << " twice";
  }
  EXPECT_GT(seen.size(), 50u);
  const sp::LineConfig c = sp::parseLineConfig(
      R"({"source": {"type": "tcp", "host": "10.0.0.2", "port": 7000, "reconnect_interval_s": 0.5},
          "scan": {"pitch_mm_per_frame": 0.5, "extrinsic": [1,0,0,0, 0,-1,0,0, 0,0,-1,600, 0,0,0,1]},
          "separation": {"gap_mm": 12, "neighbours_while_scanning": false, "index_block_points": 0},
          "plan": {"standoff_mm": 150}, "workers": 1, "threads": 2,
          "output": {"folder": "/o", "events": "-", "csv": true,
                     "program": {"format": "fanuc-ls", "zone_mm": 0, "gun_output": 3, "home": [0, 0, 800, 180, 0, 0]}},
          "conveyor": {"counts_per_mm": 4, "window_mm": [100, 900], "frame": [1, 2, 3, 0, 0, 90], "unit": 2}})",
      "/base");
  const std::string printed = sp::lineConfigToJson(c);
  const sp::LineConfig back = sp::parseLineConfig(printed, "/elsewhere");
  EXPECT_EQ(sp::lineConfigToJson(back), printed);
  EXPECT_EQ(back.source.port, 7000);
  EXPECT_FALSE(back.line.neighbours.has_value());
  EXPECT_EQ(back.line.index_block_points, 0u);
  EXPECT_EQ(back.plan.pose.standoff_mm, 150);
  EXPECT_EQ(back.plan.threads, 2);
  ASSERT_TRUE(back.output.program && back.output.program->home);
  EXPECT_EQ(back.output.program->gun_output, "3");
  EXPECT_EQ(back.output.program->home->z, 800);
  EXPECT_EQ(back.output.events, "-");
  ASSERT_TRUE(back.conveyor && back.conveyor->frame);
  EXPECT_EQ(back.conveyor->unit, 2);
  EXPECT_NEAR(back.conveyor->frame->translation().y(), 2, 1e-9);
  ASSERT_TRUE(back.line.scan.extrinsic);
  EXPECT_EQ((*back.line.scan.extrinsic)(2, 3), 600);
  // A range error names the key; a conveyor file reads the same keys.
  try {
    (void)sp::parseLineConfig(R"({"source": {"type": "stdin"}, "conveyor": {"unit": 0}})");
    ADD_FAILURE() << "unit 0 taken";
  } catch (const sp::Error& e) {
    EXPECT_NE(std::string(e.what()).find("conveyor.unit"), std::string::npos) << e.what();
  }
  EXPECT_EQ(sp::conveyorOptionsFromJson(R"({"counts_per_mm": 4, "speed_mm_s": 80})").counts_per_mm, 4);
  EXPECT_THROW((void)sp::conveyorOptionsFromJson(R"({"count_per_mm": 4})"), sp::Error);
}

// Every worker plans with the configured threads (a thread count set on the caller's thread would
// not reach a worker): one thread runs no stage side by side, two run the raster beside the edges.
TEST(LineRunner, WorkersPlanWithTheConfiguredThreads) {
  const fs::path dir = scratch();
  sp::LineStreamOptions so;
  so.parts = 2;
  so.pitch_mm = 2;
  so.side_by_side = 0;
  so.names = {"door"};
  sp::ScanOptions scan;
  writeStream(so, dir / "line.spf", scan);
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    sp::LineConfig c = configFor(dir, scan);
    c.output.folder = dir / fmt::format("out{}", threads);
    c.plan.threads = threads;
    const sp::LineSummary s = sp::runLine(c);
    ASSERT_EQ(s.planned, 2u);
    for (const char* part : {"000001", "000002"}) {
      const json j = json::parse(sp::readAll(c.output.folder / part / "toolpath.json"));
      bool beside = false;
      for (const auto& st : j["stages"]) beside = beside || st.value("beside", false);
      EXPECT_EQ(beside, threads == 2) << part;
    }
  }
  EXPECT_EQ(sp::parseLineConfig(R"({"source": {"type": "stdin"}, "threads": 3})").plan.threads, 3);
}

// The command line: a config read from a file (paths relative to it), profiles from stdin in CSV,
// a robot program per part; then SIGTERM during a real-time replay exits 0 with the log closed.
// Two parts 1 m apart as the CSV a sensor bridge pipes in, `dir`/line.csv, with a garbled line.
void writeTwoPartCsv(const fs::path& dir) {
  sp::LineStreamOptions so;
  so.parts = 2;
  so.pitch_mm = 2;
  so.side_by_side = 0;
  sp::LineGenerator g(so);
  std::ofstream csv(dir / "line.csv");
  csv << "frame,x,z\n";
  sp::ProfileFrame f;
  while (g.next(f.counter, f.samples))
    for (const auto& x : f.samples) csv << f.counter << ',' << x.x() << ',' << x.y() << '\n';
  csv << "this line is garbled\n";
}

TEST(LineRunner, CommandLineStdinProgramsAndSigterm) {
  const fs::path dir = scratch();
  writeTwoPartCsv(dir);
  std::ofstream(dir / "line.json") << R"({"source": {"type": "stdin", "format": "csv"},
    "scan": {"sensor_height_mm": 600, "pitch_mm_per_frame": 2, "rate_hz": 250},
    "plan": {"step_mm": 10},
    "output": {"folder": "out", "program": {"format": "krl", "zone_mm": 2}, "save_cloud": true}})";
  ASSERT_EQ(sh(fmt::format("cd / && {} line --config {} -q < {}", SPRAYPATH_CLI, (dir / "line.json").string(),
                           (dir / "line.csv").string())),
            0);
  for (const char* part : {"000001", "000002"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / part / "toolpath.json")) << part;
    EXPECT_TRUE(fs::exists(dir / "out" / part / fmt::format("part_{}.src", part))) << part;
    EXPECT_TRUE(fs::exists(dir / "out" / part / fmt::format("part_{}.dat", part))) << part;
    EXPECT_GT(sp::readFile(dir / "out" / part / "cloud.ply").cloud.size(), 10000u);
  }
  const auto ev = events(dir / "out" / "events.jsonl");
  EXPECT_EQ(named(ev, "part_planned").size(), 2u);
  ASSERT_EQ(named(ev, "garbled").size(), 1u);
  EXPECT_EQ(sp::readToolPath(dir / "out" / "000001" / "toolpath.json").options.spline.step_mm, 10);

  // With the bundled IRB 2400 (standing beside the belt at y = 350 mm): the first part is in its
  // reach, checked, timed, and its program carries the configurations (KRL Status and Turn); the
  // second, 1 m further along the belt, is not: logged part_unreachable, no program (a static
  // cell; following the belt is conveyor tracking's work).
  std::ofstream(dir / "robot.json") << R"({"source": {"type": "stdin", "format": "csv"},
    "scan": {"sensor_height_mm": 600, "pitch_mm_per_frame": 2, "rate_hz": 250},
    "output": {"folder": "robot", "program": {"format": "krl"}},
    "robot": ")" + (fs::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json").string() +
                                           R"("})";
  ASSERT_EQ(
      sh(fmt::format("{} line --config {} -q < {}", SPRAYPATH_CLI, (dir / "robot.json").string(), (dir / "line.csv").string())),
      0);
  const auto robot_ev = events(dir / "robot" / "events.jsonl");
  ASSERT_EQ(named(robot_ev, "part_planned").size(), 1u);
  EXPECT_GT(named(robot_ev, "part_planned").front()["cycle_time_s"].get<double>(),
            named(robot_ev, "part_planned").front()["gun_on_s"].get<double>());
  EXPECT_NE(sp::readAll(dir / "robot" / "000001" / "part_000001_1.dat").find(",S "), std::string::npos);
  ASSERT_EQ(named(robot_ev, "part_unreachable").size(), 1u);
  EXPECT_FALSE(fs::exists(dir / "robot" / "000002" / "part_000002.src"));
  EXPECT_EQ(robot_ev.back()["unreachable"], 1);

  // SIGTERM in the middle of a real-time replay (the whole stream would take ~5 s at 250 Hz), as
  // soon as the first part is complete, while it is being planned: that part is planned and
  // written whole, a part on the belt is logged unfinished, and the line exits 0.
  std::ofstream(dir / "replay.json") << R"({"source": {"type": "file", "path": "line.csv", "format": "csv"},
    "scan": {"sensor_height_mm": 600, "pitch_mm_per_frame": 2, "rate_hz": 250},
    "output": {"folder": "replay", "events": "replay.jsonl", "program": {"format": "rapid"}}})";
  const fs::path log = dir / "replay.jsonl";
  const std::string cmd = fmt::format(
      "{} line --config {} -q & pid=$!; for i in $(seq 1000); do grep -q part_completed {} 2>/dev/null && break; sleep 0.005; "
      "done; kill -TERM $pid; wait $pid",
      SPRAYPATH_CLI, (dir / "replay.json").string(), log.string());
  EXPECT_EQ(sh(cmd), 0);
  const auto rev = events(log);
  ASSERT_FALSE(rev.empty());
  ASSERT_EQ(named(rev, "stop_requested").size(), 1u);
  ASSERT_EQ(named(rev, "part_completed").size(), 1u);
  EXPECT_EQ(named(rev, "part_planned").size(), 1u);  // finished after the stop, not dropped
  EXPECT_EQ(named(rev, "part_unfinished").size(), named(rev, "stop_requested")[0]["unfinished"].get<std::size_t>());
  EXPECT_EQ(sp::readToolPath(dir / "replay" / "000001" / "toolpath.json").path.passes.size(),
            named(rev, "part_planned")[0]["passes"].get<std::size_t>());
  EXPECT_TRUE(fs::exists(dir / "replay" / "000001" / "part_000001.mod"));
  EXPECT_EQ(rev.back()["event"], "line_finished");
  EXPECT_TRUE(rev.back()["stopped"].get<bool>());
}

// Following the parts on the belt (conveyor tracking with the robot model): the robot's base is
// relative to each part as it reaches the sync point, so both parts of the stream the static cell
// above reached one of come within its reach; each program starts at the pickup its own check on
// the moving belt chose.
TEST(LineRunner, TrackedProgramsWithTheRobotFollowEachPart) {
  const fs::path dir = scratch();
  writeTwoPartCsv(dir);
  std::ofstream(dir / "tracked.json") << R"({"source": {"type": "stdin", "format": "csv"},
    "scan": {"sensor_height_mm": 600, "pitch_mm_per_frame": 2, "rate_hz": 250},
    "conveyor": {"sync_distance_mm": 800, "counts_per_mm": 10, "speed_mm_s": 20, "window_mm": [-600, 700]},
    "output": {"folder": "tracked", "program": {"format": "rapid", "tracking": "conveyor"}},
    "robot": ")" + (fs::path(SPRAYPATH_ROBOTS_DIR) / "abb_irb2400_10.json").string() +
                                             R"("})";
  ASSERT_EQ(
      sh(fmt::format("{} line --config {} -q < {}", SPRAYPATH_CLI, (dir / "tracked.json").string(), (dir / "line.csv").string())),
      0);
  const auto tracked_ev = events(dir / "tracked" / "events.jsonl");
  ASSERT_EQ(named(tracked_ev, "part_planned").size(), 2u);
  EXPECT_EQ(tracked_ev.back()["unreachable"], 0);
  for (const char* part : {"000001", "000002"}) {
    const sp::ToolPathDocument doc = sp::readToolPath(dir / "tracked" / part / "toolpath.json");
    ASSERT_TRUE(doc.checked_joints && doc.checked_joints->belt) << part;
    const std::string mod = sp::readAll(dir / "tracked" / part / fmt::format("part_{}.mod", part));
    EXPECT_NE(mod.find(fmt::format("WaitWObj wobjSpray\\RelDist:={:.6f};", doc.checked_joints->belt->pickup_mm)),
              std::string::npos)
        << part;
  }
}

TEST(LineRunner, ConfigErrorsNameTheKey) {
  auto fails = [](const std::string& text, const std::string& needle) {
    SCOPED_TRACE(text);
    try {
      (void)sp::parseLineConfig(text, "/base");
      ADD_FAILURE() << "no error";
    } catch (const sp::Error& e) {
      EXPECT_EQ(e.kind(), sp::ErrorKind::usage);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  fails(R"({"source": {"type": "file", "path": "a.csv"}, "sepration": {}})", "sepration");
  fails(R"({"source": {"type": "file", "path": "a.csv", "rate": 5}})", "source.rate");
  fails(R"({"source": {"type": "serial"}})", "file, stdin or tcp");
  fails(R"({"source": {"type": "tcp", "port": 70000}})", "port");
  fails(R"({"source": {"type": "file"}})", "needs a path");
  fails(R"({"source": {"type": "stdin"}, "separation": {"gap_mm": "ten"}})", "separation.gap_mm");
  fails(R"({"source": {"type": "stdin"}, "separation": {"gap_mm": -1}})", "gap");
  fails(R"({"source": {"type": "stdin"}, "plan": {"standoff": 110}})", "standoff");
  fails(R"({"source": {"type": "stdin"}, "plan": {"scan_gaps": [[10, 20]]}})", "each part's own");
  fails(R"({"source": {"type": "stdin"}, "output": {"program": {"zone_mm": 5}}})", "needs a format");
  fails(R"({"source": {"type": "stdin"}, "output": {"program": {"format": "val3"}}})", "val3");
  fails(R"({"source": {"type": "stdin"}, "workers": 0})", "workers");
  fails(R"({"source": {"type": "stdin"}, "threads": -1})", "threads");
  fails("{not json", "not valid JSON");
  fails(R"({"workers": 1e999})", "not valid JSON");
  fails(R"({"source": {"type": "stdin"}, "separation": {"index_block_points": -1}})", "index_block_points");
  fails(R"({"source": {"type": "stdin"}, "output": {"program": {"format": "rapid", "tracking": "conveyor"}}})",
        "needs the \"conveyor\" block");
  fails(R"({"source": {"type": "stdin"}, "output": {"program": {"format": "rapid", "tracking": "belt"}}})", "static or conveyor");
  EXPECT_EQ(
      sp::parseLineConfig(R"({"source": {"type": "stdin"}, "scan": {"speed_mm_s": 240}, "conveyor": {}})").conveyor->speed_mm_s,
      240);  // the belt's speed: the scan's unless given
  fails(R"({"source": {"type": "stdin"}, "conveyor": {"speed_mm_s": 100, "window_mm": [500, 100]}})", "window must end");
  fails(R"({"source": {"type": "stdin"}, "conveyor": {"speed_mm_s": 100, "sync_mm": 5}})", "conveyor.sync_mm");
  EXPECT_EQ(
      sp::parseLineConfig(R"({"source": {"type": "stdin"}, "separation": {"index_block_points": 0}})").line.index_block_points,
      0u);
  EXPECT_EQ(sp::parseLineConfig(R"({"source": {"type": "stdin"}})").line.index_block_points, 32768u);  // on unless turned off
  EXPECT_TRUE(sp::parseLineConfig(R"({"source": {"type": "stdin"}})").line.neighbours.has_value());    // on unless turned off
  EXPECT_FALSE(sp::parseLineConfig(R"({"source": {"type": "stdin"}, "separation": {"neighbours_while_scanning": false}})")
                   .line.neighbours.has_value());
  fails(R"({"source": {"type": "stdin"}, "separation": {"neighbours_while_scanning": 1}})", "neighbours_while_scanning");
  EXPECT_TRUE(sp::parseLineConfig(R"({"source": {"type": "stdin"}})").line.boundary.has_value());  // on unless turned off
  EXPECT_FALSE(sp::parseLineConfig(R"({"source": {"type": "stdin"}, "separation": {"boundary_while_scanning": false}})")
                   .line.boundary.has_value());
  fails(R"({"source": {"type": "stdin"}, "separation": {"boundary_while_scanning": "yes"}})", "boundary_while_scanning");
  const sp::LineConfig c = sp::parseLineConfig(
      R"({"source": {"type": "file", "path": "in/line.spf", "format": "binary", "realtime": false},
          "scan": {"rate_hz": 500, "pitch_mm_per_frame": 1},
          "separation": {"gap_mm": 15, "min_points": 50},
          "plan": {"path_interval_mm": "auto"},
          "output": {"folder": "/abs/out", "program": {"format": "urscript", "work_frame": [1, 2, 3, 0, 0, 90]}}})",
      "/base");
  EXPECT_EQ(c.source.path, fs::path("/base/in/line.spf"));
  EXPECT_EQ(c.output.folder, fs::path("/abs/out"));
  EXPECT_EQ(c.format, sp::FrameDecoder::Format::binary);
  EXPECT_FALSE(c.realtime);
  EXPECT_EQ(c.line.gap_mm, 15);
  EXPECT_EQ(c.line.min_points, 50u);
  EXPECT_TRUE(c.plan.auto_interval);
  ASSERT_TRUE(c.output.program);
  EXPECT_EQ(c.output.program->format, sp::ProgramFormat::urscript);
  EXPECT_EQ(c.output.program->work_frame.rz, 90);
  // A brush table inline: the film and the programs both get it.
  const sp::LineConfig b = sp::parseLineConfig(
      R"({"source": {"type": "stdin"}, "output": {"program": {"format": "krl", "brush_output": 17}},
          "brushes": {"brushes": [{"number": 3, "name": "a", "fluid_ml_min": 200}], "surface": "a"}})");
  ASSERT_TRUE(b.plan.brushes && b.output.program->brushes);
  EXPECT_EQ(b.output.program->brushes->brushes.front().number, 3);
  EXPECT_EQ(b.output.program->brush_output, "17");
  fails(R"({"source": {"type": "stdin"}, "brushes": {"brushes": [], "surface": "a"}})", "no brushes");
}

// Conveyor tracking in line mode: every part carries its trigger (its first frame's belt position
// and encoder counts) in the events and its tool path; its program follows it (RAPID's conveyor
// work object, targets in the part's frame); a part whose program cannot finish inside the start
// window is refused with part_too_long_for_window and gets no program.
TEST(LineRunner, ConveyorTrackedProgramsAndTheStartWindow) {
  const fs::path dir = scratch();
  sp::LineStreamOptions so;
  so.parts = 2;
  so.pitch_mm = 2;
  so.side_by_side = 0;
  sp::ScanOptions scan;
  writeStream(so, dir / "line.spf", scan);
  sp::LineConfig c = configFor(dir, scan);
  sp::ConveyorOptions belt;
  belt.sync_distance_mm = 900, belt.counts_per_mm = 10, belt.speed_mm_s = 150, belt.window_start_mm = 50;
  belt.window_end_mm = 1e6;  // room for any program
  c.conveyor = belt;
  c.output.program = sp::ExportOptions{};
  c.output.track_conveyor = true;
  sp::BrushTable brushes;  // and brushes: the events say which ran where
  brushes.brushes = {{7, "coat", 250, 0, 0, 0}, {8, "idle", 0, 0, 0, 0}};
  brushes.surface = "coat", brushes.travel = "idle";
  c.plan.brushes = c.output.program->brushes = brushes;
  const sp::LineSummary s = sp::runLine(c);
  ASSERT_EQ(s.planned, 2u);
  const auto ev = events(dir / "out" / "events.jsonl");
  const auto completed = named(ev, "part_completed");
  ASSERT_EQ(completed.size(), 2u);
  for (const auto& e : completed) {
    SCOPED_TRACE(e.dump());
    const json& t = e["trigger"];
    EXPECT_EQ(t["frame"], e["frames"][0]);                                        // the part's first frame
    EXPECT_NEAR(t["belt_mm"].get<double>(), t["frame"].get<double>() * 2, 1e-3);  // at 2 mm a frame
    EXPECT_NEAR(t["counts"].get<double>(), t["belt_mm"].get<double>() * 10, 1e-2);
    EXPECT_NEAR(t["sync_counts"].get<double>(), (t["belt_mm"].get<double>() + 900) * 10, 1e-2);
    EXPECT_LE(t["belt_mm"].get<double>(), e["box_mm"][1].get<double>() + 2);  // no later than its leading edge
  }
  for (const char* part : {"000001", "000002"}) {
    SCOPED_TRACE(part);
    const json j = json::parse(sp::readAll(dir / "out" / part / "toolpath.json"));
    const double trigger = j["trigger"]["belt_mm"].get<double>();
    const json& w = j["start_window"];
    EXPECT_TRUE(w["fits"].get<bool>());
    EXPECT_EQ(w["program_time_from"], "path at its speeds");
    EXPECT_GT(w["program_s"].get<double>(), 5);
    EXPECT_NEAR(w["pickup_counts"].get<double>(), (trigger + 900 + 50) * 10, 1e-6);
    EXPECT_NEAR(w["finish_belt_mm"].get<double>(), trigger + 950 + 150 * w["program_s"].get<double>(), 1e-6);
    // The program follows the part: its first waypoint in the part's frame (y less the trigger).
    const std::string mod = sp::readAll(dir / "out" / part / fmt::format("part_{}.mod", part));
    EXPECT_NE(mod.find("wobjSpray:=[FALSE,FALSE,\"CNV1\","), std::string::npos);
    EXPECT_NE(mod.find("WaitWObj wobjSpray"), std::string::npos);
    const json& first = j["passes"][0]["waypoints"][0]["position"];
    EXPECT_NE(mod.find(fmt::format("CONST robtarget p1_0:=[[{:.6f},{:.6f},{:.6f}]", first[0].get<double>(),
                                   first[1].get<double>() - trigger, first[2].get<double>())),
              std::string::npos);
  }
  EXPECT_EQ(named(ev, "part_planned").front()["start_window"]["slack_mm"].get<double>() > 0, true);
  const json ran = named(ev, "part_planned").front()["brushes"];
  ASSERT_EQ(ran.size(), 2u);
  EXPECT_EQ(ran[0]["brush"], "coat");
  EXPECT_GT(ran[0]["gun_on_s"].get<double>(), 1);
  EXPECT_EQ(ran[1]["gun_on_s"].get<double>(), 0);  // the travel brush never sprays
  EXPECT_NE(sp::readAll(dir / "out" / "000001" / "part_000001.mod").find("GOp:=goBrush,7;"), std::string::npos);

  // A window 400 mm long: no program at these speeds finishes inside it.
  c.conveyor->window_end_mm = 450;
  c.output.folder = dir / "short";
  const sp::LineSummary t = sp::runLine(c);
  EXPECT_EQ(t.too_long, 2u);
  EXPECT_EQ(t.planned, 0u);
  const auto sev = events(dir / "short" / "events.jsonl");
  const auto refused = named(sev, "part_too_long_for_window");
  ASSERT_EQ(refused.size(), 2u);
  EXPECT_GT(refused.front()["short_by_mm"].get<double>(), 0);
  EXPECT_FALSE(fs::exists(dir / "short" / "000001" / "part_000001.mod"));
  EXPECT_TRUE(fs::exists(dir / "short" / "000001" / "toolpath.json"));  // kept for diagnosis
  EXPECT_EQ(sev.back()["too_long_for_window"], 2);
}

namespace {
// A box and a standing cylinder on the belt, scanned by the top and two side sensors with
// realistic outliers: one binary stream file per sensor, and the line config that reads them.
json rigStream(const fs::path& dir) {
  sp::LineStreamOptions so;
  so.parts = 2;
  so.names = {"box", "cylinder_up"};
  so.pitch_mm = 2;  // keeps CI quick
  so.belt_width_mm = 1000;
  so.side_by_side = 0;
  so.outliers = 0.005;
  so.seed = 3;
  so.rig = sp::namedRig("top+sides", 600);
  sp::LineGenerator g(so);
  std::vector<std::ofstream> out;
  for (const auto& s : so.rig->sensors) out.emplace_back(dir / (s.name + ".spf"), std::ios::binary);
  sp::ProfileFrame f;
  std::vector<std::vector<Eigen::Vector2d>> samples;
  while (g.nextRig(f.counter, samples))
    for (std::size_t k = 0; k < out.size(); ++k) f.samples = samples[k], out[k] << sp::encodeFrame(f);
  json sensors = json::parse(sp::scanRigToJson(*so.rig))["sensors"];
  for (auto& s : sensors) s["source"] = {{"type", "file"}, {"path", s["name"].get<std::string>() + ".spf"}, {"format", "binary"}};
  return {{"source", {{"realtime", false}}},
          {"scan", {{"pitch_mm_per_frame", 2}, {"sensors", sensors}}},
          {"output", {{"folder", (dir / "out").string()}}}};
}
}  // namespace

// A rig's three streams merged by frame counter: each part planned with its walls, the printed
// config read back the same.
TEST(LineRunner, ARigsStreamsAreMergedAndEachPartGetsItsWalls) {
  const fs::path dir = scratch();
  const json cj = rigStream(dir);
  const sp::LineConfig c = sp::parseLineConfig(cj.dump(), dir);
  ASSERT_TRUE(c.line.rig);
  ASSERT_EQ(c.sensor_sources.size(), 3u);
  EXPECT_EQ(sp::lineConfigToJson(sp::parseLineConfig(sp::lineConfigToJson(c), dir)), sp::lineConfigToJson(c));
  const sp::LineSummary s = sp::runLine(c);
  EXPECT_EQ(s.planned, 2u);
  EXPECT_EQ(s.failed + s.unsafe, 0u);
  for (const char* part : {"000001", "000002"}) {
    const json tp = json::parse(sp::readAll(dir / "out" / part / "toolpath.json"));
    std::size_t walls = 0;
    for (const auto& p : tp["parts"]) walls += p["region"]["kind"] == "wall";
    EXPECT_GE(walls, 1u) << part;
    for (const auto& d : tp["diagnostics"]) EXPECT_NE(d["code"], "sensor_lost") << part;
  }
  const auto ev = events(dir / "out" / "events.jsonl");
  EXPECT_EQ(named(ev, "source_ended").size(), 3u);
  EXPECT_TRUE(named(ev, "sensor_lost").empty());
  const json started = named(ev, "line_started").at(0);
  EXPECT_EQ(started["sensors"].size(), 3u);
}

// A sensor that never sends (a TCP listener nobody connects to) is given up on after the stall
// timeout; the parts are planned from the other two, each with its sensor_lost diagnostic.
TEST(LineRunner, ARigSensorThatNeverSendsIsLostAndThePartsArePlannedWithoutIt) {
  const fs::path dir = scratch();
  json cj = rigStream(dir);
  cj["source"]["stall_timeout_s"] = 0.3;
  cj["scan"]["sensors"][1]["source"] = {{"type", "tcp"}, {"host", "127.0.0.1"}, {"port", 0}, {"listen", true}};
  const sp::LineConfig c = sp::parseLineConfig(cj.dump(), dir);
  std::stop_source stop;
  std::atomic<int> planned{0};
  const sp::LineSummary s = sp::runLine(c, stop.get_token(), [&](const std::string& line) {
    if (json::parse(line)["event"] == "part_planned" && ++planned == 2) stop.request_stop();
  });
  EXPECT_EQ(s.planned, 2u);
  const auto ev = events(dir / "out" / "events.jsonl");
  const auto lost = named(ev, "sensor_lost");
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0]["sensor"], "left");
  for (const char* part : {"000001", "000002"}) {
    const json tp = json::parse(sp::readAll(dir / "out" / part / "toolpath.json"));
    std::size_t n = 0;
    for (const auto& d : tp["diagnostics"])
      if (d["code"] == "sensor_lost") {
        ++n;
        EXPECT_EQ(d["figures"]["sensor"], 2) << part;
      }
    EXPECT_EQ(n, 1u) << part;
  }
}
