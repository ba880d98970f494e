// Preprocessing stages on 1M points: k-d tree build, voxel grid, statistical outlier removal.
#include <benchmark/benchmark.h>

#include "bench_common.hpp"
#include "spraypath/preprocess.hpp"

namespace sp = spraypath;

static void BM_KdTreeBuild1M(benchmark::State& state) {
  const auto& c = millionPointDoor();
  for (auto _ : state) {
    sp::KdTree tree(c.points);
    benchmark::DoNotOptimize(&tree);
  }
}

static void BM_Voxel1M(benchmark::State& state) {
  const auto& c = millionPointDoor();
  for (auto _ : state) {
    auto r = sp::voxelDownsample(c, static_cast<double>(state.range(0)) / 10.0);
    benchmark::DoNotOptimize(r.cloud.points.data());
  }
}

// SOR with k = 16 including the k-d tree build (what `preprocess` does).
static void BM_Sor1M(benchmark::State& state) {
  const auto& c = millionPointDoor();
  for (auto _ : state) {
    sp::KdTree tree(c.points);
    auto keep = sp::statisticalInliers(c, tree, {.k = 16, .std_ratio = 2.0});
    benchmark::DoNotOptimize(keep);
  }
}

static void BM_BackgroundAuto1M(benchmark::State& state) {
  const auto& c = millionPointDoor();
  sp::BackgroundOptions o;
  o.mode = sp::BackgroundMode::automatic;
  for (auto _ : state) {
    auto r = sp::removeBackground(c, o);
    benchmark::DoNotOptimize(r.kept.data());
  }
}

BENCHMARK(BM_KdTreeBuild1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Voxel1M)->Arg(10)->Arg(20)->Unit(benchmark::kMillisecond)->UseRealTime();  // 1 mm and 2 mm voxels
BENCHMARK(BM_Sor1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BackgroundAuto1M)->Unit(benchmark::kMillisecond)->UseRealTime();
