// spraypath replay: its flags and what it runs (see README, Commands).
#include "cli.hpp"

#include <fmt/format.h>

#include <thread>

#include "spraypath/error.hpp"
#include "spraypath/line.hpp"
#include "spraypath/line_source.hpp"

namespace spraypath::cli {

namespace {

struct ReplayArgs {
  std::string input, to, format;
  double rate = 500;
  bool quiet = false;
};

// Plays a recorded stream to a TCP listener (a `spraypath line` with source.listen) frame by frame
// at the frame rate, as a line sensor would: binary frames on the wire.
void runReplay(const ReplayArgs& a) {
  if (!(a.rate > 0)) usageError("--rate must be > 0 Hz");
  const auto colon = a.to.rfind(':');
  if (colon == std::string::npos) usageError(fmt::format("--to: '{}' is not HOST:PORT", a.to));
  const std::string host = a.to.substr(0, colon);
  const int port = static_cast<int>(parseList(a.to.substr(colon + 1), 1, "--to port")[0]);
  std::ifstream in(a.input, std::ios::binary);
  if (!in) throw sp::Error(sp::ErrorKind::bad_input, fmt::format("cannot open {}", a.input));
  sp::ByteSink sink(host, port);  // the listener may start after us: 10 s of tries
  sp::FrameDecoder dec(streamFormat(a.format, a.input));
  std::optional<std::int64_t> first;
  std::chrono::steady_clock::time_point start;
  std::size_t sent = 0;
  std::string chunk(1 << 20, '\0');
  auto send = [&](const std::vector<sp::ProfileFrame>& frames) {
    for (const auto& f : frames) {
      if (!first) first = f.counter, start = std::chrono::steady_clock::now();
      std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(static_cast<double>(f.counter - *first) / a.rate)));
      if (!sink.send(sp::encodeFrame(f)))
        throw sp::Error(sp::ErrorKind::output, fmt::format("{}: the listener closed the connection after {} frames", a.to, sent));
      ++sent;
    }
  };
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    send(dec.feed(std::string_view(chunk.data(), static_cast<std::size_t>(in.gcount()))));
  }
  send(dec.finish());
  if (!a.quiet)
    fmt::print("replayed {} frames to {} at {} Hz in {:.1f} s ({} garbled skipped)\n", sent, a.to, a.rate,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), dec.garbled());
}

}  // namespace

Command addReplayCommand(CLI::App& app) {
  const auto holder = std::make_shared<ReplayArgs>();
  ReplayArgs& rp_line = *holder;
  auto* c_replay =
      app.add_subcommand("replay", "play a recorded profile stream to a TCP listener at the frame rate, like a line sensor");
  c_replay->add_option("input", rp_line.input, "profile CSV or binary frames (.spf)")->required();
  c_replay->add_option("--to", rp_line.to, "HOST:PORT of the listener (spraypath line with source.listen)")->required();
  c_replay->add_option("--rate", rp_line.rate, "frames per second, by frame counter (default 500)");
  c_replay->add_option("--format", rp_line.format, "csv or binary (default: binary for .spf/.bin, else csv)")
      ->check(CLI::IsMember({"csv", "binary"}));
  return {c_replay, [holder](const Globals& g) {
            holder->quiet = g.quiet;
            runReplay(*holder);
          }};
}

}  // namespace spraypath::cli
