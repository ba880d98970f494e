// Film-thickness simulation of the door's full planned path (surface and edge passes) on the
// 300 k-point scan (1 mm pitch) and the 1.2 M-point one (0.5 mm), and the interval search.
#include <benchmark/benchmark.h>

#include "spraypath/coating.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/normals.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/spacing.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
struct Door {
  sp::PointCloud cloud;
  sp::ToolPath path;
};
const Door& door(int fine) {
  auto make = [](double pitch) {
    sp::ScannerOptions o;
    o.yaw_deg = 30;
    o.noise_mm = 0.1;
    o.x_pitch_mm = o.frame_pitch_mm = pitch;
    Door d;
    d.cloud = sp::synthesize(sp::makePart("door"), o).cloud;
    d.cloud.labels.clear();
    d.path = sp::plan(d.cloud).path;
    return d;
  };
  static const Door one = make(1.0), half = make(0.5);
  return fine ? half : one;
}
}  // namespace

// Everything `spraypath simulate` computes after reading: k-d tree, spacing, normals, areas, rim, film, figures.
static void BM_SimulateDoor(benchmark::State& state) {
  const Door& d = door(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    auto r = sp::simulateCoating(d.cloud, d.path, sp::SprayModel{});
    benchmark::DoNotOptimize(r.thickness_um.data());
  }
  state.counters["points"] = static_cast<double>(d.cloud.size());
}

// The film integration alone (normals given, tree built once).
static void BM_FilmOnlyDoor(benchmark::State& state) {
  const Door& d = door(static_cast<int>(state.range(0)));
  sp::PointCloud c = d.cloud;
  c.normals.assign(c.size(), Eigen::Vector3f::UnitZ());
  const sp::KdTree tree(c.points);
  const double spacing = sp::medianSpacing(tree);
  for (auto _ : state) {
    auto r = sp::simulateCoating(c, tree, spacing, d.path, sp::SprayModel{});
    benchmark::DoNotOptimize(r.thickness_um.data());
  }
}

static void BM_OptimiseInterval(benchmark::State& state) {
  for (auto _ : state) {
    auto r = sp::optimiseInterval(sp::SprayModel{});
    benchmark::DoNotOptimize(r.interval_mm);
  }
}

BENCHMARK(BM_SimulateDoor)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();  // 0: 1 mm pitch, 1: 0.5 mm
BENCHMARK(BM_FilmOnlyDoor)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OptimiseInterval)->Unit(benchmark::kMillisecond)->UseRealTime();
