#pragma once
/// \file line_source.hpp
/// Line mode's input: the bytes of a profile stream from a file, from standard input, or from a
/// TCP socket (connecting to the sensor, or accepting its connections), with reconnection; and the
/// sending end of such a socket (what a sensor does, and `spraypath replay`). Decoding is
/// FrameDecoder's (line.hpp); pacing a file at the recorded rate is the runner's.

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace spraypath {

/// Where the profiles come from.
struct SourceOptions {
  enum class Kind { file, stdin_stream, tcp };
  Kind kind = Kind::file;
  std::filesystem::path path;         ///< file: the recorded stream
  std::string host = "127.0.0.1";     ///< tcp: address to connect to, or to listen on
  int port = 0;                       ///< tcp: port, 1–65535 (listen: 0 picks a free one)
  bool listen = false;                ///< tcp: wait for the sender to connect instead of connecting to it
  bool reconnect = true;              ///< tcp: after a disconnect connect (or accept) again; false: a disconnect ends the stream
  double reconnect_interval_s = 0.2;  ///< tcp: wait between connection attempts, s, > 0
  void validate() const;              ///< throws Error(usage)
};

/// What one read() brought.
enum class ReadStatus {
  data,          ///< bytes were appended
  timeout,       ///< nothing within the wait (or not connected yet)
  connected,     ///< a TCP connection was made (no bytes yet)
  disconnected,  ///< the TCP peer went away; the source will reconnect
  end            ///< end of file or of standard input, or a disconnect with reconnect off: nothing more will come
};

/// A byte stream. Not thread-safe; one reader.
class ByteSource {
 public:
  /// Opens the file, or binds the listening socket (connecting waits for read()). Throws
  /// Error(bad_input) for a file that cannot be opened, Error(usage) for an address or port that
  /// cannot be used.
  explicit ByteSource(const SourceOptions& options);
  ~ByteSource();
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;

  /// Waits at most `wait` for bytes and appends them to `out`.
  ReadStatus read(std::string& out, std::chrono::milliseconds wait);
  /// "file PATH", "stdin", "tcp://HOST:PORT" (listen: "tcp listen HOST:PORT").
  [[nodiscard]] std::string describe() const;
  /// The listening port (tcp listen; useful with port 0), else the configured port.
  [[nodiscard]] int port() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The sending end of a TCP profile stream: connected to a listener, sends bytes unbuffered
/// (TCP_NODELAY: each frame leaves when it is sent, as from a sensor). Not thread-safe.
class ByteSink {
 public:
  /// Connects to host:port, trying again every `retry` for up to `patience` (the listener may start
  /// after the sender). Throws Error(usage) for a host that cannot be resolved or a port outside
  /// [1, 65535], Error(output) when no connection could be made.
  ByteSink(const std::string& host, int port, std::chrono::milliseconds patience = std::chrono::seconds(10),
           std::chrono::milliseconds retry = std::chrono::milliseconds(100));
  ~ByteSink();
  ByteSink(const ByteSink&) = delete;
  ByteSink& operator=(const ByteSink&) = delete;

  /// Sends all of `bytes`; false when the peer has closed the connection (nothing more can be sent).
  [[nodiscard]] bool send(std::string_view bytes);

 private:
  int fd_ = -1;
};

}  // namespace spraypath
