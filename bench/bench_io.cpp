// Reading 1M-point files from the page cache: binary PLY, binary PCD, binary_compressed PCD.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "bench_common.hpp"
#include "spraypath/io.hpp"

namespace sp = spraypath;

static void readFormat(benchmark::State& state, sp::FileFormat format, sp::Encoding encoding, const char* name) {
  const auto path = std::filesystem::temp_directory_path() / name;
  sp::writeFileAtomic(path, sp::encodeCloud(millionPointDoor(), format, encoding));
  for (auto _ : state) {
    auto r = sp::readFile(path);
    benchmark::DoNotOptimize(r.cloud.points.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * 1'000'000);
  std::filesystem::remove(path);
}

static void BM_ReadPlyBinary1M(benchmark::State& s) {
  readFormat(s, sp::FileFormat::ply, sp::Encoding::binary_little_endian, "spraypath_bench.ply");
}
static void BM_ReadPcdBinary1M(benchmark::State& s) {
  readFormat(s, sp::FileFormat::pcd, sp::Encoding::binary, "spraypath_bench.pcd");
}
static void BM_ReadPcdCompressed1M(benchmark::State& s) {
  readFormat(s, sp::FileFormat::pcd, sp::Encoding::binary_compressed, "spraypath_bench_z.pcd");
}
static void BM_ReadPlyAscii1M(benchmark::State& s) {
  readFormat(s, sp::FileFormat::ply, sp::Encoding::ascii, "spraypath_bench_a.ply");
}
static void BM_WritePlyBinary1M(benchmark::State& state) {
  const auto path = std::filesystem::temp_directory_path() / "spraypath_bench_w.ply";
  for (auto _ : state) sp::writeCloud(path, millionPointDoor());
  std::filesystem::remove(path);
}

BENCHMARK(BM_ReadPlyBinary1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadPcdBinary1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadPcdCompressed1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadPlyAscii1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WritePlyBinary1M)->Unit(benchmark::kMillisecond)->UseRealTime();
