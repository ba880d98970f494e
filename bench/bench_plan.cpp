// The surface planner on the 600 × 500 door (1 mm pitch ≈ 300 k points, 0.5 mm ≈ 1.2 M points):
// the whole plan, and slicing with the paper's band (d = a/2) against the adaptive band.
#include <benchmark/benchmark.h>

#include "spraypath/kdtree.hpp"
#include "spraypath/normals.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
const sp::PointCloud& door(double pitch) {
  static const sp::PointCloud one = [] {
    sp::ScannerOptions o;
    o.yaw_deg = 30;
    o.noise_mm = 0.1;
    return sp::synthesize(sp::makePart("door"), o).cloud;
  }();
  static const sp::PointCloud half = [] {
    sp::ScannerOptions o;
    o.yaw_deg = 30;
    o.noise_mm = 0.1;
    o.x_pitch_mm = o.frame_pitch_mm = 0.5;
    return sp::synthesize(sp::makePart("door"), o).cloud;
  }();
  return pitch < 1 ? half : one;
}
}  // namespace

static void BM_PlanDoor(benchmark::State& state) {
  const auto& c = door(state.range(0) == 1 ? 1.0 : 0.5);
  for (auto _ : state) {
    auto r = sp::plan(c);
    benchmark::DoNotOptimize(r.path.passes.data());
  }
  state.counters["points"] = static_cast<double>(c.size());
}

static void BM_SliceDoor(benchmark::State& state) {
  const auto& c = door(1.0);
  const auto fr = sp::alignCloud(c);
  sp::SliceOptions o;
  o.band = state.range(0) == 0 ? sp::BandMode::paper : sp::BandMode::adaptive;
  for (auto _ : state) {
    auto r = sp::sliceCloud(fr.aligned, 1.0, o);
    benchmark::DoNotOptimize(r.cuts.data());
  }
  state.SetLabel(state.range(0) == 0 ? "paper band d = a'/2" : "adaptive band d = 4 x spacing");
}

BENCHMARK(BM_PlanDoor)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();  // 1: 1 mm pitch, 2: 0.5 mm
BENCHMARK(BM_SliceDoor)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The edge stages alone (boundary detection, clustering, ordering, fitting, normals, gun path),
// on the shared index the planner builds anyway.
static void BM_EdgesDoor(benchmark::State& state) {
  const auto& c = door(state.range(0) == 1 ? 1.0 : 0.5);
  const auto fr = sp::alignCloud(c);
  const sp::KdTree tree(c.points);
  const double spacing = sp::medianSpacing(tree);
  for (auto _ : state) {
    auto r = sp::planEdges(c, tree, fr.frame, spacing, fr.frame.centroid, {}, {}, {}, {});
    benchmark::DoNotOptimize(r.passes.data());
  }
  state.counters["points"] = static_cast<double>(c.size());
}
BENCHMARK(BM_EdgesDoor)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();  // 1: 1 mm pitch, 2: 0.5 mm
