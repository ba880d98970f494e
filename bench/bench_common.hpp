#pragma once
// A 1,000,000-point noisy door scan shared by the benchmarks (built once per process).
#include "spraypath/synth.hpp"

inline const spraypath::PointCloud& millionPointDoor() {
  static const spraypath::PointCloud cloud = [] {
    spraypath::ScannerOptions o;
    o.x_pitch_mm = o.frame_pitch_mm = 0.5;  // 1201 × 1001 samples on the door
    o.noise_mm = 0.1;
    o.yaw_deg = 0;
    spraypath::PointCloud c = spraypath::synthesize(spraypath::makePart("door"), o).cloud;
    c.points.resize(1'000'000);
    c.labels.clear();
    return c;
  }();
  return cloud;
}
