#pragma once
/// \file line_source.hpp
/// Line mode's input: the bytes of a profile stream from a file, from standard input, or from a
/// TCP socket (connecting to the sensor, or accepting its connections), with reconnection.
/// Decoding is FrameDecoder's (line.hpp); pacing a file at the recorded rate is the runner's.

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>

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

}  // namespace spraypath
