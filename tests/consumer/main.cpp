// Links the installed library by component: synthesise a door (synth), plan it (pipeline), write
// its program (export); check that the plan is safe and the program is not empty.
#include <spraypath/export.hpp>
#include <spraypath/plan.hpp>
#include <spraypath/synth.hpp>

#include <cstdio>

int main() {
  spraypath::ScannerOptions scan;
  scan.x_pitch_mm = scan.frame_pitch_mm = 5.0;
  const auto s = spraypath::synthesize(spraypath::makePart("door"), scan);
  const auto r = spraypath::plan(s.cloud);
  const spraypath::ExportResult program = spraypath::exportProgram(r.path, r.gun_speed_mm_s);
  std::printf("consumer: %zu points scanned, %zu passes, %zu motions in the program\n", s.cloud.size(), r.path.passes.size(),
              program.motions);
  return r.path.safe.value_or(false) && r.path.passes.size() >= 4 && program.motions > 10 ? 0 : 1;
}
