#pragma once
// What the synthetic parts, the scanner and the line stream share (private to the synth module).
#include <Eigen/Core>
#include <cstdint>

namespace spraypath::detail {

using Vec2 = Eigen::Vector2d;

// A 64-bit mix (splitmix64's finaliser): independent seeds from a seed and a counter.
inline std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace spraypath::detail
