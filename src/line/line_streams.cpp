#include "line_streams.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace spraypath::detail {

namespace {
using Clock = std::chrono::steady_clock;
using ojson = nlohmann::ordered_json;
constexpr std::size_t kRigHeld = 4096;  // a rig: frames of one sensor held for the merge at most
double msBetween(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
double round3(double v) { return std::round(v * 1000) / 1000; }
const char* formatName(FrameDecoder::Format f) { return f == FrameDecoder::Format::csv ? "csv" : "binary"; }
}  // namespace

// One sensor's byte stream: its source and decoder, and what it has sent.
struct SensorStreams::Stream {
  Stream(std::string sensor, const SourceOptions& o, FrameDecoder::Format f)
      : name(std::move(sensor)), options(o), format(f), source(o), decoder(f) {}
  std::string name;  // the rig's sensor ("" for the one sensor)
  SourceOptions options;
  FrameDecoder::Format format;
  ByteSource source;
  FrameDecoder decoder;
  Clock::time_point last_data = Clock::now();
  bool stalled = false;
  std::size_t garbled_before = 0, garbled_logged = 0;
  [[nodiscard]] std::size_t garbled() const { return decoder.garbled() + garbled_before; }
};

SensorStreams::SensorStreams(const LineConfig& c, Log log) : c_(c), log_(std::move(log)) {
  if (c_.sensor_sources.empty()) streams_.push_back(std::make_unique<Stream>("", c.source, c.format));
  for (std::size_t k = 0; k < c_.sensor_sources.size(); ++k)
    streams_.push_back(
        std::make_unique<Stream>(c_.line.rig->sensors[k].name, c_.sensor_sources[k].source, c_.sensor_sources[k].format));
}

SensorStreams::~SensorStreams() = default;

ojson SensorStreams::describe() const {
  const bool one_format =
      std::all_of(streams_.begin(), streams_.end(), [&](const auto& st) { return st->format == streams_[0]->format; });
  ojson out{{"source", name()}, {"format", one_format ? formatName(streams_[0]->format) : "mixed"}};
  if (c_.line.rig) {
    out["sensors"] = ojson::array();
    for (const auto& st : streams_)
      out["sensors"].push_back({{"sensor", st->name}, {"source", st->source.describe()}, {"format", formatName(st->format)}});
  }
  return out;
}

std::string SensorStreams::name() const {
  return c_.line.rig ? fmt::format("a rig of {} sensors", streams_.size()) : streams_[0]->source.describe();
}

bool SensorStreams::replayed() const {
  return c_.realtime && std::all_of(streams_.begin(), streams_.end(),
                                    [](const auto& st) { return st->options.kind == SourceOptions::Kind::file; });
}

std::size_t SensorStreams::garbled() const {
  std::size_t n = 0;
  for (const auto& st : streams_) n += st->garbled();
  return n;
}

// An event about a stream, naming its sensor where there is a rig.
void SensorStreams::emit(const Stream& st, const char* event, ojson fields) const {
  if (!st.name.empty()) fields["sensor"] = st.name;
  log_(event, fields);
}

// One read of a stream (waiting up to 50 ms): what it says goes to the log, the frames it
// completes to `sink`. False at the end of the stream.
bool SensorStreams::pump(Stream& st, const std::function<void(std::vector<ProfileFrame>)>& sink) {
  std::string buf;
  const ReadStatus status = st.source.read(buf, std::chrono::milliseconds(50));
  const auto now = Clock::now();
  switch (status) {
    case ReadStatus::data:
      if (st.stalled) emit(st, "source_resumed", {{"stalled_s", round3(msBetween(st.last_data, now) / 1000)}});
      st.stalled = false;
      st.last_data = now;
      sink(decode(st, st.decoder.feed(buf)));
      break;
    case ReadStatus::timeout:
      if (!st.stalled && msBetween(st.last_data, now) > 1000 * c_.stall_timeout_s) {
        st.stalled = true;
        ++stalls_;
        emit(st, "source_stalled",
             {{"source", st.source.describe()}, {"no_data_s", round3(msBetween(st.last_data, now) / 1000)}});
      }
      break;
    case ReadStatus::connected:
      emit(st, "source_connected", {{"source", st.source.describe()}});
      st.last_data = now, st.stalled = false;
      break;
    case ReadStatus::disconnected:
      ++disconnects_;
      sink(decode(st, st.decoder.finish()));  // what the peer sent before it went
      st.garbled_before += st.decoder.garbled();
      st.decoder = FrameDecoder(st.format);
      emit(st, "source_disconnected", {{"source", st.source.describe()}, {"reconnect", st.options.reconnect}});
      st.last_data = now;
      break;
    case ReadStatus::end:
      sink(decode(st, st.decoder.finish()));
      emit(st, "source_ended", {{"source", st.source.describe()}});
      return false;
  }
  return true;
}

// The frames a stream's bytes completed, after logging the garbled lines or frames among them.
std::vector<ProfileFrame> SensorStreams::decode(Stream& st, std::vector<ProfileFrame> fs) {
  const std::size_t garbled = st.garbled();
  if (garbled > st.garbled_logged) {
    emit(st, "garbled",
         {{"skipped", garbled - st.garbled_logged},
          {"total", garbled},
          {"what", st.format == FrameDecoder::Format::csv ? "lines" : "frames"}});
    st.garbled_logged = garbled;
  }
  return fs;
}

void SensorStreams::read(const std::stop_token& stop, const std::function<void(const std::vector<ProfileFrame>&)>& one,
                         const std::function<void(const std::vector<RigFrame>&)>& rig) {
  if (c_.line.rig) {
    readRig(stop, rig);
    return;
  }
  while (!stop.stop_requested() && pump(*streams_[0], [&](const std::vector<ProfileFrame>& fs) { one(fs); })) {
  }
}

// Every sensor read on its own thread into the merger; its merged frames handed on here.
void SensorStreams::readRig(const std::stop_token& stop, const std::function<void(const std::vector<RigFrame>&)>& rig) {
  FrameMerger merger(streams_.size());
  std::vector<Clock::time_point> last_frame(streams_.size(), Clock::now());
  std::mutex mx;
  std::condition_variable cv;
  std::size_t ended = 0;
  std::vector<std::jthread> readers;
  for (std::size_t k = 0; k < streams_.size(); ++k)
    readers.emplace_back([&, k] {
      auto sink = [&](std::vector<ProfileFrame> fs) {
        std::unique_lock lock(mx);
        for (auto& f : fs) {
          const std::int64_t counter = f.counter;
          if (merger.add(k, std::move(f))) emit(*streams_[k], "sensor_resumed", {{"frame", counter}});
          last_frame[k] = Clock::now();
        }
        cv.notify_all();
        // Held back while the merge waits for the others (a file read far ahead of them).
        cv.wait(lock, [&] { return merger.held(k) < kRigHeld || stop.stop_requested() || merger.lost(k); });
      };
      while (!stop.stop_requested() && pump(*streams_[k], sink)) {
      }
      const std::lock_guard lock(mx);
      merger.end(k);
      ++ended;
      cv.notify_all();
    });
  std::unique_lock lock(mx);
  while (!stop.stop_requested()) {
    cv.wait_for(lock, std::chrono::milliseconds(20));
    loseSilentSensors(merger, last_frame);
    std::vector<RigFrame> ready = merger.ready();
    const bool done = ended == streams_.size() && merger.held() == 0;
    cv.notify_all();
    lock.unlock();
    rig(ready);
    lock.lock();
    if (done) break;
  }
  lock.unlock();
  cv.notify_all();
  readers.clear();
}

// Sensors the merge is waiting on that have sent nothing for stall_timeout_s while others have.
void SensorStreams::loseSilentSensors(FrameMerger& merger, const std::vector<Clock::time_point>& last_frame) const {
  if (merger.held() == 0) return;
  const auto now = Clock::now();
  for (std::size_t k = 0; k < streams_.size(); ++k)
    if (merger.starving(k) && msBetween(last_frame[k], now) > 1000 * c_.stall_timeout_s) {
      merger.lose(k);
      emit(*streams_[k], "sensor_lost",
           {{"no_frames_s", round3(msBetween(last_frame[k], now) / 1000)},
            {"what",
             "the parts on the belt are planned from the other sensors (their diagnostic sensor_lost) until it sends again"}});
    }
}

}  // namespace spraypath::detail
