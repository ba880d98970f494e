// Line mode's ingestion: decoding frames (binary and CSV) and separating parts, per frame of a
// 1800 mm belt at 1 mm pitch (1,801 samples) carrying doors: the work the ingestion thread does
// 500 times a second beside the planner.
#include <benchmark/benchmark.h>

#include "spraypath/line.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
const std::vector<sp::ProfileFrame>& doorFrames() {
  static const std::vector<sp::ProfileFrame> frames = [] {
    sp::LineStreamOptions o;
    o.parts = 2;
    o.names = {"door"};
    o.side_by_side = 0;
    sp::LineGenerator g(o);
    std::vector<sp::ProfileFrame> out;
    for (sp::ProfileFrame f; g.next(f.counter, f.samples);) out.push_back(f);
    return out;
  }();
  return frames;
}
}  // namespace

static void BM_LineSeparatorPush(benchmark::State& state) {
  const auto& frames = doorFrames();
  sp::LineOptions o;
  o.scan.pitch_mm_per_frame = 1;
  o.index_block_points = static_cast<std::size_t>(state.range(0));
  if (state.range(1) == 0) o.neighbours.reset();  // 0: neither, 1: neighbourhoods, 2: and boundary verdicts
  if (state.range(1) < 2) o.boundary.reset();
  std::size_t parts = 0;
  for (auto _ : state) {
    sp::LineSeparator sep(o);
    for (const auto& f : frames) parts += sep.push(f.counter, f.samples).size();
    parts += sep.finish().size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * frames.size()));
  state.counters["frames"] = static_cast<double>(frames.size());
  state.SetLabel(!o.neighbours && !o.index_block_points ? "separation only"
                 : !o.neighbours                        ? "with k-d blocks while scanning"
                 : !o.boundary                          ? "with k-d blocks and neighbourhoods while scanning"
                                                        : "with k-d blocks, neighbourhoods and boundary verdicts while scanning");
  benchmark::DoNotOptimize(parts);
}
BENCHMARK(BM_LineSeparatorPush)
    ->Args({0, 0})
    ->Args({32768, 0})
    ->Args({32768, 1})
    ->Args({32768, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

static void BM_FrameDecoder(benchmark::State& state) {
  const auto& frames = doorFrames();
  const bool binary = state.range(0) == 1;
  std::string bytes;
  std::vector<sp::ProfileSample> rows;
  for (const auto& f : frames) {
    if (binary) {
      bytes += sp::encodeFrame(f);
    } else {
      rows.clear();
      for (const auto& s : f.samples) rows.push_back({f.counter, s.x(), s.y()});
      bytes += sp::encodeProfiles(rows);
    }
  }
  std::size_t n = 0;
  for (auto _ : state) {
    sp::FrameDecoder d(binary ? sp::FrameDecoder::Format::binary : sp::FrameDecoder::Format::csv);
    for (std::size_t at = 0; at < bytes.size(); at += 65536) n += d.feed(std::string_view(bytes).substr(at, 65536)).size();
    n += d.finish().size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
  state.SetLabel(binary ? "binary frames" : "profile CSV");
  benchmark::DoNotOptimize(n);
}
BENCHMARK(BM_FrameDecoder)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();
