#pragma once
// The line's sensor streams (private to the line module): each sensor's bytes read and decoded
// into frames, what its source does (connects, stalls, disconnects, garbled bytes, the end) logged.
// One sensor is read on the calling thread; a rig's sensors each on a thread of its own, their
// frames merged by frame counter (FrameMerger, line.hpp), a sensor that sends nothing for the stall
// timeout while the others send given up on (sensor_lost) until it sends again (sensor_resumed).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <stop_token>
#include <string>
#include <vector>

#include "spraypath/line_config.hpp"

namespace spraypath::detail {

class SensorStreams {
 public:
  using Log = std::function<void(const char* event, const nlohmann::ordered_json& fields)>;
  /// The config's one source, or its rig's (scan.sensors); events go to `log` (thread-safe).
  SensorStreams(const LineConfig& config, Log log);
  ~SensorStreams();
  SensorStreams(const SensorStreams&) = delete;
  SensorStreams& operator=(const SensorStreams&) = delete;

  /// Reads until every stream has ended or `stop` is requested: the one sensor's frames go to
  /// `one`, a rig's merged frames to `rig`, in order, on the calling thread.
  void read(const std::stop_token& stop, const std::function<void(const std::vector<ProfileFrame>&)>& one,
            const std::function<void(const std::vector<RigFrame>&)>& rig);

  /// line_started's fields of the sources: source, format and, with a rig, each sensor's.
  [[nodiscard]] nlohmann::ordered_json describe() const;
  [[nodiscard]] std::string name() const;     ///< the one source, or "a rig of N sensors"
  [[nodiscard]] bool replayed() const;        ///< frames released at the recorded rate: every sensor replays a file
  [[nodiscard]] std::size_t garbled() const;  ///< lines or frames skipped as garbled, over every stream
  [[nodiscard]] std::uint64_t stalls() const noexcept { return stalls_; }
  [[nodiscard]] std::uint64_t disconnects() const noexcept { return disconnects_; }

 private:
  struct Stream;
  bool pump(Stream& st, const std::function<void(std::vector<ProfileFrame>)>& sink);
  std::vector<ProfileFrame> decode(Stream& st, std::vector<ProfileFrame> fs);
  void emit(const Stream& st, const char* event, nlohmann::ordered_json fields) const;
  void readRig(const std::stop_token& stop, const std::function<void(const std::vector<RigFrame>&)>& rig);
  void loseSilentSensors(FrameMerger& merger, const std::vector<std::chrono::steady_clock::time_point>& last_frame) const;

  const LineConfig& c_;
  Log log_;
  std::vector<std::unique_ptr<Stream>> streams_;  // one, or a rig's in its order
  std::atomic<std::uint64_t> stalls_{0}, disconnects_{0};
};

}  // namespace spraypath::detail
