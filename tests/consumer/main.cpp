// Links the installed library: synthesise a door, preprocess it, check the result.
#include <spraypath/preprocess.hpp>
#include <spraypath/synth.hpp>

#include <cstdio>

int main() {
  spraypath::ScannerOptions scan;
  scan.x_pitch_mm = scan.frame_pitch_mm = 5.0;
  const auto s = spraypath::synthesize(spraypath::makePart("door"), scan);
  const auto r = spraypath::preprocess(s.cloud);
  std::printf("consumer: %zu points scanned, %zu after preprocessing\n", s.cloud.size(), r.cloud.size());
  return r.cloud.size() > 10000 ? 0 : 1;
}
