#pragma once
// What the synthetic parts, the scanner and the line stream share (private to the synth module).
#include <Eigen/Core>
#include <cstdint>

#include "spraypath/synth.hpp"

namespace spraypath::detail {

using Vec2 = Eigen::Vector2d;

// A 64-bit mix (splitmix64's finaliser): independent seeds from a seed and a counter.
inline std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The sample grid of a scan by the top sensor: columns i0..i1 across the belt, frames c0..c1 along it.
struct Grid {
  std::int64_t i0 = 0, i1 = 0, c0 = 0, c1 = 0;
};

// The part placed on the belt (s.part_to_base, s.scan) and the grid over its rotated box and the margin.
Grid placeOnBelt(const PartModel& part, const ScannerOptions& o, SynthScan& s);

// Realistic outliers round the part (ScannerOptions::air_outliers), appended to s.cloud, labelled outlier.
void addAirOutliers(const ScannerOptions& o, SynthScan& s);

// The true rims on the top surface (s.rims), densified to <= 2 mm between points.
void addRims(const PartModel& part, SynthScan& s);

// synthesize() with ScannerOptions::rig: every sensor casts its rays at the part's solid.
SynthScan synthesizeRig(const PartModel& part, const ScannerOptions& o);

}  // namespace spraypath::detail
